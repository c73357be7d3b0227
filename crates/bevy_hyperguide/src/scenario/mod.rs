//! A hyperguide [`Scenario`] in bevy: one plugin group that sets up bevy_rapier, the
//! guidance and the scene's entities from the rapier adapter's own resolution of the
//! scenario, so that tests, benchmarks and demos share one description of a scene and one
//! builder.

use bevy::app::PluginGroupBuilder;
use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;
use bevy_rapier3d::plugin::RapierContextInitialization;
use bevy_rapier3d::prelude::{
    Collider, ColliderMassProperties, NoUserData, RapierConfiguration, RapierPhysicsPlugin,
    RigidBody, TimestepMode, Velocity,
};
use bevy_rapier3d::rapier::prelude::IntegrationParameters;
use hyperguide_rapier::scenario::{
    MassSpec, ResolvedBody, ResolvedScenario, Scenario, ScenarioError,
};

use crate::components::{GravityCompensation, GuidanceGains, GuidanceGoal, GuidanceLimits};
use crate::plugin::HyperguidePlugin;

mod asset;

pub use asset::{
    ScenarioAsset, ScenarioAssetPlugin, ScenarioLoader, ScenarioScene, ScenarioSceneEntities,
};

/// Everything a scenario needs in a bevy app, as one plugin group:
///
/// - bevy_rapier's plugin, whose default context starts with the scenario's gravity and
///   `dt`, on a fixed timestep of one `dt` per run of the physics schedule;
/// - [`HyperguidePlugin`] with the scenario's barrier, obstacle model, tolerances and
///   default gains and limits;
/// - the scene's bodies and obstacles, spawned at startup ([`ScenarioEntities`]).
///
/// ```no_run
/// use bevy::prelude::*;
/// use bevy_hyperguide::ScenarioPlugins;
/// use hyperguide_rapier::scenario::truss;
///
/// App::new()
///     .add_plugins((DefaultPlugins, ScenarioPlugins::new(truss()).expect("the truss builds")))
///     .run();
/// ```
///
/// Everything that can fail is checked by [`ScenarioPlugins::new`], before any entity
/// exists, so a bad scenario never leaves a half-built scene behind.
pub struct ScenarioPlugins {
    scenario: Scenario,
    resolved: ResolvedScenario,
    schedule: Interned<dyn ScheduleLabel>,
}

impl ScenarioPlugins {
    /// The plugins for `scenario`, in bevy_rapier's default schedule (`PostUpdate`).
    ///
    /// # Errors
    /// [`ScenarioError::Build`] naming the part of the scenario that cannot be built.
    pub fn new(scenario: Scenario) -> Result<Self, ScenarioError> {
        Ok(Self {
            resolved: scenario.resolve()?,
            scenario,
            schedule: PostUpdate.intern(),
        })
    }

    /// Runs bevy_rapier and the guidance in `schedule` instead.
    #[must_use]
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }
}

impl PluginGroup for ScenarioPlugins {
    fn build(self) -> PluginGroupBuilder {
        let mut rapier_configuration = RapierConfiguration::new(1.0);
        rapier_configuration.gravity = self.scenario.gravity;
        let integration_parameters = IntegrationParameters {
            dt: self.scenario.dt,
            ..IntegrationParameters::default()
        };
        let rapier = RapierPhysicsPlugin::<NoUserData>::default()
            .with_custom_initialization(
                RapierContextInitialization::InitializeDefaultRapierContext {
                    integration_parameters,
                    rapier_configuration,
                },
            )
            .in_schedule(self.schedule);
        let guidance = HyperguidePlugin::default()
            .with_config(self.resolved.config)
            .in_schedule(self.schedule);
        PluginGroupBuilder::start::<Self>()
            .add(rapier)
            .add(guidance)
            .add(ScenarioPlugin {
                scenario: self.scenario,
                resolved: self.resolved,
            })
    }
}

/// Spawns a resolved scenario at startup, and sets bevy_rapier's fixed timestep of its
/// `dt`. Part of [`ScenarioPlugins`].
pub struct ScenarioPlugin {
    scenario: Scenario,
    resolved: ResolvedScenario,
}

/// The scenario that [`ScenarioPlugins`] set up, and its resolution.
#[derive(Resource, Clone)]
pub struct ScenarioResource {
    /// The scenario as described.
    pub scenario: Scenario,
    /// What it resolved to: config, bodies, obstacles, step count.
    pub resolved: ResolvedScenario,
}

/// The entities of a spawned scenario.
#[derive(Resource, Clone, Debug, Default)]
pub struct ScenarioEntities {
    /// One per [`Scenario::bodies`], in order.
    pub bodies: Vec<Entity>,
    /// One per [`Scenario::obstacles`], in order.
    pub obstacles: Vec<Entity>,
}

impl Plugin for ScenarioPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ScenarioResource {
            scenario: self.scenario.clone(),
            resolved: self.resolved.clone(),
        })
        .insert_resource(TimestepMode::Fixed {
            dt: self.scenario.dt,
            substeps: 1,
        })
        .init_resource::<ScenarioEntities>()
        .add_systems(Startup, spawn_scenario_system);
    }
}

fn spawn_scenario_system(mut commands: Commands, scenario: Res<ScenarioResource>) {
    let entities = spawn_scenario(&mut commands, &scenario.resolved);
    commands.insert_resource(entities);
}

/// Spawns every body (dynamic, with its `GuidanceGoal`, gains and limits) and obstacle
/// (fixed) of a resolved scenario, each with a `Name`. It cannot fail: everything that
/// could was checked by [`Scenario::resolve`].
pub fn spawn_scenario(commands: &mut Commands, scenario: &ResolvedScenario) -> ScenarioEntities {
    let bodies = scenario
        .bodies
        .iter()
        .map(|body| {
            let mass = match body.mass {
                MassSpec::Total(mass) => ColliderMassProperties::Mass(mass),
                MassSpec::Density(density) => ColliderMassProperties::Density(density),
            };
            let mut entity = commands.spawn((
                Name::new(body.name.clone()),
                RigidBody::Dynamic,
                Collider::from(body.shape.clone()),
                mass,
                Transform::from_translation(body.start.translation)
                    .with_rotation(body.start.rotation),
                Velocity {
                    linear: body.velocity,
                    angular: body.angular_velocity,
                },
                body_components(body),
            ));
            if body.settings.gravity_compensation {
                entity.insert(GravityCompensation);
            }
            entity.id()
        })
        .collect();
    ScenarioEntities {
        bodies,
        obstacles: spawn_obstacles(commands, scenario),
    }
}

/// A body's goal, gains and limits, as components.
fn body_components(body: &ResolvedBody) -> (GuidanceGoal, GuidanceGains, GuidanceLimits) {
    (
        GuidanceGoal::new(body.goal.position, body.goal.rotation),
        GuidanceGains(body.settings.gains),
        GuidanceLimits(body.settings.limits),
    )
}

/// Spawns a resolved scenario's obstacles, fixed, each with a `Name`.
fn spawn_obstacles(commands: &mut Commands, scenario: &ResolvedScenario) -> Vec<Entity> {
    scenario
        .obstacles
        .iter()
        .map(|obstacle| {
            commands
                .spawn((
                    Name::new(obstacle.name.clone()),
                    RigidBody::Fixed,
                    Collider::from(obstacle.shape.clone()),
                    Transform::from_translation(obstacle.pose.translation)
                        .with_rotation(obstacle.pose.rotation),
                ))
                .id()
        })
        .collect()
}
