//! The body stage: each guided body's command from its snapshot and its pairs' pushes
//! (the kernel shared by the serial and the parallel path), then applying the commands,
//! the progress and stall bookkeeping, and the bodies' totals, in registration order.

use glam::Vec3;
use hyperguide_field::safety::{HalfSpace, PairState};
use hyperguide_field::{
    Deflection, Goal, ObstacleWrench, Safety, Wrench, error_angle, error_quaternion,
    relative_angular_velocity,
};
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};

use super::pairs::{PairOutcome, PairSlot};
use super::rigid_body::{Snapshot, replace_applied};
use super::settings::Tolerances;
use super::{GuidedBody, Progress};
use crate::escape::pushes_back;
use crate::report::{BodyReport, StallEvent, StepReport};

/// The safety filter keeps at most this many pairs per body, the most urgent (the least
/// `h`); the rest are counted in [`BodyReport::unguarded_pairs`].
const MAX_SAFETY_PAIRS: usize = hyperguide_field::safety::MAX_CONSTRAINTS;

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
    /// The obstacles' push on it (`Σ -φ'(d) n`).
    pub held: Vec3,
    /// The obstacles push it back from its goal, within 60° of straight back.
    pub pushed_back: bool,
    /// See [`Push::stirring`] and [`Push::waiting`].
    pub stirring: f32,
    pub waiting: bool,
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
                waiting: false,
                escaping: false,
                sub_goal: None,
                escape_switches: 0,
                no_route: false,
                deflecting: false,
                safety_active: false,
                infeasible: false,
                unguarded_pairs: 0,
                under_actuated: false,
                docking: None,
            },
            settled: false,
            pressed: false,
            held: Vec3::ZERO,
            pushed_back: false,
            stirring: 0.0,
            waiting: false,
        }
    }
}

/// What a body's pairs do to it: the barrier's push, the deflection's turn rate, and the
/// pairs the safety filter must keep able to stop.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Push {
    pub wrench: ObstacleWrench,
    /// `Σ Ω_k`, rad/s (see [`Deflection`]).
    pub turn: Vec3,
    /// The fastest that the other body's witness point of a pushing pair moves, m/s: what
    /// holds the body is still moving.
    pub stirring: f32,
    /// Some pushing pair's other body is guided and still getting closer to its goal, or
    /// escaping.
    pub waiting: bool,
    /// Some pushing pair's other body is guided and escaping: it makes way for this one.
    pub given_way: bool,
    /// The most urgent pairs' constraints, before this body's own bias.
    safety: [Guarded; MAX_SAFETY_PAIRS],
    safety_count: usize,
    /// Pairs that asked for something but were left out for more urgent ones.
    pub unguarded: u32,
}

/// One pair the safety filter guards, as the body stage finishes it.
#[derive(Clone, Copy, Debug, Default)]
struct Guarded {
    /// Its constraint without the body's own bias.
    constraint: HalfSpace,
    /// This body's witness point, from its centre of mass.
    arm: Vec3,
    /// An unguided other body's acceleration toward this one, which the bias counts
    /// against.
    other_accel: Vec3,
}

impl Push {
    /// Keeps a pair's constraint if it is among the most urgent (least slack); a pair
    /// that is not, or that one pushes out, is counted as unguarded.
    fn keep(&mut self, guarded: Guarded) {
        if self.safety_count < MAX_SAFETY_PAIRS {
            self.safety[self.safety_count] = guarded;
            self.safety_count += 1;
            return;
        }
        self.unguarded += 1;
        if let Some(least_urgent) = self
            .safety
            .iter_mut()
            .max_by(|a, b| a.constraint.slack.total_cmp(&b.constraint.slack))
            .filter(|g| g.constraint.slack > guarded.constraint.slack)
        {
            *least_urgent = guarded;
        }
    }
}

/// The other body of a pair, as the body stage sees it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Other {
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    pub centre: Vec3,
    /// Its acceleration as estimated for an unguided body (gravity and the user's force
    /// for a dynamic one, the change of its velocity for a kinematic one), m/s²; zero for
    /// a guided body, whose filter decides its own.
    pub accel: Vec3,
    /// Its braking by force, m/s² (see [`BodySettings::braking`](super::BodySettings::braking)):
    /// 0 unless it is guided.
    pub braking: f32,
    /// It is guided, and could not meet its safety constraints last step: this body takes
    /// the whole of their pair's requirement.
    pub strained: bool,
    /// It is guided, and still getting closer to its goal.
    pub advancing: bool,
    /// It is guided, and escaping: it makes way.
    pub escaping: bool,
}

