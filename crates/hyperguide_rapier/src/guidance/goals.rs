//! The goals stage: whether each new goal can be reached at all (SPEC §10). A goal is
//! blocked when the body's colliders, placed at the goal pose, overlap a fixed collider,
//! or come within the safety margin `d_s` of another guided body's colliders at that
//! body's goal pose. It runs only on a step after some goal was given: at once for
//! [`Guidance::register`] and [`Guidance::set_goal`], at most once per
//! [`Escape::check_interval`](crate::Escape::check_interval) for goals moved on with
//! [`Guidance::move_goal`]. Docking bodies are left out: their goal is a contact.
//!
//! Goals given every step (a game writing each goal each frame) make this a per-step
//! cost, so its trees are kept from one check to the next: the fixed colliders' while they
//! stay as they were, the goals' refitted to where the goals are now (SPEC §10 *Checking
//! goals every step*).

use rapier3d::dynamics::{RigidBody, RigidBodySet};
use rapier3d::geometry::ColliderHandle;
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};

use super::{Guidance, StepWorld};
use crate::report::GoalBlock;

/// When a body's goal is next checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum GoalCheck {
    /// Checked since it was last given.
    Done,
    /// Moved on: checked at the next round.
    Moved,
    /// Given afresh: checked at the next step.
    Given,
}

/// What the goal checks keep from one to the next: their trees, and their buffers, so that
/// checks at every step do not allocate.
#[derive(Default)]
pub(super) struct GoalChecks {
    /// Some goal was given, or moved on, since the last check.
    pub given: bool,
    pub moved: bool,
    /// The earliest time at which moved goals are checked again, s.
    next: f64,
    /// The fixed colliders' handles and boxes the fixed tree was built from, and this
    /// check's.
    fixed: Vec<(ColliderHandle, Aabb)>,
    fixed_now: Vec<(ColliderHandle, Aabb)>,
    fixed_tree: Bvh,
    /// This check's colliders at their goals; leaf `k` of the goal tree is `placed[k]`,
    /// its box loosened by the margin.
    placed: Vec<Placed>,
    goal_tree: Bvh,
    workspace: BvhWorkspace,
    /// Each body's block, by body.
    blocks: Vec<Option<GoalBlock>>,
    /// The pairs of goal leaves whose boxes overlap, both ways round, in leaf order.
    overlaps: Vec<(u32, u32)>,
}

/// One collider of a guided body, placed at its body's goal pose.
struct Placed {
    body: usize,
    collider: ColliderHandle,
    pose: Pose,
    aabb: Aabb,
}

impl Guidance {
    /// Finds the blocked goals, if a goal was given since the last check.
    pub(super) fn check_goals(&mut self, world: &StepWorld<'_>, bodies: &RigidBodySet) {
        let checks = &mut self.goal_checks;
        let due = checks.given || (checks.moved && self.elapsed >= checks.next);
        if !due {
            return;
        }
        (checks.given, checks.moved) = (false, false);
        checks.next = self.elapsed + f64::from(self.config.escape.check_interval);
        let margin = self.config.safety.margin;
        let mut checks = std::mem::take(&mut self.goal_checks);
        self.place_at_goals(world, bodies, &mut checks.placed);
        self.fixed_colliders(world, bodies, &mut checks.fixed_now);
        checks.refresh_trees(margin);
        let GoalChecks {
            fixed,
            fixed_tree,
            placed,
            goal_tree,
            workspace,
            blocks,
            overlaps,
            ..
        } = &mut checks;
        // Every pair of placed colliders whose loosened boxes overlap, found in one walk of
        // the tree against itself. In leaf order, not the walk's: a refitted tree walks in
        // an order that depends on its history, and the first goal found is the one
        // reported.
        overlaps.clear();
        goal_tree.traverse_bvtt_single_tree::<false>(workspace, &mut |a, b| {
            overlaps.extend([(a, b), (b, a)]);
        });
        overlaps.sort_unstable();
        let mut rest = &overlaps[..];
        blocks.clear();
        // A fixed collider blocks a goal until the goal changes.
        blocks.extend(self.bodies.iter().map(|guided| {
            let kept = guided.goal_check == GoalCheck::Done
                && matches!(guided.goal_block, Some(GoalBlock::Obstacle(_)));
            if kept { guided.goal_block } else { None }
        }));
        for (k, p) in placed.iter().enumerate() {
            // This collider's pairs come first in what is left.
            let count = rest.iter().take_while(|&&(a, _)| a as usize == k).count();
            let near;
            (near, rest) = rest.split_at(count);
            let guided = &self.bodies[p.body];
            let shape = world.colliders[p.collider].shape();
            if guided.goal_check != GoalCheck::Done && blocks[p.body].is_none() {
                blocks[p.body] = fixed_tree
                    .leaves(|node| node.aabb().intersects(&p.aabb))
                    .map(|k| fixed[k as usize].0)
                    // A pair of shapes parry cannot test does not block: the pair
                    // stage counts it as unsupported once the body is near.
                    .find(|&h| {
                        let c = &world.colliders[h];
                        let pos12 = p.pose.inv_mul(c.position());
                        world
                            .dispatcher
                            .intersection_test(&pos12, shape, c.shape())
                            .unwrap_or(false)
                    })
                    .map(GoalBlock::Obstacle);
            }
            if blocks[p.body].is_some() {
                continue;
            }
            for &(_, other) in near {
                let q = &placed[other as usize];
                if q.body == p.body {
                    continue;
                }
                let pos12 = p.pose.inv_mul(&q.pose);
                let other = world.colliders[q.collider].shape();
                let distance = world
                    .dispatcher
                    .distance(&pos12, shape, other)
                    .unwrap_or(f32::INFINITY);
                if distance < margin {
                    blocks[p.body] = Some(GoalBlock::Goal(self.bodies[q.body].handle));
                    break;
                }
            }
        }
        for (guided, &block) in self.bodies.iter_mut().zip(blocks.iter()) {
            if block.is_some() && block != guided.goal_block {
                log::warn!(
                    "hyperguide: the goal of body {:?} cannot be reached: {block:?}",
                    guided.handle
                );
            }
            guided.goal_block = block;
            guided.goal_check = GoalCheck::Done;
        }
        self.goal_checks = checks;
    }

