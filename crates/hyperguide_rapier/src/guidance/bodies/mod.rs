//! The body stage: each guided body's command from its snapshot and its pairs' pushes, in
//! four parts, each in its own file; the kernel is shared by the serial and the parallel
//! path. A quiet body (`quiet.rs`) keeps last step's command.
//!
//! | part | file | what |
//! |---|---|---|
//! | push | `push.rs` | what the pairs do to the body, and the pairs the filter guards |
//! | command | `command.rs` | the corrected Eq. 15, the actuator limits, the deflection |
//! | safety | `safety.rs` | the safety filter on the whole wrench |
//! | arrival | `arrival.rs` | the errors, convergence and settling |

mod arrival;
mod command;
mod push;
mod quiet;
mod safety;

use glam::Vec3;
use hyperguide_field::Wrench;
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};

use super::partners::Partners;
use super::settings::Tolerances;
use super::snapshot::Snapshot;
use super::{Guidance, GuidedBody, StepWorld};
use crate::escape::pushes_back;
use crate::parallel::for_each_slot;
use crate::report::BodyReport;
use push::{Own, Push, obstacle_push};
use quiet::{Inputs, may_be_quiet};

impl Guidance {
    /// The body stage: each body's command from its snapshot and its pairs' pushes (in
    /// parallel if asked).
    pub(super) fn evaluate_bodies(&mut self, world: &StepWorld<'_>, bodies: &RigidBodySet) {
        let (tolerances, deflection, safety) = (
            self.config.tolerances,
            self.config.deflection,
            self.config.safety,
        );
        let body_world = BodyWorld {
            resolution: 0.1 * safety.margin,
            gravity: world.gravity,
            dt: world.dt,
            substep_dt: world.substep_dt,
            tolerances,
        };
        let (guided, neighbours, pair_slots) = (&self.bodies, &self.neighbours, &self.pair_slots);
        let scratch = &mut self.scratch;
        let (readings, brakings) = (&scratch.readings, &scratch.brakings);
        let read_from = &scratch.read_from;
        let partners = Partners::new(&scratch.partners, &self.movers, world, bodies);
        // What every body shares, compared once: a body's kept inputs were made or
        // compared last step, under last step's.
        let same_world = scratch.body_world == Some(body_world);
        scratch.body_world = Some(body_world);
        scratch.body_steps.resize(guided.len(), BodySlot::empty());
        for_each_slot(self.config.parallel, &mut scratch.body_steps, |i, slot| {
            // Every reading is a snapshot once the unguidable bodies are dropped.
            let Ok(snapshot) = &readings[i] else {
                *slot = BodySlot::empty();
                return;
            };
            let pairs = neighbours.pairs_of(i);
            let may_be_quiet = may_be_quiet(snapshot, pairs.iter().map(|&(k, _)| &pair_slots[k]));
            slot.reused = may_be_quiet
                && same_world
                && slot.has_inputs
                && slot.inputs.as_ref().is_some_and(|inputs| {
                    inputs.unchanged(&guided[i], snapshot, read_from[i].again)
                });
            if slot.reused {
                return;
            }
            let mut push = Push::default();
            obstacle_push(
                &mut push,
                pairs,
                pair_slots,
                snapshot,
                &deflection,
                &safety,
                Own {
                    braking: brakings[i],
                    priority: guided[i].settings.priority,
                },
                world.dt,
                |k, second| partners.guided_of(&neighbours.pairs[k], second),
                |k, second| partners.in_world(&neighbours.pairs[k], second),
                |k| neighbours.spheres(&neighbours.pairs[k]),
            );
            slot.step = evaluate(&guided[i], snapshot, &mut push, brakings[i], &body_world);
            slot.has_inputs = may_be_quiet;
            if may_be_quiet {
                let inputs = Inputs::of(&guided[i], snapshot);
                match &mut slot.inputs {
                    Some(kept) => **kept = inputs,
                    None => slot.inputs = Some(Box::new(inputs)),
                }
            }
        });
    }
}

/// One body's part of the body stage, kept from one step to the next.
#[derive(Clone, Debug)]
pub(super) struct BodySlot {
    pub step: BodyStep,
    /// What `step` was computed from, if `has_inputs` (the body may be quiet, see
    /// [`Inputs`]). Boxed, so that the slots of moving bodies stay small, and kept once
    /// made, so that steady steps do not allocate.
    inputs: Option<Box<Inputs>>,
    has_inputs: bool,
    /// `step` is last step's: the body is quiet.
    pub reused: bool,
    /// Left for the totals stage's serial pass (see [`Pending`]).
    pub pending: Pending,
}

impl BodySlot {
    fn empty() -> Self {
        Self {
            step: BodyStep::scratch(),
            inputs: None,
            has_inputs: false,
            reused: false,
            pending: Pending::default(),
        }
    }
}

/// What the totals stage's serial pass does for one body, decided on the pool (see
/// `totals.rs`).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Pending {
    /// The body's accumulators change, or it must be woken: what this guidance had
    /// applied before, and whether to wake it.
    pub write: Option<(Wrench, bool)>,
    /// Its stall began or ended this step.
    pub stall_changed: bool,
    /// It became under-actuated this step.
    pub newly_under_actuated: bool,
}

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
    /// See [`Push::stirring`] and [`Push::held_by_advancing`].
    pub stirring: f32,
    pub held_by_advancing: bool,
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
                goal_blocked: None,
                stall_reason: None,
                deflecting: false,
                safety_active: false,
                infeasible: false,
                unguarded_pairs: 0,
                under_actuated: false,
                docking: None,
                unmeasured_pairs: 0,
                imprecise: false,
                command_withheld: false,
            },
            settled: false,
            pressed: false,
            held: Vec3::ZERO,
            pushed_back: false,
            stirring: 0.0,
            held_by_advancing: false,
        }
    }
}