impl Other {
    /// A static obstacle.
    pub const STILL: Self = Self {
        velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
        centre: Vec3::ZERO,
        accel: Vec3::ZERO,
        braking: 0.0,
        strained: false,
        advancing: false,
        escaping: false,
    };

    /// The velocity of its point `at`.
    fn velocity_at(&self, at: Vec3) -> Vec3 {
        self.velocity + self.angular_velocity.cross(at - self.centre)
    }
}

/// What every body of a step shares.
pub(super) struct BodyWorld {
    pub gravity: Vec3,
    pub substep_dt: f32,
}

/// The pushes of a body's pairs within `d0`, added up in list order, each at its witness
/// point; the turn rates of its closing pairs within the deflection's range (exact within
/// `d0`, from the bounding spheres beyond); and its pairs for the safety filter, with their
/// closing speeds at the witness points, ranked by urgency. `other_of(k, second)` is pair
/// `k`'s other body.
#[allow(clippy::too_many_arguments)]
pub(super) fn obstacle_push(
    pairs: &[(usize, bool)],
    slots: &[PairSlot],
    snap: &Snapshot,
    deflection: &Deflection,
    safety: &Safety,
    braking: f32,
    dt: f32,
    other_of: impl Fn(usize, bool) -> Other,
) -> Push {
    let guarded = safety.enabled && braking.is_finite();
    let state = &snap.state;
    let centre = state.position;
    let mut push = Push::default();
    for &(k, second) in pairs {
        let slot = &slots[k];
        // The normal points from the pair's second collider toward its first.
        let sign = if second { -1.0 } else { 1.0 };
        let (distance, normal, witnesses) = match slot.outcome {
            PairOutcome::Within(separation) => {
                let witnesses = if second {
                    (separation.witness2, separation.witness1)
                } else {
                    (separation.witness1, separation.witness2)
                };
                (
                    separation.distance,
                    sign * separation.normal,
                    Some(witnesses),
                )
            }
            PairOutcome::Near { gap, normal } => (gap, sign * normal, None),
            PairOutcome::Apart | PairOutcome::Unsupported | PairOutcome::Docking => continue,
        };
        let pushing = slot.force != Vec3::ZERO;
        if !(pushing || deflection.enabled || guarded) {
            continue;
        }
        let other = other_of(k, second);
        if pushing && let Some((mine, theirs)) = witnesses {
            push.wrench.add(sign * slot.force, mine, centre);
            push.stirring = push.stirring.max(other.velocity_at(theirs).length());
            push.waiting |= other.advancing || other.escaping;
            push.given_way |= other.escaping;
        }
        if deflection.enabled {
            let closing = -(state.velocity - other.velocity).dot(normal);
            push.turn += deflection.turn_rate(distance, normal, closing);
        }
        if guarded {
            let (mine, theirs) = witnesses.unwrap_or((centre, other.centre));
            let mine_velocity = state.velocity + state.angular_velocity.cross(mine - centre);
            let (arm, their_arm) = (mine - centre, theirs - other.centre);
            // A turning body's closest point can jump to a neighbouring corner that turns
            // in as fast as this one turns (a rolling box against a face): the pair is
            // taken to close by its witness points' turning speeds whatever their
            // direction now.
            let sliding = -(state.velocity - other.velocity).dot(normal);
            let turning = state.angular_velocity.cross(arm).length()
                + other.angular_velocity.cross(their_arm).length();
            let closing =
                (-(mine_velocity - other.velocity_at(theirs)).dot(normal)).max(sliding + turning);
            // A pair whose witness points separate, outside the margin, asks for nothing
            // this step (its bound is below -γ h < 0): leave it out.
            if closing <= 0.0 && distance > 2.0 * safety.margin {
                continue;
            }
            // The braking counted on is the force's alone: a turn moves a witness point
            // only as far as the body's size allows, so it cannot be counted on over a
            // stopping distance. The filter brakes with the torque only a turn that
            // carries the witness point in (`HalfSpace::turn_cap`).
            let lever = snap.mass.world_inverse_inertia * arm.cross(normal);
            let total = braking + other.braking;
            // An unguided body accelerating toward this one eats into the braking.
            let toward = other.accel.dot(normal).max(0.0);
            let pair = PairState {
                distance,
                normal,
                closing_speed: closing,
                braking: total - toward,
                share: if total > 0.0 && !other.strained {
                    braking / total
                } else {
                    1.0
                },
                bias: Vec3::ZERO,
                lever,
                turn_in: (-state.angular_velocity.cross(arm).dot(normal)).max(0.0),
                spin: state.angular_velocity.length_squared() * arm.length()
                    + other.angular_velocity.length_squared() * their_arm.length(),
            };
            if let Some(constraint) = safety.constraint(&pair, dt) {
                // Only what brings it closer counts: an estimate is not trusted to open
                // a gap (a dynamic body resting on something does not fall).
                push.keep(Guarded {
                    constraint,
                    arm,
                    other_accel: toward * normal,
                });
            }
        }
    }
    push
}

