//! The pair stage: each pair's partner, then each candidate pair measured into its own
//! slot (the kernel shared by the serial and the parallel path); docking faces allowed
//! to touch are marked last.

use glam::Vec3;
use hyperguide_field::{Barrier, Deflection, Safety};
use rapier3d::geometry::ColliderSet;
use rapier3d::parry::query::QueryDispatcher;

use rapier3d::dynamics::RigidBodySet;

use super::partners::{Partner, Partners};
use super::{Guidance, StepWorld};
use crate::neighbours::{CandidatePair, CandidateSearch, Neighbours, PairSpheres};
use crate::parallel::{fill, for_each_slot};
use crate::separation::{Measured, ObstacleModel, Separation};

impl Guidance {
    /// The pair stage: each guided body as its partners see it, the unguided bodies near
    /// guided ones, then every candidate pair measured; last, the docking faces allowed to
    /// touch.
    pub(super) fn measure_pairs(&mut self, world: &StepWorld<'_>, bodies: &RigidBodySet) {
        let widest = self.ranges(world.dt).widest();
        let (guided, scratch) = (&self.bodies, &mut self.scratch);
        let (readings, brakings) = (&scratch.readings, &scratch.brakings);
        scratch.partners.resize(guided.len(), None);
        fill(self.config.parallel, &mut scratch.partners, |i| {
            readings[i].as_ref().ok().map(|snapshot| Partner {
                velocity: snapshot.state.velocity,
                angular_velocity: snapshot.state.angular_velocity,
                centre: snapshot.state.position,
                accel: Vec3::ZERO,
                braking: brakings[i],
                strained: guided[i].strained,
                advancing: guided[i].progress.advancing,
                escaping: guided[i].escape.sub_goal().is_some(),
                priority: Some(guided[i].settings.priority),
            })
        });
        let unguided = self.neighbours.unguided_pairs();
        self.movers.refresh(
            unguided,
            (world.colliders, world.narrow_phase),
            bodies,
            (world.gravity, world.dt),
        );
        let context = PairContext {
            dispatcher: world.dispatcher,
            colliders: world.colliders,
            model: self.config.obstacle_model,
            barrier: self.config.barrier,
            deflection: self.config.deflection,
            safety: self.config.safety,
            dt: world.dt,
            widest,
            naive: self.config.candidate_search == CandidateSearch::AllPairs,
            same_dt: self.last_dt == Some(world.dt),
            parallel: self.config.parallel,
        };
        let partners = Partners::new(&scratch.partners, &self.movers, world, bodies);
        // A pair's barrier has the larger influence distance of its guided bodies.
        let barrier = |pair: &CandidatePair| {
            let d0 = |k: usize| guided[k].settings.influence_under(&context.barrier);
            let theirs = pair.guided2.map_or(f32::NEG_INFINITY, d0);
            context.barrier.with_influence(d0(pair.guided1).max(theirs))
        };
        measure_slots(
            context,
            &self.neighbours,
            &mut self.pair_slots,
            barrier,
            |pair| {
                let first = scratch.partners[pair.guided1].as_ref()?;
                let (velocity, braking) = partners.motion_of_second(pair);
                Some(PairMotion {
                    relative_velocity: first.velocity - velocity,
                    braking: brakings[pair.guided1] + braking,
                })
            },
        );
        self.exempt_docking_pairs(bodies);
    }
}

/// One measured candidate pair.
#[derive(Clone, Copy, Debug)]
pub(super) enum PairOutcome {
    /// Out of every range.
    Apart,
    /// Measured exactly: within `d0`, or within the distance the safety filter needs.
    Within(Separation),
    /// Beyond what is measured exactly, but within the deflection's range: the gap of the
    /// bounding spheres (at least the exact range) and the normal between their centres,
    /// which is all the deflection needs.
    Near { gap: f32, normal: Vec3 },
    /// parry cannot measure this pair of shapes.
    Unsupported,
    /// Measured exactly, between two docking faces allowed to touch: nothing pushes,
    /// guards or turns the pair (see [`Guidance::dock`](crate::Guidance::dock)). Their
    /// separation, m.
    Docking(f32),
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
    /// This step, `clear` proved the pair beyond the exact range without a query.
    pub kept_apart: bool,
    /// The pair's motion when it was measured.
    pub motion: Option<PairMotion>,
    /// The deflection's turn rate `Ω` for the pair (see [`Deflection::turn_rate`]), zero
    /// without its motion: the same for both its bodies, since seen from the other end the
    /// normal and the relative velocity both change sign and `Ω` does not (SPEC §10).
    pub turn: Vec3,
    /// This step, the pair kept last step's measurement: neither collider moved, and its
    /// motion is as it was.
    pub quiet: bool,
}

