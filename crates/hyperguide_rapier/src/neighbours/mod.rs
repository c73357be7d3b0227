//! Which collider pairs the guidance measures each step.
//!
//! The default is a neighbour (Verlet) list. It holds every pair whose AABBs, loosened by
//! `d0 + skin`, overlap in the broad-phase BVH, and it is reused until some collider has
//! moved more than half the skin since the list was built: two colliders that were farther
//! apart than `d0 + skin` cannot have come within `d0` before then. Each step, a bounding
//! sphere test skips listed pairs that are clearly beyond `d0` before the exact query.
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the list, its update and the per-pair bounds the pair stage reads |
//! | `ranges.rs` | how far apart a pair may be and still matter |
//! | `rebuild.rs` | listing the pairs afresh |
//! | `tracking.rs` | what the list knows of each collider between rebuilds |

mod ranges;
mod rebuild;
mod tracking;

use std::sync::atomic::{AtomicBool, Ordering};

use glam::Vec3;
use rapier3d::data::Coarena;
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{BroadPhaseBvh, Collider, ColliderHandle, ColliderSet};
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::parry::query::QueryDispatcher;
use rapier3d::pipeline::QueryFilter;

use crate::parallel::for_each_zipped;
pub(crate) use ranges::Ranges;
use tracking::{Signature, Sphere, Tracked, displacement, scan_colliders};

/// A user filter on obstacle colliders: return `false` to ignore a collider (see
/// [`Guidance::with_filter`](crate::Guidance::with_filter) and
/// [`Guidance::set_filter`](crate::Guidance::set_filter)).
pub type ObstacleFilter = dyn Fn(ColliderHandle, &Collider) -> bool + Send + Sync;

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

/// A pair's two bounding spheres, (centre, radius) each: its first collider's first.
pub(crate) type Spheres = ((Vec3, f32), (Vec3, f32));

/// A pair to measure: a collider of guided body number `guided1` and an obstacle
/// collider, which may belong to guided body number `guided2`. Guided numbers index the
/// guidance's bodies.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CandidatePair {
    pub collider1: ColliderHandle,
    pub collider2: ColliderHandle,
    pub guided1: usize,
    pub guided2: Option<usize>,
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
    /// The guided bodies' braking, by number, m/s² (for the safety filter's watch
    /// distance).
    pub brakings: &'a [f32],
    pub filter: Option<&'a ObstacleFilter>,
}

impl GuidedColliders<'_> {
    /// Whether the user's filter, if any, accepts a collider as an obstacle.
    pub fn accepts(&self, handle: ColliderHandle, collider: &Collider) -> bool {
        self.filter.is_none_or(|accept| accept(handle, collider))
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
    /// The pairs whose second collider is no guided body's, by number, in list order: the
    /// only pairs that can meet a moving obstacle, walked without the whole list.
    unguided: Vec<usize>,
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
    /// Those of them the user's filter accepts: the escape's obstacles.
    accepted_static_colliders: usize,
}

impl Neighbours {
    /// Whether the scene had static colliders at the last rebuild: without them, there is
    /// nothing to escape from.
    pub fn has_static_colliders(&self) -> bool {
        self.static_colliders > 0
    }

