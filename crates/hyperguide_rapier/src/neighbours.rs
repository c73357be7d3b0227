//! Which collider pairs the guidance measures each step.
//!
//! The default is a neighbour (Verlet) list. It holds every pair whose AABBs, loosened by
//! `d0 + skin`, overlap in the broad-phase BVH, and it is reused until some collider has
//! moved more than half the skin since the list was built: two colliders that were farther
//! apart than `d0 + skin` cannot have come within `d0` before then. Each step, a bounding
//! sphere test skips listed pairs that are clearly beyond `d0` before the exact query.

use glam::Vec3;
use hyperguide_field::Safety;
use rapier3d::data::Coarena;
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{BroadPhaseBvh, Collider, ColliderHandle, ColliderSet, InteractionGroups};
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::parry::query::QueryDispatcher;
use rapier3d::pipeline::QueryFilter;

use crate::guidance::ObstacleFilter;
use crate::parallel::update_chunks;
use crate::separation::gap_along;

/// A rebuild lists the pairs of this many guided bodies at a time (one task of a parallel
/// rebuild).
const BODIES_PER_LIST: usize = 256;

/// How the guidance finds the pairs within the influence distance `d0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CandidateSearch {
    /// A neighbour list from rapier's broad-phase BVH, with AABBs loosened by `d0 + skin`
    /// (m), rebuilt only when some collider has moved more than `skin / 2`. A larger skin
    /// means fewer rebuilds and more listed pairs; `0` queries the BVH every step that
    /// anything moved.
    NeighbourList {
        /// m, finite and `≥ 0`.
        skin: f32,
    },
    /// Every pair of colliders, each measured exactly, every step: O(N²). The naive
    /// baseline that the neighbour list is tested and benchmarked against.
    AllPairs,
}

impl CandidateSearch {
    /// The default skin, m: at 1 m/s and 60 Hz the list lasts about three steps.
    pub const DEFAULT_SKIN: f32 = 0.1;
}

impl Default for CandidateSearch {
    fn default() -> Self {
        Self::NeighbourList {
            skin: Self::DEFAULT_SKIN,
        }
    }
}

/// A pair to measure: a collider of guided body `body1` and an obstacle collider, which
/// may belong to guided body `body2`. Body numbers index the guidance's bodies.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CandidatePair {
    pub collider1: ColliderHandle,
    pub collider2: ColliderHandle,
    pub body1: usize,
    pub body2: Option<usize>,
}

/// What decides whether two colliders are a pair; any change forces a rebuild.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Signature {
    handle: ColliderHandle,
    parent: Option<RigidBodyHandle>,
    /// The address of the collider's shared shape: a new shape is a new address.
    shape: usize,
    groups: InteractionGroups,
    enabled: bool,
    sensor: bool,
}

impl Signature {
    fn of(handle: ColliderHandle, collider: &Collider) -> Self {
        Self {
            handle,
            parent: collider.parent(),
            shape: std::sync::Arc::as_ptr(&collider.shared_shape().0).cast::<u8>() as usize,
            groups: collider.collision_groups(),
            enabled: collider.is_enabled(),
            sensor: collider.is_sensor(),
        }
    }
}

/// One collider as the list last saw it.
#[derive(Clone, Copy, Debug)]
struct Tracked {
    signature: Signature,
    /// Its pose when the list was built.
    built_at: Pose,
    /// The farthest any point of its shape is from its origin, m.
    reach: f32,
    /// Its bounding sphere's centre, in its own frame.
    local_centre: Vec3,
}

/// A tracked collider's bounding sphere and motion: what the tests of each listed pair
/// (every step) and of each candidate leaf (every rebuild) read, kept apart from the rest
/// of what is tracked so that they stay in cache.
#[derive(Clone, Copy, Debug)]
struct Sphere {
    /// This step, in the world.
    centre: Vec3,
    radius: f32,
    /// How far any point of the collider can have moved since the list was built, m (see
    /// [`displacement`]).
    moved: f32,
    /// Its body's linear velocity when the list was built, m/s (zero without a body).
    velocity: Vec3,
    /// Its body's guided number, if it is guided.
    guided: Option<usize>,
}

