//! The guidance object: guided bodies, and one call per physics step that turns the field
//! into rapier forces and torques.
//!
//! A step runs in four stages, each in its own file:
//!
//! | stage | file | what |
//! |---|---|---|
//! | snapshot | [`rigid_body`] | read every guided body (in parallel if asked); drop the ones that can no longer be guided; each one's braking |
//! | list | [`crate::neighbours`] | update the neighbour list |
//! | escape | [`crate::escape`] | for bodies whose way a static collider blocks, a route and a sub-goal on it |
//! | docking | [`docking`] | each docking body's goal from its station; then, after the pairs, the faces allowed to touch |
//! | pairs | [`pairs`] | measure every candidate pair into its slot |
//! | bodies | [`bodies`] | each body's command from its snapshot and its pairs: the law, the deflection, the limits, the safety filter |
//! | totals | [`pairs`], [`bodies`] | apply the commands and add up `W` and the report, in a fixed order |
//!
//! The per-slot kernels of the pair and body stages are shared by the serial and the
//! parallel path (see `parallel.rs`), so both give the same bits.

mod bodies;
mod docking;
mod movers;
mod pairs;
mod rigid_body;
mod settings;

use glam::Vec3;
use hyperguide_field::{Deflection, Goal, Safety, Wrench};
use rapier3d::data::Coarena;
use rapier3d::dynamics::{IntegrationParameters, RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{BroadPhaseBvh, Collider, ColliderHandle, ColliderSet, NarrowPhase};
use rapier3d::parry::query::{QueryDispatcher, ShapeCastOptions};
use rapier3d::pipeline::{PhysicsWorld, QueryFilter};

use crate::docking::DockingPhase;
use crate::error::{GuidanceError, ParameterScope};
use crate::escape::{Escape, EscapeState, EscapeStep, SidestepStep, Sight};
use crate::neighbours::{CandidatePair, CandidateSearch, GuidedColliders, Neighbours, Reach};
use crate::parallel::fill;
use crate::report::{DroppedBody, StallEvent, StepReport};
use bodies::{BodyStep, BodyWorld, Other, apply_and_total, evaluate, obstacle_push, record_stall};
use docking::exempt_docking_pairs;
use movers::Movers;
use pairs::{PairContext, PairMotion, PairSlot, measure_pairs, pair_totals};
use rigid_body::{Reading, bounding_radius, has_usable_mass, read, replace_applied};
use settings::{
    guidance_wide, validate_goal, validate_parallel, validate_search, validate_settings,
};

pub use rigid_body::centre_of_mass_goal;
pub use settings::{BodySettings, GuidanceConfig, ObstacleFilter, Tolerances};

/// One guided body.
struct GuidedBody {
    handle: RigidBodyHandle,
    goal: Goal,
    settings: BodySettings,
    /// What this guidance added to the body's force and torque accumulators last step.
    applied: Wrench,
    /// Its recent errors, for stall detection.
    progress: Progress,
    /// Its route around static colliders, if one blocks its way, or its sidestep.
    escape: EscapeState,
    /// The obstacles' push on it last step (`Σ -φ'(d) n`), which a sidestep steps across.
    held: Vec3,
    /// Its gains ask for more than its actuators give (see
    /// [`BodyReport::under_actuated`](crate::BodyReport::under_actuated)).
    under_actuated: bool,
    /// It could not meet its safety constraints last step.
    strained: bool,
    /// Its docking, if it is docking.
    docking: Option<crate::docking::DockingState>,
}

/// Tracks whether a body is still getting closer to its goal: its error, in tolerances,
/// at the last two checkpoints, a stall time apart.
#[derive(Clone, Copy, Debug)]
struct Progress {
    checkpoint: f32,
    previous: f32,
    /// Time since the last checkpoint, s.
    age: f32,
    stalled: bool,
    /// Away from its goal and getting closer: a body it holds waits for it.
    advancing: bool,
    /// How long it has been stuck, s (see [`Progress::judge`]).
    stuck_for: f32,
}

/// Guides dynamic rapier bodies to goal poses, without collisions.
///
/// Call [`Guidance::step`] (or [`Guidance::step_world`]) once per physics step, *before*
/// `PhysicsPipeline::step`. It measures every pair within the barrier's influence distance
/// `d0` with parry (and beyond it, the pairs closing fast enough for the deflection and
/// the safety filter), computes the corrected Eq. 15 for each body, leads it around static
/// traps ([`Escape`]), turns it around closing bodies ([`Deflection`]), keeps every pair
/// able to stop with the actuators it has ([`Safety`]), and replaces last step's guidance
/// force and torque with the new ones. Forces the user added stay on the body.
///
/// # Cost
///
/// The pairs come from a neighbour list built from rapier's broad-phase BVH and reused
/// until something has moved half its skin ([`CandidateSearch`]); a bounding-sphere test,
/// the lower bound a query found earlier less how far the pair can have moved since, and
/// the pair's last separating axis skip listed pairs beyond `d0` without the exact query
/// (SPEC §5). Steady-state steps do not allocate. With the `parallel`
/// feature and [`GuidanceConfig::parallel`], list rebuilds, pairs and bodies run on rayon's pool,
/// with the serial results. `BENCHMARKS.md` has the measurements.
///
/// # Interaction with rapier
///
/// - **Forces.** rapier keeps user forces until `reset_forces`. The guidance removes its
///   own previous contribution and adds the new one; if you call `reset_forces` or
///   `reset_torques` on a guided body, call [`Guidance::forget_applied`] for it too.
/// - **Sleeping.** A guided body is woken every step until it has settled (at rest within
///   a tenth of its tolerances, or within its tolerances once f32 can no longer resolve its
///   motion at its coordinates), and whenever an obstacle pushes or turns it; a settled one
///   is allowed to sleep, and is woken when its goal changes.
/// - **Speed caps.** rapier caps linear speed (400 m/s by default) and, unless
///   `allow_fast_rotation` is set, rotation to about 45° per step. The guidance's commands
///   are far below both for sensible gains; if a cap binds, `W` may stop decreasing.
/// - **Gyroscopic forces.** The torque includes `ω × Iω` when the body integrates
///   gyroscopic forces (rapier's default), so it follows `ω̇` exactly.
pub struct Guidance {
    config: GuidanceConfig,
    filter: Option<Box<ObstacleFilter>>,
    bodies: Vec<GuidedBody>,
    /// Body handle → position in `bodies` (rapier's own dense map, not a hash), and the
    /// handles in that order.
    index: Coarena<usize>,
    handles: Vec<RigidBodyHandle>,
    neighbours: Neighbours,
    // Per-step scratch, reused so that steady-state steps do not allocate.
    readings: Vec<Reading>,
    /// Each body's braking this step, m/s² (see [`BodySettings::braking`]), and the body
    /// as the bodies near it see it (`None` if it could not be read).
    brakings: Vec<f32>,
    peers: Vec<Option<Other>>,
    /// The kinematic bodies near guided ones, from one step to the next.
    movers: Movers,
    pair_slots: Vec<PairSlot>,
    body_steps: Vec<BodyStep>,
    report: StepReport,
    stall_history: Vec<StallEvent>,
    /// The bounding spheres of the bodies sidestepping, for the escape stage.
    sidestepping: Vec<(Vec3, f32)>,
    /// Simulated time of the next step's state, s.
    elapsed: f64,
}

impl Guidance {
    /// A guidance with the given settings and no bodies.
    ///
    /// # Errors
    /// As [`GuidanceConfig::validate`].
    pub fn new(config: GuidanceConfig) -> Result<Self, GuidanceError> {
        config.validate()?;
        Ok(Self {
            config,
            filter: None,
            bodies: Vec::new(),
            index: Coarena::new(),
            handles: Vec::new(),
            neighbours: Neighbours::default(),
            readings: Vec::new(),
            brakings: Vec::new(),
            peers: Vec::new(),
            movers: Movers::default(),
            pair_slots: Vec::new(),
            body_steps: Vec::new(),
            report: StepReport::default(),
            stall_history: Vec::new(),
            sidestepping: Vec::new(),
            elapsed: 0.0,
        })
    }

    /// Ignores every obstacle collider for which `filter` returns `false`, in addition to
    /// sensors and to colliders that rapier's collision groups keep apart. A pair of two
    /// guided bodies pushes both, so it is ignored when the filter rejects either collider.
    #[must_use]
    pub fn with_filter(
        mut self,
        filter: impl Fn(ColliderHandle, &Collider) -> bool + Send + Sync + 'static,
    ) -> Self {
        self.filter = Some(Box::new(filter));
        self
    }

    /// The guidance-wide settings.
    #[must_use]
    pub fn config(&self) -> &GuidanceConfig {
        &self.config
    }

    /// Changes how the pairs within `d0` are found, from the next step on.
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] for a negative or non-finite skin.
    pub fn set_candidate_search(&mut self, search: CandidateSearch) -> Result<(), GuidanceError> {
        validate_search(search)?;
        self.config.candidate_search = search;
        self.neighbours.invalidate();
        Ok(())
    }

    /// Changes the gyroscopic deflection, from the next step on ([`Deflection::OFF`] for
    /// the paper's law).
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] naming the bad field.
    pub fn set_deflection(&mut self, deflection: Deflection) -> Result<(), GuidanceError> {
        deflection.validate().map_err(guidance_wide("deflection"))?;
        self.config.deflection = deflection;
        self.neighbours.invalidate();
        Ok(())
    }

    /// Changes the escape from traps, from the next step on ([`Escape::OFF`] for the
    /// paper's law). Routes and sidesteps under way are dropped.
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] naming the bad field.
    pub fn set_escape(&mut self, escape: Escape) -> Result<(), GuidanceError> {
        escape.validate().map_err(guidance_wide("escape"))?;
        self.config.escape = escape;
        for guided in &mut self.bodies {
            guided.escape.reset();
        }
        Ok(())
    }

    /// Changes the safety filter, from the next step on ([`Safety::OFF`] for the barrier
    /// alone).
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] naming the bad field.
    pub fn set_safety(&mut self, safety: Safety) -> Result<(), GuidanceError> {
        safety.validate().map_err(guidance_wide("safety"))?;
        self.config.safety = safety;
        self.neighbours.invalidate();
        Ok(())
    }

    /// Turns the parallel evaluation on or off, from the next step on.
    ///
    /// # Errors
    /// [`GuidanceError::ParallelUnavailable`] when turning it on without the `parallel`
    /// feature.
    pub fn set_parallel(&mut self, parallel: bool) -> Result<(), GuidanceError> {
        validate_parallel(parallel)?;
        self.config.parallel = parallel;
        Ok(())
    }

    /// Guides `handle` to `goal` with the default settings. Registering a guided body
    /// again replaces its goal and settings.
    ///
    /// # Errors
    /// As [`Guidance::register_with`].
    pub fn register(
        &mut self,
        bodies: &RigidBodySet,
        handle: RigidBodyHandle,
        goal: Goal,
    ) -> Result<(), GuidanceError> {
        self.register_with(bodies, handle, goal, self.config.default_settings)
    }

    /// Guides `handle` to `goal` with its own settings.
    ///
    /// # Errors
    /// [`GuidanceError::UnknownBody`], [`GuidanceError::NotDynamic`] (fixed and kinematic
    /// bodies cannot be pushed), [`GuidanceError::NoMass`], or
    /// [`GuidanceError::Parameter`] for a non-finite goal or invalid gains or limits.
    pub fn register_with(
        &mut self,
        bodies: &RigidBodySet,
        handle: RigidBodyHandle,
        goal: Goal,
        settings: BodySettings,
    ) -> Result<(), GuidanceError> {
        let body = bodies
            .get(handle)
            .ok_or(GuidanceError::UnknownBody(handle))?;
        if !body.is_dynamic() {
            return Err(GuidanceError::NotDynamic {
                handle,
                body_type: body.body_type(),
            });
        }
        if !has_usable_mass(body) {
            return Err(GuidanceError::NoMass {
                handle,
                mass: body.mass(),
            });
        }
        let goal = validate_goal(handle, &goal)?;
        validate_settings(ParameterScope::Body(handle), &settings)?;
        let under_actuated = settings.gains.max_accel() > settings.braking(body.mass(), 0.0);
        if under_actuated {
            log::warn!(
                "hyperguide: body {handle:?} is under-actuated: its gains ask for up to {} m/s², \
                 its actuators give {} m/s² (max_force / mass); the safety filter brakes for it",
                settings.gains.max_accel(),
                settings.braking(body.mass(), 0.0)
            );
        }
        if let Some(&i) = self.index.get(handle.0) {
            let guided = &mut self.bodies[i];
            guided.goal = goal;
            guided.settings = settings;
            guided.progress = Progress::START;
            guided.escape.reset();
            guided.under_actuated = under_actuated;
            guided.docking = None;
        } else {
            self.neighbours.invalidate();
            self.index.insert(handle.0, self.bodies.len());
            self.handles.push(handle);
            self.bodies.push(GuidedBody {
                handle,
                goal,
                settings,
                applied: Wrench::default(),
                progress: Progress::START,
                escape: EscapeState::START,
                held: Vec3::ZERO,
                under_actuated,
                strained: false,
                docking: None,
            });
        }
        Ok(())
    }

    /// Gives a guided body a new goal: its stall progress and escape start over (see
    /// [`Guidance::move_goal`] for a goal that moves on). It takes effect at the next step,
    /// which also wakes the body if it was asleep.
    ///
    /// # Errors
    /// [`GuidanceError::NotGuided`], or [`GuidanceError::Parameter`] for a bad goal.
    pub fn set_goal(&mut self, handle: RigidBodyHandle, goal: Goal) -> Result<(), GuidanceError> {
        let i = self.guided_index(handle)?;
        self.bodies[i].goal = validate_goal(handle, &goal)?;
        self.bodies[i].docking = None;
        self.bodies[i].progress = Progress::START;
        self.bodies[i].escape.reset();
        Ok(())
    }

    /// Moves a guided body's goal on without starting over: unlike
    /// [`Guidance::set_goal`], its stall progress and escape route are kept. For goals that
    /// move continuously, with their feed-forward: followers, formations. Like any goal
    /// given by hand, it ends a docking ([`Guidance::dock`]), which sets the goal itself.
    ///
    /// # Errors
    /// [`GuidanceError::NotGuided`], or [`GuidanceError::Parameter`] for a bad goal.
    pub fn move_goal(&mut self, handle: RigidBodyHandle, goal: Goal) -> Result<(), GuidanceError> {
        let i = self.guided_index(handle)?;
        self.bodies[i].goal = validate_goal(handle, &goal)?;
        self.bodies[i].docking = None;
        Ok(())
    }

    fn guided_index(&self, handle: RigidBodyHandle) -> Result<usize, GuidanceError> {
        self.index
            .get(handle.0)
            .copied()
            .ok_or(GuidanceError::NotGuided(handle))
    }

    /// The goal of a guided body.
    #[must_use]
    pub fn goal(&self, handle: RigidBodyHandle) -> Option<&Goal> {
        self.index.get(handle.0).map(|&i| &self.bodies[i].goal)
    }

    /// The settings of a guided body.
    #[must_use]
    pub fn settings(&self, handle: RigidBodyHandle) -> Option<&BodySettings> {
        self.index.get(handle.0).map(|&i| &self.bodies[i].settings)
    }

    /// Whether `handle` is guided.
    #[must_use]
    pub fn is_guided(&self, handle: RigidBodyHandle) -> bool {
        self.index.get(handle.0).is_some()
    }

    /// The guided bodies, in registration order.
    pub fn handles(&self) -> impl ExactSizeIterator<Item = RigidBodyHandle> + '_ {
        self.handles.iter().copied()
    }

    /// Stops guiding `handle` and takes the guidance's force and torque off the body.
    ///
    /// # Errors
    /// [`GuidanceError::NotGuided`].
    pub fn remove(
        &mut self,
        bodies: &mut RigidBodySet,
        handle: RigidBodyHandle,
    ) -> Result<(), GuidanceError> {
        let i = self
            .index
            .remove(handle.0, usize::MAX)
            .ok_or(GuidanceError::NotGuided(handle))?;
        let guided = self.bodies.remove(i);
        if let Some(body) = bodies.get_mut(handle) {
            replace_applied(body, guided.applied, Wrench::default(), false);
        }
        // A body no longer guided is no longer stalled.
        record_stall(&mut self.stall_history, handle, false, self.elapsed);
        self.reindex();
        Ok(())
    }

    /// Tells the guidance that the body's force accumulators were reset by the user, so
    /// that it does not subtract its previous contribution from them next step.
    pub fn forget_applied(&mut self, handle: RigidBodyHandle) {
        if let Some(&i) = self.index.get(handle.0) {
            self.bodies[i].applied = Wrench::default();
        }
    }

    /// The report of the last step.
    #[must_use]
    pub fn report(&self) -> &StepReport {
        &self.report
    }

    /// Every stretch of time a guided body was stalled, in the order they began; an open
    /// one (`until: None`) is still going on.
    #[must_use]
    pub fn stall_history(&self) -> &[StallEvent] {
        &self.stall_history
    }

    /// The candidate pairs of the last step, as (collider of a guided body, obstacle
    /// collider): every pair that can be within `d0`, and more (see [`CandidateSearch`]).
    pub fn candidate_pairs(
        &self,
    ) -> impl ExactSizeIterator<Item = (ColliderHandle, ColliderHandle)> + '_ {
        self.neighbours
            .pairs
            .iter()
            .map(|pair| (pair.collider1, pair.collider2))
    }

    /// [`Guidance::step`] on a rapier [`PhysicsWorld`].
    pub fn step_world(&mut self, world: &mut PhysicsWorld) -> &StepReport {
        self.step(
            &world.integration_parameters,
            world.gravity,
            &mut world.bodies,
            &world.colliders,
            &world.broad_phase,
            &world.narrow_phase,
        )
    }

    /// Computes and applies this step's guidance forces and torques. Call it once per
    /// physics step, before `PhysicsPipeline::step`, with the same sets.
    ///
    /// # Returns
    /// The step report: `W`, the closest pair, the largest commands, saturation, and per
    /// body its errors, convergence and stall; bodies dropped because they were removed,
    /// became non-finite, or stopped being dynamic are listed in `dropped`.
    pub fn step(
        &mut self,
        params: &IntegrationParameters,
        gravity: Vec3,
        bodies: &mut RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        narrow_phase: &NarrowPhase,
    ) -> &StepReport {
        let dt = params.dt;
        let parallel = self.config.parallel;
        self.report.bodies.clear();
        self.report.dropped.clear();

        // 1. Snapshot: read every body; drop the ones that can no longer be guided.
        let guided = &self.bodies;
        self.readings
            .resize(guided.len(), Err(crate::DropReason::Removed));
        fill(parallel, &mut self.readings, |i| {
            read(bodies.get(guided[i].handle))
        });
        if self.readings.iter().any(Result::is_err) {
            self.drop_unguidable(bodies);
        }
        // What each body's actuators can brake with, for the safety filter.
        self.brakings.clear();
        self.brakings.extend(
            self.bodies
                .iter()
                .zip(&self.readings)
                .map(|(guided, reading)| {
                    reading.as_ref().map_or(0.0, |snap| {
                        let g = (snap.gravity_scale * gravity).length();
                        guided.settings.braking(snap.mass.mass, g)
                    })
                }),
        );
        let safety = self.config.safety;
        self.update_docking(&*bodies, dt);

        // 2. Pairs: the candidate list, then every candidate measured.
        let dispatcher = narrow_phase.query_dispatcher();
        let reach = Reach {
            d0: self.config.barrier.influence(),
            range: self.config.deflection.reach(),
            horizon: self.config.deflection.horizon,
            safety,
            dt,
        };
        let update = self.neighbours.update(
            self.config.candidate_search,
            reach,
            dt,
            GuidedColliders {
                bodies: &*bodies,
                colliders,
                broad_phase,
                dispatcher,
                guided: &self.index,
                handles: &self.handles,
                brakings: &self.brakings,
                filter: self.filter.as_deref(),
            },
            parallel,
        );
        self.report.candidates_rebuilt = update.rebuilt;
        self.report.rebuilt_search_tree = update.rebuilt_search_tree;
        if update.rebuilt {
            self.pair_slots.clear();
        }
        // Escape: routes for the bodies whose way a static collider blocks, sidesteps for
        // the ones other bodies hold.
        let escape = self.config.escape;
        let stuck_or_stepping = |g: &GuidedBody| g.progress.stalled || g.escape.sidestepping();
        if escape.enabled
            && (self.neighbours.has_static_colliders()
                || (escape.sidestep && self.bodies.iter().any(stuck_or_stepping)))
        {
            self.update_escapes(&*bodies, colliders, broad_phase, dispatcher);
        }

        let context = PairContext {
            dispatcher,
            colliders,
            model: self.config.obstacle_model,
            barrier: self.config.barrier,
            deflection: self.config.deflection,
            safety,
            dt,
            reach: reach.max(),
            naive: self.config.candidate_search == CandidateSearch::AllPairs,
            parallel,
        };
        // Each guided body as the bodies near it see it, packed, so that the pair and body
        // stages read one small record per other body rather than its whole snapshot.
        self.peers.clear();
        self.peers.extend(
            self.bodies
                .iter()
                .zip(&self.readings)
                .zip(&self.brakings)
                .map(|((guided, reading), &braking)| {
                    reading.as_ref().ok().map(|snapshot| Other {
                        velocity: snapshot.state.velocity,
                        angular_velocity: snapshot.state.angular_velocity,
                        centre: snapshot.state.position,
                        accel: Vec3::ZERO,
                        braking,
                        strained: guided.strained,
                        advancing: guided.progress.advancing,
                        escaping: guided.escape.sub_goal().is_some(),
                    })
                }),
        );
        self.movers
            .refresh(&self.neighbours.pairs, colliders, &*bodies, dt);
        let (readings, brakings, peers) = (&self.readings, &self.brakings, &self.peers);
        let (world_bodies, movers) = (&*bodies, &self.movers);
        let other_of = |pair: &CandidatePair, second: bool| {
            other_body(
                pair,
                second,
                peers,
                movers,
                colliders,
                world_bodies,
                gravity,
            )
        };
        measure_pairs(context, &self.neighbours, &mut self.pair_slots, |pair| {
            let first = peers[pair.body1]?;
            let other = other_of(pair, false);
            let braking = brakings[pair.body1];
            Some(PairMotion {
                relative_velocity: first.velocity - other.velocity,
                braking: braking.is_finite().then_some(braking + other.braking),
            })
        });
        exempt_docking_pairs(
            &self.bodies,
            &self.neighbours,
            &mut self.pair_slots,
            &*bodies,
            colliders,
        );

        // 3. Bodies: each one's command from its snapshot and its pairs' pushes.
        let tolerances = self.config.tolerances;
        let deflection = self.config.deflection;
        let substep_dt = dt / params.num_solver_iterations.max(1) as f32;
        let guided = &self.bodies;
        let (neighbours, pair_slots) = (&self.neighbours, &self.pair_slots);
        let world = BodyWorld {
            gravity,
            substep_dt,
        };
        self.body_steps.resize(guided.len(), BodyStep::scratch());
        fill(parallel, &mut self.body_steps, |i| {
            // Every reading is a snapshot once the unguidable bodies are dropped.
            let Ok(snapshot) = &readings[i] else {
                return BodyStep::scratch();
            };
            let push = obstacle_push(
                neighbours.pairs_of(i),
                pair_slots,
                snapshot,
                &deflection,
                &safety,
                brakings[i],
                dt,
                |k, second| other_of(&neighbours.pairs[k], second),
            );
            evaluate(&guided[i], snapshot, &push, &world, &tolerances)
        });

        // 4. Totals, in a fixed order: apply the commands, add up W and the report.
        let handles = &self.handles;
        let pair_energy = pair_totals(
            &mut self.report,
            &self.neighbours,
            &self.pair_slots,
            colliders,
            |i| handles[i],
        );
        self.report.time = self.elapsed;
        let body_energy = apply_and_total(
            &mut self.report,
            &mut self.bodies,
            &self.body_steps,
            bodies,
            &tolerances,
            dt,
            &mut self.stall_history,
        );
        let report = &mut self.report;
        self.elapsed += f64::from(dt);
        report.w = body_energy + pair_energy;
        report.converged = !report.bodies.is_empty() && report.bodies.iter().all(|b| b.converged);
        report.stalled = report.bodies.iter().any(|b| b.stalled);
        &self.report
    }

    /// The escape stage: each guided body checks its line of sight among the static
    /// colliders when due, and plans, follows or ends its route; a stalled one with no
    /// route sidesteps, unless a body near it already does (SPEC §10).
    fn update_escapes(
        &mut self,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        dispatcher: &dyn QueryDispatcher,
    ) {
        let filter = self.filter.as_deref();
        let accept = |handle: ColliderHandle, collider: &Collider| {
            filter.is_none_or(|accept| accept(handle, collider))
        };
        let query = broad_phase.as_query_pipeline(
            dispatcher,
            bodies,
            colliders,
            QueryFilter::only_fixed()
                .exclude_sensors()
                .predicate(&accept),
        );
        let has_static = self.neighbours.has_static_colliders();
        let escape = self.config.escape;
        let d0 = self.config.barrier.influence();
        let margin = d0 + escape.clearance;
        // The bodies sidestepping, as bounding spheres: the ones near them wait.
        let sidestepping = &mut self.sidestepping;
        sidestepping.clear();
        for (guided, reading) in self.bodies.iter().zip(&self.readings) {
            if let (true, Ok(snapshot)) = (guided.escape.sidestepping(), reading) {
                let centre = snapshot.state.position;
                sidestepping.push((
                    centre,
                    bounding_radius(&bodies[guided.handle], colliders, centre),
                ));
            }
        }
        for (i, guided) in self.bodies.iter_mut().enumerate() {
            let Ok(snapshot) = &self.readings[i] else {
                continue;
            };
            let docking = guided.docking.as_ref().map(|d| d.report.phase);
            if docking.is_some_and(|phase| phase != DockingPhase::Approach) {
                continue;
            }
            let position = snapshot.state.position;
            let radius = || bounding_radius(&bodies[guided.handle], colliders, position);
            if has_static && guided.escape.due(self.elapsed) {
                let sight = Sight {
                    query: &query,
                    radius: radius(),
                    margin,
                };
                let step = EscapeStep {
                    time: self.elapsed,
                    check_interval: escape.check_interval,
                    lookahead: escape.lookahead_for(&guided.settings.gains),
                    stalled: guided.progress.stalled,
                    seed: i as u64,
                };
                guided
                    .escape
                    .update(&sight, &step, position, guided.goal.position);
            }
            if !escape.sidestep || !(guided.progress.stalled || guided.escape.sidestepping()) {
                continue;
            }
            let radius = radius();
            let gains = &guided.settings.gains;
            let length = radius + d0;
            let step = SidestepStep {
                time: self.elapsed,
                position,
                goal: guided.goal.position,
                held: guided.held,
                length,
                reach: d0,
                duration: 2.0
                    * (length / gains.coast_speed() + gains.coast_speed() / gains.max_accel()),
                stalled: guided.progress.stalled,
                seed: i as u64,
            };
            let clear = sidestepping
                .iter()
                .all(|&(centre, r)| centre.distance(position) > r + radius + margin);
            let was_sidestepping = guided.escape.sidestepping();
            // The fraction of a motion the body's colliders can make before touching any
            // collider not their own.
            let handle = guided.handle;
            let others = broad_phase.as_query_pipeline(
                dispatcher,
                bodies,
                colliders,
                QueryFilter::new()
                    .exclude_sensors()
                    .exclude_rigid_body(handle)
                    .predicate(&accept),
            );
            let free = |motion: Vec3| {
                let options = ShapeCastOptions {
                    max_time_of_impact: 1.0,
                    target_distance: 0.0,
                    stop_at_penetration: false,
                    compute_impact_geometry_on_penetration: false,
                };
                bodies[handle]
                    .colliders()
                    .iter()
                    .filter_map(|&c| colliders.get(c))
                    .filter_map(|c| others.cast_shape(c.position(), motion, c.shape(), options))
                    .map(|(_, hit)| hit.time_of_impact)
                    .fold(1.0, f32::min)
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

    /// Drops the bodies whose reading this step says they can no longer be guided (removed,
    /// non-finite, or no longer dynamic), with their readings, and lists them in the report.
    fn drop_unguidable(&mut self, bodies: &mut RigidBodySet) {
        let dropped = &mut self.report.dropped;
        let (history, time) = (&mut self.stall_history, self.elapsed);
        let mut readings = self.readings.iter();
        self.bodies.retain(|guided| {
            let Some(&Err(reason)) = readings.next() else {
                return true;
            };
            if let Some(body) = bodies.get_mut(guided.handle) {
                replace_applied(body, guided.applied, Wrench::default(), false);
            }
            record_stall(history, guided.handle, false, time);
            dropped.push(DroppedBody {
                handle: guided.handle,
                reason,
            });
            false
        });
        self.readings.retain(Result::is_ok);
        self.reindex();
    }

    fn reindex(&mut self) {
        self.neighbours.invalidate();
        self.index = Coarena::new();
        self.handles.clear();
        for (i, guided) in self.bodies.iter().enumerate() {
            self.index.insert(guided.handle.0, i);
            self.handles.push(guided.handle);
        }
    }
}

/// The other body of a pair, seen from one of its ends (`second`: from the pair's second
/// collider, whose other body is the first): a guided body's snapshot, an unguided
/// body as [`Movers::other`] sees it, or a static obstacle at rest. Only a guided body
/// brakes.
fn other_body(
    pair: &CandidatePair,
    second: bool,
    peers: &[Option<Other>],
    movers: &Movers,
    colliders: &ColliderSet,
    bodies: &RigidBodySet,
    gravity: Vec3,
) -> Other {
    let guided = if second { Some(pair.body1) } else { pair.body2 };
    if let Some(peer) = guided.and_then(|j| peers[j]) {
        return peer;
    }
    colliders
        .get(pair.collider2)
        .and_then(Collider::parent)
        .and_then(|h| bodies.get(h).map(|b| movers.other(h, b, gravity)))
        .unwrap_or(Other::STILL)
}
