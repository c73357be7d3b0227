//! Scenario files as bevy assets: load a scene with the `AssetServer`, and edit the file
//! while the game runs.

use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;
use bevy_rapier3d::prelude::RapierConfiguration;
use hyperguide_rapier::scenario::{MassSpec, ResolvedScenario, Scenario, ScenarioError, ShapeSpec};

use super::{body_components, spawn_obstacles, spawn_scenario};
use crate::components::GravityCompensation;
use crate::state::{GuidanceSettings, GuidanceState};

/// A scenario file (`*.scenario.json`, `*.scenario.ron`), read and resolved: a file that
/// does not parse or cannot be built fails to load, with the error naming the file, the
/// line and the field.
#[derive(Asset, TypePath, Clone)]
pub struct ScenarioAsset {
    /// The scenario as the file describes it.
    pub scenario: Scenario,
    /// What it resolved to.
    pub resolved: ResolvedScenario,
}

/// Reads `*.scenario.json` and `*.scenario.ron` files into [`ScenarioAsset`]s.
#[derive(Default, TypePath)]
pub struct ScenarioLoader;

impl AssetLoader for ScenarioLoader {
    type Asset = ScenarioAsset;
    type Settings = ();
    type Error = ScenarioError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _: &(),
        context: &mut LoadContext<'_>,
    ) -> Result<ScenarioAsset, ScenarioError> {
        let file = context.path().to_string();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|source| ScenarioError::Io {
                file: file.clone(),
                source,
            })?;
        let text = String::from_utf8(bytes).map_err(|e| ScenarioError::Io {
            file: file.clone(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        })?;
        let scenario = Scenario::from_file_text(&text, &file)?;
        let resolved = scenario.resolve()?;
        Ok(ScenarioAsset { scenario, resolved })
    }

    fn extensions(&self) -> &[&str] {
        &["scenario.json", "scenario.ron"]
    }
}

/// Spawns the scene of a [`ScenarioAsset`] once it loads, and brings it up to date each
/// time the asset changes: with bevy's `file_watcher` feature, each time the file is saved.
///
/// On a change, bodies that are still the same (the same names, shapes and masses, in
/// the same order) keep flying from where they are, toward their new goals with their new
/// gains, limits and gravity compensation; otherwise the scene's bodies are spawned
/// afresh. The obstacles are spawned afresh, and the guidance-wide settings the plugin
/// can change while it runs (safety, escape, deflection, tolerances, and the world's
/// gravity) are handed over. A change of `dt`, barrier or obstacle model needs a restart
/// (the last two are logged). A file that fails to load leaves the scene as it was (bevy logs why).
///
/// The entities it spawned are in the entity's [`ScenarioSceneEntities`].
#[derive(Component, Clone, Debug)]
#[require(ScenarioSceneEntities)]
pub struct ScenarioScene(pub Handle<ScenarioAsset>);

/// The entities a [`ScenarioScene`] spawned: one per scenario body, in order, and one per
/// obstacle.
#[derive(Component, Clone, Debug, Default)]
pub struct ScenarioSceneEntities {
    /// One per [`Scenario::bodies`], in order.
    pub bodies: Vec<Entity>,
    /// One per [`Scenario::obstacles`], in order.
    pub obstacles: Vec<Entity>,
}

/// Registers [`ScenarioAsset`] and its loader, and keeps every [`ScenarioScene`] up to
/// date. Add it after the asset plugin (in `DefaultPlugins`) and [`HyperguidePlugin`](crate::HyperguidePlugin).
pub struct ScenarioAssetPlugin;

impl Plugin for ScenarioAssetPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<ScenarioAsset>()
            .init_asset_loader::<ScenarioLoader>()
            .add_systems(Update, update_scenario_scenes);
    }
}

/// The scene entities whose asset loaded or changed this frame, brought up to date.
fn update_scenario_scenes(
    mut commands: Commands,
    mut events: MessageReader<AssetEvent<ScenarioAsset>>,
    assets: Res<Assets<ScenarioAsset>>,
    mut scenes: Query<(
        &ScenarioScene,
        &mut ScenarioSceneEntities,
        Option<&SpawnedFrom>,
        Entity,
    )>,
    mut settings: ResMut<GuidanceSettings>,
    state: Res<GuidanceState>,
    mut rapier: Query<&mut RapierConfiguration>,
) {
    let changed: Vec<AssetId<ScenarioAsset>> = events
        .read()
        .filter_map(|event| match *event {
            AssetEvent::LoadedWithDependencies { id } | AssetEvent::Modified { id } => Some(id),
            _ => None,
        })
        .collect();
    for (scene, mut entities, spawned_from, entity) in &mut scenes {
        let Some(asset) = changed
            .contains(&scene.0.id())
            .then(|| assets.get(&scene.0))
            .flatten()
        else {
            continue;
        };
        let bodies = SpawnedFrom::of(&asset.scenario);
        let same_bodies = spawned_from == Some(&bodies);
        if same_bodies {
            retune_bodies(&mut commands, &entities, &asset.resolved);
            for &obstacle in &entities.obstacles {
                commands.entity(obstacle).despawn();
            }
            entities.obstacles = spawn_obstacles(&mut commands, &asset.resolved);
        } else {
            for &old in entities.bodies.iter().chain(&entities.obstacles) {
                commands.entity(old).despawn();
            }
            let spawned = spawn_scenario(&mut commands, &asset.resolved);
            (entities.bodies, entities.obstacles) = (spawned.bodies, spawned.obstacles);
        }
        commands.entity(entity).insert(bodies);
        settings.set_if_neq(GuidanceSettings::of(&asset.resolved.config));
        warn_of_restart(&asset.resolved, &state, &asset.scenario.name);
        for mut configuration in &mut rapier {
            configuration.gravity = asset.scenario.gravity;
        }
    }
}

/// What makes a scene's bodies the same bodies: each one's name, shape and mass, in order.
#[derive(Component, Clone, Debug, PartialEq)]
struct SpawnedFrom(Vec<(String, ShapeSpec, MassSpec)>);

impl SpawnedFrom {
    fn of(scenario: &Scenario) -> Self {
        Self(
            scenario
                .bodies
                .iter()
                .map(|b| (b.name.clone(), b.shape.clone(), b.mass))
                .collect(),
        )
    }
}

/// New goals and settings for the scene's bodies, where they are.
fn retune_bodies(
    commands: &mut Commands,
    entities: &ScenarioSceneEntities,
    scenario: &ResolvedScenario,
) {
    for (&entity, body) in entities.bodies.iter().zip(&scenario.bodies) {
        let mut entity = commands.entity(entity);
        entity.insert(body_components(body));
        if body.settings.gravity_compensation {
            entity.insert(GravityCompensation);
        } else {
            entity.remove::<GravityCompensation>();
        }
    }
}

/// Logs the changes the running guidance cannot take.
fn warn_of_restart(scenario: &ResolvedScenario, state: &GuidanceState, name: &str) {
    let running = state.guidance().config();
    if running.barrier != scenario.config.barrier
        || running.obstacle_model != scenario.config.obstacle_model
    {
        warn!("scenario `{name}`: its barrier or obstacle model changed; that takes a restart");
    }
}