/// The world and the guided bodies, as the candidate search sees them.
pub(crate) struct GuidedColliders<'a> {
    pub bodies: &'a RigidBodySet,
    pub colliders: &'a ColliderSet,
    pub broad_phase: &'a BroadPhaseBvh,
    pub dispatcher: &'a dyn QueryDispatcher,
    /// Body handle → guided body number.
    pub guided: &'a Coarena<usize>,
    /// The guided bodies' handles, by number.
    pub handles: &'a [RigidBodyHandle],
    /// The guided bodies' braking, by number, m/s² (for the safety filter's reach).
    pub brakings: &'a [f32],
    pub filter: Option<&'a ObstacleFilter>,
}

/// How far apart a pair may be and still matter: the barrier's `d0` always; beyond it,
/// for the deflection, out to its range, for pairs fast enough to close within its
/// horizon; and for the safety filter, as far as the pair needs to stop.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reach {
    pub d0: f32,
    /// The deflection's range (0 when it is off), m.
    pub range: f32,
    /// The deflection's time horizon, s.
    pub horizon: f32,
    pub safety: Safety,
    pub dt: f32,
}

impl Reach {
    /// The farthest the deflection can matter, m.
    pub fn max(&self) -> f32 {
        self.d0.max(self.range)
    }

    /// How far apart a pair at this relative speed, with this braking, may be listed, m.
    /// Both reaches grow with the speed, taken at twice its value, so that a list built
    /// now still holds the pairs that matter while the speeds change.
    fn for_speed(&self, relative_speed: f32, braking: f32) -> f32 {
        let fast = 2.0 * relative_speed;
        self.d0
            .max((self.horizon * fast).min(self.range))
            .max(self.safety.reach(fast, braking, self.dt))
    }
}

/// What [`Neighbours::update`] did.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Update {
    /// The list was built afresh: the pairs' slots start over.
    pub rebuilt: bool,
    /// rapier's broad phase did not hold every collider yet, so a fresh tree was searched.
    pub rebuilt_search_tree: bool,
}

/// The neighbour list, and what it needs to know when it went stale.
#[derive(Default)]
pub(crate) struct Neighbours {
    pub pairs: Vec<CandidatePair>,
    /// Each guided body's pairs, in list order: `incidence[offsets[b]..offsets[b + 1]]`,
    /// as (pair number, whether the body is the pair's second). Lets each body add up its
    /// own pushes, in parallel, in the order a serial pass over the list would.
    offsets: Vec<usize>,
    incidence: Vec<(usize, bool)>,
    /// The pairs of each run of [`BODIES_PER_LIST`] guided bodies at the last rebuild,
    /// before they are joined into `pairs`.
    listed: Vec<Vec<CandidatePair>>,
    /// By collider index; `None` for an index with no collider.
    tracked: Vec<Option<Tracked>>,
    spheres: Vec<Option<Sphere>>,
    tracked_count: usize,
    /// Cleared when the guided bodies change.
    valid: bool,
    /// The tree searched while rapier's broad phase lacks some collider.
    fresh_tree: Bvh,
    /// Solid colliders without a parent or on a fixed body, at the last rebuild.
    static_colliders: usize,
}

impl Neighbours {
    /// Whether the scene had static colliders at the last rebuild: without them, there is
    /// nothing to escape from.
    pub fn has_static_colliders(&self) -> bool {
        self.static_colliders > 0
    }

