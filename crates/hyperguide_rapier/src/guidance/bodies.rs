//! The body stage: each guided body's command from its snapshot and its pairs' pushes
//! (the kernel shared by the serial and the parallel path), then applying the commands,
//! the progress and stall bookkeeping, and the bodies' totals, in registration order.

use glam::Vec3;
use hyperguide_field::{ObstacleWrench, Wrench, error_angle, error_quaternion};
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};

use super::pairs::{PairOutcome, PairSlot};
use super::rigid_body::{Snapshot, replace_applied};
use super::settings::Tolerances;
use super::{GuidedBody, Progress};
use crate::report::{BodyReport, StepReport};

/// A body may fall asleep once its errors are below this fraction of its tolerances, or
/// once f32 can no longer resolve its motion toward the goal (see [`evaluate`]).
const SETTLED_FRACTION: f32 = 0.1;

/// One body's command this step, before it is applied.
#[derive(Clone, Copy, Debug)]
pub(super) struct BodyStep {
    pub applied: Wrench,
    /// The report, but for `stalled`, which needs the body's progress.
    pub report: BodyReport,
    /// At rest within its tolerances, and no closer to settle: it may sleep.
    pub settled: bool,
    /// Some obstacle pushes or turns it.
    pub pressed: bool,
}

impl BodyStep {
    /// Scratch space, overwritten before it is read.
    pub fn scratch() -> Self {
        Self {
            applied: Wrench {
                force: Vec3::ZERO,
                torque: Vec3::ZERO,
            },
            report: BodyReport {
                handle: RigidBodyHandle::invalid(),
                position_error: 0.0,
                attitude_error_deg: 0.0,
                speed: 0.0,
                angular_speed: 0.0,
                commanded_accel: Vec3::ZERO,
                commanded_angular_accel: Vec3::ZERO,
                energy: 0.0,
                saturated: false,
                converged: false,
                stalled: false,
            },
            settled: false,
            pressed: false,
        }
    }
}

/// The pushes of a body's pairs within `d0`, added up in list order, each at its witness
/// point.
pub(super) fn obstacle_wrench(
    pairs: &[(usize, bool)],
    slots: &[PairSlot],
    snap: &Snapshot,
) -> ObstacleWrench {
    let centre = snap.state.position;
    let mut wrench = ObstacleWrench::default();
    for &(k, second) in pairs {
        let slot = &slots[k];
        if let PairOutcome::Within(separation) = slot.outcome {
            if second {
                wrench.add(-slot.force, separation.witness2, centre);
            } else {
                wrench.add(slot.force, separation.witness1, centre);
            }
        }
    }
    wrench
}

/// One body's command from its state and the obstacles' push: the corrected Eq. 15, the
/// actuator limits, and the report.
pub(super) fn evaluate(
    guided: &GuidedBody,
    snap: &Snapshot,
    obstacle: &ObstacleWrench,
    gravity: Vec3,
    tolerances: &Tolerances,
    substep_dt: f32,
) -> BodyStep {
    let (state, mass, goal) = (&snap.state, &snap.mass, &guided.goal);
    let settings = &guided.settings;
    let command = settings.gains.command(state, mass, goal, obstacle);
    let mut wrench = command.wrench(state, mass, snap.gyroscopic);
    let weight = mass.mass * snap.gravity_scale * gravity;
    if settings.gravity_compensation {
        wrench.force -= weight;
    }
    let actuation = settings.limits.apply(wrench);

    // What the body will do under the (possibly scaled) wrench: gravity acts on it whether
    // or not it is compensated, and rapier adds the gyroscopic term itself.
    let net_force = actuation.wrench.force + weight;
    let mut net_torque = actuation.wrench.torque;
    if snap.gyroscopic {
        net_torque -= state
            .angular_velocity
            .cross(mass.world_inertia * state.angular_velocity);
    }

    let position_error = state.position.distance(goal.position);
    let attitude_error_deg =
        error_angle(error_quaternion(state.rotation, goal.rotation)).to_degrees();
    let speed = (state.velocity - goal.velocity).length();
    let angular_speed = state.angular_velocity.length();
    let at_rest = speed <= tolerances.speed && angular_speed <= tolerances.angular_speed;
    let converged = at_rest
        && position_error <= tolerances.position
        && attitude_error_deg <= tolerances.attitude_deg;
    // rapier would otherwise freeze a body asleep at the edge of its tolerances. Far from
    // the origin a converged body can stop short of a tenth of its tolerance: once its
    // displacement per substep is below half the f32 spacing of its coordinates, rapier's
    // integrator no longer moves it. It is settled then too.
    let resolution = f32::EPSILON * state.position.abs().max_element();
    let settled = converged
        && ((position_error <= SETTLED_FRACTION * tolerances.position
            && attitude_error_deg <= SETTLED_FRACTION * tolerances.attitude_deg)
            || speed * substep_dt <= resolution);
    BodyStep {
        applied: actuation.wrench,
        report: BodyReport {
            handle: guided.handle,
            position_error,
            attitude_error_deg,
            speed,
            angular_speed,
            commanded_accel: net_force / mass.mass,
            commanded_angular_accel: mass.world_inverse_inertia * net_torque,
            energy: settings.gains.energy(state, mass, goal),
            saturated: actuation.force_saturated || actuation.torque_saturated,
            converged,
            stalled: false,
        },
        settled,
        pressed: obstacle.force != Vec3::ZERO || obstacle.torque != Vec3::ZERO,
    }
}

