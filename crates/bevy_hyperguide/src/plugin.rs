//! The plugin: its settings, its system sets, and what it adds to the app. The systems
//! are in `systems/`, the resources in `state.rs`.

use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;
use bevy_rapier3d::prelude::PhysicsSet;
use hyperguide_field::{ActuatorLimits, Barrier, Gains};
use hyperguide_rapier::{
    Deflection, Escape, Guidance, GuidanceConfig, GuidanceError, ObstacleModel, Safety, Tolerances,
};

use crate::components::{
    GravityCompensation, GuidanceGains, GuidanceGoal, GuidanceInfluence, GuidanceLimits,
    GuidancePriority, GuidanceStatus, IgnoredByGuidance,
};
use crate::docking::DockWith;
use crate::follow::GoalFollows;
use crate::path::GuidancePath;
use crate::state::{DockingBook, GuidanceSettings, GuidanceState};
use crate::systems::{
    apply_settings, dock_entities, follow_paths, follow_targets, guide, ignore_colliders, publish,
    register_goals,
};
use crate::telemetry::{
    BodyConverged, BodyDocked, BodyStalled, FollowTargetLost, GoalBlocked, GuidanceDropped,
    GuidanceRejected, GuidanceTelemetry, WaypointReached,
};

/// The plugin's systems, in order, between bevy_rapier's `PhysicsSet::SyncBackend` and
/// `PhysicsSet::StepSimulation`. Order your own systems around them.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HyperguideSystems {
    /// Moves the goals of [`GoalFollows`] entities to their targets' poses, and of
    /// [`GuidancePath`](crate::GuidancePath) entities along their paths.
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
            .register_type::<GuidanceStatus>()
            .register_type::<IgnoredByGuidance>()
            .register_type::<GuidancePriority>()
            .register_type::<GuidanceInfluence>()
            .register_type::<GuidanceGains>()
            .register_type::<GuidanceLimits>()
            .register_type::<GravityCompensation>()
            .register_type::<GoalFollows>()
            .register_type::<DockWith>()
            .register_type::<GuidancePath>()
            .register_type::<GuidanceSettings>()
            .add_message::<BodyConverged>()
            .add_message::<BodyStalled>()
            .add_message::<GoalBlocked>()
            .add_message::<GuidanceDropped>()
            .add_message::<GuidanceRejected>()
            .add_message::<FollowTargetLost>()
            .add_message::<BodyDocked>()
            .add_message::<WaypointReached>()
            .init_resource::<GuidanceTelemetry>()
            .insert_resource(GuidanceSettings::of(guidance.config()))
            .insert_resource(GuidanceState::new(guidance))
            .init_resource::<DockingBook>()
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
                    (follow_targets, follow_paths)
                        .chain()
                        .in_set(HyperguideSystems::Follow),
                    (
                        apply_settings,
                        ignore_colliders,
                        register_goals,
                        dock_entities,
                    )
                        .chain()
                        .in_set(HyperguideSystems::Register),
                    guide.in_set(HyperguideSystems::Guide),
                    publish.in_set(HyperguideSystems::Publish),
                ),
            );
    }
}