    /// Forces a rebuild at the next step (the guided bodies changed).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Brings the candidate list up to date for this step: reuses it while it still holds
    /// every pair within `d0`, and lists the pairs afresh otherwise (on rayon's pool if
    /// `parallel`).
    pub fn update(
        &mut self,
        search: CandidateSearch,
        reach: Reach,
        dt: f32,
        world: GuidedColliders<'_>,
        parallel: bool,
    ) -> Update {
        let current = match search {
            CandidateSearch::NeighbourList { skin } => self.refresh(world.colliders, skin),
            CandidateSearch::AllPairs => false,
        };
        let mut update = Update {
            rebuilt: !current,
            rebuilt_search_tree: false,
        };
        if current {
            return update;
        }
        let skin = match search {
            CandidateSearch::AllPairs => {
                self.rebuild(&world, None, None, parallel);
                return update;
            }
            CandidateSearch::NeighbourList { skin } => skin,
        };
        let rapier_tree = world
            .broad_phase
            .as_query_pipeline(
                world.dispatcher,
                world.bodies,
                world.colliders,
                QueryFilter::default(),
            )
            .bvh;
        let (complete, stale_margin) =
            scan_colliders(dt, rapier_tree, world.bodies, world.colliders);
        update.rebuilt_search_tree = !complete;
        if !complete {
            self.fresh_tree = Bvh::from_iter(
                BvhBuildStrategy::default(),
                world
                    .colliders
                    .iter()
                    .filter(|(_, c)| c.is_enabled())
                    .map(|(h, c)| (index(h), c.compute_aabb())),
            );
        }
        // rapier's BVH holds each collider's AABB from the start of the last physics step:
        // search wider by what any collider can have moved since. The fresh tree is exact.
        let fresh = std::mem::take(&mut self.fresh_tree);
        let (tree, margin) = if complete {
            (rapier_tree, stale_margin)
        } else {
            (&fresh, 1e-3)
        };
        self.rebuild(&world, Some((tree, margin)), Some((reach, skin)), parallel);
        self.fresh_tree = fresh;
        update
    }

    /// Updates each collider's bounding sphere and returns whether the list still holds
    /// every pair within `d0`: nothing was added, removed or changed, and no collider moved
    /// more than `skin / 2` since the build.
    fn refresh(&mut self, colliders: &ColliderSet, skin: f32) -> bool {
        let mut valid = self.valid && colliders.len() == self.tracked_count;
        for (handle, collider) in colliders.iter() {
            let i = index(handle);
            let (Some(Some(tracked)), Some(Some(sphere))) =
                (self.tracked.get(i), self.spheres.get_mut(i))
            else {
                valid = false;
                continue;
            };
            let pose = collider.position();
            sphere.centre = pose * tracked.local_centre;
            sphere.moved = displacement(&tracked.built_at, pose, tracked.reach);
            valid = valid
                && sphere.moved <= 0.5 * skin
                && tracked.signature == Signature::of(handle, collider);
        }
        valid
    }

