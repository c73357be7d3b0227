//! Spawning a hyperguide [`Scenario`] as bevy entities, so that tests, benchmarks and
//! demos share one description of a scene.

use bevy::prelude::*;
use bevy_rapier3d::plugin::RapierContextInitialization;
use bevy_rapier3d::prelude::{
    Collider, ColliderMassProperties, NoUserData, RapierConfiguration, RapierPhysicsPlugin,
    RigidBody, TimestepMode, Velocity,
};
use bevy_rapier3d::rapier::prelude::IntegrationParameters;
use hyperguide_rapier::GuidanceConfig;
use hyperguide_rapier::scenario::{MassSpec, Scenario, ScenarioError};

use crate::components::{GravityCompensation, GuidanceGains, GuidanceGoal, GuidanceLimits};
use crate::plugin::HyperguidePlugin;

/// Spawns a scenario at startup and runs it with bevy_rapier's fixed timestep of its `dt`.
///
/// Add it with [`rapier_plugin_for`] and [`plugin_for`] of the same scenario. The
/// scenario and its entities are then the resources [`ScenarioResource`] and
/// [`ScenarioEntities`].
pub struct ScenarioPlugin(pub Scenario);

/// The scenario a [`ScenarioPlugin`] spawned.
#[derive(Resource, Clone, Debug)]
pub struct ScenarioResource(pub Scenario);

impl Plugin for ScenarioPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ScenarioResource(self.0.clone()))
            .insert_resource(timestep_for(&self.0))
            .init_resource::<ScenarioEntities>()
            .add_systems(Startup, spawn_scenario_system);
    }
}

fn spawn_scenario_system(mut commands: Commands, scenario: Res<ScenarioResource>) {
    match spawn_scenario(&mut commands, &scenario.0) {
        Ok(entities) => commands.insert_resource(entities),
        Err(error) => error!("{error}"),
    }
}

/// bevy_rapier's plugin for a scenario: its default context starts with the scenario's
/// gravity and `dt`, so that the very first step is right.
#[must_use]
pub fn rapier_plugin_for(scenario: &Scenario) -> RapierPhysicsPlugin<NoUserData> {
    let mut rapier_configuration = RapierConfiguration::new(1.0);
    rapier_configuration.gravity = scenario.gravity;
    let integration_parameters = IntegrationParameters {
        dt: scenario.dt,
        ..IntegrationParameters::default()
    };
    RapierPhysicsPlugin::<NoUserData>::default().with_custom_initialization(
        RapierContextInitialization::InitializeDefaultRapierContext {
            integration_parameters,
            rapier_configuration,
        },
    )
}

/// The entities of a spawned scenario.
#[derive(Resource, Clone, Debug, Default)]
pub struct ScenarioEntities {
    /// One per [`Scenario::bodies`], in order.
    pub bodies: Vec<Entity>,
    /// One per [`Scenario::obstacles`], in order.
    pub obstacles: Vec<Entity>,
}

/// The plugin configured with a scenario's default gains, limits, barrier, obstacle model
/// and tolerances.
///
/// # Errors
/// [`ScenarioError::Build`] when the scenario's gains are invalid.
pub fn plugin_for(scenario: &Scenario) -> Result<HyperguidePlugin, ScenarioError> {
    let gains = scenario.gains.gains().map_err(|e| ScenarioError::Build {
        scenario: scenario.name.clone(),
        field: "gains".into(),
        message: e.to_string(),
    })?;
    let mut config = GuidanceConfig {
        barrier: scenario.barrier,
        obstacle_model: scenario.obstacle_model,
        tolerances: scenario.tolerances,
        ..GuidanceConfig::default()
    };
    config.default_settings.gains = gains;
    config.default_settings.limits = scenario.limits.limits();
    Ok(HyperguidePlugin::default().with_config(config))
}

/// bevy_rapier's fixed timestep for a scenario: one rapier step of `dt` per run of the
/// physics schedule.
#[must_use]
pub fn timestep_for(scenario: &Scenario) -> TimestepMode {
    TimestepMode::Fixed {
        dt: scenario.dt,
        substeps: 1,
    }
}

/// Spawns every body (dynamic, with its `GuidanceGoal` and optional gains and limits) and
/// obstacle (fixed) of `scenario`, each with a `Name`.
///
/// # Errors
/// [`ScenarioError::Build`] naming a body whose gains are invalid or whose convex hull
/// parry cannot build.
pub fn spawn_scenario(
    commands: &mut Commands,
    scenario: &Scenario,
) -> Result<ScenarioEntities, ScenarioError> {
    let fail = |field: String, message: &str| ScenarioError::Build {
        scenario: scenario.name.clone(),
        field,
        message: message.to_owned(),
    };
    let mut entities = ScenarioEntities::default();
    for (i, spec) in scenario.bodies.iter().enumerate() {
        let field = || format!("bodies[{i}] (`{}`)", spec.name);
        let shape = spec
            .shape
            .shared_shape()
            .ok_or_else(|| fail(field(), "degenerate convex hull"))?;
        let mass = match spec.mass {
            MassSpec::Total(mass) => ColliderMassProperties::Mass(mass),
            MassSpec::Density(density) => ColliderMassProperties::Density(density),
        };
        let mut entity = commands.spawn((
            Name::new(spec.name.clone()),
            RigidBody::Dynamic,
            Collider::from(shape),
            mass,
            Transform::from_translation(spec.start.position).with_rotation(spec.start.rotation),
            Velocity {
                linear: spec.velocity,
                angular: spec.angular_velocity,
            },
            GuidanceGoal::new(spec.goal.position, spec.goal.rotation),
        ));
        if let Some(gains) = &spec.gains {
            let gains = gains.gains().map_err(|e| fail(field(), &e.to_string()))?;
            entity.insert(GuidanceGains(gains));
        }
        if let Some(limits) = spec.limits {
            entity.insert(GuidanceLimits(limits.limits()));
        }
        if spec.gravity_compensation {
            entity.insert(GravityCompensation);
        }
        entities.bodies.push(entity.id());
    }
    for (i, spec) in scenario.obstacles.iter().enumerate() {
        let shape = spec.shape.shared_shape().ok_or_else(|| {
            fail(
                format!("obstacles[{i}] (`{}`)", spec.name),
                "degenerate convex hull",
            )
        })?;
        let entity = commands.spawn((
            Name::new(spec.name.clone()),
            RigidBody::Fixed,
            Collider::from(shape),
            Transform::from_translation(spec.pose.position).with_rotation(spec.pose.rotation),
        ));
        entities.obstacles.push(entity.id());
    }
    Ok(entities)
}
