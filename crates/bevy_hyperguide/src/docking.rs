//! Docking with a port on another entity's body (SPEC §13), as a component.

use bevy::prelude::*;
use hyperguide_rapier::{Corridor, Docking};

use crate::components::GuidanceGoal;

/// Docks this guided entity's `face` (a pose in its own frame: origin at the face's centre,
/// `+z` out of the body) with `port` (a pose in `station`'s frame, `+z` out of the
/// station's face), along the approach corridor, as the station moves and turns. The two
/// faces may touch there and nowhere else (see `hyperguide_rapier::Docking`).
///
/// While it docks, the docking sets the goal: the entity's [`GuidanceGoal`] (which this
/// component requires) is not used, and changing it starts the docking over. Remove this
/// component to undock; the body then holds its last goal.
/// [`BodyDocked`](crate::BodyDocked) is sent when it docks, and the telemetry's body report
/// carries the docking's figures.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
#[require(GuidanceGoal)]
pub struct DockWith {
    /// The entity with the station's rigid body.
    #[entities]
    pub station: Entity,
    /// The port in the station's frame (scale ignored).
    pub port: Transform,
    /// This entity's docking face in its own frame (scale ignored).
    pub face: Transform,
    /// How far from each face's centre the two may touch, m (at least half the diagonal of
    /// this entity's face).
    pub face_radius: f32,
    /// The approach corridor.
    pub corridor: Corridor,
    /// The station's collider entity that carries the port: the only one of its colliders
    /// this entity may touch. `None`: the one that meets the port's centre (see
    /// `hyperguide_rapier::Docking::port_collider`).
    #[entities]
    pub port_collider: Option<Entity>,
    /// This entity's collider entity that carries its face. `None`: the one that meets
    /// the face's centre.
    #[entities]
    pub face_collider: Option<Entity>,
}

impl DockWith {
    /// Docks `face` with `port` on `station`, with the default corridor and face radius
    /// (`Docking::DEFAULT_FACE_RADIUS`).
    #[must_use]
    pub fn new(station: Entity, port: Transform, face: Transform) -> Self {
        Self {
            station,
            port,
            face,
            face_radius: Docking::DEFAULT_FACE_RADIUS,
            corridor: Corridor::default(),
            port_collider: None,
            face_collider: None,
        }
    }
}