    /// Every solid collider of every guided body that is not docking, placed at its body's
    /// goal pose, into `placed`.
    fn place_at_goals(
        &self,
        world: &StepWorld<'_>,
        bodies: &RigidBodySet,
        placed: &mut Vec<Placed>,
    ) {
        placed.clear();
        for (i, guided) in self.bodies.iter().enumerate() {
            let Some(body) = bodies.get(guided.handle) else {
                continue;
            };
            if guided.docking.is_some() {
                continue;
            }
            let frame = goal_frame(body, guided.goal.position, guided.goal.rotation);
            for &handle in body.colliders() {
                let Some(collider) = world.colliders.get(handle) else {
                    continue;
                };
                if collider.is_sensor() || !collider.is_enabled() {
                    continue;
                }
                let pose = frame * collider.position_wrt_parent().copied().unwrap_or_default();
                let aabb = collider.shape().compute_aabb(&pose);
                placed.push(Placed {
                    body: i,
                    collider: handle,
                    pose,
                    aabb,
                });
            }
        }
    }

    /// The solid colliders on no body or on a fixed one that the obstacle filter accepts,
    /// with their boxes, into `fixed`.
    fn fixed_colliders(
        &self,
        world: &StepWorld<'_>,
        bodies: &RigidBodySet,
        fixed: &mut Vec<(ColliderHandle, Aabb)>,
    ) {
        fixed.clear();
        let solid = world
            .colliders
            .iter()
            .filter(|(_, c)| !c.is_sensor() && c.is_enabled())
            .filter(|(_, c)| {
                c.parent()
                    .is_none_or(|b| bodies.get(b).is_some_and(RigidBody::is_fixed))
            })
            .filter(|&(h, c)| self.filter.as_deref().is_none_or(|accept| accept(h, c)));
        fixed.extend(solid.map(|(h, c)| (h, c.compute_aabb())));
    }
}

impl GoalChecks {
    /// Brings both trees to this check's colliders. The fixed tree is built again only when
    /// the fixed colliders or their boxes changed, so it is the tree a fresh build gives.
    /// The goal tree is built afresh when the number of placed colliders changed, and
    /// otherwise refitted to the new boxes and optimised a little, as rapier keeps its
    /// broad phase. The optimisation rebuilds subtrees into new nodes at the end of the
    /// tree's storage, and only `refit` (not `refit_without_opt`) packs them again: the
    /// pair keeps the storage from growing with every check.
    fn refresh_trees(&mut self, margin: f32) {
        if self.fixed != self.fixed_now {
            std::mem::swap(&mut self.fixed, &mut self.fixed_now);
            self.fixed_tree = Bvh::from_iter(
                BvhBuildStrategy::default(),
                self.fixed
                    .iter()
                    .enumerate()
                    .map(|(k, &(_, aabb))| (k, aabb)),
            );
        }
        let boxes = self
            .placed
            .iter()
            .enumerate()
            .map(|(k, p)| (k, p.aabb.loosened(margin)));
        if self.goal_tree.leaf_count() as usize == self.placed.len() {
            for (k, aabb) in boxes {
                self.goal_tree
                    .insert_or_update_partially(aabb, k as u32, 0.0);
            }
            self.goal_tree.refit(&mut self.workspace);
            self.goal_tree.optimize_incremental(&mut self.workspace);
        } else {
            self.goal_tree = Bvh::from_iter(BvhBuildStrategy::default(), boxes);
        }
    }
}

/// The body's frame when its centre of mass stands at `position` with `rotation`.
fn goal_frame(body: &RigidBody, position: glam::Vec3, rotation: glam::Quat) -> Pose {
    let com = body.mass_properties().local_mprops.local_com;
    Pose::from_parts(position - rotation * com, rotation)
}
