//! Moving followed goals: each [`GoalFollows`] entity's goal from its target's pose and
//! motion.

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;

use crate::components::GuidanceGoal;
use crate::follow::GoalFollows;
use crate::state::GuidanceState;
use crate::telemetry::{FollowTargetLost, announce};

/// The target frame's pose and, when rapier has them, its velocities: `(position,
/// rotation, Some((linear velocity at the frame origin, angular velocity)))`.
type TargetPose = (Vec3, Quat, Option<(Vec3, Vec3)>);

fn target_pose(
    target: Entity,
    set: Option<&RapierRigidBodySet>,
    bodies: &Query<&RapierRigidBodyHandle>,
    transforms: &Query<&GlobalTransform>,
) -> Option<TargetPose> {
    let body = bodies
        .get(target)
        .ok()
        .and_then(|handle| set?.bodies.get(handle.0));
    if let Some(body) = body {
        let origin = body.translation();
        // rapier's linvel is the centre of mass's; the frame origin moves with the turn.
        let linvel = body.linvel() + body.angvel().cross(origin - body.center_of_mass());
        return Some((origin, *body.rotation(), Some((linvel, body.angvel()))));
    }
    let (_, rotation, translation) = transforms.get(target).ok()?.to_scale_rotation_translation();
    Some((translation, rotation, None))
}

pub(crate) fn follow_targets(
    state: Res<GuidanceState>,
    context: Query<&RapierRigidBodySet, With<DefaultRapierContext>>,
    mut followers: Query<(Entity, &mut GoalFollows, &mut GuidanceGoal)>,
    bodies: Query<&RapierRigidBodyHandle>,
    transforms: Query<&GlobalTransform>,
    mut lost: MessageWriter<FollowTargetLost>,
    mut commands: Commands,
) {
    let set = context.single().ok();
    let now = state.guidance().report().time;
    for (entity, mut follows, mut goal) in &mut followers {
        let target = follows.target;
        let Some((origin, rotation, rates)) = target_pose(target, set, &bodies, &transforms) else {
            warn!("{entity} lost the target it follows, {target}; holding its last goal");
            announce(
                &mut lost,
                &mut commands,
                FollowTargetLost { entity, target },
            );
            commands.entity(entity).remove::<GoalFollows>();
            *goal = GuidanceGoal::new(goal.position, goal.rotation);
            continue;
        };
        let position = origin + rotation * follows.offset.translation;
        let rotation = (rotation * follows.offset.rotation).normalize();
        let track = &mut follows.track;
        // Velocities from rapier where it has them, else from the pose's change.
        let (velocity, angular_velocity) = match (rates, track.last) {
            (Some((linvel, angvel)), _) => (linvel + angvel.cross(position - origin), angvel),
            (None, Some((then, p, q, v, w))) => {
                let dt = (now - then) as f32;
                if dt > 0.0 {
                    let turn = (rotation * q.inverse()).to_scaled_axis();
                    ((position - p) / dt, turn / dt)
                } else {
                    (v, w)
                }
            }
            (None, None) => (Vec3::ZERO, Vec3::ZERO),
        };
        if let Some((then, _, _, v, w)) = track.last {
            let dt = (now - then) as f32;
            if dt > 0.0 {
                track.acceleration = (velocity - v) / dt;
                track.angular_acceleration = (angular_velocity - w) / dt;
            }
        }
        track.last = Some((now, position, rotation, velocity, angular_velocity));
        let next = GuidanceGoal {
            position,
            rotation,
            velocity,
            acceleration: track.acceleration,
            angular_velocity,
            angular_acceleration: track.angular_acceleration,
        };
        let next = if follows.feed_forward {
            next
        } else {
            GuidanceGoal::new(position, rotation)
        };
        // Written only when it moved, so that change detection means what it says.
        goal.set_if_neq(next);
    }
}
