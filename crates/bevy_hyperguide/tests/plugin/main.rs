//! The bevy plugin's tests, in one binary: headless `MinimalPlugins` apps with a manual
//! time step, as bevy_rapier's and avian's own tests run.

mod arrive;
mod bevy_plugin;
mod bevy_truss;
mod defects;
mod docking;
mod follow;
mod paths;
mod reflect;
mod scenario_asset;
mod settings;
mod status;

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{GuidanceGoal, HyperguidePlugin};
use bevy_rapier3d::prelude::{
    Collider, NoUserData, RapierConfiguration, RapierPhysicsPlugin, RigidBody,
};

/// Spawns a dynamic ball of radius 0.25 m at `at`, guided to `goal`.
fn guided_ball(world: &mut World, at: Vec3, goal: Vec3) -> Entity {
    world
        .spawn((
            RigidBody::Dynamic,
            Collider::ball(0.25),
            Transform::from_translation(at),
            GuidanceGoal::new(goal, Quat::IDENTITY),
        ))
        .id()
}

/// A headless app with bevy_rapier and the plugin in their default schedule, stepping
/// 1/60 s per update.
fn headless_app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        RapierPhysicsPlugin::<NoUserData>::default(),
        HyperguidePlugin::default(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 60.0,
    )));
    app
}

/// Runs the first update, which creates rapier's context, and turns its gravity off: the
/// tests' scenes are in free space from then on.
fn start_in_free_space(app: &mut App) {
    app.update();
    let world = app.world_mut();
    world
        .query::<&mut RapierConfiguration>()
        .single_mut(world)
        .expect("bevy_rapier's default context")
        .gravity = Vec3::ZERO;
}
