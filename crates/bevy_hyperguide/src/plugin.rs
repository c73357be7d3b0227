//! The plugin: registers guided entities with the rapier adapter's `Guidance`, steps it
//! between bevy_rapier's sync and its simulation step, and publishes telemetry.

use std::collections::{HashMap, HashSet};

use bevy::ecs::entity::Entities;
use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{
    DefaultRapierContext, RapierContextColliders, RapierContextSimulation, RapierRigidBodySet,
    SimulationToRenderTime,
};
use bevy_rapier3d::prelude::{
    ExternalForce, PhysicsSet, RapierConfiguration, RapierRigidBodyHandle, TimestepMode,
};
use bevy_rapier3d::rapier::prelude::RigidBodyHandle;
use hyperguide_field::{ActuatorLimits, Barrier, Gains};
use hyperguide_rapier::{
    BodySettings, Deflection, DropReason, Escape, Guidance, GuidanceConfig, GuidanceError,
    ObstacleModel, Safety, Tolerances, centre_of_mass_goal,
};

use crate::components::{GravityCompensation, GuidanceGains, GuidanceGoal, GuidanceLimits};
use crate::docking::{DockWith, dock_entities, docked_messages};
use crate::follow::{GoalFollows, follow_targets};
use crate::telemetry::{
    BodyConverged, BodyDocked, BodyStalled, FollowTargetLost, GuidanceDropped, GuidanceRejected,
    GuidanceTelemetry,
};

/// The plugin's systems, in order, between bevy_rapier's `PhysicsSet::SyncBackend` and
/// `PhysicsSet::StepSimulation`. Order your own systems around them.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HyperguideSystems {
    /// Moves the goals of [`GoalFollows`] entities to their targets' poses.
    Follow,
    /// Registers new and changed `GuidanceGoal`s, and removes the removed ones.
    Register,
    /// Steps the guidance: writes this step's forces and torques into rapier.
    Guide,
    /// Updates [`GuidanceTelemetry`] and sends the convergence, stall and drop messages.
    Publish,
}

/// Collision-free potential-field guidance of bevy_rapier3d bodies.
///
/// Add it after `RapierPhysicsPlugin`, in the same schedule (`PostUpdate` by default).
/// Entities with a [`GuidanceGoal`] and a dynamic `RigidBody` are guided; see the crate
/// docs for the other components, the telemetry and the messages.
///
/// It runs the rapier adapter's own `Guidance::step`, so a bevy app and a pure-rapier
/// program given the same scene compute the same forces.
pub struct HyperguidePlugin {
    schedule: Interned<dyn ScheduleLabel>,
    config: GuidanceConfig,
}

impl Default for HyperguidePlugin {
    fn default() -> Self {
        Self {
            schedule: PostUpdate.intern(),
            config: GuidanceConfig::default(),
        }
    }
}

impl HyperguidePlugin {
    /// Runs in `schedule`, which must be bevy_rapier's schedule.
    #[must_use]
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }

    /// Runs in `FixedUpdate`, for `RapierPhysicsPlugin::in_fixed_schedule`.
    #[must_use]
    pub fn in_fixed_schedule(self) -> Self {
        self.in_schedule(FixedUpdate)
    }

    /// All guidance-wide settings at once.
    #[must_use]
    pub fn with_config(mut self, config: GuidanceConfig) -> Self {
        self.config = config;
        self
    }

    /// The gains of entities without a [`GuidanceGains`].
    #[must_use]
    pub fn with_default_gains(mut self, gains: Gains) -> Self {
        self.config.default_settings.gains = gains;
        self
    }

    /// The limits of entities without a [`GuidanceLimits`].
    #[must_use]
    pub fn with_default_limits(mut self, limits: ActuatorLimits) -> Self {
        self.config.default_settings.limits = limits;
        self
    }

    /// The pair barrier, and with it the influence distance `d0`.
    #[must_use]
    pub fn with_barrier(mut self, barrier: Barrier) -> Self {
        self.config.barrier = barrier;
        self
    }

    /// Arrival, rest and stall criteria.
    #[must_use]
    pub fn with_tolerances(mut self, tolerances: Tolerances) -> Self {
        self.config.tolerances = tolerances;
        self
    }

    /// How separations are measured.
    #[must_use]
    pub fn with_obstacle_model(mut self, model: ObstacleModel) -> Self {
        self.config.obstacle_model = model;
        self
    }

    /// The zero-work gyroscopic deflection that turns closing bodies around each other
    /// (on by default; `Deflection::OFF` for the paper's law alone).
    #[must_use]
    pub fn with_deflection(mut self, deflection: Deflection) -> Self {
        self.config.deflection = deflection;
        self
    }

    /// The braking-aware safety filter (on by default; `Safety::OFF` for the barrier
    /// alone).
    #[must_use]
    pub fn with_safety(mut self, safety: Safety) -> Self {
        self.config.safety = safety;
        self
    }

    /// The escape from traps: routes around fixed colliders that block a body's way, and
    /// sidesteps for a body other bodies hold (on by default; `Escape::OFF` for the
    /// paper's law alone).
    #[must_use]
    pub fn with_escape(mut self, escape: Escape) -> Self {
        self.config.escape = escape;
        self
    }

    /// Checks the configuration, as [`Plugin::build`] will.
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] naming the bad field and value.
    pub fn validate(&self) -> Result<(), GuidanceError> {
        Guidance::new(self.config).map(|_| ())
    }
}