impl PairSlot {
    pub const NEW: Self = Self {
        outcome: PairOutcome::Apart,
        force: Vec3::ZERO,
        energy: 0.0,
        axis: Vec3::ZERO,
        clear: f32::NEG_INFINITY,
        kept_apart: false,
        motion: None,
        turn: Vec3::ZERO,
        quiet: false,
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
    /// The deflection's range (at least `d0`): pairs up to this far apart matter; beyond
    /// the exact range they are estimated, not measured.
    pub widest: f32,
    /// The naive baseline: every pair goes to the exact query, from scratch, with none of
    /// the shortcuts.
    pub naive: bool,
    /// `dt` is last step's: a pair that has not moved measures as it did.
    pub same_dt: bool,
    pub parallel: bool,
}

/// How the bodies of a pair move, for the ranges that depend on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PairMotion {
    /// The first body's velocity less the other's, m/s.
    pub relative_velocity: Vec3,
    /// Their braking together, m/s² (infinite when either has no force limit).
    pub braking: f32,
}

/// Measures every listed pair into its slot (on rayon's pool if asked), each under its
/// own `barrier`: exactly within its `d0`, and beyond it as far as the pair needs to stop
/// (from its `motion`, if the first body was read); from the bounding spheres beyond that,
/// for the pairs that the deflection turns or the safety filter guards.
fn measure_slots(
    context: PairContext<'_>,
    neighbours: &Neighbours,
    slots: &mut Vec<PairSlot>,
    barrier: impl Fn(&CandidatePair) -> Barrier + Sync,
    motion: impl Fn(&CandidatePair) -> Option<PairMotion> + Sync,
) {
    slots.resize(neighbours.pairs.len(), PairSlot::NEW);
    for_each_slot(context.parallel, slots, |k, slot| {
        let pair = &neighbours.pairs[k];
        let spheres = neighbours.pair_spheres(pair);
        let motion = motion(pair);
        // Nothing the measurement depends on changed (SPEC §5 *Pairs at rest*).
        slot.quiet = context.same_dt
            && !context.naive
            && motion.is_some()
            && slot.motion == motion
            && !matches!(slot.outcome, PairOutcome::Docking(_))
            && spheres.still();
        if slot.quiet {
            slot.kept_apart = false;
            return;
        }
        slot.motion = motion;
        let barrier = barrier(pair);
        let safety_distance = match motion {
            Some(PairMotion {
                relative_velocity,
                braking,
            }) if context.safety.enabled => {
                context
                    .safety
                    .watch_distance(relative_velocity.length(), braking, context.dt)
            }
            _ => 0.0,
        };
        let exact_within = barrier.influence().max(safety_distance);
        let estimated_within = context.widest.max(exact_within);
        // Beyond the exact range: the bounding spheres' estimate, if anything needs one.
        let estimate = || near(context, spheres, exact_within, estimated_within, motion);
        slot.kept_apart = false;
        if context.naive {
            let mut fresh = Vec3::ZERO;
            (slot.outcome, _) = measure(context, pair, exact_within, &mut fresh, false);
        } else if spheres.clearly_apart(estimated_within) {
            slot.outcome = PairOutcome::Apart;
        } else if spheres.clearly_apart(exact_within) {
            slot.outcome = estimate();
        } else if slot.clear - spheres.moved() > exact_within + ROUNDING {
            // Temporal coherence without history: what a query would find, proven.
            slot.kept_apart = true;
            slot.outcome = estimate();
        } else {
            // A pair measured within range last step very likely still is: skip the axis test.
            let test_axis = !matches!(
                slot.outcome,
                PairOutcome::Within(_) | PairOutcome::Docking(_)
            );
            let beyond;
            (slot.outcome, beyond) =
                measure(context, pair, exact_within, &mut slot.axis, test_axis);
            if matches!(slot.outcome, PairOutcome::Apart) {
                if let Some(bound) = beyond {
                    slot.clear = bound - spheres.moved();
                }
                slot.outcome = estimate();
            }
        }
        (slot.force, slot.energy) = match slot.outcome {
            PairOutcome::Within(separation) => (
                barrier.pair_force(separation.distance, separation.normal),
                barrier.value(separation.distance),
            ),
            _ => (Vec3::ZERO, 0.0),
        };
        // Once per pair, not once per end.
        let seen = match slot.outcome {
            PairOutcome::Within(separation) => Some((separation.distance, separation.normal)),
            PairOutcome::Near { gap, normal } => Some((gap, normal)),
            _ => None,
        };
        slot.turn = match (seen, motion) {
            (Some((distance, normal)), Some(motion)) => {
                context
                    .deflection
                    .turn_rate(distance, normal, motion.relative_velocity)
            }
            _ => Vec3::ZERO,
        };
    });
}

/// A pair known to be farther apart than `exact_within`, for the deflection and the
/// safety filter: the gap of its bounding spheres (at least `exact_within`), if that is
/// within `estimated_within` and, when the pair's motion is known, the pair closes fast enough for the deflection
/// to turn it or is guarded and closing (the body stage ignores it otherwise).
fn near(
    context: PairContext<'_>,
    spheres: PairSpheres<'_>,
    exact_within: f32,
    estimated_within: f32,
    motion: Option<PairMotion>,
) -> PairOutcome {
    let Some((gap, normal)) = spheres.gap() else {
        return PairOutcome::Apart;
    };
    if !(estimated_within > exact_within && gap < estimated_within) {
        return PairOutcome::Apart;
    }
    let gap = gap.max(exact_within);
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

/// How far a lower bound must clear the exact range for a pair to stay unmeasured, m: the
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