    /// Rebuilds the list. With a `tree`, candidates are the leaves whose AABBs meet each
    /// guided collider's AABB loosened by the largest reach a pair of its body can have (at
    /// its speed plus the fastest other body's, the fastest the pair can close) plus the
    /// skin and the tree's staleness `margin`; without one, every collider is a
    /// candidate. With `keep_within`, a candidate is listed only if a lower bound of
    /// its distance now (bounding spheres, then the gap along the line between the
    /// centres) is at most the pair's reach (at its relative speed, with the braking of
    /// both bodies if both are guided) plus the skin: a pair farther apart cannot come
    /// within it before the list goes stale.
    ///
    /// A pair of two guided bodies is listed once, from its lower collider index, and only
    /// when the user filter accepts both colliders: it pushes both bodies, so whether it
    /// counts must not depend on which side is looked from.
    fn rebuild(
        &mut self,
        world: &GuidedColliders<'_>,
        tree: Option<(&Bvh, f32)>,
        keep_within: Option<(Reach, f32)>,
        parallel: bool,
    ) {
        let colliders = world.colliders;
        self.track(world.bodies, colliders, world.guided);
        let spheres = &self.spheres;
        let accept = |handle: ColliderHandle, collider: &Collider| {
            world.filter.is_none_or(|accept| accept(handle, collider))
        };
        // Every pair's reach is at most the reach at the fastest it can close (this body's
        // speed and the fastest other body's) with its own braking, alone or with the
        // largest other: the safety's reach is convex in the braking.
        let fastest = world
            .bodies
            .iter()
            .filter(|(_, b)| !b.is_fixed())
            .map(|(_, b)| b.linvel().length())
            .fold(0.0, f32::max);
        let braking_of = |body: usize| world.brakings.get(body).copied().unwrap_or(0.0);
        let most_braking = world
            .brakings
            .iter()
            .copied()
            .filter(|b| b.is_finite())
            .fold(0.0, f32::max);
        // Each run of bodies lists its pairs (on rayon's pool if asked), and the lists are
        // joined in body order: the serial list, whoever listed what. A list per run rather
        // than per body keeps its storage steady from one rebuild to the next.
        let runs = world.handles.len().div_ceil(BODIES_PER_LIST);
        self.listed.resize_with(runs, Vec::new);
        update_chunks(parallel, &mut self.listed, BODIES_PER_LIST, |run, pairs| {
            pairs.clear();
            let first = run * BODIES_PER_LIST;
            let last = (first + BODIES_PER_LIST).min(world.handles.len());
            for body1 in first..last {
                let handle = world.handles[body1];
                let Some(body) = world.bodies.get(handle) else {
                    continue;
                };
                let velocity1 = body.linvel();
                let search = keep_within.map_or(0.0, |(reach, skin)| {
                    let closing = velocity1.length() + fastest;
                    let braking = braking_of(body1);
                    reach
                        .for_speed(closing, braking)
                        .max(reach.for_speed(closing, braking + most_braking))
                        + skin
                });
                for &collider1 in body.colliders() {
                    let Some(c1) = colliders.get(collider1) else {
                        continue;
                    };
                    if c1.is_sensor() || !c1.is_enabled() {
                        continue;
                    }
                    let Some(Some(sphere1)) = spheres.get(index(collider1)) else {
                        continue;
                    };
                    // The tests that read only the packed spheres go first.
                    let mut consider = |collider2: ColliderHandle, c2: &Collider| {
                        let Some(Some(sphere2)) = spheres.get(index(collider2)) else {
                            return;
                        };
                        let body2 = sphere2.guided;
                        if body2.is_some() && index(collider2) < index(collider1) {
                            return;
                        }
                        let within = keep_within.map(|(reach, skin)| {
                            let braking = braking_of(body1) + body2.map_or(0.0, braking_of);
                            let speed = velocity1.distance(sphere2.velocity);
                            reach.for_speed(speed, braking) + skin
                        });
                        let between = sphere1.centre - sphere2.centre;
                        let length = between.length();
                        if within.is_some_and(|w| length - sphere1.radius - sphere2.radius > w) {
                            return;
                        }
                        if !is_obstacle(handle, c1, c2)
                            || !accept(collider2, c2)
                            || (body2.is_some() && !accept(collider1, c1))
                        {
                            return;
                        }
                        // Then the gap along the line between the centres, a lower bound
                        // of the distance too, from two support points.
                        if let Some(within) = within
                            && length > 0.0
                            && gap_along(between / length, c1, c2) > within
                        {
                            return;
                        }
                        pairs.push(CandidatePair {
                            collider1,
                            collider2,
                            body1,
                            body2,
                        });
                    };
                    match tree {
                        Some((tree, margin)) => {
                            let aabb = c1.compute_aabb().loosened(search + margin);
                            for leaf in tree.intersect_aabb(&aabb) {
                                if let Some((c2, collider2)) = colliders.get_unknown_gen(leaf) {
                                    consider(collider2, c2);
                                }
                            }
                        }
                        None => {
                            for (collider2, c2) in colliders.iter() {
                                consider(collider2, c2);
                            }
                        }
                    }
                }
            }
        });
        self.pairs.clear();
        for pairs in &self.listed {
            self.pairs.extend_from_slice(pairs);
        }
        self.index_incidence(world.handles.len());
        self.valid = true;
    }

