//! Typed errors of the adapter: registration, goals, and bodies it cannot guide.

use hyperguide_field::ParameterError;
use rapier3d::prelude::{RigidBodyHandle, RigidBodyType};

/// Why a body cannot be registered, or its goal or settings cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GuidanceError {
    /// The handle is not in the `RigidBodySet`.
    #[error("rigid body {0:?} does not exist in the RigidBodySet")]
    UnknownBody(RigidBodyHandle),
    /// Only dynamic bodies can be guided by forces.
    #[error("rigid body {handle:?} is {body_type:?}; only dynamic bodies can be guided")]
    NotDynamic {
        /// The body.
        handle: RigidBodyHandle,
        /// Its type.
        body_type: RigidBodyType,
    },
    /// The body has no mass (no collider with density, and no additional mass).
    #[error("rigid body {handle:?} has mass {mass}; guidance needs a positive, finite mass")]
    NoMass {
        /// The body.
        handle: RigidBodyHandle,
        /// Its mass.
        mass: f32,
    },
    /// The body is not registered.
    #[error("rigid body {0:?} is not guided")]
    NotGuided(RigidBodyHandle),
    /// A goal, gain, limit or barrier parameter is invalid.
    #[error("invalid {context} {scope}: {source}")]
    Parameter {
        /// Whose setting it is: the guidance's, or one body's.
        scope: ParameterScope,
        /// `"goal"`, `"gains"`, `"limits"`, `"barrier"` or `"candidate_search"`.
        context: &'static str,
        /// The field and value.
        #[source]
        source: ParameterError,
    },
    /// A body cannot dock with itself.
    #[error("rigid body {0:?} cannot dock with itself: `Docking::station` must be another body")]
    DockingWithItself(RigidBodyHandle),
    /// The collider that carries a docking face cannot be told: the one named is not the
    /// body's, none or several of the body's colliders meet the face's centre, or it is a
    /// compound shape (the exemption would cover all of it).
    #[error("docking: {which} of rigid body {body:?}: {why}")]
    DockingCollider {
        /// The body the face is on: the station (`which` is "the port's collider") or the
        /// docking body ("the face's collider").
        body: RigidBodyHandle,
        /// "the port's collider" or "the face's collider".
        which: &'static str,
        /// What is wrong, with the figures.
        why: String,
    },
    /// `parallel` was asked for, but the crate was built without its `parallel` feature.
    #[error("parallel evaluation needs hyperguide_rapier's `parallel` cargo feature")]
    ParallelUnavailable,
}

/// Whose parameter was invalid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterScope {
    /// A guidance-wide setting ([`GuidanceConfig`](crate::GuidanceConfig)).
    Guidance,
    /// One body's goal or settings.
    Body(RigidBodyHandle),
}

impl std::fmt::Display for ParameterScope {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Guidance => f.write_str("in the guidance configuration"),
            Self::Body(handle) => write!(f, "for rigid body {handle:?}"),
        }
    }
}