    /// Whether the user's filter accepted any of them: without, no line of sight is
    /// blocked, and the escape's checks would find every goal in sight.
    pub fn has_accepted_static_colliders(&self) -> bool {
        self.accepted_static_colliders > 0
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
        ranges: Ranges,
        dt: f32,
        world: GuidedColliders<'_>,
        parallel: bool,
    ) -> Update {
        let current = match search {
            CandidateSearch::NeighbourList { skin } => {
                self.refresh(world.colliders, skin, parallel)
            }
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
        self.rebuild(&world, Some((tree, margin)), Some((ranges, skin)), parallel);
        self.fresh_tree = fresh;
        update
    }

    /// Updates each collider's bounding sphere and returns whether the list still holds
    /// every pair within `d0`: nothing was added, removed or changed, and no collider moved
    /// more than `skin / 2` since the build. Each tracked collider on its own, on rayon's
    /// pool if `parallel`: with as many colliders as were tracked, each tracked one still
    /// there means none was added either.
    fn refresh(&mut self, colliders: &ColliderSet, skin: f32, parallel: bool) -> bool {
        let stale = AtomicBool::new(!self.valid || colliders.len() != self.tracked_count);
        for_each_zipped(
            parallel,
            &mut self.tracked,
            &mut self.spheres,
            |i, tracked, sphere| {
                let (tracked, sphere) = match (tracked, sphere) {
                    (Some(tracked), Some(sphere)) => (tracked, sphere),
                    (None, None) => return,
                    _ => {
                        stale.store(true, Ordering::Relaxed);
                        return;
                    }
                };
                let Some((collider, handle)) = colliders.get_unknown_gen(i as u32) else {
                    stale.store(true, Ordering::Relaxed);
                    return;
                };
                let pose = collider.position();
                sphere.still = *pose == tracked.last_pose;
                tracked.last_pose = *pose;
                sphere.centre = pose * tracked.local_centre;
                sphere.moved = displacement(&tracked.built_at, pose, tracked.radius);
                if sphere.moved > 0.5 * skin || tracked.signature != Signature::of(handle, collider)
                {
                    stale.store(true, Ordering::Relaxed);
                }
            },
        );
        !stale.into_inner()
    }

    /// The pairs of guided body `body`, in list order, each with whether the body is the
    /// pair's second.
    pub fn pairs_of(&self, body: usize) -> &[(usize, bool)] {
        &self.incidence[self.offsets[body]..self.offsets[body + 1]]
    }

    /// The listed pairs whose second collider is no guided body's, in list order.
    pub fn unguided_pairs(&self) -> impl Iterator<Item = &CandidatePair> {
        self.unguided.iter().map(|&k| &self.pairs[k])
    }

    /// Sorts the pairs' ends by body (a counting sort that keeps the list order), and notes
    /// the pairs without a second guided body.
    fn index_incidence(&mut self, body_count: usize) {
        self.offsets.clear();
        self.offsets.resize(body_count + 1, 0);
        self.unguided.clear();
        for (k, pair) in self.pairs.iter().enumerate() {
            self.offsets[pair.guided1 + 1] += 1;
            match pair.guided2 {
                Some(j) => self.offsets[j + 1] += 1,
                None => self.unguided.push(k),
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
            if let Some(j) = pair.guided2 {
                cursor[j] -= 1;
                self.incidence[cursor[j]] = (k, true);
            }
            cursor[pair.guided1] -= 1;
            self.incidence[cursor[pair.guided1]] = (k, false);
        }
        self.offsets[body_count] = total;
    }

    /// The bounding spheres of a listed pair's two colliders, looked up once for the
    /// pair stage's several tests.
    pub fn pair_spheres(&self, pair: &CandidatePair) -> PairSpheres<'_> {
        PairSpheres(self.spheres_of(pair))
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

    /// The bounding spheres of a listed pair's two colliders.
    pub(crate) fn spheres(&self, pair: &CandidatePair) -> Option<Spheres> {
        let (a, b) = self.spheres_of(pair)?;
        Some(((a.centre, a.radius), (b.centre, b.radius)))
    }
}

/// The bounding spheres of a listed pair's two colliders (first, second), if both are
/// tracked.
#[derive(Clone, Copy)]
pub(crate) struct PairSpheres<'a>(Option<(&'a Sphere, &'a Sphere)>);

impl PairSpheres<'_> {
    /// Whether the spheres are farther apart than `d0`, so that the exact query can be
    /// skipped.
    pub fn clearly_apart(&self, d0: f32) -> bool {
        let Some((a, b)) = self.0 else {
            return false;
        };
        let apart = d0 + a.radius + b.radius;
        a.centre.distance_squared(b.centre) > apart * apart
    }

    /// How far the two colliders can have moved since the list was built, together, m: a
    /// pair at least `L` apart at some step since is at least `L` less this and less its
    /// value at that step apart now (each collider's motion between the two steps is at
    /// most its motion since the build, then, plus now).
    pub fn moved(&self) -> f32 {
        self.0.map_or(f32::INFINITY, |(a, b)| a.moved + b.moved)
    }

    /// Whether neither collider has moved since last step, to the bit.
    pub fn still(&self) -> bool {
        self.0.is_some_and(|(a, b)| a.still && b.still)
    }

    /// The gap between the spheres (a lower bound of the pair's distance) and the unit
    /// normal between their centres, from the second toward the first: a cheap estimate
    /// for pairs that only the deflection sees.
    pub fn gap(&self) -> Option<(f32, Vec3)> {
        let (a, b) = self.0?;
        let between = a.centre - b.centre;
        let length = between.length();
        (length > 0.0).then(|| (length - a.radius - b.radius, between / length))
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
