//! The window: meshes for the bodies, an orbit camera, the HUD, the keys, and the
//! screenshot mode.

use bevy::gizmos::config::GizmoConfigStore;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
use bevy_rapier3d::prelude::{Collider, RigidBody};
use bevy_rapier3d::rapier::parry::shape::TypedShape;
use hyperguide::bevy::{
    GuidanceGoal, GuidanceTelemetry, HyperguideDebugPlugin, HyperguideGizmos, ScenarioEntities,
    ScenarioResource, spawn_scenario,
};

use super::record::{Recording, restart, stalled_now};
use super::{Args, Clock};

pub struct ViewPlugin;

impl Plugin for ViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(HyperguideDebugPlugin)
            .add_systems(Startup, setup)
            .add_systems(
                Update,
                (add_meshes, orbit, keys, hud, screenshot_when_assembled).after(super::advance),
            );
    }
}

const KEYS: &str = "Space pause/resume   N single step   R restart   G gizmos   T time x1/x10   mouse: drag to orbit, wheel to zoom";

#[derive(Component)]
struct Hud;

/// Orbits `focus` at `radius`, with yaw and pitch in radians.
#[derive(Component)]
struct Orbit {
    focus: Vec3,
    radius: f32,
    yaw: f32,
    pitch: f32,
}

impl Orbit {
    fn transform(&self) -> Transform {
        let offset =
            Quat::from_euler(EulerRot::YXZ, self.yaw, self.pitch, 0.0) * Vec3::Z * self.radius;
        Transform::from_translation(self.focus + offset).looking_at(self.focus, Vec3::Y)
    }
}

fn setup(mut commands: Commands, args: Res<Args>) {
    // Framing the truss (x 0..8, y 0..3.5) and the start line at y = -10; the screenshot,
    // taken once assembled, frames the truss alone.
    let orbit = if args.screenshot.is_some() {
        Orbit {
            focus: Vec3::new(4.0, 1.7, 0.0),
            radius: 10.0,
            yaw: 0.3,
            pitch: -0.2,
        }
    } else {
        Orbit {
            focus: Vec3::new(4.0, -3.0, 0.0),
            radius: 20.0,
            yaw: 0.35,
            pitch: -0.25,
        }
    };
    commands.spawn((Camera3d::default(), orbit.transform(), orbit));
    commands.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(6.0, 12.0, 10.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 2500.0,
            ..default()
        },
        Transform::from_xyz(-8.0, -4.0, -6.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Hud,
        Text::new(""),
        TextFont {
            font_size: FontSize::Px(16.0),
            ..default()
        },
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(10.0),
            left: Val::Px(12.0),
            ..default()
        },
    ));
}

/// Rigid bodies that have no mesh yet.
type Unmeshed = (With<RigidBody>, Without<Mesh3d>);

/// Gives every new collider a mesh of its shape: orange for guided bodies, grey for
/// obstacles.
fn add_meshes(
    mut commands: Commands,
    new: Query<(Entity, &Collider, Has<GuidanceGoal>), Unmeshed>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (entity, collider, guided) in &new {
        let mesh = match collider.raw.as_typed_shape() {
            TypedShape::Cuboid(c) => meshes.add(Cuboid::from_size(2.0 * c.half_extents)),
            TypedShape::Ball(b) => meshes.add(Sphere::new(b.radius)),
            TypedShape::Capsule(c) => meshes.add(Capsule3d::new(c.radius, 2.0 * c.half_height())),
            _ => meshes.add(Cuboid::from_size(
                collider.raw.compute_local_aabb().extents(),
            )),
        };
        let color = if guided {
            Color::srgb(0.95, 0.55, 0.2)
        } else {
            Color::srgb(0.5, 0.5, 0.55)
        };
        commands.entity(entity).insert((
            Mesh3d(mesh),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: color,
                perceptual_roughness: 0.6,
                ..default()
            })),
        ));
    }
}

