//! The totals stage: the pairs' figures added up a run at a time and each body's progress
//! and stall judged (each on its own, so on rayon's pool if asked), then, serially and in
//! a fixed order, each body's command applied and the report's figures joined over the
//! pairs and the bodies.

use hyperguide_field::Wrench;
use rapier3d::dynamics::RigidBodySet;
use rapier3d::geometry::{Collider, ColliderSet};

use super::bodies::{BodySlot, Pending};
use super::pairs::{PairOutcome, PairSlot};
use super::settings::Tolerances;
use super::snapshot::{leaves_unchanged, replace_applied};
use super::{Guidance, GuidedBody};
use crate::neighbours::Neighbours;
use crate::parallel::{for_each_chunk, for_each_zipped};
use crate::report::{ColliderPair, StallEvent, StallReason, StepReport, record_stall};

impl Guidance {
    /// The totals stage: the pairs' figures and `Σ φ(d)`, then each body's command applied
    /// and its figures, `W` and the step's verdicts.
    pub(super) fn total(&mut self, bodies: &mut RigidBodySet, colliders: &ColliderSet, dt: f32) {
        let handles = &self.handles;
        let pair_energy = pair_totals(
            &mut self.report,
            &self.neighbours,
            &self.pair_slots,
            &mut self.scratch.pair_runs,
            self.config.parallel,
            colliders,
            |i| handles[i],
        );
        let body_energy = apply_and_total(
            &mut self.report,
            &mut self.bodies,
            &mut self.scratch.body_steps,
            bodies,
            &self.config.tolerances,
            dt,
            &mut self.stall_history,
            self.config.parallel,
        );
        self.report.w = body_energy + pair_energy;
    }
}

/// The listed pairs a [`PairRun`] adds up.
const PAIRS_PER_RUN: usize = 1024;

/// One run of [`PAIRS_PER_RUN`] listed pairs, added up on its own (on rayon's pool if
/// asked); the runs are joined in list order. Kept from one step to the next, so that
/// steady steps do not allocate.
#[derive(Clone, Debug, Default)]
pub(super) struct PairRun {
    kept_apart: usize,
    quiet: usize,
    unsupported: usize,
    docking: usize,
    docking_contacts: usize,
    evaluated: usize,
    overlapping: usize,
    /// The run's closest pair within range, the first of equals: (distance, pair number).
    closest: Option<(f32, usize)>,
    /// `φ(d)` of its pairs within range, in list order, for `W`'s sum in that order.
    energies: Vec<f32>,
}

impl PairRun {
    fn add_up(&mut self, first: usize, slots: &[PairSlot]) {
        let mut energies = std::mem::take(&mut self.energies);
        energies.clear();
        *self = Self {
            energies,
            ..Self::default()
        };
        for (k, slot) in (first..).zip(slots) {
            self.kept_apart += usize::from(slot.kept_apart);
            self.quiet += usize::from(slot.quiet);
            let distance = match slot.outcome {
                PairOutcome::Apart | PairOutcome::Near { .. } => continue,
                PairOutcome::Unsupported => {
                    self.unsupported += 1;
                    continue;
                }
                PairOutcome::Docking(distance) => {
                    self.docking += 1;
                    self.docking_contacts += usize::from(distance <= 0.0);
                    continue;
                }
                PairOutcome::Within(separation) => separation.distance,
            };
            self.evaluated += 1;
            self.overlapping += usize::from(distance <= 0.0);
            // As the report compares, from +∞: a NaN or an infinite distance is no closest.
            if distance < self.closest.map_or(f32::INFINITY, |(closest, _)| closest) {
                self.closest = Some((distance, k));
            }
            self.energies.push(slot.energy);
        }
    }
}

/// Adds up the pairs: fills the report's pair figures (the closest pair, the counts) and
/// returns `Σ φ(d)`, summed in list order whoever added up which run.
fn pair_totals(
    report: &mut StepReport,
    neighbours: &Neighbours,
    slots: &[PairSlot],
    runs: &mut Vec<PairRun>,
    parallel: bool,
    colliders: &ColliderSet,
    body_handle: impl Fn(usize) -> rapier3d::dynamics::RigidBodyHandle,
) -> f64 {
    report.candidate_pairs = neighbours.pairs.len();
    runs.resize_with(slots.len().div_ceil(PAIRS_PER_RUN), PairRun::default);
    for_each_chunk(parallel, runs, PAIRS_PER_RUN, |r, run| {
        let first = r * PAIRS_PER_RUN;
        run.add_up(
            first,
            &slots[first..(first + PAIRS_PER_RUN).min(slots.len())],
        );
    });
    let (mut pair_energy, mut closest) = (0.0f64, None);
    for run in runs.iter() {
        report.pairs_kept_apart += run.kept_apart;
        report.quiet_pairs += run.quiet;
        report.unsupported_pairs += run.unsupported;
        report.docking_pairs += run.docking;
        report.docking_contacts += run.docking_contacts;
        report.pairs_evaluated += run.evaluated;
        report.overlapping_pairs += run.overlapping;
        if let Some((distance, k)) = run.closest
            && distance < report.min_separation
        {
            report.min_separation = distance;
            closest = Some(k);
        }
        for &energy in &run.energies {
            pair_energy += f64::from(energy);
        }
    }
    if let Some(k) = closest
        && let PairOutcome::Within(separation) = slots[k].outcome
    {
        let pair = &neighbours.pairs[k];
        report.min_separation_pair = Some(ColliderPair {
            collider1: pair.collider1,
            collider2: pair.collider2,
            body1: body_handle(pair.guided1),
            body2: colliders.get(pair.collider2).and_then(Collider::parent),
            witness1: separation.witness1,
            witness2: separation.witness2,
        });
    }
    pair_energy
}

