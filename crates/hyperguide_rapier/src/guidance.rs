//! The guidance object: guided bodies, and one call per physics step that turns the field
//! into rapier forces and torques.

use glam::{Mat3, Vec3};
use hyperguide_field::{
    ActuatorLimits, Barrier, BodyState, Gains, Goal, MassProperties, ObstacleWrench,
    ParameterError, Wrench, error_angle, error_quaternion,
};
use rapier3d::data::Coarena;
use rapier3d::dynamics::{IntegrationParameters, RigidBody, RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{BroadPhaseBvh, Collider, ColliderHandle, ColliderSet, NarrowPhase};
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::parry::query::QueryDispatcher;
use rapier3d::parry::utils::SdpMatrix3;
use rapier3d::pipeline::{PhysicsWorld, QueryFilter};

use crate::error::GuidanceError;
use crate::neighbours::{CandidatePair, CandidateSearch, Neighbours};
use crate::parallel::{fill, update};
use crate::report::{BodyReport, ColliderPair, DropReason, DroppedBody, StepReport};
use crate::separation::{ObstacleModel, Separation};

/// A body may fall asleep once its errors are below this fraction of its tolerances.
const SETTLED_FRACTION: f32 = 0.1;

/// When a body counts as arrived, at rest, or stalled.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerances {
    /// Position error below which a body is at its goal, m.
    pub position: f32,
    /// Attitude error below which a body is at its goal, degrees.
    pub attitude_deg: f32,
    /// Speed relative to the goal below which a body is at rest, m/s.
    pub speed: f32,
    /// Angular speed below which a body is at rest, rad/s.
    pub angular_speed: f32,
    /// How long a body away from its goal may go without progress before it is reported
    /// stalled, s. Progress is a drop of its position or attitude error by the smaller of
    /// its tolerance and a tenth of the error.
    pub stall_time: f32,
    /// Only a body slower than this can be stalled, m/s: a body detouring around an
    /// obstacle makes no progress for a while but keeps moving.
    pub stall_speed: f32,
}

impl Default for Tolerances {
    /// 1 cm and 0.5° (the truss criterion), at rest below 1 mm/s and 1 mrad/s, stalled
    /// after 5 s without progress below 1 cm/s.
    fn default() -> Self {
        Self {
            position: 0.01,
            attitude_deg: 0.5,
            speed: 1e-3,
            angular_speed: 1e-3,
            stall_time: 5.0,
            stall_speed: 0.01,
        }
    }
}

/// Per-body settings. [`Guidance::register`] uses the guidance's defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodySettings {
    /// The field's gains for this body.
    pub gains: Gains,
    /// Its actuator limits.
    pub limits: ActuatorLimits,
    /// Cancel gravity with `-m g · gravity_scale`, so the body does not fall (counted
    /// against `max_force`). Off by default.
    pub gravity_compensation: bool,
}

/// Guidance-wide settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuidanceConfig {
    /// The pair barrier; its influence distance `d0` decides which colliders are obstacles.
    pub barrier: Barrier,
    /// How separations are measured.
    pub obstacle_model: ObstacleModel,
    /// Arrival, rest and stall criteria.
    pub tolerances: Tolerances,
    /// The settings [`Guidance::register`] gives a body.
    pub default_settings: BodySettings,
    /// How the pairs within `d0` are found.
    pub candidate_search: CandidateSearch,
    /// Measure pairs and evaluate bodies on rayon's thread pool. Needs the `parallel`
    /// feature; the results are the serial ones, bit for bit.
    pub parallel: bool,
}

/// A user filter on obstacle colliders: return `false` to ignore a collider.
pub type ObstacleFilter = dyn Fn(ColliderHandle, &Collider) -> bool + Send + Sync;

struct GuidedBody {
    handle: RigidBodyHandle,
    goal: Goal,
    settings: BodySettings,
    /// What this guidance added to the body's force and torque accumulators last step.
    applied: Wrench,
    /// The errors at the last progress, and the time since, for stall detection.
    progress: Progress,
}

/// Tracks whether a body is still getting closer to its goal.
#[derive(Clone, Copy, Debug)]
struct Progress {
    position_error: f32,
    attitude_error_deg: f32,
    time_since: f32,
}

