//! Docking with a port on another entity's body (SPEC §13), as a component.

use std::collections::HashSet;

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use bevy_rapier3d::rapier::math::Pose;
use hyperguide_rapier::{Corridor, Docking, DockingPhase};

use crate::components::GuidanceGoal;
use crate::plugin::GuidanceState;
use crate::telemetry::{BodyDocked, GuidanceRejected};

/// Docks this guided entity's `face` (a pose in its own frame: origin at the face's centre,
/// `+z` out of the body) with `port` (a pose in `station`'s frame, `+z` out of the
/// station's face), along the approach corridor, as the station moves and turns. The two
/// faces may touch there and nowhere else (see `hyperguide_rapier::Docking`).
///
/// While it docks, the docking sets the goal: the entity's [`GuidanceGoal`] (which this
/// component requires) is not used, and changing it starts the docking over. Remove this
/// component to undock; the body then holds its last goal. [`BodyDocked`] is sent when it
/// docks, and the telemetry's body report carries the docking's figures.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(opaque)]
#[reflect(Component, Debug, PartialEq, Clone)]
#[require(GuidanceGoal)]
pub struct DockWith {
    /// The entity with the station's rigid body.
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
        }
    }
}

fn pose(transform: &Transform) -> Pose {
    Pose::from_parts(transform.translation, transform.rotation)
}

/// Hands new and changed dockings to the guidance, and docks again a body whose docking a
/// new goal or registration ended; undocks the removed ones. A docking that was rejected is
/// tried again only once its `DockWith` changes, so the rejection is reported once.
pub(crate) fn dock_entities(
    mut state: ResMut<GuidanceState>,
    context: Query<&RapierRigidBodySet, With<DefaultRapierContext>>,
    dockings: Query<(Entity, Ref<DockWith>)>,
    handles: Query<&RapierRigidBodyHandle>,
    mut removed: RemovedComponents<DockWith>,
    mut rejected: MessageWriter<GuidanceRejected>,
) {
    let Ok(set) = context.single() else {
        return;
    };
    for entity in removed.read() {
        state.rejected_docks.remove(&entity);
        if let Some(handle) = state.handle(entity) {
            let _ = state.guidance_mut().undock(handle);
        }
    }
    for (entity, dock) in &dockings {
        let Some(handle) = state.handle(entity) else {
            continue;
        };
        if dock.is_changed() {
            state.rejected_docks.remove(&entity);
        } else if state.guidance().docking(handle).is_some()
            || state.rejected_docks.contains(&entity)
        {
            continue;
        }
        let Ok(station) = handles.get(dock.station) else {
            let error = format!(
                "its docking station {} has no rapier rigid body",
                dock.station
            );
            warn!("DockWith on {entity} rejected: {error}");
            rejected.write(GuidanceRejected { entity, error });
            state.rejected_docks.insert(entity);
            continue;
        };
        let docking = Docking {
            station: station.0,
            port: pose(&dock.port),
            face: pose(&dock.face),
            face_radius: dock.face_radius,
            corridor: dock.corridor,
        };
        if let Err(error) = state.guidance_mut().dock(&set.bodies, handle, docking) {
            state.rejected_docks.insert(entity);
            warn!("DockWith on {entity} rejected: {error}");
            rejected.write(GuidanceRejected {
                entity,
                error: error.to_string(),
            });
        }
    }
}

/// `BodyDocked` once per docking, when its phase turns to docked.
pub(crate) fn docked_messages(
    docked: &mut HashSet<Entity>,
    entity: Entity,
    phase: Option<DockingPhase>,
    messages: &mut MessageWriter<BodyDocked>,
) {
    if phase == Some(DockingPhase::Docked) {
        if docked.insert(entity) {
            messages.write(BodyDocked(entity));
        }
    } else {
        docked.remove(&entity);
    }
}