/// Applies each body's step in registration order: swaps its wrench in, updates its
/// progress and stall, fills the report's body figures, and returns the bodies' part of
/// `W`.
pub(super) fn apply_and_total(
    report: &mut StepReport,
    guided: &mut [GuidedBody],
    steps: &[BodyStep],
    bodies: &mut RigidBodySet,
    tolerances: &Tolerances,
    dt: f32,
) -> f64 {
    report.max_accel = 0.0;
    report.max_angular_accel = 0.0;
    report.saturated = 0;
    let mut energy = 0.0f64;
    for (guided, step) in guided.iter_mut().zip(steps) {
        let mut body_report = step.report;
        body_report.stalled = guided.progress.stalled(&body_report, tolerances, dt);

        // A settled body may sleep, unless an obstacle presses on it: it must be awake
        // to make way.
        replace_applied(
            &mut bodies[guided.handle],
            guided.applied,
            step.applied,
            !step.settled || step.pressed,
        );
        guided.applied = step.applied;

        energy += f64::from(body_report.energy);
        report.max_accel = report.max_accel.max(body_report.commanded_accel.length());
        report.max_angular_accel = report
            .max_angular_accel
            .max(body_report.commanded_angular_accel.length());
        report.saturated += usize::from(body_report.saturated);
        report.bodies.push(body_report);
    }
    energy
}

impl Progress {
    pub(super) const START: Self = Self {
        position_error: f32::INFINITY,
        attitude_error_deg: f32::INFINITY,
        time_since: 0.0,
    };

    /// Records this step's errors, and returns whether the body is stalled: away from its
    /// goal, slow, and without progress for the stall time.
    fn stalled(&mut self, report: &BodyReport, tolerances: &Tolerances, dt: f32) -> bool {
        let (position_error, attitude_error_deg) =
            (report.position_error, report.attitude_error_deg);
        let step = |best: f32, tolerance: f32| tolerance.min(0.1 * best);
        let closer = position_error
            < self.position_error - step(self.position_error, tolerances.position)
            || attitude_error_deg
                < self.attitude_error_deg - step(self.attitude_error_deg, tolerances.attitude_deg);
        if closer {
            *self = Self {
                position_error,
                attitude_error_deg,
                time_since: 0.0,
            };
        } else {
            self.time_since += dt;
        }
        let at_goal =
            position_error <= tolerances.position && attitude_error_deg <= tolerances.attitude_deg;
        !at_goal
            && report.speed <= tolerances.stall_speed
            && self.time_since >= tolerances.stall_time
    }
}

#[cfg(test)]
mod tests {
    use glam::Quat;
    use hyperguide_field::{BodyState, Goal, MassProperties};

    use super::super::settings::BodySettings;
    use super::*;

    /// Two pairs pushing opposite ends of a body the opposite way add up to a couple: no
    /// net force, but a torque. That still presses on the body, which must stay awake to
    /// turn out of the way even when it is settled at its goal.
    #[test]
    fn a_torque_alone_presses_a_body() {
        let guided = GuidedBody {
            handle: RigidBodyHandle::invalid(),
            goal: Goal::at(Vec3::ZERO, Quat::IDENTITY),
            settings: BodySettings::default(),
            applied: Wrench::default(),
            progress: Progress::START,
        };
        let snap = Snapshot {
            state: BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY),
            mass: MassProperties::from_principal(1.0, Vec3::ONE, Quat::IDENTITY).unwrap(),
            gyroscopic: true,
            gravity_scale: 1.0,
        };
        let mut couple = ObstacleWrench::default();
        couple.add(Vec3::Y, Vec3::X, Vec3::ZERO);
        couple.add(-Vec3::Y, -Vec3::X, Vec3::ZERO);
        assert_eq!(couple.force, Vec3::ZERO);
        let step = evaluate(
            &guided,
            &snap,
            &couple,
            Vec3::ZERO,
            &Tolerances::default(),
            1.0 / 240.0,
        );
        assert!(step.settled, "at its goal and at rest");
        assert!(step.pressed, "a pure couple presses on the body");
    }
}