/// Applies each body's step and fills the report's body figures; returns the bodies' part
/// of `W`. Each body's own part (its progress and stall, its report, whether its
/// accumulators change) runs on rayon's pool if asked; what is shared (the writes to
/// `bodies`, the stall history, the sums) follows serially, in registration order.
#[allow(clippy::too_many_arguments)]
fn apply_and_total(
    report: &mut StepReport,
    guided: &mut [GuidedBody],
    slots: &mut [BodySlot],
    bodies: &mut RigidBodySet,
    tolerances: &Tolerances,
    dt: f32,
    stall_history: &mut Vec<StallEvent>,
    parallel: bool,
) -> f64 {
    let readable: &RigidBodySet = bodies;
    for_each_zipped(parallel, guided, slots, |_, guided, slot| {
        finish(guided, slot, readable, tolerances, dt);
    });
    let mut energy = 0.0f64;
    let (mut converged, mut stalled) = (true, false);
    for (guided, slot) in guided.iter().zip(slots.iter()) {
        let (step, pending) = (&slot.step, slot.pending);
        if let Some((previous, wake)) = pending.write {
            replace_applied(&mut bodies[guided.handle], previous, step.applied, wake);
        }
        let body_report = &step.report;
        if pending.stall_changed {
            record_stall(
                stall_history,
                guided.handle,
                body_report.stalled,
                report.time,
            );
        }
        if pending.newly_under_actuated {
            log::warn!(
                "hyperguide: body {:?} is under-actuated: its actuators give less braking than \
                 its gains ask for (or none beyond holding it up); the safety filter brakes \
                 with what it has",
                guided.handle
            );
        }
        report.quiet_bodies += usize::from(slot.reused);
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
        report.blocked_goals += usize::from(body_report.goal_blocked.is_some());
        report.unguarded_pairs += body_report.unguarded_pairs as usize;
        report.withheld_commands += usize::from(body_report.command_withheld);
        converged &= body_report.converged;
        stalled |= body_report.stalled;
        report.bodies.push(*body_report);
    }
    report.converged = converged && !report.bodies.is_empty();
    report.stalled = stalled;
    energy
}

/// One body's own part of the totals: its progress and stall judged into its report, what
/// it keeps for the next step, and what the serial pass must do for it.
fn finish(
    guided: &mut GuidedBody,
    slot: &mut BodySlot,
    bodies: &RigidBodySet,
    tolerances: &Tolerances,
    dt: f32,
) {
    let step = &mut slot.step;
    // Nothing that is not finite reaches rapier: the body is reported instead.
    if !(step.applied.force.is_finite() && step.applied.torque.is_finite()) {
        step.applied = Wrench::default();
        step.report.command_withheld = true;
    }
    let was_stalled = guided.progress.stalled;
    let stalled = guided.progress.judge(&step.report, step, tolerances, dt);
    let report = &mut step.report;
    report.stalled = stalled;
    report.stall_reason = stalled.then(|| {
        if report.goal_blocked.is_some() {
            StallReason::GoalBlocked
        } else if guided.escape.gave_up {
            StallReason::EscapeExhausted
        } else if report.no_route {
            StallReason::NoRoute
        } else {
            StallReason::Held
        }
    });
    // A settled body may sleep, unless an obstacle presses on it: it must be awake to make
    // way. A body whose accumulators would not change is not touched, so that rapier does
    // not count it as modified (and wake its island's bookkeeping).
    let wake = !step.settled || step.pressed;
    let untouched = leaves_unchanged(&bodies[guided.handle], guided.applied, step.applied, wake);
    slot.pending = Pending {
        write: (!untouched).then_some((guided.applied, wake)),
        stall_changed: stalled != was_stalled,
        newly_under_actuated: report.under_actuated && !guided.under_actuated,
    };
    guided.applied = step.applied;
    // A body that could not meet its constraints, or had to leave some out, leaves its
    // partners the whole of their pairs' requirement next step.
    guided.strained = report.infeasible || report.unguarded_pairs > 0;
    guided.under_actuated = report.under_actuated;
    guided.held = step.held;
}
