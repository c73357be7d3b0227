//! The candidates stage: the neighbour list brought up to date (the search itself is in
//! `crate::neighbours`).

use rapier3d::dynamics::RigidBodySet;

use super::{Guidance, StepWorld};
use crate::neighbours::{GuidedColliders, Ranges};

impl Guidance {
    /// How far apart a pair may be and still matter this step: the widest influence
    /// distance of any body lists every pair that one of its bodies feels.
    pub(super) fn ranges(&self, dt: f32) -> Ranges {
        let barrier = &self.config.barrier;
        Ranges {
            d0: self
                .bodies
                .iter()
                .map(|guided| guided.settings.influence_under(barrier))
                .fold(barrier.influence(), f32::max),
            deflection: self.config.deflection.watch_distance(),
            horizon: self.config.deflection.horizon,
            safety: self.config.safety,
            dt,
        }
    }

    /// The candidates stage: reuses the list while it still holds every pair that
    /// matters, and lists the pairs afresh otherwise, when their slots start over.
    pub(super) fn list_candidates(&mut self, world: &StepWorld<'_>, bodies: &RigidBodySet) {
        let update = self.neighbours.update(
            self.config.candidate_search,
            self.ranges(world.dt),
            world.dt,
            GuidedColliders {
                bodies,
                colliders: world.colliders,
                broad_phase: world.broad_phase,
                dispatcher: world.dispatcher,
                guided: &self.index,
                handles: &self.handles,
                brakings: &self.scratch.brakings,
                filter: self.filter.as_deref(),
            },
            self.config.parallel,
        );
        self.report.candidates_rebuilt = update.rebuilt;
        self.report.rebuilt_search_tree = update.rebuilt_search_tree;
        if update.rebuilt {
            self.pair_slots.clear();
        }
    }
}
