//! A route around the static obstacles: an any-angle search over a visibility graph of
//! the obstacles' inflated bounding boxes (SPEC §10).
//!
//! The nodes are the corners of each static collider's local bounding box, grown by a
//! little more than the body's inflated radius, and points along its longer edges; the
//! edges are straight moves the body's inflated ball can make ([`Sight::clear`]). The
//! search is Lazy Theta*: a node's line of sight to its parent is checked only when the
//! node is expanded, which keeps the number of parry queries near the number of nodes
//! expanded. When the boxes give no route (the region is crowded, or a node is buried),
//! seeded random free points are added and the search runs again, over a larger region.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::Vec3;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};

use super::sight::Sight;

/// How much farther than the inflated radius the nodes sit from a box.
const NODE_OFFSET: f32 = 1.2;
/// At most this many nodes along one edge of a box.
const MAX_EDGE_NODES: usize = 4;
/// Random free points added per attempt when the boxes give no route.
const SAMPLES: usize = 48;
/// Attempts, each over a region twice as large as the last.
const ATTEMPTS: usize = 3;

/// A route from `start` to `goal` around the static colliders, as a polyline that starts
/// at `start` and ends at `goal`, or `None` if none was found.
pub(crate) fn plan(sight: &Sight<'_>, start: Vec3, goal: Vec3, seed: u64) -> Option<Vec<Vec3>> {
    let inflated = sight.inflated();
    let mut spread = (0.5 * start.distance(goal)).max(4.0 * inflated);
    let mut nodes = vec![start, goal];
    let mut random = SplitMix(seed);
    for attempt in 0..ATTEMPTS {
        let region = Aabb::from_points([start, goal]).loosened(spread);
        if attempt == 0 {
            add_box_nodes(sight, region, &mut nodes);
        } else {
            add_samples(sight, region, &mut random, &mut nodes);
        }
        if let Some(route) = search(sight, &nodes) {
            return Some(route);
        }
        spread *= 2.0;
    }
    None
}

/// The corners of every static collider's grown local box in `region`, and points along
/// its edges, that are free.
fn add_box_nodes(sight: &Sight<'_>, region: Aabb, nodes: &mut Vec<Vec3>) {
    let grow = NODE_OFFSET * sight.inflated() + 0.05;
    for (_, collider) in sight.query.intersect_aabb_conservative(region) {
        let local = collider.shape().compute_local_aabb().loosened(grow);
        let pose = collider.position();
        let corners = local.vertices();
        for (i, &a) in corners.iter().enumerate() {
            nodes.push(pose.transform_point(a));
            // The edges from this corner to the corners that differ in one coordinate.
            for &b in &corners[i + 1..] {
                let differs = (a - b).abs().cmpgt(Vec3::splat(1e-6));
                if differs.bitmask().count_ones() != 1 {
                    continue;
                }
                let count = ((a.distance(b) / (2.0 * grow)) as usize).min(MAX_EDGE_NODES);
                for k in 1..=count {
                    let t = k as f32 / (count + 1) as f32;
                    nodes.push(pose.transform_point(a.lerp(b, t)));
                }
            }
        }
    }
    // Start and goal stay, whatever their clearance; a buried box node goes.
    let mut index = 0;
    nodes.retain(|&node| {
        index += 1;
        index <= 2 || sight.free(node)
    });
}

/// Seeded random free points in `region`.
fn add_samples(sight: &Sight<'_>, region: Aabb, random: &mut SplitMix, nodes: &mut Vec<Vec3>) {
    let size = region.maxs - region.mins;
    let mut added = 0;
    for _ in 0..4 * SAMPLES {
        let unit = Vec3::new(random.unit(), random.unit(), random.unit());
        let point = region.mins + unit * size;
        if sight.free(point) {
            nodes.push(point);
            added += 1;
            if added == SAMPLES {
                break;
            }
        }
    }
}

/// Lazy Theta* from node 0 to node 1: the any-angle route, as points.
fn search(sight: &Sight<'_>, nodes: &[Vec3]) -> Option<Vec<Vec3>> {
    let (start, goal) = (0, 1);
    let n = nodes.len();
    let mut cost = vec![f32::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    let heuristic = |i: usize| nodes[i].distance(nodes[goal]);
    cost[start] = 0.0;
    parent[start] = start;
    open.push(Open(heuristic(start), start));
    while let Some(Open(_, i)) = open.pop() {
        if closed[i] || !cost[i].is_finite() {
            continue;
        }
        if i != start && !visible(sight, nodes, parent[i], i, goal) {
            // The parent was optimistic: take the best expanded node that sees `i`.
            let mut candidates: Vec<(f32, usize)> = (0..n)
                .filter(|&j| closed[j])
                .map(|j| (cost[j] + nodes[j].distance(nodes[i]), j))
                .collect();
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            match candidates
                .into_iter()
                .find(|&(_, j)| visible(sight, nodes, j, i, goal))
            {
                Some((c, j)) => {
                    cost[i] = c;
                    parent[i] = j;
                }
                None => {
                    cost[i] = f32::INFINITY;
                    parent[i] = usize::MAX;
                    continue;
                }
            }
        }
        closed[i] = true;
        if i == goal {
            let mut route = vec![nodes[goal]];
            let mut k = goal;
            while k != start {
                k = parent[k];
                route.push(nodes[k]);
            }
            route.reverse();
            return Some(route);
        }
        // Theta*: a node seen from this one's parent hangs from the parent directly.
        let from = parent[i];
        for j in 0..n {
            if closed[j] {
                continue;
            }
            let c = cost[from] + nodes[from].distance(nodes[j]);
            if c < cost[j] {
                cost[j] = c;
                parent[j] = from;
                open.push(Open(c + heuristic(j), j));
            }
            let c = cost[i] + nodes[i].distance(nodes[j]);
            if c < cost[j] {
                cost[j] = c;
                parent[j] = i;
                open.push(Open(c + heuristic(j), j));
            }
        }
    }
    None
}

fn visible(sight: &Sight<'_>, nodes: &[Vec3], from: usize, to: usize, goal: usize) -> bool {
    if to == goal {
        sight.ball_reaches_goal(nodes[from], nodes[to])
    } else {
        sight.clear(nodes[from], nodes[to])
    }
}

/// An open node, lowest estimate first (ties by index, so the search is deterministic).
#[derive(PartialEq)]
struct Open(f32, usize);

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// SplitMix64: a tiny seeded generator, so that a route does not depend on anything but
/// the scene and the seed.
pub(super) struct SplitMix(pub u64);

impl SplitMix {
    pub fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 40) as f32 / (1u64 << 24) as f32
    }
}
