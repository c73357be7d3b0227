//! The components a user puts on a guided entity.

use bevy::prelude::*;
use hyperguide_field::{ActuatorLimits, Gains, Goal};
use hyperguide_rapier::{BodyReport, DockingPhase, StallReason};

/// Guides this entity's dynamic rigid body to a goal pose. Adding it marks the entity
/// guided; removing it stops the guidance and takes its force off the body.
///
/// The pose is that of the entity's frame (its `Transform`); the guidance steers the
/// body's centre of mass to where it sits in that frame, and moves and turns it with the
/// frame when the goal moves and turns.
///
/// Changing it gives the body a new goal: its stall detection and escape start over. A goal
/// that [`GoalFollows`](crate::GoalFollows) drives moves on instead. Writing the value it
/// already has changes nothing, so a system may write it every frame. The default is the
/// origin, at rest.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, Default, PartialEq, Clone)]
#[require(GuidanceStatus)]
pub struct GuidanceGoal {
    /// Goal position of the entity's frame, m.
    pub position: Vec3,
    /// Goal attitude, body to world. Normalised when read; rejected (with an error
    /// message) when its norm is off by more than 1e-3.
    pub rotation: Quat,
    /// Feed-forward goal velocity, m/s (zero for a static goal).
    pub velocity: Vec3,
    /// Feed-forward goal acceleration, m/s² (zero for a static goal).
    pub acceleration: Vec3,
    /// Feed-forward angular velocity of the goal frame, world frame, rad/s (zero for a goal
    /// that does not turn).
    pub angular_velocity: Vec3,
    /// Feed-forward angular acceleration of the goal frame, world frame, rad/s².
    pub angular_acceleration: Vec3,
}

impl GuidanceGoal {
    /// A static goal pose.
    #[must_use]
    pub fn new(position: Vec3, rotation: Quat) -> Self {
        Self {
            position,
            rotation,
            ..Self::default()
        }
    }

    /// A static goal at the pose of `transform`.
    #[must_use]
    pub fn from_transform(transform: &Transform) -> Self {
        Self::new(transform.translation, transform.rotation)
    }

    /// The same goal, moving at `velocity`.
    #[must_use]
    pub fn with_velocity(self, velocity: Vec3) -> Self {
        Self { velocity, ..self }
    }

    /// The same goal, turning at `angular_velocity` (world frame, rad/s).
    #[must_use]
    pub fn with_angular_velocity(self, angular_velocity: Vec3) -> Self {
        Self {
            angular_velocity,
            ..self
        }
    }

    /// The goal as the law takes it, for the entity's frame.
    pub(crate) fn as_goal(&self) -> Goal {
        Goal {
            position: self.position,
            velocity: self.velocity,
            acceleration: self.acceleration,
            rotation: self.rotation,
            angular_velocity: self.angular_velocity,
            angular_acceleration: self.angular_acceleration,
        }
    }
}

/// This entity's own gains, replacing the plugin's defaults.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
pub struct GuidanceGains(pub Gains);

/// This entity's own actuator limits, replacing the plugin's defaults.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
pub struct GuidanceLimits(pub ActuatorLimits);

/// Cancel gravity on this guided body (`-m g · gravity_scale`, counted against its force
/// limit), so that it hovers instead of falling.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, Default, PartialEq, Clone)]
pub struct GravityCompensation;

/// What the guidance made of this entity at its last step: a game system reads it with
/// `Query<&GuidanceStatus>`. Every [`GuidanceGoal`] entity has one (it is required), and the
/// plugin updates it after each guidance step; it changes only when something in it does.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, Default, PartialEq, Clone)]
pub struct GuidanceStatus {
    /// Where the body is on its way.
    pub phase: GuidancePhase,
    /// Distance of its centre of mass from the goal's, m.
    pub position_error: f32,
    /// Its error angle, degrees.
    pub attitude_error_deg: f32,
    /// Its speed relative to the goal's, m/s.
    pub speed: f32,
    /// The safety filter changed its command, to keep a pair able to stop.
    pub safety_active: bool,
    /// The safety filter could not meet every pair's constraint.
    pub infeasible: bool,
    /// Its actuators give less braking than its gains ask for.
    pub under_actuated: bool,
    /// Its force or torque was cut to the actuator limits.
    pub saturated: bool,
    /// The last escape plan found no route around the static colliders.
    pub no_route: bool,
    /// It made its escape attempts without getting nearer its goal, and stopped trying.
    pub escape_exhausted: bool,
    /// Some pair within its reach has shapes parry cannot measure (voxels, say):
    /// nothing guards it there.
    pub unmeasured: bool,
    /// So far from the origin that f32 cannot resolve its safety margin well.
    pub imprecise: bool,
    /// Its command was not finite, and was not applied.
    pub command_withheld: bool,
}