/// One body's command from its state and its pairs' push: the corrected Eq. 15 toward its
/// goal (or its escape's sub-goal), the actuator limits, the deflection within what the
/// limits leave, and the report.
pub(super) fn evaluate(
    guided: &GuidedBody,
    snap: &Snapshot,
    push: &Push,
    world: &BodyWorld,
    tolerances: &Tolerances,
) -> BodyStep {
    let (gravity, substep_dt) = (world.gravity, world.substep_dt);
    let (state, mass, goal) = (&snap.state, &snap.mass, &guided.goal);
    let settings = &guided.settings;
    let sub_goal = guided.escape.sub_goal();
    // A sub-goal is a waypoint: it does not move, but the attitude goal still turns.
    let target = sub_goal.map_or(*goal, |position| Goal {
        position,
        velocity: Vec3::ZERO,
        acceleration: Vec3::ZERO,
        ..*goal
    });
    let obstacle = &push.wrench;
    let command = settings.gains.command(state, mass, &target, obstacle);
    let mut wrench = command.wrench(state, mass, snap.gyroscopic);
    let weight = mass.mass * snap.gravity_scale * gravity;
    if settings.gravity_compensation {
        wrench.force -= weight;
    }
    let mut actuation = settings.limits.apply(wrench);
    // The deflection is saturated on its own, within the force the limits leave: scaled,
    // it stays normal to ė and does no work.
    let e_dot = state.velocity - target.velocity;
    let deflection = Deflection::acceleration(push.turn, e_dot, settings.gains.max_accel());
    let budget = (settings.limits.max_force - actuation.wrench.force.length()).max(0.0);
    let deflecting = deflection != Vec3::ZERO;
    if deflecting {
        actuation.wrench.force += (mass.mass * deflection).clamp_length_max(budget);
    }

    // The safety filter, last: it may override everything above, force and torque, to
    // keep every pair able to stop (SPEC §11). Each constraint's bias is what its witness
    // point does with no command: the spin, the gyroscopic term (rapier adds `-ω × Iω`
    // when the body integrates it), gravity, less an unguided other body's acceleration.
    let w = state.angular_velocity;
    let gyroscopic = if snap.gyroscopic {
        w.cross(mass.world_inertia * w)
    } else {
        Vec3::ZERO
    };
    let coasting = -(mass.world_inverse_inertia * gyroscopic);
    let fall = snap.gravity_scale * gravity;
    let mut constraints = [HalfSpace::default(); MAX_SAFETY_PAIRS];
    let kept = &push.safety[..push.safety_count];
    for (c, g) in constraints.iter_mut().zip(kept) {
        let bias = coasting.cross(g.arm) + w.cross(w.cross(g.arm)) + fall - g.other_accel;
        *c = HalfSpace {
            bound: g.constraint.bound - g.constraint.normal.dot(bias),
            ..g.constraint
        };
    }
    let filtered = Safety::filter(
        actuation.wrench.force / mass.mass,
        actuation.wrench.torque,
        &constraints[..kept.len()],
        settings.limits.max_force / mass.mass,
        settings.limits.max_torque,
    );
    if filtered.active {
        actuation.wrench.force = mass.mass * filtered.accel;
        actuation.wrench.torque = filtered.torque;
    }
    // What the body will do under the final wrench: gravity acts on it whether or not it
    // is compensated, and rapier adds the gyroscopic term itself.
    let net_torque = actuation.wrench.torque - gyroscopic;
    let net_force = actuation.wrench.force + weight;
    // Its gains ask for more than its actuators give beyond holding it up, or they give
    // nothing at all to brake with.
    let braking = settings.braking(mass.mass, fall.length());
    let under_actuated = braking <= 0.0 || settings.gains.max_accel() > braking;

    let position_error = state.position.distance(goal.position);
    let q_e = error_quaternion(state.rotation, goal.rotation);
    let attitude_error_deg = error_angle(q_e).to_degrees();
    let speed = (state.velocity - goal.velocity).length();
    let angular_speed =
        relative_angular_velocity(state.angular_velocity, q_e, goal.angular_velocity).length();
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
            waiting: push.given_way,
            escaping: sub_goal.is_some(),
            sub_goal,
            escape_switches: guided.escape.switches,
            no_route: guided.escape.no_route,
            deflecting,
            safety_active: filtered.active,
            infeasible: filtered.infeasible,
            unguarded_pairs: push.unguarded,
            under_actuated,
            docking: guided.docking.as_ref().map(|d| d.report),
        },
        settled,
        held: obstacle.force,
        pushed_back: pushes_back(obstacle.force, goal.position - state.position),
        stirring: push.stirring,
        waiting: push.waiting,
        pressed: obstacle.force != Vec3::ZERO
            || obstacle.torque != Vec3::ZERO
            || deflecting
            || filtered.active,
    }
}