    /// The pairs of guided body `body`, in list order, each with whether the body is the
    /// pair's second.
    pub fn pairs_of(&self, body: usize) -> &[(usize, bool)] {
        &self.incidence[self.offsets[body]..self.offsets[body + 1]]
    }

    /// Sorts the pairs' ends by body (a counting sort that keeps the list order).
    fn index_incidence(&mut self, body_count: usize) {
        self.offsets.clear();
        self.offsets.resize(body_count + 1, 0);
        for pair in &self.pairs {
            self.offsets[pair.body1 + 1] += 1;
            if let Some(j) = pair.body2 {
                self.offsets[j + 1] += 1;
            }
        }
        for b in 0..body_count {
            self.offsets[b + 1] += self.offsets[b];
        }
        let total = self.offsets[body_count];
        self.incidence.clear();
        self.incidence.resize(total, (0, false));
        // A cursor per body at its end; walking the list backwards and filling downwards
        // leaves each body's entries in list order, and each cursor at its body's start.
        self.offsets.rotate_left(1);
        let cursor = &mut self.offsets;
        for (k, pair) in self.pairs.iter().enumerate().rev() {
            if let Some(j) = pair.body2 {
                cursor[j] -= 1;
                self.incidence[cursor[j]] = (k, true);
            }
            cursor[pair.body1] -= 1;
            self.incidence[cursor[pair.body1]] = (k, false);
        }
        self.offsets[body_count] = total;
    }

    /// Whether the bounding spheres of a listed pair are farther apart than `d0`, so that
    /// the exact query can be skipped.
    pub fn clearly_apart(&self, pair: &CandidatePair, d0: f32) -> bool {
        let Some((a, b)) = self.spheres_of(pair) else {
            return false;
        };
        let reach = d0 + a.radius + b.radius;
        a.centre.distance_squared(b.centre) > reach * reach
    }

    /// How far the two colliders of a listed pair can have moved since the list was built,
    /// together, m: a pair at least `L` apart at some step since is at least `L` less this
    /// and less its value at that step apart now (each collider's motion between the two
    /// steps is at most its motion since the build, then, plus now).
    pub fn moved(&self, pair: &CandidatePair) -> f32 {
        self.spheres_of(pair)
            .map_or(f32::INFINITY, |(a, b)| a.moved + b.moved)
    }

    fn spheres_of(&self, pair: &CandidatePair) -> Option<(&Sphere, &Sphere)> {
        match (
            self.spheres.get(index(pair.collider1)),
            self.spheres.get(index(pair.collider2)),
        ) {
            (Some(Some(a)), Some(Some(b))) => Some((a, b)),
            _ => None,
        }
    }

    /// The gap between the bounding spheres of a listed pair (a lower bound of its
    /// distance) and the unit normal between their centres, from the second toward the
    /// first: a cheap estimate for pairs that only the deflection sees.
    pub fn sphere_gap(&self, pair: &CandidatePair) -> Option<(f32, Vec3)> {
        let (a, b) = self.spheres_of(pair)?;
        let between = a.centre - b.centre;
        let length = between.length();
        (length > 0.0).then(|| (length - a.radius - b.radius, between / length))
    }

    /// Records every collider's signature, pose, bounding sphere and body. Reuses the
    /// storage.
    fn track(&mut self, bodies: &RigidBodySet, colliders: &ColliderSet, guided: &Coarena<usize>) {
        self.tracked.iter_mut().for_each(|t| *t = None);
        self.spheres.iter_mut().for_each(|s| *s = None);
        self.static_colliders = 0;
        for (handle, collider) in colliders.iter() {
            let body = collider.parent().and_then(|parent| bodies.get(parent));
            let fixed = body.is_none_or(|b| b.is_fixed());
            self.static_colliders += usize::from(fixed && !collider.is_sensor());
            let i = index(handle);
            if i >= self.tracked.len() {
                self.tracked.resize(i + 1, None);
                self.spheres.resize(i + 1, None);
            }
            let sphere = collider.shape().compute_local_bounding_sphere();
            let pose = collider.position();
            self.tracked[i] = Some(Tracked {
                signature: Signature::of(handle, collider),
                built_at: *pose,
                reach: sphere.center.length() + sphere.radius,
                local_centre: sphere.center,
            });
            self.spheres[i] = Some(Sphere {
                centre: pose * sphere.center,
                radius: sphere.radius,
                moved: 0.0,
                velocity: body.map_or(Vec3::ZERO, |b| b.linvel()),
                guided: collider
                    .parent()
                    .and_then(|parent| guided.get(parent.0))
                    .copied(),
            });
        }
        self.tracked_count = colliders.len();
    }
}

