//! Goals tied to other entities: followers, formations and docking approaches. Each
//! physics step, a [`GoalFollows`] entity's [`GuidanceGoal`] becomes a pose in its
//! target's frame, with the feed-forward velocity, acceleration and turn of that pose.

use bevy::prelude::*;

use crate::components::GuidanceGoal;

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
///   [`FollowTargetLost`](crate::FollowTargetLost), removes this component, and holds the
///   last goal, at rest.
/// - **Continuity.** The goal moves on without starting the body's stall detection and
///   escape over (`Guidance::move_goal`), as a goal you change yourself would.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
#[require(GuidanceGoal)]
pub struct GoalFollows {
    /// The entity to follow.
    #[entities]
    pub target: Entity,
    /// The goal pose in the target's frame (scale ignored).
    pub offset: Transform,
    /// Hand the law the target's motion as feed-forward (the default). Off, the goal is
    /// the pose alone, and the body lags a moving target: for comparison.
    pub feed_forward: bool,
    #[reflect(ignore)]
    pub(crate) track: Track,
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
pub(crate) struct Track {
    /// The guidance clock, the point's pose and velocities at the previous sample.
    pub last: Option<(f64, Vec3, Quat, Vec3, Vec3)>,
    pub acceleration: Vec3,
    pub angular_acceleration: Vec3,
}
