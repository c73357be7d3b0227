//! A leader flies a circle, turning at 0.05 rad/s, and eight followers hold a V in its
//! frame; at 120 s they re-form into a ring around it, crossing each other's paths. The
//! summary has the station errors and the closest any two bodies came.
//!
//! ```text
//! cargo run --release --example formation                   # a window
//! cargo run --release --example formation -- --headless     # target/formation/summary.json
//! cargo run --release --example formation -- --screenshot formation.png
//! cargo run --release --example formation -- --animation formation.gif
//! ```
//!
//! Window keys as in the truss demo: Space pause/resume, N single step, R restart, G gizmos,
//! T time ×1/×10; drag to orbit, scroll to zoom.

#[path = "demo/mod.rs"]
mod demo;

use std::process::ExitCode;

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use demo::{Clock, Demo, Focus, Measure, Orbit, Steer, Tint};
use hyperguide::prelude::*;

const RADIUS: f32 = 10.0;
const SPEED: f32 = 0.5;
/// When the V re-forms into a ring, s.
const RING_AT: f32 = 120.0;
/// Station errors count from this long after each formation is taken up, s.
const SETTLE: f32 = 40.0;

/// The V: four a side, 1.2 m apart, behind the leader (its +z is its heading).
fn v_slot(k: usize) -> Vec3 {
    let rank = (k % 4 + 1) as f32;
    let side = if k < 4 { 1.0 } else { -1.0 };
    Vec3::new(side * 1.2 * rank, 0.0, -1.2 * rank)
}

/// The ring: 3 m around the leader, the right side's four first.
fn ring_slot(k: usize) -> Vec3 {
    let angle = (22.5 + 45.0 * k as f32).to_radians();
    3.0 * Vec3::new(angle.sin(), 0.0, angle.cos())
}

#[derive(Component)]
struct Leader;

#[derive(Component)]
struct Slot(usize);

#[derive(Resource, Default)]
struct Formation {
    leader: Option<Entity>,
    ring: bool,
    /// The worst station error while each formation is held (V, ring), m.
    worst: [f32; 2],
    min_separation: f32,
    contact_steps: u64,
    safety_steps: u64,
}

fn spawn(world: &mut World) {
    // Facing its way: -z at the start.
    let facing = Quat::from_rotation_y(std::f32::consts::PI);
    let start = Vec3::new(RADIUS, 0.0, 0.0);
    let leader = world
        .spawn((
            Leader,
            Focus,
            RigidBody::KinematicVelocityBased,
            Velocity::zero(),
            Collider::ball(0.4),
            Tint(Color::srgb(0.25, 0.5, 0.95)),
            Transform::from_translation(start).with_rotation(facing),
        ))
        .id();
    for k in 0..8 {
        let offset = v_slot(k);
        world.spawn((
            Slot(k),
            RigidBody::Dynamic,
            Collider::ball(0.3),
            ColliderMassProperties::Mass(1.0),
            Transform::from_translation(start + facing * offset),
            GoalFollows::new(leader, Transform::from_translation(offset)),
        ));
    }
    world.insert_resource(Formation {
        leader: Some(leader),
        min_separation: f32::INFINITY,
        ..Formation::default()
    });
}

/// The leader circles the origin counter-clockwise seen from above, facing its way.
fn steer(
    clock: Res<Clock>,
    mut formation: ResMut<Formation>,
    mut leader: Query<&mut Velocity, With<Leader>>,
    mut followers: Query<(&Slot, &mut GoalFollows)>,
) {
    let rate = SPEED / RADIUS;
    let angle = rate * clock.time();
    for mut velocity in &mut leader {
        *velocity = Velocity {
            linear: SPEED * Vec3::new(-angle.sin(), 0.0, -angle.cos()),
            angular: Vec3::new(0.0, rate, 0.0),
        };
    }
    if clock.time() >= RING_AT && !formation.ring {
        formation.ring = true;
        for (slot, mut follows) in &mut followers {
            follows.offset = Transform::from_translation(ring_slot(slot.0));
        }
    }
}

fn measure(
    clock: Res<Clock>,
    mut formation: ResMut<Formation>,
    telemetry: Res<GuidanceTelemetry>,
    poses: Query<&Transform>,
    followers: Query<(&Slot, &Transform)>,
) {
    let report = &telemetry.report;
    formation.min_separation = formation.min_separation.min(report.min_separation);
    formation.contact_steps += u64::from(report.overlapping_pairs > 0);
    formation.safety_steps += u64::from(report.safety_active > 0);
    let t = clock.time();
    let held = (SETTLE..RING_AT).contains(&t) || t >= RING_AT + SETTLE;
    let Some(Ok(leader)) = formation.leader.map(|l| poses.get(l)) else {
        return;
    };
    if !held {
        return;
    }
    let ring = formation.ring;
    for (slot, pose) in &followers {
        let offset = if ring {
            ring_slot(slot.0)
        } else {
            v_slot(slot.0)
        };
        let station = leader.translation + leader.rotation * offset;
        let error = pose.translation.distance(station);
        let worst = &mut formation.worst[usize::from(ring)];
        *worst = worst.max(error);
    }
}

fn hud(world: &World) -> String {
    let f = world.resource::<Formation>();
    let shape = if f.ring { "ring" } else { "V" };
    let closest = if f.min_separation.is_finite() {
        format!("{:.3} m", f.min_separation)
    } else {
        "none within d0".to_owned()
    };
    format!(
        "formation: {shape}   worst station error V {:.4} m, ring {:.4} m   closest pair {closest}   contacts {}",
        f.worst[0], f.worst[1], f.contact_steps
    )
}

fn summary(world: &World) -> serde_json::Value {
    let f = world.resource::<Formation>();
    serde_json::json!({
        "leader": format!("a {RADIUS} m circle at {SPEED} m/s, turning at {} rad/s", SPEED / RADIUS),
        "followers": 8,
        "v_worst_station_error_m": f.worst[0],
        "ring_worst_station_error_m": f.worst[1],
        "closest_pair_m": f.min_separation.is_finite().then_some(f.min_separation),
        "safety_margin_m": Safety::default().margin,
        "contact_steps": f.contact_steps,
        "safety_active_steps": f.safety_steps,
    })
}

fn main() -> ExitCode {
    let demo = Demo {
        name: "formation",
        dt: 1.0 / 60.0,
        gravity: Vec3::ZERO,
        duration: 240.0,
        steps_per_frame: None,
        config: demo::ball_config(),
        camera: Orbit {
            focus: Vec3::ZERO,
            radius: 14.0,
            yaw: 0.4,
            pitch: -0.9,
        },
        spawn,
        hud,
        summary,
        done: |_| false,
        finish: demo::nothing_more,
    };
    demo::run(demo, |app| {
        app.add_systems(
            demo::PhysicsStep,
            (steer.in_set(Steer), measure.in_set(Measure)),
        );
    })
}
