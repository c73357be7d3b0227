//! Moving the goals of `GuidancePath` entities along their paths.

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use hyperguide_field::ParameterError;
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
        // The entity's coast speed, once the guidance knows its gains.
        let coast = state
            .guidance()
            .settings(handle.0)
            .map(|s| s.gains.coast_speed());
        let Some(speed) = path.speed.or(coast) else {
            continue;
        };
        // A rejected path is tried again once the user changes it. The plugin's own
        // bookkeeping bypasses change detection, so that only the user's edits count.
        if path.is_changed() {
            path.bypass_change_detection().rejected = false;
        } else if path.rejected {
            continue;
        }
        let path = path.bypass_change_detection();
        if let Err(error) = bring_up_to_date(path, speed) {
            path.follower = None;
            path.rejected = true;
            let error = format!("its GuidancePath: {error}");
            warn!("{entity}: {error}");
            announce(
                &mut rejected,
                &mut commands,
                GuidanceRejected { entity, error },
            );
            continue;
        }
        let Some(follower) = path.follower.as_mut() else {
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
            angular_velocity: step.goal.angular_velocity,
            ..GuidanceGoal::default()
        };
        goal.set_if_neq(next);
    }
}

/// Builds the follower afresh when the waypoints or the loop changed, and otherwise
/// retunes it (speed, lookahead, pass radius, heading) where it is on the path.
fn bring_up_to_date(path: &mut GuidancePath, speed: f32) -> Result<(), ParameterError> {
    let (lookahead, pass_radius) = (path.lookahead, path.pass_radius);
    let same_path = path
        .follower
        .as_ref()
        .is_some_and(|f| f.waypoints() == path.waypoints.as_slice() && f.looped == path.looped);
    if !same_path {
        let mut follower =
            PathFollower::new(path.waypoints.clone(), speed, lookahead, pass_radius)?;
        follower.looped = path.looped;
        path.follower = Some(follower);
    }
    let follower = path.follower.as_mut().expect("built above");
    if (follower.speed, follower.lookahead, follower.pass_radius) != (speed, lookahead, pass_radius)
    {
        follower.retune(speed, lookahead, pass_radius)?;
    }
    if follower.heading() != &path.heading {
        follower.set_heading(path.heading.clone())?;
    }
    Ok(())
}
