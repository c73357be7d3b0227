//! The guidance object: guided bodies, and one call per physics step that turns the field
//! into rapier forces and torques.
//!
//! [`Guidance::step`] runs these stages in order, each a method in its own file:
//!
//! | stage | file | what |
//! |---|---|---|
//! | snapshot | `snapshot.rs` | read every guided body (in parallel if asked); drop the ones that can no longer be guided; each one's braking |
//! | goals | `goals.rs` | whether the goals given since the last check can be reached |
//! | docking | `docking.rs` | each docking body's goal from its station |
//! | candidates | `candidates.rs` | bring the neighbour list up to date |
//! | escape | `escape.rs` | routes around static colliders that block the way, and sidesteps |
//! | pairs | `pairs.rs` | each pair's partner (`partners.rs`, `movers.rs`), every candidate pair measured into its slot, the docking faces allowed to touch |
//! | bodies | `bodies/` | each body's command from its snapshot and its pairs: the law, the deflection, the limits, the safety filter (an unguided partner's pass predicted in `passing.rs`) |
//! | totals | `totals.rs` | judge each body's progress (`progress.rs`, in parallel if asked), then apply the commands and add up `W` and the report, in a fixed order |
//!
//! `settings.rs` holds the configuration and its checks. The per-slot kernels of the pair
//! and body stages are shared by the serial and the parallel path (see `parallel.rs`), so
//! both give the same bits.

mod bodies;
mod candidates;
mod docking;
mod escape;
mod goals;
mod movers;
mod pairs;
mod partners;
mod passing;
mod progress;
mod settings;
mod snapshot;
mod totals;

use glam::Vec3;
use hyperguide_field::{Deflection, Goal, Safety, Wrench};
use rapier3d::data::Coarena;
use rapier3d::dynamics::{IntegrationParameters, RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{BroadPhaseBvh, Collider, ColliderHandle, ColliderSet, NarrowPhase};
use rapier3d::parry::query::QueryDispatcher;
use rapier3d::pipeline::PhysicsWorld;

use crate::error::{GuidanceError, ParameterScope};
use crate::escape::{Escape, EscapeState};
use crate::neighbours::{CandidateSearch, Neighbours, ObstacleFilter};
use crate::report::{GoalBlock, Refusal, StallEvent, StepReport, record_stall};
use bodies::{BodySlot, BodyWorld};
use goals::{GoalCheck, GoalChecks};
use movers::Movers;
use pairs::PairSlot;
use partners::Partner;
use progress::Progress;
use settings::{
    guidance_wide, validate_goal, validate_parallel, validate_search, validate_settings,
};
use snapshot::{ReadFrom, Reading, has_usable_mass, replace_applied};

pub use settings::{BodySettings, GuidanceConfig, Tolerances};

pub use snapshot::centre_of_mass_goal;

/// What every stage of one step reads of the world.
struct StepWorld<'a> {
    dt: f32,
    /// The solver's substep, s (for when f32 can no longer resolve a body's motion).
    substep_dt: f32,
    gravity: Vec3,
    colliders: &'a ColliderSet,
    broad_phase: &'a BroadPhaseBvh,
    /// rapier's contact graph: which unguided bodies are held by their contacts.
    narrow_phase: &'a NarrowPhase,
    dispatcher: &'a dyn QueryDispatcher,
}

/// Per-step scratch, reused so that steady-state steps do not allocate.
#[derive(Default)]
struct StepScratch {
    readings: Vec<Reading>,
    /// What each reading was read from, beside it.
    read_from: Vec<ReadFrom>,
    /// Each body's braking this step, m/s² (see [`BodySettings::braking`]).
    brakings: Vec<f32>,
    /// Each body as its partners see it (`None` if it could not be read).
    partners: Vec<Option<Partner>>,
    body_steps: Vec<BodySlot>,
    /// What every body shared last step, which the kept inputs of `body_steps` hold for.
    body_world: Option<BodyWorld>,
    /// The bounding spheres of the bodies sidestepping, for the escape stage.
    sidestepping: Vec<(Vec3, f32)>,
    /// The pairs' figures, a run at a time, for the totals stage.
    pair_runs: Vec<totals::PairRun>,
}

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
    /// Why its goal cannot be reached, if it cannot.
    goal_block: Option<GoalBlock>,
    /// When its goal is next checked.
    goal_check: GoalCheck,
}

