//! The escape stage: routes for the bodies whose way a static collider blocks, and
//! sidesteps for the ones other bodies hold (SPEC §10; the method is in `crate::escape`).

use glam::Vec3;
use hyperguide_field::Barrier;
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{Collider, ColliderHandle};
use rapier3d::pipeline::{QueryFilter, QueryPipeline};

use super::snapshot::{Snapshot, bounding_radius};
use super::{Guidance, GuidedBody, StepWorld};
use crate::docking::DockingPhase;
use crate::escape::{Escape, EscapeStep, SidestepStep, Sight, first_touch};

/// What every body's escape shares in one step.
struct EscapeWorld<'w, 'a> {
    world: &'w StepWorld<'a>,
    bodies: &'w RigidBodySet,
    escape: Escape,
    /// The guidance's barrier: each body escapes by its own influence distance.
    barrier: Barrier,
    time: f64,
    accept: &'w dyn Fn(ColliderHandle, &Collider) -> bool,
}

impl Guidance {
    /// The escape stage: each guided body checks its line of sight among the static
    /// colliders when due, and plans, follows or ends its route; a stalled one with no
    /// route sidesteps, unless a body near it already does. Nothing runs without static
    /// colliders or a body that is stuck or sidestepping.
    pub(super) fn update_escapes(&mut self, world: &StepWorld<'_>, bodies: &RigidBodySet) {
        let escape = self.config.escape;
        let stuck_or_stepping = |g: &GuidedBody| g.progress.stalled || g.escape.sidestepping();
        let has_static = self.neighbours.has_static_colliders();
        // Static colliders the filter leaves out block no line of sight: no cast is made.
        let sees_static = self.neighbours.has_accepted_static_colliders();
        if !escape.enabled
            || !(has_static || (escape.sidestep && self.bodies.iter().any(stuck_or_stepping)))
        {
            return;
        }
        let filter = self.filter.as_deref();
        let accept = |handle: ColliderHandle, collider: &Collider| {
            filter.is_none_or(|accept| accept(handle, collider))
        };
        let statics = world.broad_phase.as_query_pipeline(
            world.dispatcher,
            bodies,
            world.colliders,
            QueryFilter::only_fixed()
                .exclude_sensors()
                .predicate(&accept),
        );
        let shared = EscapeWorld {
            world,
            bodies,
            escape,
            barrier: self.config.barrier,
            time: self.elapsed,
            accept: &accept,
        };
        // The bodies sidestepping, as bounding spheres: the ones near them wait.
        let sidestepping = &mut self.scratch.sidestepping;
        sidestepping.clear();
        for (guided, reading) in self.bodies.iter().zip(&self.scratch.readings) {
            if let (true, Ok(snapshot)) = (guided.escape.sidestepping(), reading) {
                let centre = snapshot.state.position;
                sidestepping.push((
                    centre,
                    bounding_radius(&bodies[guided.handle], world.colliders, centre),
                ));
            }
        }
        for (i, guided) in self.bodies.iter_mut().enumerate() {
            let Ok(snapshot) = &self.scratch.readings[i] else {
                continue;
            };
            let docking = guided.docking.as_ref().map(|d| d.report.phase);
            if docking.is_some_and(|phase| phase != DockingPhase::Approach) {
                continue;
            }
            // A blocked goal cannot be reached by any route; a body that tried long
            // enough without getting nearer stops trying.
            if guided.goal_block.is_some() {
                guided.escape.abandon();
                continue;
            }
            let distance = snapshot.state.position.distance(guided.goal.position);
            if !guided.escape.note_distance(distance, escape.max_attempts) {
                continue;
            }
            if has_static && guided.escape.due(shared.time) {
                if sees_static {
                    shared.follow_route(&statics, guided, snapshot, i);
                } else {
                    guided.escape.goal_in_sight();
                }
            }
            if escape.sidestep && (guided.progress.stalled || guided.escape.sidestepping()) {
                shared.sidestep(guided, snapshot, i, sidestepping);
            }
        }
    }
}

impl EscapeWorld<'_, '_> {
    fn radius(&self, handle: RigidBodyHandle, position: Vec3) -> f32 {
        bounding_radius(&self.bodies[handle], self.world.colliders, position)
    }

    /// A body's influence distance `d0`, m.
    fn d0(&self, guided: &GuidedBody) -> f32 {
        guided.settings.influence_under(&self.barrier)
    }

    /// How far a route keeps a body's bounding sphere from static colliders, m.
    fn margin(&self, guided: &GuidedBody) -> f32 {
        self.d0(guided) + self.escape.clearance
    }

    /// Checks body `i`'s line of sight to its goal among the static colliders, and plans,
    /// follows or ends its route.
    fn follow_route(
        &self,
        statics: &QueryPipeline<'_>,
        guided: &mut GuidedBody,
        snapshot: &Snapshot,
        i: usize,
    ) {
        let position = snapshot.state.position;
        let sight = Sight {
            query: statics,
            radius: self.radius(guided.handle, position),
            margin: self.margin(guided),
            body: &self.bodies[guided.handle],
            colliders: self.world.colliders,
            goal_rotation: guided.goal.rotation,
        };
        let step = EscapeStep {
            time: self.time,
            check_interval: self.escape.check_interval,
            lookahead: self.escape.lookahead_for(&guided.settings.gains),
            stalled: guided.progress.stalled,
            seed: i as u64,
        };
        guided
            .escape
            .update(&sight, &step, position, guided.goal.position);
    }

    /// Starts or ends body `i`'s sidestep; `sidestepping` holds the bounding spheres of the
    /// bodies sidestepping, which the ones near them wait for.
    fn sidestep(
        &self,
        guided: &mut GuidedBody,
        snapshot: &Snapshot,
        i: usize,
        sidestepping: &mut Vec<(Vec3, f32)>,
    ) {
        let (world, bodies) = (self.world, self.bodies);
        let position = snapshot.state.position;
        let radius = self.radius(guided.handle, position);
        let gains = &guided.settings.gains;
        let d0 = self.d0(guided);
        let length = radius + d0;
        let step = SidestepStep {
            time: self.time,
            position,
            goal: guided.goal.position,
            held: guided.held,
            length,
            clear_by: d0,
            duration: 2.0
                * (length / gains.coast_speed() + gains.coast_speed() / gains.max_accel()),
            stalled: guided.progress.stalled,
            seed: i as u64,
        };
        let margin = self.margin(guided);
        let clear = sidestepping
            .iter()
            .all(|&(centre, r)| centre.distance(position) > r + radius + margin);
        let was_sidestepping = guided.escape.sidestepping();
        // The fraction of a motion the body's colliders can make before touching any
        // collider not their own.
        let handle = guided.handle;
        let others = world.broad_phase.as_query_pipeline(
            world.dispatcher,
            bodies,
            world.colliders,
            QueryFilter::new()
                .exclude_sensors()
                .exclude_rigid_body(handle)
                .predicate(&self.accept),
        );
        let free = |motion: Vec3| {
            let colliders = bodies[handle]
                .colliders()
                .iter()
                .filter_map(|&c| world.colliders.get(c));
            first_touch(&others, colliders, Vec3::ZERO, motion, Vec3::ZERO, position).unwrap_or(1.0)
        };
        if guided.escape.update_sidestep(&step, clear, free) {
            // Its progress is judged afresh, from where the sidestep starts or ends.
            guided.progress.restart();
            if !was_sidestepping {
                sidestepping.push((position, radius));
            }
        }
    }
}
