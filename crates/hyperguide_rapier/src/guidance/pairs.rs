//! The pair stage: each candidate pair measured into its own slot (the kernel shared by
//! the serial and the parallel path), then the pairs' totals added up in list order.

use glam::Vec3;
use hyperguide_field::Barrier;
use rapier3d::geometry::{Collider, ColliderSet};
use rapier3d::parry::query::QueryDispatcher;

use crate::neighbours::{CandidatePair, Neighbours};
use crate::parallel::update;
use crate::report::{ColliderPair, StepReport};
use crate::separation::{ObstacleModel, Separation};

/// One measured candidate pair.
#[derive(Clone, Copy, Debug)]
pub(super) enum PairOutcome {
    /// Farther apart than `d0`, and out of the deflection's reach.
    Apart,
    /// At or within `d0`, measured exactly.
    Within(Separation),
    /// Beyond `d0`, but within the deflection's reach: the gap of the bounding spheres
    /// (at least `d0`) and the normal between their centres, which is all the deflection
    /// needs, without an exact query to its distance.
    Near { gap: f32, normal: Vec3 },
    /// parry cannot measure this pair of shapes.
    Unsupported,
}

/// A candidate pair's measurement this step, and what the next step starts from.
#[derive(Clone, Copy, Debug)]
pub(super) struct PairSlot {
    pub outcome: PairOutcome,
    /// For a pair within `d0`: the barrier's push on the first collider, and `φ(d)`.
    pub force: Vec3,
    pub energy: f32,
    /// The last separating direction found (see [`ObstacleModel::separation_from`]).
    pub axis: Vec3,
}

impl PairSlot {
    pub const NEW: Self = Self {
        outcome: PairOutcome::Apart,
        force: Vec3::ZERO,
        energy: 0.0,
        axis: Vec3::ZERO,
    };
}

/// What every pair of one step is measured with.
#[derive(Clone, Copy)]
pub(super) struct PairContext<'a> {
    pub dispatcher: &'a dyn QueryDispatcher,
    pub colliders: &'a ColliderSet,
    pub model: ObstacleModel,
    pub barrier: Barrier,
    /// Pairs up to this far apart matter: `d0`, or the deflection's range. Beyond `d0`
    /// they are estimated, not measured.
    pub reach: f32,
    /// The naive baseline: every pair goes to the exact query, from scratch, with none of
    /// the shortcuts.
    pub naive: bool,
    pub parallel: bool,
}

/// Measures every listed pair into its slot (on rayon's pool if asked).
pub(super) fn measure_pairs(
    context: PairContext<'_>,
    neighbours: &Neighbours,
    slots: &mut Vec<PairSlot>,
) {
    let (d0, reach) = (context.barrier.influence(), context.reach);
    slots.resize(neighbours.pairs.len(), PairSlot::NEW);
    update(context.parallel, slots, |k, slot| {
        let pair = &neighbours.pairs[k];
        if context.naive {
            let mut fresh = Vec3::ZERO;
            slot.outcome = measure(context, pair, d0, &mut fresh, false);
        } else if neighbours.clearly_apart(pair, reach) {
            slot.outcome = PairOutcome::Apart;
        } else if neighbours.clearly_apart(pair, d0) {
            slot.outcome = near(neighbours, pair, d0, reach);
        } else {
            // A pair within d0 last step very likely still is: skip the axis test.
            let test_axis = !matches!(slot.outcome, PairOutcome::Within(_));
            slot.outcome = measure(context, pair, d0, &mut slot.axis, test_axis);
            if matches!(slot.outcome, PairOutcome::Apart) {
                slot.outcome = near(neighbours, pair, d0, reach);
            }
        }
        (slot.force, slot.energy) = match slot.outcome {
            PairOutcome::Within(separation) => (
                context
                    .barrier
                    .pair_force(separation.distance, separation.normal),
                context.barrier.value(separation.distance),
            ),
            _ => (Vec3::ZERO, 0.0),
        };
    });
}

/// A pair known to be beyond `d0`, for the deflection: the gap of its bounding spheres
/// (at least `d0`), if that is within reach.
fn near(neighbours: &Neighbours, pair: &CandidatePair, d0: f32, reach: f32) -> PairOutcome {
    match neighbours.sphere_gap(pair) {
        Some((gap, normal)) if reach > d0 && gap < reach => PairOutcome::Near {
            gap: gap.max(d0),
            normal,
        },
        _ => PairOutcome::Apart,
    }
}

/// The separation of one candidate pair, starting from last step's separating `axis`,
/// which it updates (see [`ObstacleModel::separation_from`]).
fn measure(
    context: PairContext<'_>,
    pair: &CandidatePair,
    d0: f32,
    axis: &mut Vec3,
    test_axis: bool,
) -> PairOutcome {
    let colliders = context.colliders;
    let (Some(first), Some(second)) =
        (colliders.get(pair.collider1), colliders.get(pair.collider2))
    else {
        return PairOutcome::Apart;
    };
    // GJK's distance is an upper bound that can end just beyond `d0` (it stops within
    // about 1e-3 of the distance): a pair is within `d0` only if its measure is.
    match context
        .model
        .separation_from(context.dispatcher, first, second, d0, axis, test_axis)
    {
        Ok(Some(separation)) if separation.distance <= d0 => PairOutcome::Within(separation),
        Ok(_) => PairOutcome::Apart,
        Err(_) => PairOutcome::Unsupported,
    }
}

/// Adds up the pairs in list order: fills the report's pair figures (the closest pair,
/// the counts) and returns `Σ φ(d)`.
pub(super) fn pair_totals(
    report: &mut StepReport,
    neighbours: &Neighbours,
    slots: &[PairSlot],
    colliders: &ColliderSet,
    body_handle: impl Fn(usize) -> rapier3d::dynamics::RigidBodyHandle,
) -> f64 {
    report.candidate_pairs = neighbours.pairs.len();
    report.min_separation = f32::INFINITY;
    report.min_separation_pair = None;
    report.pairs_evaluated = 0;
    report.overlapping_pairs = 0;
    report.unsupported_pairs = 0;
    let mut pair_energy = 0.0f64;
    for (pair, slot) in neighbours.pairs.iter().zip(slots) {
        let separation = match slot.outcome {
            PairOutcome::Apart | PairOutcome::Near { .. } => continue,
            PairOutcome::Unsupported => {
                report.unsupported_pairs += 1;
                continue;
            }
            PairOutcome::Within(separation) => separation,
        };
        report.pairs_evaluated += 1;
        if separation.distance <= 0.0 {
            report.overlapping_pairs += 1;
        }
        if separation.distance < report.min_separation {
            report.min_separation = separation.distance;
            report.min_separation_pair = Some(ColliderPair {
                collider1: pair.collider1,
                collider2: pair.collider2,
                body1: body_handle(pair.body1),
                body2: colliders.get(pair.collider2).and_then(Collider::parent),
                witness1: separation.witness1,
                witness2: separation.witness2,
            });
        }
        pair_energy += f64::from(slot.energy);
    }
    pair_energy
}