/// Applies each body's step in registration order: swaps its wrench in, updates its
/// progress, stall and stall history, fills the report's body figures, and returns the
/// bodies' part of `W`.
pub(super) fn apply_and_total(
    report: &mut StepReport,
    guided: &mut [GuidedBody],
    steps: &[BodyStep],
    bodies: &mut RigidBodySet,
    tolerances: &Tolerances,
    dt: f32,
    stall_history: &mut Vec<StallEvent>,
) -> f64 {
    report.max_accel = 0.0;
    report.max_angular_accel = 0.0;
    report.saturated = 0;
    report.escaping = 0;
    report.deflecting = 0;
    report.escape_switches = 0;
    report.safety_active = 0;
    report.infeasible = 0;
    report.unguarded_pairs = 0;
    let mut energy = 0.0f64;
    for (guided, step) in guided.iter_mut().zip(steps) {
        let mut body_report = step.report;
        let was_stalled = guided.progress.stalled;
        body_report.stalled = guided.progress.judge(&body_report, step, tolerances, dt);
        if body_report.stalled != was_stalled {
            record_stall(
                stall_history,
                guided.handle,
                body_report.stalled,
                report.time,
            );
        }

        // A settled body may sleep, unless an obstacle presses on it: it must be awake
        // to make way.
        replace_applied(
            &mut bodies[guided.handle],
            guided.applied,
            step.applied,
            !step.settled || step.pressed,
        );
        guided.applied = step.applied;
        // A body that could not meet its constraints, or had to leave some out, leaves
        // its partners the whole of their pairs' requirement next step.
        guided.strained = step.report.infeasible || step.report.unguarded_pairs > 0;
        if step.report.under_actuated && !guided.under_actuated {
            log::warn!(
                "hyperguide: body {:?} is under-actuated: its actuators give less braking than \
                 its gains ask for (or none beyond holding it up); the safety filter brakes \
                 with what it has",
                guided.handle
            );
        }
        guided.under_actuated = step.report.under_actuated;
        guided.held = step.held;

        energy += f64::from(body_report.energy);
        report.max_accel = report.max_accel.max(body_report.commanded_accel.length());
        report.max_angular_accel = report
            .max_angular_accel
            .max(body_report.commanded_angular_accel.length());
        report.saturated += usize::from(body_report.saturated);
        report.escaping += usize::from(body_report.escaping);
        report.deflecting += usize::from(body_report.deflecting);
        report.escape_switches += u64::from(body_report.escape_switches);
        report.safety_active += usize::from(body_report.safety_active);
        report.infeasible += usize::from(body_report.infeasible);
        report.unguarded_pairs += body_report.unguarded_pairs as usize;
        report.bodies.push(body_report);
    }
    energy
}

