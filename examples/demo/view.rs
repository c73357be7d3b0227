//! The window: shared meshes for the bodies (one mesh and one material per shape and
//! colour, so that bevy draws alike bodies as instances), an orbit camera, the HUD, the
//! keys, and the screenshot mode.

use std::collections::HashMap;

use bevy::gizmos::config::GizmoConfigStore;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
use bevy_rapier3d::prelude::{Collider, RigidBody};
use bevy_rapier3d::rapier::parry::shape::TypedShape;
use hyperguide::bevy::{GuidanceGoal, HyperguideDebugPlugin, HyperguideGizmos};

use super::{Args, Clock, Demo};

pub struct ViewPlugin;

impl Plugin for ViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(HyperguideDebugPlugin)
            .init_resource::<Palette>()
            .add_systems(Startup, setup)
            .add_systems(
                Update,
                (add_meshes, orbit, keys, hud, screenshot_when_done).after(super::advance),
            );
    }
}

const KEYS: &str = "Space pause/resume   N single step   R restart   G gizmos   T time x1/x10   mouse: drag to orbit, wheel to zoom";

/// A body's colour, instead of orange (guided) or grey (the rest).
#[derive(Component, Clone, Copy, Debug)]
pub struct Tint(pub Color);

/// The camera keeps this entity at the centre of the view.
#[derive(Component, Clone, Copy, Debug)]
pub struct Focus;

#[derive(Component)]
struct Hud;

/// The camera orbits `focus` at `radius`, with yaw and pitch in radians.
#[derive(Component, Clone, Copy, Debug)]
pub struct Orbit {
    pub focus: Vec3,
    pub radius: f32,
    pub yaw: f32,
    pub pitch: f32,
}

impl Orbit {
    fn transform(&self) -> Transform {
        let offset =
            Quat::from_euler(EulerRot::YXZ, self.yaw, self.pitch, 0.0) * Vec3::Z * self.radius;
        Transform::from_translation(self.focus + offset).looking_at(self.focus, Vec3::Y)
    }
}

