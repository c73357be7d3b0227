//! What the window draws over the scene, for a sense of motion and scale: a ground grid
//! below the bodies, a trail behind each guided body over the last eighth of the run, and
//! captions that follow the bodies they name.

use std::collections::{HashMap, VecDeque};
use std::f32::consts::FRAC_PI_2;

use bevy::prelude::*;
use bevy_rapier3d::prelude::RigidBody;
use hyperguide::bevy::GuidanceGoal;

use super::{Clock, Demo, Orbit, Tint};

/// Trails for at most this many bodies (the swarm has a thousand), each of at most
/// `TRAIL_POINTS` points.
const TRAILS: usize = 64;
const TRAIL_POINTS: usize = 120;

/// A caption drawn beside this entity, following it on screen.
#[derive(Component, Clone, Debug)]
pub struct Caption(pub String);

pub struct OverlayPlugin;

impl Plugin for OverlayPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Trails>()
            .init_resource::<Ground>()
            .add_systems(
                Update,
                (find_ground, draw_ground, draw_trails, place_captions).after(super::advance),
            );
    }
}

/// The height of the ground grid, found once the scene is spawned.
#[derive(Resource, Default)]
struct Ground(Option<f32>);

/// Half a metre below the lowest body of the scene as spawned.
fn find_ground(mut ground: ResMut<Ground>, bodies: Query<&Transform, With<RigidBody>>) {
    if ground.0.is_none() {
        ground.0 = bodies
            .iter()
            .map(|t| t.translation.y)
            .reduce(f32::min)
            .map(|y| y - 0.5);
    }
}

/// A 1 m grid, 60 m across, under the camera's focus.
fn draw_ground(mut gizmos: Gizmos, ground: Res<Ground>, camera: Query<&Orbit>) {
    let (Some(y), Ok(orbit)) = (ground.0, camera.single()) else {
        return;
    };
    let centre = Vec3::new(orbit.focus.x.round(), y, orbit.focus.z.round());
    gizmos.grid(
        Isometry3d::new(centre, Quat::from_rotation_x(-FRAC_PI_2)),
        UVec2::splat(60),
        Vec2::splat(1.0),
        Color::srgba(0.6, 0.6, 0.65, 0.35),
    );
}

/// Each guided body's recent positions, with the simulated time of each.
#[derive(Resource, Default)]
struct Trails(HashMap<Entity, VecDeque<(f32, Vec3)>>);

/// Samples the guided bodies' positions as simulated time goes on, and draws each trail,
/// fading toward its oldest end.
fn draw_trails(
    mut gizmos: Gizmos,
    mut trails: ResMut<Trails>,
    clock: Res<Clock>,
    demo: Res<Demo>,
    bodies: Query<(Entity, &GlobalTransform, Option<&Tint>), With<GuidanceGoal>>,
) {
    let length = demo.duration / 8.0;
    let now = clock.time();
    let trails = &mut trails.0;
    trails.retain(|&entity, _| bodies.contains(entity));
    for (entity, pose, tint) in bodies.iter().take(TRAILS) {
        let trail = trails.entry(entity).or_default();
        // Restarted (R): the old trail is from another run.
        if trail.back().is_some_and(|&(t, _)| t > now) {
            trail.clear();
        }
        if trail
            .back()
            .is_none_or(|&(t, _)| now - t >= length / TRAIL_POINTS as f32)
        {
            trail.push_back((now, pose.translation()));
        }
        while trail.front().is_some_and(|&(t, _)| now - t > length) {
            trail.pop_front();
        }
        let colour = tint
            .map_or(Color::srgb(1.0, 0.55, 0.1), |t| t.0)
            .to_linear();
        let points = trail.iter().map(|&(t, p)| {
            let fade = 1.0 - (now - t) / length;
            (p, colour.with_alpha(0.15 + 0.75 * fade))
        });
        gizmos.linestrip_gradient(points);
    }
}

/// Puts each caption's text beside its entity, where the camera sees it, and takes the
/// text away with the entity.
fn place_captions(
    mut commands: Commands,
    mut texts: Local<HashMap<Entity, Entity>>,
    captions: Query<(Entity, &Caption, &GlobalTransform)>,
    camera: Query<(&Camera, &GlobalTransform)>,
    mut nodes: Query<&mut Node>,
) {
    let Ok((camera, camera_pose)) = camera.single() else {
        return;
    };
    texts.retain(|&entity, &mut text| {
        let alive = captions.contains(entity);
        if !alive {
            commands.entity(text).despawn();
        }
        alive
    });
    for (entity, caption, pose) in &captions {
        let text = *texts.entry(entity).or_insert_with(|| {
            commands
                .spawn((
                    Text::new(caption.0.clone()),
                    TextFont::from_font_size(15.0),
                    TextColor(Color::WHITE),
                    Node {
                        position_type: PositionType::Absolute,
                        ..default()
                    },
                ))
                .id()
        });
        let at = pose.translation() + 0.45 * Vec3::Y;
        if let (Ok(mut node), Ok(screen)) = (
            nodes.get_mut(text),
            camera.world_to_viewport(camera_pose, at),
        ) {
            node.left = Val::Px(screen.x + 8.0);
            node.top = Val::Px(screen.y - 8.0);
        }
    }
}