impl Progress {
    const START: Self = Self {
        position_error: f32::INFINITY,
        attitude_error_deg: f32::INFINITY,
        time_since: 0.0,
    };

    /// Records this step's errors; returns how long the body has gone without progress.
    fn update(
        &mut self,
        position_error: f32,
        attitude_error_deg: f32,
        tolerances: &Tolerances,
        dt: f32,
    ) -> f32 {
        let step = |best: f32, tolerance: f32| tolerance.min(0.1 * best);
        let closer = position_error
            < self.position_error - step(self.position_error, tolerances.position)
            || attitude_error_deg
                < self.attitude_error_deg - step(self.attitude_error_deg, tolerances.attitude_deg);
        if closer {
            *self = Self {
                position_error,
                attitude_error_deg,
                time_since: 0.0,
            };
        } else {
            self.time_since += dt;
        }
        self.time_since
    }
}

/// The state of one guided body this step, read from rapier.
#[derive(Clone, Copy)]
struct Snapshot {
    state: BodyState,
    mass: MassProperties,
    gyroscopic: bool,
    gravity_scale: f32,
}

impl Snapshot {
    /// A placeholder for scratch space, and the mark of a body that cannot be guided
    /// (its mass is NaN).
    const EMPTY: Self = Self {
        state: BodyState {
            position: Vec3::ZERO,
            velocity: Vec3::ZERO,
            rotation: glam::Quat::IDENTITY,
            angular_velocity: Vec3::ZERO,
        },
        mass: MassProperties {
            mass: f32::NAN,
            world_inertia: Mat3::IDENTITY,
            world_inverse_inertia: Mat3::IDENTITY,
        },
        gyroscopic: false,
        gravity_scale: 1.0,
    };
}

/// One measured candidate pair.
#[derive(Clone, Copy, Debug)]
enum PairOutcome {
    /// Farther apart than `d0`.
    Apart,
    Within(Separation),
    /// parry cannot measure this pair of shapes.
    Unsupported,
}

/// A candidate pair's measurement this step, and what the next step starts from.
#[derive(Clone, Copy, Debug)]
struct PairSlot {
    outcome: PairOutcome,
    /// For a pair within `d0`: the barrier's push on the first collider, and `φ(d)`.
    force: Vec3,
    energy: f32,
    /// The last separating direction found (see [`ObstacleModel::separation_from`]).
    axis: Vec3,
}

impl PairSlot {
    const NEW: Self = Self {
        outcome: PairOutcome::Apart,
        force: Vec3::ZERO,
        energy: 0.0,
        axis: Vec3::ZERO,
    };
}

/// One body's command this step, before it is applied.
#[derive(Clone, Copy, Debug)]
struct BodyStep {
    applied: Wrench,
    /// The report, but for `stalled`, which needs the body's progress.
    report: BodyReport,
    /// Within a tenth of its tolerances and at rest: it may sleep.
    settled: bool,
    /// Some obstacle pushes on it.
    pressed: bool,
}

impl BodyStep {
    /// A placeholder for scratch space, overwritten before use.
    fn empty() -> Self {
        Self {
            applied: Wrench::default(),
            report: BodyReport {
                handle: RigidBodyHandle::invalid(),
                position_error: 0.0,
                attitude_error_deg: 0.0,
                speed: 0.0,
                angular_speed: 0.0,
                commanded_accel: Vec3::ZERO,
                commanded_angular_accel: Vec3::ZERO,
                energy: 0.0,
                saturated: false,
                converged: false,
                stalled: false,
            },
            settled: false,
            pressed: false,
        }
    }
}

