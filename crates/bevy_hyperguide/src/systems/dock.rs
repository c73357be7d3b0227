//! Handing dockings to the guidance, and the message when a body docks.

use bevy::ecs::entity::EntityHashSet;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{
    DefaultRapierContext, RapierContextColliders, RapierRigidBodySet,
};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use bevy_rapier3d::rapier::math::Pose;
use hyperguide_rapier::{Docking, DockingPhase};

use crate::docking::DockWith;
use crate::state::{DockingBook, GuidanceState, unmark};
use crate::telemetry::{BodyDocked, GuidanceRejected, announce};

/// Where rejected dockings are reported.
#[derive(SystemParam)]
pub(crate) struct Rejections<'w, 's> {
    messages: MessageWriter<'w, GuidanceRejected>,
    commands: Commands<'w, 's>,
}

impl Rejections<'_, '_> {
    fn report(&mut self, event: GuidanceRejected) {
        warn!("DockWith on {} rejected: {}", event.entity, event.error);
        announce(&mut self.messages, &mut self.commands, event);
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
    mut book: ResMut<DockingBook>,
    context: Query<(&RapierRigidBodySet, &RapierContextColliders), With<DefaultRapierContext>>,
    dockings: Query<(Entity, Ref<DockWith>)>,
    handles: Query<&RapierRigidBodyHandle>,
    mut removed: RemovedComponents<DockWith>,
    mut rejected: Rejections,
) {
    let Ok((set, colliders)) = context.single() else {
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
            rejected.report(GuidanceRejected { entity, error });
            book.rejected.insert(entity);
            continue;
        };
        // Named colliders by their entities; one with no rapier collider is refused.
        let named = |entity: Option<Entity>, which: &str| match entity {
            None => Ok(None),
            Some(e) => colliders
                .entity2collider()
                .get(&e)
                .map(|&h| Some(h))
                .ok_or(format!("its DockWith::{which} {e} has no rapier collider")),
        };
        let carriers = named(dock.port_collider, "port_collider")
            .and_then(|port| Ok((port, named(dock.face_collider, "face_collider")?)));
        let (port_collider, face_collider) = match carriers {
            Ok(carriers) => carriers,
            Err(error) => {
                rejected.report(GuidanceRejected { entity, error });
                book.rejected.insert(entity);
                continue;
            }
        };
        let docking = Docking {
            station: station.0,
            port: pose(&dock.port),
            face: pose(&dock.face),
            face_radius: dock.face_radius,
            corridor: dock.corridor,
            port_collider,
            face_collider,
        };
        let colliders = &colliders.colliders;
        if let Err(error) = state
            .guidance_mut()
            .dock(&set.bodies, colliders, handle, docking)
        {
            book.rejected.insert(entity);
            let event = GuidanceRejected {
                entity,
                error: error.to_string(),
            };
            rejected.report(event);
        }
    }
}

/// `BodyDocked` once per docking, when its phase turns to docked.
pub(crate) fn docked_messages(
    docked: &mut EntityHashSet,
    entity: Entity,
    phase: Option<DockingPhase>,
    messages: &mut MessageWriter<BodyDocked>,
    commands: &mut Commands,
) {
    if phase == Some(DockingPhase::Docked) {
        if docked.insert(entity) {
            announce(messages, commands, BodyDocked(entity));
        }
    } else {
        unmark(docked, entity);
    }
}
