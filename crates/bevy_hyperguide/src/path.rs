//! Paths of waypoints as a component: a patrol, or a route from a navmesh crate.

use bevy::prelude::*;
use hyperguide_rapier::{PathFollower, PathHeading};

use crate::components::GuidanceGoal;

/// Flies this guided entity through `waypoints` without stopping at each corner, then
/// holds at the last or, `looped`, goes round for ever. Each physics step the plugin
/// rewrites its [`GuidanceGoal`] (which it requires): a point `lookahead` ahead along the
/// path, moving at `speed` as the goal's feed-forward (`hyperguide_rapier::PathFollower`).
/// [`WaypointReached`](crate::WaypointReached) is sent as each waypoint is passed, the
/// last one when the path is finished; a path that cannot be flown (fewer than two
/// waypoints, a non-finite one) is rejected with
/// [`GuidanceRejected`](crate::GuidanceRejected).
///
/// A `Vec<Vec3>`, as a navmesh crate returns a route, converts into one; so does a
/// `Vec<Transform>` of waypoint poses, whose attitudes the goal turns through
/// ([`PathHeading::Waypoints`]).
#[derive(Component, Reflect, Clone, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
#[require(GuidanceGoal)]
pub struct GuidancePath {
    /// The waypoints, in order.
    pub waypoints: Vec<Vec3>,
    /// Back to the first waypoint after the last, for ever; otherwise hold at the last.
    pub looped: bool,
    /// The speed along the path, m/s; `None`: the entity's coast speed.
    pub speed: Option<f32>,
    /// How far ahead of the body its goal leads it, m.
    pub lookahead: f32,
    /// How close to a waypoint counts as passing it, m.
    pub pass_radius: f32,
    /// The goal's attitude along the path.
    pub heading: PathHeading,
    /// The follower built from the fields above (the body's place on the path is not
    /// saved: a path loaded from a scene starts at its beginning).
    #[reflect(ignore)]
    pub(crate) follower: Option<PathFollower>,
    /// The path was rejected: it is tried again once it changes.
    #[reflect(ignore)]
    pub(crate) rejected: bool,
}

impl GuidancePath {
    /// A path through `waypoints` that holds at the last, at the entity's coast speed,
    /// with a lookahead of 1 m and a pass radius of 0.5 m, and the attitude it had.
    #[must_use]
    pub fn new(waypoints: Vec<Vec3>) -> Self {
        Self {
            waypoints,
            looped: false,
            speed: None,
            lookahead: 1.0,
            pass_radius: 0.5,
            heading: PathHeading::Fixed(Quat::IDENTITY),
            follower: None,
            rejected: false,
        }
    }

    /// The same path, going round for ever.
    #[must_use]
    pub fn looped(self) -> Self {
        Self {
            looped: true,
            ..self
        }
    }

    /// The same path, flown at `speed` m/s.
    #[must_use]
    pub fn with_speed(self, speed: f32) -> Self {
        Self {
            speed: Some(speed),
            ..self
        }
    }

    /// The same path, with the goal `lookahead` m ahead of the body.
    #[must_use]
    pub fn with_lookahead(self, lookahead: f32) -> Self {
        Self { lookahead, ..self }
    }

    /// The same path, with this attitude rule.
    #[must_use]
    pub fn with_heading(self, heading: PathHeading) -> Self {
        Self { heading, ..self }
    }
}

impl From<Vec<Vec3>> for GuidancePath {
    fn from(waypoints: Vec<Vec3>) -> Self {
        Self::new(waypoints)
    }
}

impl From<Vec<Transform>> for GuidancePath {
    fn from(poses: Vec<Transform>) -> Self {
        let (waypoints, attitudes) = poses.iter().map(|p| (p.translation, p.rotation)).unzip();
        Self::new(waypoints).with_heading(PathHeading::Waypoints(attitudes))
    }
}
