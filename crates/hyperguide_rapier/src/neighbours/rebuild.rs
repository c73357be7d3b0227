//! Rebuilding the list: each guided collider's candidates from a tree (or every collider),
//! kept when a lower bound of their distance is within the pair's watch distance.

use glam::Vec3;
use rapier3d::geometry::{Collider, ColliderHandle};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::partitioning::Bvh;

use super::tracking::Sphere;
use super::{BODIES_PER_LIST, CandidatePair, GuidedColliders, Neighbours, Ranges, index};
use crate::parallel::for_each_chunk;
use crate::separation::gap_along;

/// What every run of bodies of one rebuild shares.
struct Lister<'w, 'a> {
    world: &'w GuidedColliders<'a>,
    spheres: &'w [Option<Sphere>],
    /// The tree to search and how stale it is, m; `None`: every collider is a candidate.
    tree: Option<(&'w Bvh, f32)>,
    /// The ranges and the skin a candidate must be within; `None`: keep every candidate.
    keep_within: Option<(Ranges, f32)>,
    /// The fastest any body that is not fixed moves, m/s.
    fastest: f32,
    /// The largest braking of any guided body, m/s².
    most_braking: f32,
}

/// One guided collider whose candidates are being listed.
struct Own<'w> {
    guided: usize,
    handle: ColliderHandle,
    collider: &'w Collider,
    sphere: &'w Sphere,
    /// Its body's linear velocity, m/s.
    velocity: Vec3,
}

impl Neighbours {
    /// Rebuilds the list. With a `tree`, candidates are the leaves whose AABBs meet each
    /// guided collider's AABB loosened by the largest watch distance a pair of its body
    /// can have (at its speed plus the fastest other body's, the fastest the pair can
    /// close) plus the skin and the tree's staleness `margin`; without one, every collider
    /// is a candidate. With `keep_within`, a candidate is listed only if a lower bound of
    /// its distance now (bounding spheres, then the gap along the line between the
    /// centres) is at most the pair's watch distance (at its relative speed, with the
    /// braking of both bodies if both are guided) plus the skin: a pair farther apart
    /// cannot come within it before the list goes stale.
    ///
    /// A pair of two guided bodies is listed once, from its lower collider index, and only
    /// when the user filter accepts both colliders: it pushes both bodies, so whether it
    /// counts must not depend on which side is looked from.
    pub(super) fn rebuild(
        &mut self,
        world: &GuidedColliders<'_>,
        tree: Option<(&Bvh, f32)>,
        keep_within: Option<(Ranges, f32)>,
        parallel: bool,
    ) {
        self.track(world);
        // Every pair's watch distance is at most the one at the fastest it can close (this
        // body's speed and the fastest other body's) with its own braking, alone or with
        // the largest other: the safety's watch distance is convex in the braking.
        let lister = Lister {
            world,
            spheres: &self.spheres,
            tree,
            keep_within,
            fastest: world
                .bodies
                .iter()
                .filter(|(_, b)| !b.is_fixed())
                .map(|(_, b)| b.linvel().length())
                .fold(0.0, f32::max),
            most_braking: world
                .brakings
                .iter()
                .copied()
                .filter(|b| b.is_finite())
                .fold(0.0, f32::max),
        };
        // Each run of bodies lists its pairs (on rayon's pool if asked), and the lists are
        // joined in body order: the serial list, whoever listed what. A list per run rather
        // than per body keeps its storage steady from one rebuild to the next.
        let runs = world.handles.len().div_ceil(BODIES_PER_LIST);
        self.listed.resize_with(runs, Vec::new);
        for_each_chunk(parallel, &mut self.listed, BODIES_PER_LIST, |run, pairs| {
            pairs.clear();
            let first = run * BODIES_PER_LIST;
            let last = (first + BODIES_PER_LIST).min(world.handles.len());
            for guided in first..last {
                lister.list_body(guided, pairs);
            }
        });
        self.pairs.clear();
        for pairs in &self.listed {
            self.pairs.extend_from_slice(pairs);
        }
        self.index_incidence(world.handles.len());
        self.valid = true;
    }
}

impl Lister<'_, '_> {
    fn braking_of(&self, guided: usize) -> f32 {
        self.world.brakings.get(guided).copied().unwrap_or(0.0)
    }

    /// Lists the pairs of one guided body's colliders.
    fn list_body(&self, guided: usize, pairs: &mut Vec<CandidatePair>) {
        let world = self.world;
        let Some(body) = world.bodies.get(world.handles[guided]) else {
            return;
        };
        let velocity = body.linvel();
        let search = self.keep_within.map_or(0.0, |(ranges, skin)| {
            let closing = velocity.length() + self.fastest;
            let braking = self.braking_of(guided);
            ranges
                .watch_distance(closing, braking)
                .max(ranges.watch_distance(closing, braking + self.most_braking))
                + skin
        });
        for &handle in body.colliders() {
            let Some(collider) = world.colliders.get(handle) else {
                continue;
            };
            if collider.is_sensor() || !collider.is_enabled() {
                continue;
            }
            let Some(Some(sphere)) = self.spheres.get(index(handle)) else {
                continue;
            };
            let own = Own {
                guided,
                handle,
                collider,
                sphere,
                velocity,
            };
            let mut consider = |handle2: ColliderHandle, collider2: &Collider| {
                if let Some(pair) = self.candidate(&own, handle2, collider2) {
                    pairs.push(pair);
                }
            };
            match self.tree {
                Some((tree, margin)) => {
                    let aabb = collider.compute_aabb().loosened(search + margin);
                    for leaf in tree.intersect_aabb(&aabb) {
                        if let Some((collider2, handle2)) = world.colliders.get_unknown_gen(leaf) {
                            consider(handle2, collider2);
                        }
                    }
                }
                None => {
                    for (handle2, collider2) in world.colliders.iter() {
                        consider(handle2, collider2);
                    }
                }
            }
        }
    }

    /// The pair of `own` and a candidate collider, if it is one to list. The tests that
    /// read only the packed spheres go first.
    fn candidate(
        &self,
        own: &Own<'_>,
        handle2: ColliderHandle,
        collider2: &Collider,
    ) -> Option<CandidatePair> {
        let world = self.world;
        let Some(Some(sphere2)) = self.spheres.get(index(handle2)) else {
            return None;
        };
        let guided2 = sphere2.guided;
        if guided2.is_some() && index(handle2) < index(own.handle) {
            return None;
        }
        let within = self.keep_within.map(|(ranges, skin)| {
            let braking = self.braking_of(own.guided) + guided2.map_or(0.0, |j| self.braking_of(j));
            let speed = own.velocity.distance(sphere2.velocity);
            ranges.watch_distance(speed, braking) + skin
        });
        let between = own.sphere.centre - sphere2.centre;
        let length = between.length();
        if within.is_some_and(|w| length - own.sphere.radius - sphere2.radius > w) {
            return None;
        }
        let body = world.handles[own.guided];
        if !super::is_obstacle(body, own.collider, collider2)
            || !world.accepts(handle2, collider2)
            || (guided2.is_some() && !world.accepts(own.handle, own.collider))
        {
            return None;
        }
        // Then the gap along the line between the centres, a lower bound of the distance
        // too, from two support points.
        if let Some(within) = within
            && length > 0.0
            && gap_along(between / length, own.collider, collider2) > within
        {
            return None;
        }
        Some(CandidatePair {
            collider1: own.handle,
            collider2: handle2,
            guided1: own.guided,
            guided2,
        })
    }
}