/// Whether `other` is an obstacle for collider `own` of guided body `body`: enabled, not a
/// sensor, on another body, and allowed by both colliders' collision groups.
fn is_obstacle(body: RigidBodyHandle, own: &Collider, other: &Collider) -> bool {
    other.is_enabled()
        && !other.is_sensor()
        && other.parent() != Some(body)
        && own.collision_groups().test(other.collision_groups())
}

fn index(handle: ColliderHandle) -> usize {
    handle.into_raw_parts().0 as usize
}

/// One pass over every collider, for the candidate search:
/// - whether rapier's broad phase has a leaf for each enabled collider (it has none before
///   the first physics step, or for colliders inserted since the last one);
/// - how far any collider can have moved since the broad phase stored its AABB: one step
///   at its body's current linear and angular speed, doubled for safety, plus 1 mm.
fn scan_colliders(
    dt: f32,
    tree: &Bvh,
    bodies: &RigidBodySet,
    colliders: &ColliderSet,
) -> (bool, f32) {
    let mut complete = true;
    let mut fastest = 0.0f32;
    for (handle, collider) in colliders.iter() {
        complete &= !collider.is_enabled() || tree.leaf_node(handle.into_raw_parts().0).is_some();
        let Some(body) = collider.parent().and_then(|h| bodies.get(h)) else {
            continue;
        };
        if body.is_fixed() {
            continue;
        }
        let sphere = collider.shape().compute_local_bounding_sphere();
        let reach = (collider.position().translation - body.center_of_mass()).length()
            + sphere.center.length()
            + sphere.radius;
        fastest = fastest.max(body.linvel().length() + body.angvel().length() * reach);
    }
    (complete, 2.0 * dt * fastest + 1e-3)
}

/// The farthest any point within `reach` of a collider's origin has moved from `from` to
/// `to`: the origin's displacement plus the chord `2 sin(θ/2) · reach` of the turn.
fn displacement(from: &Pose, to: &Pose, reach: f32) -> f32 {
    let cos_half = from.rotation.dot(to.rotation).abs().min(1.0);
    let chord = 2.0 * (1.0 - cos_half * cos_half).sqrt();
    from.translation.distance(to.translation) + chord * reach
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn displacement_bounds_every_point_of_a_turning_shape() {
        let from = Pose::from_parts(Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_y(0.3));
        let to = Pose::from_parts(Vec3::new(1.1, 2.0, 2.9), Quat::from_rotation_x(1.2));
        let reach = 2.0;
        let bound = displacement(&from, &to, reach);
        for k in 0..200 {
            let t = k as f32 * 0.37;
            let p = Vec3::new(t.sin() * t.cos(), t.cos(), (2.0 * t).sin()).normalize() * reach;
            assert!((to * p).distance(from * p) <= bound * (1.0 + 1e-5) + 1e-6);
        }
        // The bound is tight for a point at the reach, normal to the turn's axis.
        let turn = Pose::from_parts(Vec3::ZERO, Quat::from_rotation_z(0.5));
        let point = Vec3::X * reach;
        let moved = (turn * point).distance(point);
        let bound = displacement(&Pose::IDENTITY, &turn, reach);
        assert!((bound - moved).abs() < 1e-5, "{bound} vs {moved}");
    }
}