/// Guides dynamic rapier bodies to goal poses, without collisions.
///
/// Call [`Guidance::step`] (or [`Guidance::step_world`]) once per physics step, *before*
/// `PhysicsPipeline::step`. It measures every pair within the barrier's influence distance
/// `d0` with parry, computes the corrected Eq. 15 for each body, and replaces last step's
/// guidance force and torque with the new ones. Forces the user added stay on the body.
///
/// # Cost
///
/// The pairs come from a neighbour list built from rapier's broad-phase BVH and reused
/// until something has moved half its skin ([`CandidateSearch`]); a bounding-sphere test
/// and the pair's last separating axis skip listed pairs beyond `d0` without the exact
/// query. Steady-state steps do not allocate. With the `parallel`
/// feature and [`GuidanceConfig::parallel`], pairs and bodies are evaluated on rayon's pool,
/// with the serial results. `BENCHMARKS.md` has the measurements.
///
/// # Interaction with rapier
///
/// - **Forces.** rapier keeps user forces until `reset_forces`. The guidance removes its
///   own previous contribution and adds the new one; if you call `reset_forces` or
///   `reset_torques` on a guided body, call [`Guidance::forget_applied`] for it too.
/// - **Sleeping.** A guided body is woken every step until it has settled within a tenth
///   of its tolerances, and whenever an obstacle presses on it; a settled one is allowed to
///   sleep, and is woken when its goal changes.
/// - **Speed caps.** rapier caps linear speed (400 m/s by default) and, unless
///   `allow_fast_rotation` is set, rotation to about 45° per step. The guidance's commands
///   are far below both for sensible gains; if a cap binds, `W` may stop decreasing.
/// - **Gyroscopic forces.** The torque includes `ω × Iω` when the body integrates
///   gyroscopic forces (rapier's default), so it follows `ω̇` exactly.
pub struct Guidance {
    config: GuidanceConfig,
    filter: Option<Box<ObstacleFilter>>,
    bodies: Vec<GuidedBody>,
    /// Body handle → position in `bodies` (rapier's own dense map, not a hash).
    index: Coarena<usize>,
    neighbours: Neighbours,
    // Per-step scratch, reused so that steady-state steps do not allocate.
    snapshots: Vec<Snapshot>,
    pair_slots: Vec<PairSlot>,
    body_steps: Vec<BodyStep>,
    fresh_tree: Bvh,
    report: StepReport,
    /// Simulated time of the next step's state, s.
    elapsed: f64,
}