/// Where a guided body is on its way (see [`GuidanceStatus`]).
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Debug, Default, PartialEq, Clone)]
pub enum GuidancePhase {
    /// Not guided yet: the plugin has not stepped it, or rejected it (see
    /// [`GuidanceRejected`](crate::GuidanceRejected)).
    #[default]
    Pending,
    /// On its way to its goal.
    Moving,
    /// Following a route around static colliders, or sidestepping a jam.
    Escaping,
    /// Stuck away from its goal (see [`BodyStalled`](crate::BodyStalled)).
    Stalled,
    /// Its goal cannot be reached (see [`GoalBlocked`](crate::GoalBlocked)): it stays as
    /// near as it safely can.
    Blocked,
    /// Within its tolerances of its goal, and at rest.
    Arrived,
    /// Docking, on its way to the corridor's mouth.
    DockingApproach,
    /// Docking, in the corridor.
    DockingClosing,
    /// Docked.
    Docked,
    /// Its docking station is gone; it holds its last goal.
    StationLost,
}

impl From<&BodyReport> for GuidanceStatus {
    fn from(report: &BodyReport) -> Self {
        let phase = match (report.docking.map(|d| d.phase), report) {
            (Some(DockingPhase::Docked), _) => GuidancePhase::Docked,
            (Some(DockingPhase::Closing), _) => GuidancePhase::DockingClosing,
            (Some(DockingPhase::StationLost), _) => GuidancePhase::StationLost,
            (_, r) if r.converged => GuidancePhase::Arrived,
            (_, r) if r.goal_blocked.is_some() => GuidancePhase::Blocked,
            (_, r) if r.stalled => GuidancePhase::Stalled,
            (_, r) if r.escaping => GuidancePhase::Escaping,
            (Some(DockingPhase::Approach), _) => GuidancePhase::DockingApproach,
            _ => GuidancePhase::Moving,
        };
        Self {
            phase,
            position_error: report.position_error,
            attitude_error_deg: report.attitude_error_deg,
            speed: report.speed,
            safety_active: report.safety_active,
            infeasible: report.infeasible,
            under_actuated: report.under_actuated,
            saturated: report.saturated,
            no_route: report.no_route,
            escape_exhausted: report.stall_reason == Some(StallReason::EscapeExhausted),
            unmeasured: report.unmeasured_pairs > 0,
            imprecise: report.imprecise,
            command_withheld: report.command_withheld,
        }
    }
}

/// Marks an entity's collider as not an obstacle for the guidance: guided bodies neither
/// keep away from it nor brake for it (a floor the bodies rest on, a trigger volume
/// that is not a sensor). Remove it and it is an obstacle again, from the next step on.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Component, Debug, Default, PartialEq, Clone)]
pub struct IgnoredByGuidance;

/// Who gives way: between two guided bodies, the one of lower priority takes more of their
/// pair's braking and turns more round the other (`BodySettings::priority`; the default
/// is 1). A player's escort at 10 walks through a crowd at 1 that makes way for it.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
pub struct GuidancePriority(pub f32);

/// This entity's own influence distance `d0`, m: how far from an obstacle or another body
/// the barrier starts to push it (`BodySettings::influence`). A cautious escort keeps
/// 1 m from everything while the crowd keeps the plugin's barrier's 0.3 m; between two
/// guided bodies the larger of their two holds.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq, Clone)]
pub struct GuidanceInfluence(pub f32);