fn setup(mut commands: Commands, demo: Res<Demo>) {
    let orbit = demo.camera;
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

/// One mesh per shape and one material per colour, shared by every body that has them.
#[derive(Resource, Default)]
struct Palette {
    meshes: HashMap<[u32; 4], Handle<Mesh>>,
    materials: HashMap<[u32; 3], Handle<StandardMaterial>>,
}

/// Colliders that have no mesh yet: whether they are guided, and their tint.
type Unmeshed = (With<Collider>, Without<Mesh3d>);
type NewShape<'a> = (Entity, &'a Collider, Has<GuidanceGoal>, Option<&'a Tint>);

fn add_meshes(
    mut commands: Commands,
    new: Query<NewShape, Unmeshed>,
    mut palette: ResMut<Palette>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (entity, collider, guided, tint) in &new {
        let key = shape_key(collider);
        let mesh = palette
            .meshes
            .entry(key)
            .or_insert_with(|| meshes.add(mesh_of(collider)))
            .clone();
        let color = tint.map_or(
            if guided {
                Color::srgb(0.95, 0.55, 0.2)
            } else {
                Color::srgb(0.5, 0.5, 0.55)
            },
            |t| t.0,
        );
        let rgb = color.to_srgba();
        let material = palette
            .materials
            .entry([rgb.red, rgb.green, rgb.blue].map(f32::to_bits))
            .or_insert_with(|| {
                materials.add(StandardMaterial {
                    base_color: color,
                    perceptual_roughness: 0.6,
                    ..default()
                })
            })
            .clone();
        commands
            .entity(entity)
            .insert((Mesh3d(mesh), MeshMaterial3d(material)));
    }
}

/// What tells one shape from another: kind and dimensions (other shapes are drawn as
/// their bounding boxes).
fn shape_key(collider: &Collider) -> [u32; 4] {
    match collider.raw.as_typed_shape() {
        TypedShape::Cuboid(c) => {
            let h = c.half_extents;
            [0, h.x.to_bits(), h.y.to_bits(), h.z.to_bits()]
        }
        TypedShape::Ball(b) => [1, b.radius.to_bits(), 0, 0],
        TypedShape::Capsule(c) => [2, c.radius.to_bits(), c.half_height().to_bits(), 0],
        _ => {
            let e = collider.raw.compute_local_aabb().extents();
            [3, e.x.to_bits(), e.y.to_bits(), e.z.to_bits()]
        }
    }
}

fn mesh_of(collider: &Collider) -> Mesh {
    match collider.raw.as_typed_shape() {
        TypedShape::Cuboid(c) => Cuboid::from_size(2.0 * c.half_extents).into(),
        // Few triangles: a thousand of them render in software too.
        TypedShape::Ball(b) => Sphere::new(b.radius)
            .mesh()
            .ico(2)
            .expect("subdivisions 2 are within the limit"),
        TypedShape::Capsule(c) => Capsule3d::new(c.radius, 2.0 * c.half_height()).into(),
        _ => Cuboid::from_size(collider.raw.compute_local_aabb().extents()).into(),
    }
}

fn orbit(
    mut camera: Query<(&mut Orbit, &mut Transform), Without<Focus>>,
    focus: Query<&Transform, With<Focus>>,
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
) {
    let Ok((mut orbit, mut transform)) = camera.single_mut() else {
        return;
    };
    if let Ok(focus) = focus.single() {
        orbit.focus = focus.translation;
    }
    if buttons.pressed(MouseButton::Left) {
        orbit.yaw -= motion.delta.x * 0.005;
        orbit.pitch = (orbit.pitch - motion.delta.y * 0.005).clamp(-1.5, 1.5);
    }
    orbit.radius = (orbit.radius * (1.0 - scroll.delta.y * 0.1)).clamp(2.0, 400.0);
    *transform = orbit.transform();
}

fn keys(
    input: Res<ButtonInput<KeyCode>>,
    mut clock: ResMut<Clock>,
    mut store: ResMut<GizmoConfigStore>,
    mut commands: Commands,
    bodies: Query<Entity, With<RigidBody>>,
    args: Res<Args>,
) {
    if args.taking_pictures() {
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
        for entity in &bodies {
            commands.entity(entity).despawn();
        }
        clock.restart();
        commands.queue(|world: &mut World| {
            let spawn = world.resource::<Demo>().spawn;
            spawn(world);
        });
    }
}

fn hud(world: &mut World) {
    let lines = {
        let (demo, clock) = (world.resource::<Demo>(), world.resource::<Clock>());
        let speed = match (clock.finished, clock.paused, clock.speed) {
            (true, _, _) => "done".to_owned(),
            (false, true, _) => "paused".to_owned(),
            (false, false, Some(s)) => format!("x{s}"),
            (false, false, None) => "as fast as possible".to_owned(),
        };
        format!(
            "{}   t = {:6.1} s ({speed})\n{}\n{KEYS}",
            demo.name,
            clock.time(),
            (demo.hud)(world),
        )
    };
    let mut text = world.query_filtered::<&mut Text, With<Hud>>();
    if let Ok(mut text) = text.single_mut(world) {
        text.0 = lines;
    }
}

/// In screenshot mode: once done, and the renderer has had 30 frames and 3 s to compile
/// its pipelines for the new meshes (asynchronously: until then it draws without them),
/// save the window and exit.
fn screenshot_when_done(
    mut commands: Commands,
    args: Res<Args>,
    clock: Res<Clock>,
    time: Res<Time<bevy::time::Real>>,
    mut since_done: Local<Option<(f32, u32)>>,
    mut taken: Local<bool>,
) {
    let Some(path) = args.screenshot.clone() else {
        return;
    };
    if *taken || !clock.finished {
        return;
    }
    let now = time.elapsed_secs();
    let (done_at, frames) = since_done.get_or_insert((now, 0));
    *frames += 1;
    if now - *done_at < 3.0 || *frames < 30 {
        return;
    }
    *taken = true;
    let mut save = save_to_disk(path);
    commands.spawn(Screenshot::primary_window()).observe(
        move |captured: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
            save(captured);
            exit.write(AppExit::Success);
        },
    );
}