impl Guidance {
    /// A guidance with the given settings and no bodies.
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] when the barrier, the default gains or the default
    /// limits are invalid.
    pub fn new(config: GuidanceConfig) -> Result<Self, GuidanceError> {
        let global = RigidBodyHandle::invalid();
        config
            .barrier
            .validate()
            .map_err(|source| GuidanceError::Parameter {
                handle: global,
                context: "barrier",
                source,
            })?;
        validate_settings(global, &config.default_settings)?;
        validate_search(config.candidate_search)?;
        if config.parallel && !cfg!(feature = "parallel") {
            return Err(GuidanceError::ParallelUnavailable);
        }
        Ok(Self {
            config,
            filter: None,
            bodies: Vec::new(),
            index: Coarena::new(),
            neighbours: Neighbours::default(),
            snapshots: Vec::new(),
            pair_slots: Vec::new(),
            body_steps: Vec::new(),
            fresh_tree: Bvh::new(),
            report: StepReport::default(),
            elapsed: 0.0,
        })
    }

    /// Ignores every obstacle collider for which `filter` returns `false`, in addition to
    /// sensors and to colliders that rapier's collision groups keep apart.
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

    /// Turns the parallel evaluation on or off, from the next step on.
    ///
    /// # Errors
    /// [`GuidanceError::ParallelUnavailable`] when turning it on without the `parallel`
    /// feature.
    pub fn set_parallel(&mut self, parallel: bool) -> Result<(), GuidanceError> {
        if parallel && !cfg!(feature = "parallel") {
            return Err(GuidanceError::ParallelUnavailable);
        }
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
        validate_settings(handle, &settings)?;
        if let Some(&i) = self.index.get(handle.0) {
            let guided = &mut self.bodies[i];
            guided.goal = goal;
            guided.settings = settings;
            guided.progress = Progress::START;
        } else {
            self.neighbours.invalidate();
            self.index.insert(handle.0, self.bodies.len());
            self.bodies.push(GuidedBody {
                handle,
                goal,
                settings,
                applied: Wrench::default(),
                progress: Progress::START,
            });
        }
        Ok(())
    }

    /// Changes the goal of a guided body. It takes effect at the next step, which also
    /// wakes the body if it was asleep.
    ///
    /// # Errors
    /// [`GuidanceError::NotGuided`], or [`GuidanceError::Parameter`] for a bad goal.
    pub fn set_goal(&mut self, handle: RigidBodyHandle, goal: Goal) -> Result<(), GuidanceError> {
        let goal = validate_goal(handle, &goal)?;
        let i = *self
            .index
            .get(handle.0)
            .ok_or(GuidanceError::NotGuided(handle))?;
        self.bodies[i].goal = goal;
        self.bodies[i].progress = Progress::START;
        Ok(())
    }

    /// The goal of a guided body.
    #[must_use]
    pub fn goal(&self, handle: RigidBodyHandle) -> Option<&Goal> {
        self.index.get(handle.0).map(|&i| &self.bodies[i].goal)
    }

    /// Whether `handle` is guided.
    #[must_use]
    pub fn is_guided(&self, handle: RigidBodyHandle) -> bool {
        self.index.get(handle.0).is_some()
    }

    /// The guided bodies, in registration order.
    pub fn handles(&self) -> impl ExactSizeIterator<Item = RigidBodyHandle> + '_ {
        self.bodies.iter().map(|b| b.handle)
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
        self.report.bodies.clear();
        self.report.dropped.clear();
        // Read every body (in parallel if asked); in the rare step where one can no longer
        // be guided, drop it and read again.
        if !self.read_snapshots(bodies) {
            self.drop_unguidable(bodies);
            self.read_snapshots(bodies);
        }
        let pair_energy = self.measure_obstacles(dt, bodies, colliders, broad_phase, narrow_phase);
        let body_energy = self.command(dt, gravity, bodies);
        let report = &mut self.report;
        report.time = self.elapsed;
        self.elapsed += f64::from(dt);
        report.w = body_energy + pair_energy;
        report.converged = !report.bodies.is_empty() && report.bodies.iter().all(|b| b.converged);
        report.stalled = report.bodies.iter().any(|b| b.stalled);
        &self.report
    }

    /// Reads each guided body's state into `snapshots`; returns whether every body can
    /// still be guided.
    fn read_snapshots(&mut self, bodies: &RigidBodySet) -> bool {
        let guided = &self.bodies;
        self.snapshots.resize(guided.len(), Snapshot::EMPTY);
        fill(self.config.parallel, &mut self.snapshots, |i| {
            bodies
                .get(guided[i].handle)
                .filter(|body| unguidable(body).is_none())
                .map_or(Snapshot::EMPTY, snapshot)
        });
        // A snapshot is EMPTY only for a body that cannot be guided: a real one has a
        // position and mass of its own, and EMPTY's mass is marked with NaN.
        self.snapshots.iter().all(|s| !s.mass.mass.is_nan())
    }

    /// Drops bodies that were removed, became non-finite or stopped being dynamic.
    fn drop_unguidable(&mut self, bodies: &mut RigidBodySet) {
        let before = self.bodies.len();
        let dropped = &mut self.report.dropped;
        self.bodies.retain(|guided| {
            let Some(body) = bodies.get(guided.handle) else {
                dropped.push(DroppedBody {
                    handle: guided.handle,
                    reason: DropReason::Removed,
                });
                return false;
            };
            let Some(reason) = unguidable(body) else {
                return true;
            };
            replace_applied(
                &mut bodies[guided.handle],
                guided.applied,
                Wrench::default(),
                false,
            );
            dropped.push(DroppedBody {
                handle: guided.handle,
                reason,
            });
            false
        });
        if self.bodies.len() != before {
            self.reindex();
        }
    }

    fn reindex(&mut self) {
        self.neighbours.invalidate();
        self.index = Coarena::new();
        for (i, guided) in self.bodies.iter().enumerate() {
            self.index.insert(guided.handle.0, i);
        }
    }

    /// Measures every pair within `d0` of a guided collider, fills the report's pair
    /// figures, and returns `Σ φ(d)` over the pairs.
    fn measure_obstacles(
        &mut self,
        dt: f32,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        narrow_phase: &NarrowPhase,
    ) -> f64 {
        let barrier = self.config.barrier;
        let d0 = barrier.influence();
        let dispatcher = narrow_phase.query_dispatcher();
        let search = self.config.candidate_search;
        let current = match search {
            CandidateSearch::NeighbourList { skin } => self.neighbours.refresh(colliders, skin),
            CandidateSearch::AllPairs => false,
        };
        self.report.candidates_rebuilt = !current;
        self.report.rebuilt_search_tree = false;
        if !current {
            self.rebuild_candidates(dt, bodies, colliders, broad_phase, dispatcher);
            self.pair_slots.clear();
        }

        // Measure every candidate (in parallel if asked), then add them up in order. The
        // naive baseline gets none of the shortcuts: every pair goes to the exact query,
        // from scratch.
        let (neighbours, model) = (&self.neighbours, self.config.obstacle_model);
        let naive = search == CandidateSearch::AllPairs;
        self.pair_slots
            .resize(neighbours.pairs.len(), PairSlot::NEW);
        update(self.config.parallel, &mut self.pair_slots, |k, slot| {
            let pair = &neighbours.pairs[k];
            if naive {
                let mut fresh = Vec3::ZERO;
                slot.outcome = measure(dispatcher, model, colliders, pair, d0, &mut fresh, false);
            } else if neighbours.clearly_apart(pair, d0) {
                slot.outcome = PairOutcome::Apart;
            } else {
                // A pair within d0 last step very likely still is: skip the axis test.
                let test_axis = !matches!(slot.outcome, PairOutcome::Within(_));
                slot.outcome = measure(
                    dispatcher,
                    model,
                    colliders,
                    pair,
                    d0,
                    &mut slot.axis,
                    test_axis,
                );
            }
            if let PairOutcome::Within(separation) = slot.outcome {
                slot.force = barrier.pair_force(separation.distance, separation.normal);
                slot.energy = barrier.value(separation.distance);
            }
        });

        let report = &mut self.report;
        report.candidate_pairs = neighbours.pairs.len();
        report.min_separation = f32::INFINITY;
        report.min_separation_pair = None;
        report.pairs_evaluated = 0;
        report.overlapping_pairs = 0;
        report.unsupported_pairs = 0;
        let mut pair_energy = 0.0f64;
        for (pair, slot) in neighbours.pairs.iter().zip(&self.pair_slots) {
            let separation = match slot.outcome {
                PairOutcome::Apart => continue,
                PairOutcome::Unsupported => {
                    report.unsupported_pairs += 1;
                    continue;
                }
                PairOutcome::Within(separation) => separation,
            };
            report.pairs_evaluated += 1;
            if separation.distance <= 0.0 {
                report.overlapping_pairs += 1;
            }
            if separation.distance < report.min_separation {
                report.min_separation = separation.distance;
                report.min_separation_pair = Some(ColliderPair {
                    collider1: pair.collider1,
                    collider2: pair.collider2,
                    body1: self.bodies[pair.body1].handle,
                    body2: colliders.get(pair.collider2).and_then(Collider::parent),
                    witness1: separation.witness1,
                    witness2: separation.witness2,
                });
            }
            pair_energy += f64::from(slot.energy);
        }
        pair_energy
    }

    /// Lists the candidate pairs afresh: from rapier's broad-phase BVH (or a fresh tree
    /// when rapier's does not hold every collider yet), or every pair.
    fn rebuild_candidates(
        &mut self,
        dt: f32,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        dispatcher: &dyn QueryDispatcher,
    ) {
        let d0 = self.config.barrier.influence();
        let (tree, search, keep_within) = match self.config.candidate_search {
            CandidateSearch::AllPairs => (None, 0.0, None),
            CandidateSearch::NeighbourList { skin } => {
                let rapier_tree = broad_phase
                    .as_query_pipeline(dispatcher, bodies, colliders, QueryFilter::default())
                    .bvh;
                let (complete, stale_margin) = scan_colliders(dt, rapier_tree, bodies, colliders);
                self.report.rebuilt_search_tree = !complete;
                if complete {
                    // rapier's BVH holds each collider's AABB from the start of the last
                    // physics step: search wider by what any collider can have moved since.
                    (Some(rapier_tree), d0 + skin + stale_margin, Some(d0 + skin))
                } else {
                    self.fresh_tree = Bvh::from_iter(
                        BvhBuildStrategy::default(),
                        colliders
                            .iter()
                            .filter(|(_, c)| c.is_enabled())
                            .map(|(h, c)| (h.into_raw_parts().0 as usize, c.compute_aabb())),
                    );
                    (Some(&self.fresh_tree), d0 + skin + 1e-3, Some(d0 + skin))
                }
            }
        };
        let index = &self.index;
        let filter = self.filter.as_deref();
        self.neighbours.rebuild(
            colliders,
            tree,
            search,
            keep_within,
            self.bodies
                .iter()
                .map(|guided| (guided.handle, bodies[guided.handle].colliders())),
            |handle| index.get(handle.0).copied(),
            |handle, collider| filter.is_none_or(|accept| accept(handle, collider)),
        );
    }

    /// Computes each body's command, applies it, fills the per-body reports, and returns
    /// the bodies' part of `W`.
    fn command(&mut self, dt: f32, gravity: Vec3, bodies: &mut RigidBodySet) -> f64 {
        let tolerances = self.config.tolerances;
        let (guided, snapshots) = (&self.bodies, &self.snapshots);
        let (neighbours, pair_slots) = (&self.neighbours, &self.pair_slots);
        self.body_steps.resize(guided.len(), BodyStep::empty());
        fill(self.config.parallel, &mut self.body_steps, |i| {
            let obstacle = obstacle_wrench(neighbours.pairs_of(i), pair_slots, &snapshots[i]);
            evaluate(&guided[i], &snapshots[i], &obstacle, gravity, &tolerances)
        });

        let report = &mut self.report;
        report.max_accel = 0.0;
        report.max_angular_accel = 0.0;
        report.saturated = 0;
        let mut energy = 0.0f64;
        for (guided, step) in self.bodies.iter_mut().zip(&self.body_steps) {
            let mut body_report = step.report;
            let without_progress = guided.progress.update(
                body_report.position_error,
                body_report.attitude_error_deg,
                &tolerances,
                dt,
            );
            let at_goal = body_report.position_error <= tolerances.position
                && body_report.attitude_error_deg <= tolerances.attitude_deg;
            body_report.stalled = !at_goal
                && body_report.speed <= tolerances.stall_speed
                && without_progress >= tolerances.stall_time;

            // A settled body may sleep, unless an obstacle presses on it: it must be awake
            // to make way.
            let body = &mut bodies[guided.handle];
            replace_applied(
                body,
                guided.applied,
                step.applied,
                !step.settled || step.pressed,
            );
            guided.applied = step.applied;

            energy += f64::from(body_report.energy);
            report.max_accel = report.max_accel.max(body_report.commanded_accel.length());
            report.max_angular_accel = report
                .max_angular_accel
                .max(body_report.commanded_angular_accel.length());
            report.saturated += usize::from(body_report.saturated);
            report.bodies.push(body_report);
        }
        energy
    }
}

