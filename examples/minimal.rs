//! The README's bevy quick start: a beam flies to its goal under bevy_rapier's default
//! gravity, held up by `GravityCompensation`, drawn by both debug renders.
//!
//! ```text
//! cargo run --release --example minimal
//! ```

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use hyperguide::prelude::*;

fn main() -> AppExit {
    App::new()
        .add_plugins((
            DefaultPlugins,
            RapierDebugRenderPlugin::default(),
            HyperguideDebugPlugin,
        ))
        .add_plugins(quick_start)
        .add_systems(Startup, camera_and_light)
        .run()
}

/// Everything but the window: physics, guidance, the beam, and a line when it arrives.
pub fn quick_start(app: &mut App) {
    app.add_plugins((
        // Gravity is bevy_rapier's default, -9.81 m/s² along y.
        RapierPhysicsPlugin::<NoUserData>::default(),
        HyperguidePlugin::default(),
    ))
    .add_systems(Startup, spawn_beam)
    .add_systems(Update, say_when_arrived);
}

fn spawn_beam(mut commands: Commands) {
    commands.spawn((
        RigidBody::Dynamic,
        Collider::cuboid(1.5, 0.1, 0.1),
        Transform::default(),
        // The guidance holds the beam up against gravity and flies it to its goal.
        GravityCompensation,
        GuidanceGoal::new(Vec3::new(4.0, 1.0, 0.0), Quat::from_rotation_y(1.0)),
    ));
}

fn say_when_arrived(mut arrived: MessageReader<BodyConverged>) {
    for BodyConverged(entity) in arrived.read() {
        info!("{entity} arrived at its goal");
    }
}

fn camera_and_light(mut commands: Commands) {
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(2.0, 3.0, 10.0).looking_at(Vec3::new(2.0, 0.5, 0.0), Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight::default(),
        Transform::from_xyz(4.0, 8.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}
