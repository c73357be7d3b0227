//! The pair stage: each candidate pair measured into its own slot (the kernel shared by
//! the serial and the parallel path), then the pairs' totals added up in list order.

use glam::Vec3;
use hyperguide_field::{Barrier, Deflection, Safety};
use rapier3d::geometry::{Collider, ColliderSet};
use rapier3d::parry::query::QueryDispatcher;

use crate::neighbours::{CandidatePair, Neighbours};
use crate::parallel::update;
use crate::report::{ColliderPair, StepReport};
use crate::separation::{Measured, ObstacleModel, Separation};

/// One measured candidate pair.
#[derive(Clone, Copy, Debug)]
pub(super) enum PairOutcome {
    /// Out of every reach.
    Apart,
    /// Measured exactly: within `d0`, or within the distance the safety filter needs.
    Within(Separation),
    /// Beyond what is measured exactly, but within the deflection's reach: the gap of the
    /// bounding spheres (at least the exact reach) and the normal between their centres,
    /// which is all the deflection needs.
    Near { gap: f32, normal: Vec3 },
    /// parry cannot measure this pair of shapes.
    Unsupported,
    /// Measured exactly, between two docking faces allowed to touch: nothing pushes,
    /// guards or turns the pair (see [`Guidance::dock`](crate::Guidance::dock)).
    Docking,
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
    /// A lower bound of the pair's distance from a query since the list was built, less
    /// how far its colliders had moved then ([`Neighbours::moved`]); `-∞` if none.
    pub clear: f32,
    /// This step, `clear` proved the pair beyond the exact reach without a query.
    pub kept_apart: bool,
}

impl PairSlot {
    pub const NEW: Self = Self {
        outcome: PairOutcome::Apart,
        force: Vec3::ZERO,
        energy: 0.0,
        axis: Vec3::ZERO,
        clear: f32::NEG_INFINITY,
        kept_apart: false,
    };
}

/// What every pair of one step is measured with.
#[derive(Clone, Copy)]
pub(super) struct PairContext<'a> {
    pub dispatcher: &'a dyn QueryDispatcher,
    pub colliders: &'a ColliderSet,
    pub model: ObstacleModel,
    pub barrier: Barrier,
    pub deflection: Deflection,
    pub safety: Safety,
    pub dt: f32,
    /// The deflection's reach (at least `d0`): pairs up to this far apart matter; beyond
    /// the exact reach they are estimated, not measured.
    pub reach: f32,
    /// The naive baseline: every pair goes to the exact query, from scratch, with none of
    /// the shortcuts.
    pub naive: bool,
    pub parallel: bool,
}

/// How the bodies of a pair move, for the reaches that depend on it.
#[derive(Clone, Copy, Debug)]
pub(super) struct PairMotion {
    /// The first body's velocity less the other's, m/s.
    pub relative_velocity: Vec3,
    /// Their braking together, m/s², if the safety filter guards the first body.
    pub braking: Option<f32>,
}