/// The exact (or superquadric) separation of one candidate pair, starting from last step's
/// separating `axis`, which it updates (see [`ObstacleModel::separation_from`]).
fn measure(
    dispatcher: &dyn QueryDispatcher,
    model: ObstacleModel,
    colliders: &ColliderSet,
    pair: &CandidatePair,
    d0: f32,
    axis: &mut Vec3,
    test_axis: bool,
) -> PairOutcome {
    let (Some(first), Some(second)) =
        (colliders.get(pair.collider1), colliders.get(pair.collider2))
    else {
        return PairOutcome::Apart;
    };
    match model.separation_from(dispatcher, first, second, d0, axis, test_axis) {
        Ok(Some(separation)) => PairOutcome::Within(separation),
        Ok(None) => PairOutcome::Apart,
        Err(_) => PairOutcome::Unsupported,
    }
}

/// The pushes of a body's pairs within `d0`, added up in list order, each at its witness
/// point.
fn obstacle_wrench(pairs: &[(usize, bool)], slots: &[PairSlot], snap: &Snapshot) -> ObstacleWrench {
    let centre = snap.state.position;
    let mut wrench = ObstacleWrench::default();
    for &(k, second) in pairs {
        let slot = &slots[k];
        if let PairOutcome::Within(separation) = slot.outcome {
            if second {
                wrench.add(-slot.force, separation.witness2, centre);
            } else {
                wrench.add(slot.force, separation.witness1, centre);
            }
        }
    }
    wrench
}