/// What every body of a step shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BodyWorld {
    /// The coarsest f32 spacing at a body's coordinates that still resolves its pairs'
    /// margin, m (see [`BodyReport::imprecise`]).
    resolution: f32,
    gravity: Vec3,
    /// The step, s (the damping's part of the drift depends on it).
    dt: f32,
    substep_dt: f32,
    tolerances: Tolerances,
}

/// One body's command from its state and its pairs' push: the corrected Eq. 15 toward its
/// goal (or its escape's sub-goal), the actuator limits, the deflection within what the
/// limits leave, the safety filter (for a body that brakes with `braking` m/s²), and the
/// report.
fn evaluate(
    guided: &GuidedBody,
    snap: &Snapshot,
    push: &mut Push,
    braking: f32,
    world: &BodyWorld,
) -> BodyStep {
    let sub_goal = guided.escape.sub_goal();
    let command = command::command(guided, snap, push, world.gravity);
    let filtered = safety::filter(
        &guided.settings,
        snap,
        push,
        command.actuation.wrench,
        braking,
        (world.gravity, world.dt),
    );
    let mut wrench = command.actuation.wrench;
    if filtered.active {
        wrench = filtered.wrench;
    }
    let arrival = arrival::judge(guided, snap, &world.tolerances, world.substep_dt);
    let (state, mass, goal) = (&snap.state, &snap.mass, &guided.goal);
    let settings = &guided.settings;
    // What the body will do under the final wrench: gravity acts on it whether or not it
    // is compensated, and rapier adds the gyroscopic term itself.
    let net_torque = wrench.torque - filtered.gyroscopic;
    let net_force = wrench.force + command.weight;
    let obstacle = &push.wrench;
    BodyStep {
        applied: wrench,
        report: BodyReport {
            handle: guided.handle,
            position_error: arrival.position_error,
            attitude_error_deg: arrival.attitude_error_deg,
            speed: arrival.speed,
            angular_speed: arrival.angular_speed,
            commanded_accel: net_force / mass.mass,
            commanded_angular_accel: mass.world_inverse_inertia * net_torque,
            energy: settings.gains.energy(state, mass, goal),
            saturated: command.actuation.force_saturated || command.actuation.torque_saturated,
            converged: arrival.converged,
            stalled: false,
            waiting: push.given_way,
            escaping: sub_goal.is_some(),
            sub_goal,
            escape_switches: guided.escape.switches,
            no_route: guided.escape.no_route,
            goal_blocked: guided.goal_block,
            stall_reason: None,
            deflecting: command.deflecting,
            safety_active: filtered.active,
            infeasible: filtered.infeasible,
            unguarded_pairs: push.unguarded,
            under_actuated: filtered.under_actuated,
            docking: guided.docking.as_ref().map(|d| d.report),
            unmeasured_pairs: push.unmeasured,
            imprecise: state.position.abs().max_element() * f32::EPSILON > world.resolution,
            command_withheld: false,
        },
        settled: arrival.settled,
        held: obstacle.force,
        pushed_back: pushes_back(obstacle.force, goal.position - state.position),
        stirring: push.stirring,
        held_by_advancing: push.held_by_advancing,
        pressed: obstacle.force != Vec3::ZERO
            || obstacle.torque != Vec3::ZERO
            || command.deflecting
            || filtered.active,
    }
}

#[cfg(test)]
mod tests {
    use glam::Quat;
    use hyperguide_field::{BodyState, Goal, MassProperties};
    use rapier3d::dynamics::RigidBodyHandle;

    use super::super::settings::BodySettings;
    use super::super::snapshot::Loads;
    use super::*;

    /// Two pairs pushing opposite ends of a body the opposite way add up to a couple: no
    /// net force, but a torque. That still presses on the body, which must stay awake to
    /// turn out of the way even when it is settled at its goal.
    #[test]
    fn a_torque_alone_presses_a_body() {
        let guided = GuidedBody::new(
            RigidBodyHandle::invalid(),
            Goal::at(Vec3::ZERO, Quat::IDENTITY),
            BodySettings::default(),
            false,
        );
        let snap = Snapshot {
            state: BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY),
            mass: MassProperties::from_principal(1.0, Vec3::ONE, Quat::IDENTITY).unwrap(),
            gyroscopic: true,
            gravity_scale: 1.0,
            loads: Loads::default(),
        };
        let mut couple = Push::default();
        couple.wrench.add(Vec3::Y, Vec3::X, Vec3::ZERO);
        couple.wrench.add(-Vec3::Y, -Vec3::X, Vec3::ZERO);
        assert_eq!(couple.wrench.force, Vec3::ZERO);
        let world = BodyWorld {
            resolution: 0.005,
            gravity: Vec3::ZERO,
            dt: 1.0 / 60.0,
            substep_dt: 1.0 / 240.0,
            tolerances: Tolerances::default(),
        };
        let step = evaluate(&guided, &snap, &mut couple, f32::INFINITY, &world);
        assert!(step.settled, "at its goal and at rest");
        assert!(step.pressed, "a pure couple presses on the body");
    }
}
