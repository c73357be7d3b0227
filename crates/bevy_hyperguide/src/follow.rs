//! Goals tied to other entities: followers, formations and docking approaches. Each
//! physics step, a [`GoalFollows`] entity's [`GuidanceGoal`] becomes a pose in its
//! target's frame, with the feed-forward velocity, acceleration and turn of that pose.

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;

use crate::components::GuidanceGoal;
use crate::plugin::GuidanceState;
use crate::telemetry::FollowTargetLost;

/// Guides this entity to `offset`, a pose in `target`'s frame, and keeps it there while
/// the target moves and turns: each physics step the plugin rewrites this entity's
/// [`GuidanceGoal`] (which it requires) from the target's pose.
///
/// - **Feed-forward.** For a target with a rapier body, the goal's velocity and turn rate
///   are the target's rapier velocities at the offset point, and its accelerations the
///   change of those over the last step. For a target with only a `GlobalTransform`, both
///   come from the change of its transform over the last step.
/// - **Chains.** Every follower reads its target's physics state as it is before the coming
///   step, so `A` following `B` following `C` lags no step per link.
/// - **Losing the target.** When the target is despawned (or has no pose), the plugin sends
///   [`FollowTargetLost`], removes this component, and holds the last goal, at rest.
/// - **Continuity.** The goal moves on without starting the body's stall detection and
///   escape over (`Guidance::move_goal`), as a goal you change yourself would.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
#[require(GuidanceGoal)]
pub struct GoalFollows {
    /// The entity to follow.
    pub target: Entity,
    /// The goal pose in the target's frame (scale ignored).
    pub offset: Transform,
    /// Hand the law the target's motion as feed-forward (the default). Off, the goal is
    /// the pose alone, and the body lags a moving target: for comparison.
    pub feed_forward: bool,
    #[reflect(ignore)]
    track: Track,
}

impl GoalFollows {
    /// Follows `target` at `offset` in its frame.
    #[must_use]
    pub fn new(target: Entity, offset: Transform) -> Self {
        Self {
            target,
            offset,
            feed_forward: true,
            track: Track::default(),
        }
    }

    /// The same, with the pose alone as the goal: no feed-forward (for comparison).
    #[must_use]
    pub fn without_feed_forward(self) -> Self {
        Self {
            feed_forward: false,
            ..self
        }
    }
}

/// The offset point's velocities at the previous step, for its accelerations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Track {
    /// The guidance clock, the point's pose and velocities at the previous sample.
    last: Option<(f64, Vec3, Quat, Vec3, Vec3)>,
    acceleration: Vec3,
    angular_acceleration: Vec3,
}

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
            lost.write(FollowTargetLost { entity, target });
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