/// One body's command from its state and the obstacles' push: the corrected Eq. 15, the
/// actuator limits, and the report.
fn evaluate(
    guided: &GuidedBody,
    snap: &Snapshot,
    obstacle: &ObstacleWrench,
    gravity: Vec3,
    tolerances: &Tolerances,
) -> BodyStep {
    let (state, mass, goal) = (&snap.state, &snap.mass, &guided.goal);
    let settings = &guided.settings;
    let command = settings.gains.command(state, mass, goal, obstacle);
    let mut wrench = command.wrench(state, mass, snap.gyroscopic);
    let weight = mass.mass * snap.gravity_scale * gravity;
    if settings.gravity_compensation {
        wrench.force -= weight;
    }
    let actuation = settings.limits.apply(wrench);

    // What the body will actually do under the (possibly scaled) wrench.
    let mut net_force = actuation.wrench.force;
    if settings.gravity_compensation {
        net_force += weight;
    }
    let mut net_torque = actuation.wrench.torque;
    if snap.gyroscopic {
        net_torque -= state
            .angular_velocity
            .cross(mass.world_inertia * state.angular_velocity);
    }

    let position_error = state.position.distance(goal.position);
    let attitude_error_deg =
        error_angle(error_quaternion(state.rotation, goal.rotation)).to_degrees();
    let speed = (state.velocity - goal.velocity).length();
    let angular_speed = state.angular_velocity.length();
    let at_rest = speed <= tolerances.speed && angular_speed <= tolerances.angular_speed;
    let converged = at_rest
        && position_error <= tolerances.position
        && attitude_error_deg <= tolerances.attitude_deg;
    // rapier would otherwise freeze a body asleep at the edge of its tolerances.
    let settled = at_rest
        && position_error <= SETTLED_FRACTION * tolerances.position
        && attitude_error_deg <= SETTLED_FRACTION * tolerances.attitude_deg;
    BodyStep {
        applied: actuation.wrench,
        report: BodyReport {
            handle: guided.handle,
            position_error,
            attitude_error_deg,
            speed,
            angular_speed,
            commanded_accel: net_force / mass.mass,
            commanded_angular_accel: mass.world_inverse_inertia * net_torque,
            energy: settings.gains.energy(state, mass, goal),
            saturated: actuation.force_saturated || actuation.torque_saturated,
            converged,
            stalled: false,
        },
        settled,
        pressed: obstacle.force != Vec3::ZERO,
    }
}

