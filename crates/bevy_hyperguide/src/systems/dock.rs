//! Handing dockings to the guidance, and the message when a body docks.

use std::collections::HashSet;

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use bevy_rapier3d::rapier::math::Pose;
use hyperguide_rapier::{Docking, DockingPhase};

use crate::docking::DockWith;
use crate::state::{DockingBook, GuidanceState};
use crate::telemetry::{BodyDocked, GuidanceRejected};

fn pose(transform: &Transform) -> Pose {
    Pose::from_parts(transform.translation, transform.rotation)
}

/// Hands new and changed dockings to the guidance, and docks again a body whose docking a
/// new goal or registration ended; undocks the removed ones. A docking that was rejected is
/// tried again only once its `DockWith` changes, so the rejection is reported once.
pub(crate) fn dock_entities(
    mut state: ResMut<GuidanceState>,
    mut book: ResMut<DockingBook>,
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
        book.rejected.remove(&entity);
        if let Some(handle) = state.handle(entity) {
            let _ = state.guidance_mut().undock(handle);
        }
    }
    for (entity, dock) in &dockings {
        let Some(handle) = state.handle(entity) else {
            continue;
        };
        if dock.is_changed() {
            book.rejected.remove(&entity);
        } else if state.guidance().docking(handle).is_some() || book.rejected.contains(&entity) {
            continue;
        }
        let Ok(station) = handles.get(dock.station) else {
            let error = format!(
                "its docking station {} has no rapier rigid body",
                dock.station
            );
            warn!("DockWith on {entity} rejected: {error}");
            rejected.write(GuidanceRejected { entity, error });
            book.rejected.insert(entity);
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
            book.rejected.insert(entity);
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
