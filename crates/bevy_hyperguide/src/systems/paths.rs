//! Moving the goals of `GuidancePath` entities along their paths.

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use hyperguide_rapier::PathFollower;

use crate::components::GuidanceGoal;
use crate::path::GuidancePath;
use crate::state::GuidanceState;
use crate::telemetry::{GuidanceRejected, WaypointReached, announce};

type PathRow<'a> = (
    Entity,
    &'a mut GuidancePath,
    &'a mut GuidanceGoal,
    &'a RapierRigidBodyHandle,
);

/// Each path entity's goal for the coming step, from where its body is now.
pub(crate) fn follow_paths(
    state: Res<GuidanceState>,
    context: Query<&RapierRigidBodySet, With<DefaultRapierContext>>,
    mut paths: Query<PathRow>,
    mut reached: MessageWriter<WaypointReached>,
    mut rejected: MessageWriter<GuidanceRejected>,
    mut commands: Commands,
) {
    let Ok(set) = context.single() else {
        return;
    };
    for (entity, mut path, mut goal, handle) in &mut paths {
        let Some(body) = set.bodies.get(handle.0) else {
            continue;
        };
        let current = path.follower.as_ref().is_some_and(|f| {
            f.waypoints() == path.waypoints.as_slice()
                && f.looped == path.looped
                && path.speed.is_none_or(|s| s == f.speed)
        });
        if !current {
            if path.rejected.as_ref() == Some(&path.waypoints) {
                continue;
            }
            // The entity's coast speed, once the guidance knows its gains.
            let coast = state
                .guidance()
                .settings(handle.0)
                .map(|s| s.gains.coast_speed());
            let Some(speed) = path.speed.or(coast) else {
                continue;
            };
            match PathFollower::new(
                path.waypoints.clone(),
                speed,
                path.lookahead,
                path.pass_radius,
            ) {
                Ok(mut follower) => {
                    follower.looped = path.looped;
                    follower.heading = path.heading;
                    path.follower = Some(follower);
                    path.rejected = None;
                }
                Err(error) => {
                    path.follower = None;
                    path.rejected = Some(path.waypoints.clone());
                    let error = format!("its GuidancePath: {error}");
                    warn!("{entity}: {error}");
                    announce(
                        &mut rejected,
                        &mut commands,
                        GuidanceRejected { entity, error },
                    );
                    continue;
                }
            }
        }
        let Some(follower) = path.bypass_change_detection().follower.as_mut() else {
            continue;
        };
        // The path is the entity frame's, as its `GuidanceGoal` is.
        let step = follower.goal(body.translation());
        if let Some(index) = step.passed {
            announce(
                &mut reached,
                &mut commands,
                WaypointReached { entity, index },
            );
        }
        let next = GuidanceGoal {
            position: step.goal.position,
            rotation: step.goal.rotation,
            velocity: step.goal.velocity,
            ..GuidanceGoal::default()
        };
        goal.set_if_neq(next);
    }
}
