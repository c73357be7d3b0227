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
use rapier3d::geometry::{Collider, ColliderHandle};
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

/// What the goal checks keep from one to the next.
#[derive(Default)]
pub(super) struct GoalChecks {
    /// Some goal was given, or moved on, since the last check.
    pub given: bool,
    pub moved: bool,
    /// The earliest time at which moved goals are checked again, s.
    next: f64,
    /// The fixed colliders' handles and boxes the fixed tree was built from.
    fixed: Vec<(ColliderHandle, Aabb)>,
    fixed_tree: Bvh,
    /// One leaf per placed collider, loosened by the margin.
    goal_tree: Bvh,
    workspace: BvhWorkspace,
    /// The goal leaves near one placed collider, in leaf order.
    near: Vec<u32>,
}

/// One collider of a guided body, placed at its body's goal pose.
struct Placed<'a> {
    body: usize,
    pose: Pose,
    collider: &'a Collider,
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
        let placed = self.placed_at_goals(world, bodies);
        let fixed = self.fixed_colliders(world, bodies);
        let checks = &mut self.goal_checks;
        checks.refresh_trees(&fixed, &placed, margin);
        let mut blocks: Vec<Option<GoalBlock>> = vec![None; self.bodies.len()];
        for (i, guided) in self.bodies.iter().enumerate() {
            // A fixed collider blocks a goal until the goal changes.
            if guided.goal_check == GoalCheck::Done
                && matches!(guided.goal_block, Some(GoalBlock::Obstacle(_)))
            {
                blocks[i] = guided.goal_block;
            }
        }
        for p in &placed {
            let guided = &self.bodies[p.body];
            if guided.goal_check != GoalCheck::Done && blocks[p.body].is_none() {
                blocks[p.body] = checks
                    .fixed_tree
                    .leaves(|node| node.aabb().intersects(&p.aabb))
                    .map(|k| fixed[k as usize])
                    // A pair of shapes parry cannot test does not block: the pair
                    // stage counts it as unsupported once the body is near.
                    .find(|&(h, _)| {
                        let c = &world.colliders[h];
                        let pos12 = p.pose.inv_mul(c.position());
                        world
                            .dispatcher
                            .intersection_test(&pos12, p.collider.shape(), c.shape())
                            .unwrap_or(false)
                    })
                    .map(|(handle, _)| GoalBlock::Obstacle(handle));
            }
            if blocks[p.body].is_some() {
                continue;
            }
            // In leaf order, not the tree's: a refitted tree walks its leaves in an order
            // that depends on its history, and the first goal found is the one reported.
            let loosened = p.aabb.loosened(margin);
            checks.near.clear();
            checks.near.extend(
                checks
                    .goal_tree
                    .leaves(|node| node.aabb().intersects(&loosened)),
            );
            checks.near.sort_unstable();
            for &k in &checks.near {
                let q = &placed[k as usize];
                if q.body == p.body {
                    continue;
                }
                let pos12 = p.pose.inv_mul(&q.pose);
                let distance = world
                    .dispatcher
                    .distance(&pos12, p.collider.shape(), q.collider.shape())
                    .unwrap_or(f32::INFINITY);
                if distance < margin {
                    blocks[p.body] = Some(GoalBlock::Goal(self.bodies[q.body].handle));
                    break;
                }
            }
        }
        for (guided, block) in self.bodies.iter_mut().zip(blocks) {
            if block.is_some() && block != guided.goal_block {
                log::warn!(
                    "hyperguide: the goal of body {:?} cannot be reached: {block:?}",
                    guided.handle
                );
            }
            guided.goal_block = block;
            guided.goal_check = GoalCheck::Done;
        }
    }

    /// Every solid collider of every guided body that is not docking, placed at its body's
    /// goal pose.
    fn placed_at_goals<'c>(
        &self,
        world: &StepWorld<'c>,
        bodies: &'c RigidBodySet,
    ) -> Vec<Placed<'c>> {
        let mut placed = Vec::new();
        for (i, guided) in self.bodies.iter().enumerate() {
            let Some(body) = bodies.get(guided.handle) else {
                continue;
            };
            if guided.docking.is_some() {
                continue;
            }
            let frame = goal_frame(body, guided.goal.position, guided.goal.rotation);
            let solid = body
                .colliders()
                .iter()
                .filter_map(|&c| world.colliders.get(c))
                .filter(|c| !c.is_sensor() && c.is_enabled());
            for collider in solid {
                let pose = frame * collider.position_wrt_parent().copied().unwrap_or_default();
                let aabb = collider.shape().compute_aabb(&pose);
                placed.push(Placed {
                    body: i,
                    pose,
                    collider,
                    aabb,
                });
            }
        }
        placed
    }

    /// The solid colliders on no body or on a fixed one that the obstacle filter accepts,
    /// with their boxes.
    fn fixed_colliders(
        &self,
        world: &StepWorld<'_>,
        bodies: &RigidBodySet,
    ) -> Vec<(ColliderHandle, Aabb)> {
        world
            .colliders
            .iter()
            .filter(|(_, c)| !c.is_sensor() && c.is_enabled())
            .filter(|(_, c)| {
                c.parent()
                    .is_none_or(|b| bodies.get(b).is_some_and(RigidBody::is_fixed))
            })
            .filter(|&(h, c)| self.filter.as_deref().is_none_or(|accept| accept(h, c)))
            .map(|(h, c)| (h, c.compute_aabb()))
            .collect()
    }
}

impl GoalChecks {
    /// Brings both trees to this check's colliders. The fixed tree is built again only when
    /// the fixed colliders or their boxes changed, so it is the tree a fresh build gives.
    /// The goal tree is built afresh when the number of placed colliders changed, and
    /// otherwise refitted to the new boxes and optimised a little, as rapier keeps its
    /// broad phase: leaf `k` is always `placed[k]`.
    fn refresh_trees(
        &mut self,
        fixed: &[(ColliderHandle, Aabb)],
        placed: &[Placed<'_>],
        margin: f32,
    ) {
        if self.fixed != fixed {
            self.fixed_tree = Bvh::from_iter(
                BvhBuildStrategy::default(),
                fixed.iter().enumerate().map(|(k, &(_, aabb))| (k, aabb)),
            );
            self.fixed.clear();
            self.fixed.extend_from_slice(fixed);
        }
        let boxes = placed
            .iter()
            .enumerate()
            .map(|(k, p)| (k, p.aabb.loosened(margin)));
        if self.goal_tree.leaf_count() as usize == placed.len() {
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
