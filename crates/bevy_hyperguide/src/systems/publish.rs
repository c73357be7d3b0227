//! Publishing each step: the telemetry, each entity's `GuidanceStatus`, and the
//! convergence, stall, docking and drop messages and entity events.

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{
    DefaultRapierContext, RapierContextColliders, RapierRigidBodySet,
};

use super::dock::docked_messages;
use crate::components::GuidanceStatus;
use crate::state::{DockingBook, GuidanceState, unmark};
use crate::telemetry::{
    BodyConverged, BodyDocked, BodyStalled, GoalBlocked, GuidanceDropped, GuidanceTelemetry,
    announce,
};
use hyperguide_rapier::GoalBlock;

/// What publishing reports.
#[derive(SystemParam)]
pub(crate) struct PublishMessages<'w> {
    converged: MessageWriter<'w, BodyConverged>,
    stalled: MessageWriter<'w, BodyStalled>,
    dropped: MessageWriter<'w, GuidanceDropped>,
    docked: MessageWriter<'w, BodyDocked>,
    blocked: MessageWriter<'w, GoalBlocked>,
}

pub(crate) fn publish(
    mut state: ResMut<GuidanceState>,
    mut telemetry: ResMut<GuidanceTelemetry>,
    context: Query<(&RapierRigidBodySet, &RapierContextColliders), With<DefaultRapierContext>>,
    mut book: ResMut<DockingBook>,
    mut messages: PublishMessages,
    mut statuses: Query<&mut GuidanceStatus>,
    mut commands: Commands,
) {
    let (state, book) = (&mut *state, &mut *book);
    if !state.stepped {
        return;
    }
    let report = state.guidance.report();
    for dropped in &report.dropped {
        if let Some(&entity) = state.entities.get(&dropped.handle) {
            warn!("guided entity {entity} left guidance: {:?}", dropped.reason);
            let event = GuidanceDropped {
                entity,
                reason: dropped.reason,
            };
            announce(&mut messages.dropped, &mut commands, event);
        }
    }
    let telemetry = &mut *telemetry;
    telemetry.report.clone_from(report);
    telemetry.steps += 1;
    telemetry.step_time = state.step_time;
    state.map_report();
    let report = state.guidance.report();
    telemetry.entities.clear();
    telemetry
        .entities
        .extend(state.report_entities.iter().map(|&(_, entity)| entity));
    for (body, &(_, entity)) in report.bodies.iter().zip(&state.report_entities) {
        let Some(entity) = entity else {
            continue;
        };
        if let Ok(mut status) = statuses.get_mut(entity) {
            status.set_if_neq(GuidanceStatus::from(body));
        }
        if body.converged && state.converged.insert(entity) {
            announce(
                &mut messages.converged,
                &mut commands,
                BodyConverged(entity),
            );
        } else if !body.converged {
            unmark(&mut state.converged, entity);
        }
        docked_messages(
            &mut book.docked,
            entity,
            body.docking.map(|d| d.phase),
            &mut messages.docked,
            &mut commands,
        );
        if let Some(block) = body.goal_blocked {
            if state.blocked.insert(entity) {
                let by = context
                    .single()
                    .ok()
                    .and_then(|(set, colliders)| match block {
                        GoalBlock::Obstacle(collider) => colliders.collider_entity(collider),
                        GoalBlock::Goal(other) => set.rigid_body_entity(other),
                    });
                let event = GoalBlocked { entity, by };
                announce(&mut messages.blocked, &mut commands, event);
            }
        } else {
            unmark(&mut state.blocked, entity);
        }
        if body.stalled && state.stalled.insert(entity) {
            announce(&mut messages.stalled, &mut commands, BodyStalled(entity));
        } else if !body.stalled {
            unmark(&mut state.stalled, entity);
        }
    }
    telemetry.closest_pair = report.min_separation_pair.and_then(|pair| {
        let (set, colliders) = context.single().ok()?;
        let first = state.entities.get(&pair.body1).copied()?;
        let second = pair
            .body2
            .and_then(|h| set.rigid_body_entity(h))
            .or_else(|| colliders.collider_entity(pair.collider2));
        Some((first, second))
    });
    let dropped: Vec<_> = report.dropped.iter().map(|d| d.handle).collect();
    for handle in dropped {
        if let Some(entity) = state.entities.get(&handle).copied() {
            state.forget(entity);
            book.forget(entity);
        }
    }
}