impl Plugin for HyperguidePlugin {
    /// # Panics
    /// When the configuration is invalid (call [`HyperguidePlugin::validate`] first to
    /// get the error as a value): a plugin that silently guided nothing would be worse.
    fn build(&self, app: &mut App) {
        let guidance = match Guidance::new(self.config) {
            Ok(guidance) => guidance,
            Err(error) => panic!("invalid HyperguidePlugin configuration: {error}"),
        };
        app.register_type::<GuidanceGoal>()
            .register_type::<GuidanceGains>()
            .register_type::<GuidanceLimits>()
            .register_type::<GravityCompensation>()
            .register_type::<GoalFollows>()
            .register_type::<DockWith>()
            .add_message::<BodyConverged>()
            .add_message::<BodyStalled>()
            .add_message::<GuidanceDropped>()
            .add_message::<GuidanceRejected>()
            .add_message::<FollowTargetLost>()
            .add_message::<BodyDocked>()
            .init_resource::<GuidanceTelemetry>()
            .insert_resource(GuidanceState::new(guidance))
            .configure_sets(
                self.schedule,
                (
                    HyperguideSystems::Follow,
                    HyperguideSystems::Register,
                    HyperguideSystems::Guide,
                    HyperguideSystems::Publish,
                )
                    .chain()
                    .after(PhysicsSet::SyncBackend)
                    .before(PhysicsSet::StepSimulation),
            )
            .add_systems(
                self.schedule,
                (
                    follow_targets.in_set(HyperguideSystems::Follow),
                    (register_goals, dock_entities)
                        .chain()
                        .in_set(HyperguideSystems::Register),
                    guide.in_set(HyperguideSystems::Guide),
                    publish.in_set(HyperguideSystems::Publish),
                ),
            );
    }
}

/// The rapier adapter's guidance for the default rapier context, and the entity ↔ handle
/// bookkeeping around it.
#[derive(Resource)]
pub struct GuidanceState {
    guidance: Guidance,
    entities: HashMap<RigidBodyHandle, Entity>,
    handles: HashMap<Entity, RigidBodyHandle>,
    converged: HashSet<Entity>,
    stalled: HashSet<Entity>,
    pub(crate) docked: HashSet<Entity>,
    /// Entities whose `DockWith` was rejected, until it changes.
    pub(crate) rejected_docks: HashSet<Entity>,
    /// Whether the guidance stepped this run of the schedule (not while physics is paused).
    stepped: bool,
}

impl GuidanceState {
    fn new(guidance: Guidance) -> Self {
        Self {
            guidance,
            entities: HashMap::new(),
            handles: HashMap::new(),
            converged: HashSet::new(),
            stalled: HashSet::new(),
            docked: HashSet::new(),
            rejected_docks: HashSet::new(),
            stepped: false,
        }
    }

    /// The underlying rapier guidance (goals, settings, the last report).
    #[must_use]
    pub fn guidance(&self) -> &Guidance {
        &self.guidance
    }

    pub(crate) fn guidance_mut(&mut self) -> &mut Guidance {
        &mut self.guidance
    }

    /// The entity of a guided rapier body.
    #[must_use]
    pub fn entity(&self, handle: RigidBodyHandle) -> Option<Entity> {
        self.entities.get(&handle).copied()
    }

    /// The rapier body of a guided entity.
    #[must_use]
    pub fn handle(&self, entity: Entity) -> Option<RigidBodyHandle> {
        self.handles.get(&entity).copied()
    }

    fn forget(&mut self, entity: Entity) -> Option<RigidBodyHandle> {
        let handle = self.handles.remove(&entity)?;
        self.entities.remove(&handle);
        self.converged.remove(&entity);
        self.stalled.remove(&entity);
        self.docked.remove(&entity);
        self.rejected_docks.remove(&entity);
        Some(handle)
    }
}

type GoalQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static GuidanceGoal,
        Option<&'static RapierRigidBodyHandle>,
        Option<&'static GuidanceGains>,
        Option<&'static GuidanceLimits>,
        Has<GravityCompensation>,
        Has<GoalFollows>,
    ),
>;

type ChangedGoals = Or<(
    Changed<GuidanceGoal>,
    Changed<GuidanceGains>,
    Changed<GuidanceLimits>,
    Added<GravityCompensation>,
    Added<RapierRigidBodyHandle>,
)>;

#[expect(clippy::too_many_arguments, reason = "a bevy system's parameters")]
fn register_goals(
    mut state: ResMut<GuidanceState>,
    mut context: Query<&mut RapierRigidBodySet, With<DefaultRapierContext>>,
    goals: GoalQuery,
    changed: Query<Entity, (With<GuidanceGoal>, ChangedGoals)>,
    mut removed_goals: RemovedComponents<GuidanceGoal>,
    mut removed_compensation: RemovedComponents<GravityCompensation>,
    entities: &Entities,
    mut messages: (
        MessageWriter<GuidanceRejected>,
        MessageWriter<GuidanceDropped>,
    ),
) {
    let Ok(mut set) = context.single_mut() else {
        return;
    };
    let state = &mut *state;
    for entity in removed_goals.read() {
        let Some(handle) = state.forget(entity) else {
            continue;
        };
        // The body may already be gone (despawned with its entity); that is fine.
        let _ = state.guidance.remove(&mut set.bodies, handle);
        if !entities.contains(entity) {
            warn!("guided entity {entity} was despawned; its guidance stopped");
            messages.1.write(GuidanceDropped {
                entity,
                reason: DropReason::Removed,
            });
        }
    }
    let to_register = changed
        .iter()
        .chain(removed_compensation.read().filter(|&e| goals.contains(e)));
    let to_register: Vec<Entity> = to_register.collect();
    for entity in to_register {
        let Ok((entity, goal, handle, gains, limits, compensation, follows)) = goals.get(entity)
        else {
            continue;
        };
        let Some(&RapierRigidBodyHandle(handle)) = handle else {
            let error =
                "the entity has no rapier rigid body (add a dynamic `RigidBody`)".to_owned();
            warn!("GuidanceGoal on {entity} ignored: {error}");
            messages.0.write(GuidanceRejected { entity, error });
            continue;
        };
        let settings = BodySettings {
            gains: gains.map_or(state.guidance.config().default_settings.gains, |g| g.0),
            limits: limits.map_or(state.guidance.config().default_settings.limits, |l| l.0),
            gravity_compensation: compensation,
        };
        // Only the goal changed: a followed goal moves on, one set by hand starts over.
        let goal_only = state.handles.get(&entity) == Some(&handle)
            && state.guidance.settings(handle) == Some(&settings);
        let outcome = match set.bodies.get(handle) {
            None => Err(GuidanceError::UnknownBody(handle)),
            Some(body) => {
                let goal = centre_of_mass_goal(body, goal.as_goal());
                match (goal_only, follows) {
                    (true, true) => state.guidance.move_goal(handle, goal),
                    (true, false) => state.guidance.set_goal(handle, goal),
                    (false, _) => state
                        .guidance
                        .register_with(&set.bodies, handle, goal, settings),
                }
            }
        };
        match outcome {
            Ok(()) if goal_only && follows => {}
            Ok(()) => {
                // Re-added under a new handle (its rapier body was replaced): the old
                // handle is no longer this entity's, and must not be guided or dropped
                // in its name.
                if let Some(old) = state.handles.insert(entity, handle)
                    && old != handle
                {
                    state.entities.remove(&old);
                    let _ = state.guidance.remove(&mut set.bodies, old);
                }
                state.entities.insert(handle, entity);
                state.converged.remove(&entity);
                state.stalled.remove(&entity);
            }
            Err(error) => {
                // A body that was guided and now cannot be (e.g. made kinematic) stops.
                if let Some(old) = state.forget(entity) {
                    let _ = state.guidance.remove(&mut set.bodies, old);
                }
                warn!("GuidanceGoal on {entity} rejected: {error}");
                messages.0.write(GuidanceRejected {
                    entity,
                    error: error.to_string(),
                });
            }
        }
    }
}

