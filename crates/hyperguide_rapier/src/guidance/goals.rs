//! The goals stage: whether each new goal can be reached at all (SPEC §10). A goal is
//! blocked when the body's colliders, placed at the goal pose, overlap a fixed collider,
//! or come within the safety margin `d_s` of another guided body's colliders at that
//! body's goal pose. It runs only on a step after some goal was given: at once for
//! [`Guidance::register`] and [`Guidance::set_goal`], at most once per
//! [`Escape::check_interval`](crate::Escape::check_interval) for goals moved on with
//! [`Guidance::move_goal`]. Docking bodies are left out: their goal is a contact.

use rapier3d::dynamics::{RigidBody, RigidBodySet};
use rapier3d::geometry::{Collider, ColliderHandle};
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};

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
        let due = self.goals_given || (self.goals_moved && self.elapsed >= self.next_goal_check);
        if !due {
            return;
        }
        (self.goals_given, self.goals_moved) = (false, false);
        self.next_goal_check = self.elapsed + f64::from(self.config.escape.check_interval);
        let margin = self.config.safety.margin;
        let placed = self.placed_at_goals(world, bodies);
        let fixed = self.fixed_colliders(world, bodies);
        let fixed_tree = Bvh::from_iter(
            BvhBuildStrategy::default(),
            fixed
                .iter()
                .enumerate()
                .map(|(k, (_, c))| (k, c.compute_aabb())),
        );
        let goal_tree = Bvh::from_iter(
            BvhBuildStrategy::default(),
            placed
                .iter()
                .enumerate()
                .map(|(k, p)| (k, p.aabb.loosened(margin))),
        );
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
                blocks[p.body] = fixed_tree
                    .leaves(|node| node.aabb().intersects(&p.aabb))
                    .map(|k| fixed[k as usize])
                    // A pair of shapes parry cannot test does not block: the pair
                    // stage counts it as unsupported once the body is near.
                    .find(|(_, c)| {
                        let pos12 = p.pose.inv_mul(c.position());
                        world
                            .dispatcher
                            .intersection_test(&pos12, p.collider.shape(), c.shape())
                            .unwrap_or(false)
                    })
                    .map(|(handle, _)| GoalBlock::Obstacle(handle));
            }
            for k in goal_tree.leaves(|node| node.aabb().intersects(&p.aabb.loosened(margin))) {
                let q = &placed[k as usize];
                if q.body == p.body || blocks[p.body].is_some() {
                    continue;
                }
                let pos12 = p.pose.inv_mul(&q.pose);
                let distance = world
                    .dispatcher
                    .distance(&pos12, p.collider.shape(), q.collider.shape())
                    .unwrap_or(f32::INFINITY);
                if distance < margin {
                    blocks[p.body] = Some(GoalBlock::Goal(self.bodies[q.body].handle));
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

    /// The solid colliders on no body or on a fixed one that the obstacle filter accepts.
    fn fixed_colliders<'c>(
        &self,
        world: &StepWorld<'c>,
        bodies: &RigidBodySet,
    ) -> Vec<(ColliderHandle, &'c Collider)> {
        world
            .colliders
            .iter()
            .filter(|(_, c)| !c.is_sensor() && c.is_enabled())
            .filter(|(_, c)| {
                c.parent()
                    .is_none_or(|b| bodies.get(b).is_some_and(RigidBody::is_fixed))
            })
            .filter(|&(h, c)| self.filter.as_deref().is_none_or(|accept| accept(h, c)))
            .collect()
    }
}

/// The body's frame when its centre of mass stands at `position` with `rotation`.
fn goal_frame(body: &RigidBody, position: glam::Vec3, rotation: glam::Quat) -> Pose {
    let com = body.mass_properties().local_mprops.local_com;
    Pose::from_parts(position - rotation * com, rotation)
}