/// Opens a stall event, or closes the body's open one.
pub(super) fn record_stall(
    history: &mut Vec<StallEvent>,
    handle: RigidBodyHandle,
    stalled: bool,
    time: f64,
) {
    if stalled {
        history.push(StallEvent {
            handle,
            since: time,
            until: None,
        });
    } else if let Some(open) = history
        .iter_mut()
        .rev()
        .find(|e| e.handle == handle && e.until.is_none())
    {
        open.until = Some(time);
    }
}

/// The least fall of its error, per stall time and as a fraction of what is left, of a
/// body that others wait for: at that rate it arrives within ten stall times.
const ADVANCING: f32 = 0.1;

/// How long, as a fraction of the stall time, a body must be stuck to be flagged.
const ONSET: f32 = 0.4;

impl Progress {
    pub(super) const START: Self = Self {
        checkpoint: f32::INFINITY,
        previous: f32::INFINITY,
        age: 0.0,
        stalled: false,
        advancing: false,
        stuck_for: 0.0,
    };

    /// Judges the body's progress afresh from the next step on: it cannot be stalled
    /// again for a stall time. `stalled` stays as it was, so that the next judgement closes
    /// an open stall event.
    pub(super) fn restart(&mut self) {
        *self = Self {
            stalled: self.stalled,
            ..Self::START
        };
    }

    /// Records this step's error and returns whether the body is stalled (SPEC §10). It is
    /// stuck when it is away from its goal, no guided body that pushes it is advancing or
    /// escaping (a body that waits while another passes or settles is not stuck; two that
    /// hold each other are), and either
    ///
    /// - it gets nowhere: slower than the stall speed, its error (in tolerances) fell by
    ///   less than the stall progress, or than a tenth of what is left to arrive if that is
    ///   less, since the checkpoint before last, one to two stall times ago (the second
    ///   keeps a body's slow exponential approach of its tolerance from reading as a
    ///   stall), an obstacle pushes or turns it or it follows a sub-goal, and no other
    ///   body's witness point of a pushing pair moves faster than the stall speed; or
    /// - it loses ground: pushed back from its goal, further from it at the last checkpoint
    ///   than at the one before and no nearer since, neither deflecting nor escaping.
    ///
    /// It is stalled once it has been stuck for [`ONSET`] stall times; a stalled body stays
    /// stalled up to twice the stall speed and the least progress.
    fn judge(
        &mut self,
        report: &BodyReport,
        step: &BodyStep,
        tolerances: &Tolerances,
        dt: f32,
    ) -> bool {
        let error = (report.position_error / tolerances.position)
            .max(report.attitude_error_deg / tolerances.attitude_deg);
        if !self.checkpoint.is_finite() {
            self.checkpoint = error;
        }
        self.age += dt;
        if self.age >= tolerances.stall_time {
            self.previous = self.checkpoint;
            self.checkpoint = error;
            self.age = 0.0;
        }
        // Hysteresis: a stalled body must go twice as fast, or make twice the progress,
        // to be moving again, so that one jittering about a threshold does not flicker.
        let factor = if self.stalled { 2.0 } else { 1.0 };
        let least_progress = tolerances.stall_progress.min(0.1 * (error - 1.0));
        let slow = factor * tolerances.stall_speed;
        // A body nothing pushes or turns, pulled by its own goal, is on its way: `W`
        // falls. Toward a sub-goal it is not.
        let pressed = step.pressed || report.escaping;
        let progress = self.previous - error;
        let getting_nowhere = report.speed <= slow && progress < factor * least_progress;
        // At its rate, it arrives within a few stall times: a body it holds may wait.
        self.advancing = error > 1.0 && progress >= least_progress.max(ADVANCING * (error - 1.0));
        // Pushed back from its goal, further from it at each checkpoint, it is losing
        // ground, however fast; unless the deflection turns it, which is how bodies pass,
        // or it escapes, away from its goal on purpose.
        let losing_ground = step.pushed_back
            && !report.deflecting
            && !report.escaping
            && self.previous + factor * least_progress < self.checkpoint
            && self.checkpoint <= error;
        let stuck = error > 1.0
            && !step.waiting
            && ((getting_nowhere && pressed && step.stirring <= slow) || losing_ground);
        // Only a stall that lasts counts: a body that a passing push holds for a moment
        // is not stuck.
        self.stuck_for = if stuck { self.stuck_for + dt } else { 0.0 };
        self.stalled = stuck && (self.stalled || self.stuck_for >= ONSET * tolerances.stall_time);
        self.stalled
    }
}