/// The simulated time that bevy_rapier's coming `step_simulation` covers, as it will
/// compute it, or `None` when it will not step at all. The guidance commands once per run
/// of the schedule, and its command is held for every rapier step of that run.
fn step_dt(mode: TimestepMode, time: &Time, behind: &SimulationToRenderTime) -> Option<f32> {
    match mode {
        TimestepMode::Fixed { dt, .. } => Some(dt),
        TimestepMode::Variable {
            max_dt, time_scale, ..
        } => Some((time.delta_secs() * time_scale).min(max_dt)),
        // bevy_rapier runs one step of `dt · time_scale` (in substeps) for each `dt` of
        // the render time it is behind: zero, one or several per frame.
        TimestepMode::Interpolated { dt, time_scale, .. } => {
            let mut diff = behind.diff + time.delta_secs();
            let mut steps = 0u32;
            while diff > 0.0 {
                steps += 1;
                diff -= dt;
            }
            (steps > 0).then_some(steps as f32 * dt * time_scale)
        }
    }
}

fn guide(
    mut state: ResMut<GuidanceState>,
    mut context: Query<
        (
            &RapierContextSimulation,
            &RapierContextColliders,
            &mut RapierRigidBodySet,
            &RapierConfiguration,
            &SimulationToRenderTime,
        ),
        With<DefaultRapierContext>,
    >,
    mode: Res<TimestepMode>,
    time: Res<Time>,
    reset_by_bevy_rapier: Query<
        &RapierRigidBodyHandle,
        (With<GuidanceGoal>, Changed<ExternalForce>),
    >,
) {
    state.stepped = false;
    let Ok((simulation, colliders, mut set, configuration, behind)) = context.single_mut() else {
        return;
    };
    // bevy_rapier applies a changed `ExternalForce` by resetting the body's forces, which
    // removed the guidance's previous contribution too, whether or not it steps now.
    for handle in &reset_by_bevy_rapier {
        state.guidance.forget_applied(handle.0);
    }
    if !configuration.physics_pipeline_active {
        return;
    }
    let Some(dt) = step_dt(*mode, &time, behind) else {
        return;
    };
    state.stepped = true;
    let mut params = simulation.integration_parameters;
    params.dt = dt;
    state.guidance.step(
        &params,
        configuration.gravity,
        &mut set.bodies,
        &colliders.colliders,
        &simulation.broad_phase,
        &simulation.narrow_phase,
    );
}

fn publish(
    mut state: ResMut<GuidanceState>,
    mut telemetry: ResMut<GuidanceTelemetry>,
    context: Query<(&RapierRigidBodySet, &RapierContextColliders), With<DefaultRapierContext>>,
    mut messages: (
        MessageWriter<BodyConverged>,
        MessageWriter<BodyStalled>,
        MessageWriter<GuidanceDropped>,
        MessageWriter<BodyDocked>,
    ),
) {
    let state = &mut *state;
    if !state.stepped {
        return;
    }
    let report = state.guidance.report();
    for dropped in &report.dropped {
        if let Some(&entity) = state.entities.get(&dropped.handle) {
            warn!("guided entity {entity} left guidance: {:?}", dropped.reason);
            messages.2.write(GuidanceDropped {
                entity,
                reason: dropped.reason,
            });
        }
    }
    let telemetry = &mut *telemetry;
    telemetry.report.clone_from(report);
    telemetry.steps += 1;
    telemetry.bodies.clear();
    for body in &report.bodies {
        let Some(&entity) = state.entities.get(&body.handle) else {
            continue;
        };
        telemetry.bodies.push((entity, *body));
        if body.converged && state.converged.insert(entity) {
            messages.0.write(BodyConverged(entity));
        } else if !body.converged {
            state.converged.remove(&entity);
        }
        docked_messages(
            &mut state.docked,
            entity,
            body.docking.map(|d| d.phase),
            &mut messages.3,
        );
        if body.stalled && state.stalled.insert(entity) {
            messages.1.write(BodyStalled(entity));
        } else if !body.stalled {
            state.stalled.remove(&entity);
        }
    }
    telemetry.closest_pair = report.min_separation_pair.and_then(|pair| {
        let (set, colliders) = context.single().ok()?;
        let first = state.entities.get(&pair.body1).copied()?;
        let second = pair
            .body2
            .and_then(|h| set.rigid_body_entity(h))
            .or_else(|| colliders.collider_entity(pair.collider2));
        Some((first, second))
    });
    let dropped: Vec<_> = report.dropped.iter().map(|d| d.handle).collect();
    for handle in dropped {
        if let Some(entity) = state.entities.get(&handle).copied() {
            state.forget(entity);
        }
    }
}