fn orbit(
    mut camera: Query<(&mut Orbit, &mut Transform)>,
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
) {
    let Ok((mut orbit, mut transform)) = camera.single_mut() else {
        return;
    };
    if buttons.pressed(MouseButton::Left) {
        orbit.yaw -= motion.delta.x * 0.005;
        orbit.pitch = (orbit.pitch - motion.delta.y * 0.005).clamp(-1.5, 1.5);
    }
    orbit.radius = (orbit.radius * (1.0 - scroll.delta.y * 0.1)).clamp(2.0, 200.0);
    *transform = orbit.transform();
}

#[expect(clippy::too_many_arguments, reason = "a bevy system's parameters")]
fn keys(
    input: Res<ButtonInput<KeyCode>>,
    mut clock: ResMut<Clock>,
    mut store: ResMut<GizmoConfigStore>,
    mut commands: Commands,
    mut recording: ResMut<Recording>,
    entities: Res<ScenarioEntities>,
    scenario: Res<ScenarioResource>,
    args: Res<Args>,
) {
    if args.screenshot.is_some() {
        return;
    }
    if input.just_pressed(KeyCode::Space) {
        clock.paused = !clock.paused;
    }
    if input.just_pressed(KeyCode::KeyN) {
        clock.paused = true;
        clock.single_steps += 1;
    }
    if input.just_pressed(KeyCode::KeyT) {
        clock.speed = Some(if clock.speed == Some(1.0) { 10.0 } else { 1.0 });
    }
    if input.just_pressed(KeyCode::KeyG) {
        let (config, _) = store.config_mut::<HyperguideGizmos>();
        config.enabled = !config.enabled;
    }
    if input.just_pressed(KeyCode::KeyR) {
        for &entity in entities.bodies.iter().chain(&entities.obstacles) {
            commands.entity(entity).despawn();
        }
        let fresh = spawn_scenario(&mut commands, &scenario.resolved);
        commands.insert_resource(fresh);
        restart(&mut recording);
        clock.steps = 0;
        clock.owed = 0.0;
    }
}

fn hud(
    mut text: Query<&mut Text, With<Hud>>,
    telemetry: Res<GuidanceTelemetry>,
    recording: Res<Recording>,
    clock: Res<Clock>,
    scenario: Res<ScenarioResource>,
    names: Query<&Name>,
) {
    let Ok(mut text) = text.single_mut() else {
        return;
    };
    let report = &telemetry.report;
    let stalled = stalled_now(&telemetry, &names);
    let status = if recording.assembled() {
        "assembled".to_owned()
    } else if !stalled.is_empty() {
        format!("stalled: {}", stalled.join(", "))
    } else {
        "assembling".to_owned()
    };
    let speed = match (clock.paused, clock.speed) {
        (true, _) => "paused".to_owned(),
        (false, Some(s)) => format!("x{s}"),
        (false, None) => "as fast as possible".to_owned(),
    };
    let separation = if report.min_separation.is_finite() {
        format!("{:.3} m", report.min_separation)
    } else {
        format!("> {:.2} m", scenario.scenario.barrier.influence())
    };
    text.0 = format!(
        "{}   t = {:6.1} s ({speed})\nW = {:.5}   min separation {separation}   status: {status}\n{KEYS}",
        scenario.scenario.name,
        recording.time(f64::from(scenario.scenario.dt)),
        report.w,
    );
}

/// In screenshot mode: once assembled, save the window and exit.
fn screenshot_when_assembled(
    mut commands: Commands,
    args: Res<Args>,
    recording: Res<Recording>,
    mut clock: ResMut<Clock>,
    mut taken: Local<bool>,
) {
    let Some(path) = args.screenshot.clone() else {
        return;
    };
    if *taken || !(recording.assembled() || clock.finished()) {
        return;
    }
    *taken = true;
    // Hold the scene still while the frame is captured.
    clock.paused = true;
    let mut save = save_to_disk(path);
    commands.spawn(Screenshot::primary_window()).observe(
        move |captured: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
            save(captured);
            exit.write(AppExit::Success);
        },
    );
}