#[cfg(test)]
mod tests {
    use glam::Quat;
    use hyperguide_field::{BodyState, MassProperties};

    use super::super::settings::BodySettings;
    use super::*;
    use crate::escape::EscapeState;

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
            escape: EscapeState::START,
            held: Vec3::ZERO,
            under_actuated: false,
            strained: false,
            docking: None,
        };
        let snap = Snapshot {
            state: BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY),
            mass: MassProperties::from_principal(1.0, Vec3::ONE, Quat::IDENTITY).unwrap(),
            gyroscopic: true,
            gravity_scale: 1.0,
        };
        let mut couple = Push::default();
        couple.wrench.add(Vec3::Y, Vec3::X, Vec3::ZERO);
        couple.wrench.add(-Vec3::Y, -Vec3::X, Vec3::ZERO);
        assert_eq!(couple.wrench.force, Vec3::ZERO);
        let world = BodyWorld {
            gravity: Vec3::ZERO,
            substep_dt: 1.0 / 240.0,
        };
        let step = evaluate(&guided, &snap, &couple, &world, &Tolerances::default());
        assert!(step.settled, "at its goal and at rest");
        assert!(step.pressed, "a pure couple presses on the body");
    }

    /// Judges a body held 5 cm from its goal, at rest, for `seconds`; `step` says what
    /// holds it. Returns when it was first flagged, s.
    fn first_flagged(step: &BodyStep, error_per_second: f32, seconds: f32) -> Option<f32> {
        let tolerances = Tolerances::default();
        let dt = 1.0 / 60.0;
        let mut progress = Progress::START;
        let mut report = step.report;
        (0..(seconds / dt) as usize).find_map(|k| {
            let t = k as f32 * dt;
            report.position_error = 0.05 + error_per_second * t;
            progress.judge(&report, step, &tolerances, dt).then_some(t)
        })
    }

    fn held_at_rest() -> BodyStep {
        let mut step = BodyStep::scratch();
        step.pressed = true;
        step.held = Vec3::X;
        step
    }

    /// A body an obstacle holds at rest is flagged within two stall times and the onset;
    /// the same body with nothing pushing it is on its way (`W` falls) and never is.
    #[test]
    fn only_a_held_body_stalls() {
        let tolerances = Tolerances::default();
        let flagged = first_flagged(&held_at_rest(), 0.0, 30.0).expect("never flagged");
        assert!(
            flagged <= (2.0 + ONSET) * tolerances.stall_time + 0.05,
            "{flagged} s"
        );
        assert!(
            flagged >= ONSET * tolerances.stall_time,
            "{flagged} s: no onset"
        );
        let free = BodyStep::scratch();
        assert_eq!(first_flagged(&free, 0.0, 30.0), None);
    }

    /// A body held by a guided body that is still on its way, or by one whose witness point
    /// moves faster than the stall speed, waits: it is not stuck.
    #[test]
    fn a_body_that_waits_is_not_stalled() {
        let mut waiting = held_at_rest();
        waiting.waiting = true;
        assert_eq!(first_flagged(&waiting, 0.0, 30.0), None);
        let mut stirred = held_at_rest();
        stirred.stirring = 2.0 * Tolerances::default().stall_speed;
        assert_eq!(first_flagged(&stirred, 0.0, 30.0), None);
    }

    /// Pushed back from its goal and further from it at every checkpoint, a body is losing
    /// ground and stalled, however fast it moves; unless the deflection is turning it.
    #[test]
    fn losing_ground_is_a_stall_however_fast() {
        let mut pushed = held_at_rest();
        pushed.report.speed = 0.1;
        pushed.pushed_back = true;
        assert!(first_flagged(&pushed, 0.01, 30.0).is_some());
        pushed.pushed_back = false;
        assert_eq!(first_flagged(&pushed, 0.01, 30.0), None, "not pushed back");
        pushed.pushed_back = true;
        pushed.report.deflecting = true;
        assert_eq!(first_flagged(&pushed, 0.01, 30.0), None, "deflecting");
    }
}