/// Measures every listed pair into its slot (on rayon's pool if asked): exactly within
/// `d0`, and beyond it as far as the pair needs to stop (from its `motion`, if the first
/// body was read); from the bounding spheres beyond that, for the pairs that the
/// deflection turns or the safety filter guards.
pub(super) fn measure_pairs(
    context: PairContext<'_>,
    neighbours: &Neighbours,
    slots: &mut Vec<PairSlot>,
    motion: impl Fn(&CandidatePair) -> Option<PairMotion> + Sync,
) {
    slots.resize(neighbours.pairs.len(), PairSlot::NEW);
    update(context.parallel, slots, |k, slot| {
        let pair = &neighbours.pairs[k];
        let motion = motion(pair);
        let safety_reach = match motion {
            Some(PairMotion {
                relative_velocity,
                braking: Some(braking),
            }) if context.safety.enabled => {
                context
                    .safety
                    .reach(relative_velocity.length(), braking, context.dt)
            }
            _ => 0.0,
        };
        let exact = context.barrier.influence().max(safety_reach);
        let reach = context.reach.max(exact);
        slot.kept_apart = false;
        if context.naive {
            let mut fresh = Vec3::ZERO;
            (slot.outcome, _) = measure(context, pair, exact, &mut fresh, false);
        } else if neighbours.clearly_apart(pair, reach) {
            slot.outcome = PairOutcome::Apart;
        } else if neighbours.clearly_apart(pair, exact) {
            slot.outcome = near(context, neighbours, pair, exact, reach, motion);
        } else if slot.clear - neighbours.moved(pair) > exact + ROUNDING {
            // Temporal coherence without history: what a query would find, proven.
            slot.kept_apart = true;
            slot.outcome = near(context, neighbours, pair, exact, reach, motion);
        } else {
            // A pair within reach last step very likely still is: skip the axis test.
            let test_axis = !matches!(slot.outcome, PairOutcome::Within(_) | PairOutcome::Docking);
            let beyond;
            (slot.outcome, beyond) = measure(context, pair, exact, &mut slot.axis, test_axis);
            if matches!(slot.outcome, PairOutcome::Apart) {
                if let Some(bound) = beyond {
                    slot.clear = bound - neighbours.moved(pair);
                }
                slot.outcome = near(context, neighbours, pair, exact, reach, motion);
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

/// A pair known to be farther apart than `exact`, for the deflection and the safety
/// filter: the gap of its bounding spheres (at least `exact`), if that is within reach
/// and, when the pair's motion is known, the pair closes fast enough for the deflection
/// to turn it or is guarded and closing (the body stage ignores it otherwise).
fn near(
    context: PairContext<'_>,
    neighbours: &Neighbours,
    pair: &CandidatePair,
    exact: f32,
    reach: f32,
    motion: Option<PairMotion>,
) -> PairOutcome {
    let Some((gap, normal)) = neighbours.sphere_gap(pair) else {
        return PairOutcome::Apart;
    };
    if !(reach > exact && gap < reach) {
        return PairOutcome::Apart;
    }
    let gap = gap.max(exact);
    let matters = motion.is_none_or(|motion| {
        let closing = -motion.relative_velocity.dot(normal);
        let safety = &context.safety;
        context.deflection.turns(gap, closing)
            || (safety.enabled && (closing > 0.0 || gap <= 2.0 * safety.margin))
    });
    if matters {
        PairOutcome::Near { gap, normal }
    } else {
        PairOutcome::Apart
    }
}

/// How far a lower bound must clear the exact reach for a pair to stay unmeasured, m: the
/// f32 rounding of the bounds, with room to spare.
const ROUNDING: f32 = 1e-4;

/// The separation of one candidate pair, starting from last step's separating `axis`,
/// which it updates (see [`ObstacleModel::separation_from`]); for a pair the exact model
/// finds beyond `d0`, a lower bound of its distance.
fn measure(
    context: PairContext<'_>,
    pair: &CandidatePair,
    d0: f32,
    axis: &mut Vec3,
    test_axis: bool,
) -> (PairOutcome, Option<f32>) {
    let colliders = context.colliders;
    let (Some(first), Some(second)) =
        (colliders.get(pair.collider1), colliders.get(pair.collider2))
    else {
        return (PairOutcome::Apart, None);
    };
    // GJK's distance is an upper bound that can end just beyond `d0` (it stops within
    // about 1e-3 of the distance): a pair is within `d0` only if its measure is.
    match context
        .model
        .measure_from(context.dispatcher, first, second, d0, axis, test_axis)
    {
        Ok(Measured::Within(separation)) if separation.distance <= d0 => {
            (PairOutcome::Within(separation), None)
        }
        Ok(Measured::Within(_)) => (PairOutcome::Apart, None),
        // Only a distance moves no faster than the shapes: the superquadric model's radial
        // measure proves nothing about the steps to come.
        Ok(Measured::Beyond(bound)) => (
            PairOutcome::Apart,
            (context.model == ObstacleModel::Exact).then_some(bound),
        ),
        Err(_) => (PairOutcome::Unsupported, None),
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
    report.docking_pairs = 0;
    report.pairs_kept_apart = 0;
    let mut pair_energy = 0.0f64;
    for (pair, slot) in neighbours.pairs.iter().zip(slots) {
        report.pairs_kept_apart += usize::from(slot.kept_apart);
        let separation = match slot.outcome {
            PairOutcome::Apart | PairOutcome::Near { .. } => continue,
            PairOutcome::Unsupported => {
                report.unsupported_pairs += 1;
                continue;
            }
            PairOutcome::Docking => {
                report.docking_pairs += 1;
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