impl GuidedBody {
    /// A body just registered: nothing applied yet, its progress and escape at the start,
    /// its goal to be checked.
    fn new(
        handle: RigidBodyHandle,
        goal: Goal,
        settings: BodySettings,
        under_actuated: bool,
    ) -> Self {
        Self {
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
            goal_block: None,
            goal_check: GoalCheck::Given,
        }
    }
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
/// (SPEC §5). Steady-state steps do not allocate. With the `parallel` feature and
/// [`GuidanceConfig::parallel`], the reading of the bodies, list rebuilds, pairs, bodies and
/// each body's part of the totals run on rayon's pool, with the serial results.
/// `BENCHMARKS.md` has the measurements.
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
    /// The kinematic bodies near guided ones, from one step to the next.
    movers: Movers,
    /// Each candidate pair's measurement, and what the next step starts from.
    pair_slots: Vec<PairSlot>,
    scratch: StepScratch,
    report: StepReport,
    stall_history: Vec<StallEvent>,
    /// Simulated time of the next step's state, s.
    elapsed: f64,
    /// The last step's `dt`, s.
    last_dt: Option<f32>,
    /// When goals are next checked, and the trees kept between checks.
    goal_checks: GoalChecks,
    /// Some body may be docking: set by [`Guidance::dock`], cleared by the docking stage
    /// when it finds none. While it is clear, the docking stage and the docking pairs'
    /// exemption do not walk the bodies.
    maybe_docking: bool,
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
            movers: Movers::default(),
            pair_slots: Vec::new(),
            scratch: StepScratch::default(),
            report: StepReport::default(),
            stall_history: Vec::new(),
            elapsed: 0.0,
            last_dt: None,
            goal_checks: GoalChecks::default(),
            maybe_docking: false,
        })
    }

    /// Ignores every obstacle collider for which `filter` returns `false`, in addition to
    /// sensors and to colliders that rapier's collision groups keep apart. A pair of two
    /// guided bodies pushes both, so it is ignored when the filter rejects either collider.
    ///
    /// It is asked when the pairs are listed, and by the escape's checks of the line of
    /// sight; a filter whose answers change is given again with [`Guidance::set_filter`].
    #[must_use]
    pub fn with_filter(
        mut self,
        filter: impl Fn(ColliderHandle, &Collider) -> bool + Send + Sync + 'static,
    ) -> Self {
        self.filter = Some(Box::new(filter));
        self
    }

    /// Replaces the obstacle filter (see [`Guidance::with_filter`]), or removes it with
    /// `None`, from the next step on.
    pub fn set_filter(&mut self, filter: Option<Box<ObstacleFilter>>) {
        self.filter = filter;
        self.neighbours.invalidate();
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

    /// Changes the arrival, rest and stall criteria, from the next step on.
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] naming the bad field.
    pub fn set_tolerances(&mut self, tolerances: Tolerances) -> Result<(), GuidanceError> {
        tolerances.validate().map_err(guidance_wide("tolerances"))?;
        self.config.tolerances = tolerances;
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
            if guided.settings.influence != settings.influence {
                // The list holds the pairs within the old reach only.
                self.neighbours.invalidate();
            }
            guided.goal = goal;
            guided.settings = settings;
            guided.progress = Progress::START;
            guided.escape.reset();
            guided.under_actuated = under_actuated;
            guided.docking = None;
            guided.goal_check = GoalCheck::Given;
        } else {
            self.neighbours.invalidate();
            self.index.insert(handle.0, self.bodies.len());
            self.handles.push(handle);
            self.bodies
                .push(GuidedBody::new(handle, goal, settings, under_actuated));
        }
        self.goal_checks.given = true;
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
        self.bodies[i].goal_check = GoalCheck::Given;
        self.goal_checks.given = true;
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
        if self.bodies[i].goal_check == GoalCheck::Done {
            self.bodies[i].goal_check = GoalCheck::Moved;
        }
        self.goal_checks.moved = true;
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
        // A body no longer guided is no longer stalled, and its goal blocks no other.
        record_stall(&mut self.stall_history, handle, false, self.elapsed);
        self.goal_checks.given = true;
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
    /// became non-finite, or stopped being dynamic are listed in `dropped`. A `dt` that is
    /// not finite and positive steps nothing: the report is the last step's, with
    /// [`StepReport::refused`] saying why.
    pub fn step(
        &mut self,
        params: &IntegrationParameters,
        gravity: Vec3,
        bodies: &mut RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        narrow_phase: &NarrowPhase,
    ) -> &StepReport {
        if !(params.dt.is_finite() && params.dt > 0.0) {
            self.report.refused = Some(Refusal::Timestep { dt: params.dt });
            return &self.report;
        }
        let world = StepWorld {
            dt: params.dt,
            substep_dt: params.dt / params.num_solver_iterations.max(1) as f32,
            gravity,
            colliders,
            broad_phase,
            narrow_phase,
            dispatcher: narrow_phase.query_dispatcher(),
        };
        self.report.start(self.elapsed);
        self.snapshot(bodies, gravity);
        self.check_goals(&world, bodies);
        self.update_docking(bodies, world.dt);
        self.list_candidates(&world, bodies);
        self.update_escapes(&world, bodies);
        self.measure_pairs(&world, bodies);
        self.evaluate_bodies(&world, bodies);
        self.total(bodies, colliders, world.dt);
        self.elapsed += f64::from(world.dt);
        self.last_dt = Some(world.dt);
        &self.report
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