/// The goal of a body's centre of mass, from a goal for its frame (the pose a user places
/// a body by). The guidance steers centres of mass; the two differ for off-centre shapes.
#[must_use]
pub fn centre_of_mass_goal(body: &RigidBody, frame_goal: Goal) -> Goal {
    let local_com = body.mass_properties().local_mprops.local_com;
    Goal {
        position: frame_goal.position + frame_goal.rotation * local_com,
        velocity: frame_goal.velocity,
        acceleration: frame_goal.acceleration,
        rotation: frame_goal.rotation,
    }
}

fn validate_goal(handle: RigidBodyHandle, goal: &Goal) -> Result<Goal, GuidanceError> {
    goal.validate().map_err(|source| GuidanceError::Parameter {
        handle,
        context: "goal",
        source,
    })
}

fn validate_search(search: CandidateSearch) -> Result<(), GuidanceError> {
    let CandidateSearch::NeighbourList { skin } = search else {
        return Ok(());
    };
    let source = if !skin.is_finite() {
        ParameterError::NotFinite {
            field: "skin",
            value: skin,
        }
    } else if skin < 0.0 {
        ParameterError::OutOfRange {
            field: "skin",
            value: skin,
            range: "[0, ∞)",
        }
    } else {
        return Ok(());
    };
    Err(GuidanceError::Parameter {
        handle: RigidBodyHandle::invalid(),
        context: "candidate_search",
        source,
    })
}

fn validate_settings(
    handle: RigidBodyHandle,
    settings: &BodySettings,
) -> Result<(), GuidanceError> {
    settings
        .gains
        .validate()
        .map_err(|source| GuidanceError::Parameter {
            handle,
            context: "gains",
            source,
        })?;
    settings
        .limits
        .validate()
        .map_err(|source| GuidanceError::Parameter {
            handle,
            context: "limits",
            source,
        })
}

/// Swaps the guidance's previous contribution to the body's force and torque accumulators
/// for the new one, leaving the user's own forces in place.
fn replace_applied(body: &mut RigidBody, previous: Wrench, next: Wrench, wake: bool) {
    let user_force = body.user_force() - previous.force;
    let user_torque = body.user_torque() - previous.torque;
    body.reset_forces(false);
    body.reset_torques(false);
    body.add_force(user_force + next.force, wake);
    body.add_torque(user_torque + next.torque, wake);
    if wake && body.is_sleeping() {
        body.wake_up(true);
    }
}

/// Why a body can no longer be guided, if it cannot.
fn unguidable(body: &RigidBody) -> Option<DropReason> {
    if !is_finite(body) {
        Some(DropReason::NonFinite)
    } else if !(body.is_dynamic() && has_usable_mass(body)) {
        Some(DropReason::NotGuidable)
    } else {
        None
    }
}

fn has_usable_mass(body: &RigidBody) -> bool {
    body.mass().is_finite() && body.mass() > 0.0
}

fn is_finite(body: &RigidBody) -> bool {
    body.translation().is_finite()
        && body.rotation().is_finite()
        && body.linvel().is_finite()
        && body.angvel().is_finite()
}

fn snapshot(body: &RigidBody) -> Snapshot {
    let props = body.mass_properties();
    Snapshot {
        state: BodyState {
            position: body.center_of_mass(),
            velocity: body.linvel(),
            rotation: *body.rotation(),
            angular_velocity: body.angvel(),
        },
        mass: MassProperties {
            mass: body.mass(),
            world_inertia: sdp_to_mat3(props.effective_angular_inertia()),
            world_inverse_inertia: sdp_to_mat3(props.effective_world_inv_inertia),
        },
        gyroscopic: body.gyroscopic_forces_enabled(),
        gravity_scale: body.gravity_scale(),
    }
}

fn sdp_to_mat3(m: SdpMatrix3<f32>) -> Mat3 {
    Mat3::from_cols(
        Vec3::new(m.m11, m.m12, m.m13),
        Vec3::new(m.m12, m.m22, m.m23),
        Vec3::new(m.m13, m.m23, m.m33),
    )
}

/// One pass over every collider, for the candidate search:
/// - whether rapier's broad phase has a leaf for each enabled collider (it has none before
///   the first physics step, or for colliders inserted since the last one);
/// - how far any collider can have moved since the broad phase stored its AABB: one step
///   at its body's current linear and angular speed, doubled for safety, plus 1 mm.
fn scan_colliders(
    dt: f32,
    tree: &Bvh,
    bodies: &RigidBodySet,
    colliders: &ColliderSet,
) -> (bool, f32) {
    let mut complete = true;
    let mut fastest = 0.0f32;
    for (handle, collider) in colliders.iter() {
        complete &= !collider.is_enabled() || tree.leaf_node(handle.into_raw_parts().0).is_some();
        let Some(body) = collider.parent().and_then(|h| bodies.get(h)) else {
            continue;
        };
        if body.is_fixed() {
            continue;
        }
        let sphere = collider.shape().compute_local_bounding_sphere();
        let reach = (collider.position().translation - body.center_of_mass()).length()
            + sphere.center.length()
            + sphere.radius;
        fastest = fastest.max(body.linvel().length() + body.angvel().length() * reach);
    }
    (complete, 2.0 * dt * fastest + 1e-3)
}
