//! A patrol through a cluttered room: a guard flies a looped `GuidancePath` of six
//! waypoints round the furniture, passing every corner without stopping; a second guard
//! walks the same loop the other way, and the two make way for each other. The summary
//! has the laps, the slowest corner and the closest pass.
//!
//! ```text
//! cargo run --release --example patrol                    # a window
//! cargo run --release --example patrol -- --headless      # no window; target/patrol/summary.json
//! cargo run --release --example patrol -- --screenshot patrol.png
//! cargo run --release --example patrol -- --animation patrol.gif
//! ```

#[path = "demo/mod.rs"]
mod demo;

use std::process::ExitCode;

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use demo::{Demo, Measure, Orbit, Tint};
use hyperguide::prelude::*;

/// The loop round the room, m: six waypoints, four of them right-angled corners.
const LOOP: [Vec3; 6] = [
    Vec3::new(-6.0, 0.0, -4.0),
    Vec3::new(0.0, 0.0, -4.0),
    Vec3::new(6.0, 0.0, -4.0),
    Vec3::new(6.0, 0.0, 4.0),
    Vec3::new(0.0, 0.0, 4.0),
    Vec3::new(-6.0, 0.0, 4.0),
];

#[derive(Resource, Default)]
struct Patrol {
    /// Waypoints passed, per guard, with the guard's speed there.
    passed: [Vec<(usize, f32)>; 2],
    min_separation: f32,
    contact_steps: u64,
}

fn spawn(world: &mut World) {
    // Furniture inside the loop and beside it: a table in the middle, two cabinets a metre
    // from the path, a pillar inside a corner. The path goes round them, as a navmesh's
    // would.
    for (centre, half) in [
        (Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.5, 1.5)),
        (Vec3::new(-3.0, 0.0, -2.6), Vec3::new(0.6, 0.8, 0.4)),
        (Vec3::new(3.0, 0.0, 2.6), Vec3::new(0.6, 0.8, 0.4)),
        (Vec3::new(4.5, 0.0, 0.0), Vec3::new(0.3, 1.0, 0.3)),
    ] {
        world.spawn((
            RigidBody::Fixed,
            Collider::cuboid(half.x, half.y, half.z),
            Transform::from_translation(centre),
        ));
    }
    let guard = |world: &mut World, start: usize, reversed: bool, tint: Color| {
        let mut waypoints: Vec<Vec3> = LOOP.to_vec();
        if reversed {
            waypoints.reverse();
        }
        waypoints.rotate_left(start);
        world
            .spawn((
                RigidBody::Dynamic,
                Collider::capsule_y(0.3, 0.25),
                ColliderMassProperties::Mass(60.0),
                Transform::from_translation(waypoints[0]),
                Velocity::default(),
                GuidanceGains(
                    Tuning::game(1.5)
                        .gains_without_overshoot()
                        .expect("critically damped"),
                ),
                GuidanceLimits(ActuatorLimits {
                    max_force: 60.0 * 4.0 * 1.5,
                    max_torque: 60.0,
                }),
                GuidancePath::from(waypoints).looped().with_lookahead(1.5),
                Tint(tint),
            ))
            .observe(
                move |reached: On<WaypointReached>,
                      speeds: Query<&Velocity>,
                      mut patrol: ResMut<Patrol>| {
                    let speed = speeds
                        .get(reached.entity)
                        .map_or(0.0, |v| v.linear.length());
                    patrol.passed[usize::from(reversed)].push((reached.index, speed));
                },
            )
            .id()
    };
    guard(world, 0, false, Color::srgb(0.95, 0.55, 0.2));
    guard(world, 0, true, Color::srgb(0.25, 0.5, 0.95));
    world.insert_resource(Patrol {
        min_separation: f32::INFINITY,
        ..Patrol::default()
    });
}

fn measure(mut patrol: ResMut<Patrol>, telemetry: Res<GuidanceTelemetry>) {
    let report = &telemetry.report;
    patrol.min_separation = patrol.min_separation.min(report.min_separation);
    patrol.contact_steps += u64::from(report.overlapping_pairs > 0);
}

fn hud(world: &World) -> String {
    let patrol = world.resource::<Patrol>();
    format!(
        "waypoints passed: {} and {}   closest pass {:.3} m",
        patrol.passed[0].len(),
        patrol.passed[1].len(),
        patrol.min_separation
    )
}

fn summary(world: &World) -> serde_json::Value {
    let patrol = world.resource::<Patrol>();
    let slowest = patrol
        .passed
        .iter()
        .flatten()
        .map(|p| p.1)
        .fold(f32::INFINITY, f32::min);
    serde_json::json!({
        "cruise_m_s": 1.5,
        "waypoints_passed": [patrol.passed[0].len(), patrol.passed[1].len()],
        "laps": [patrol.passed[0].len() / LOOP.len(), patrol.passed[1].len() / LOOP.len()],
        "slowest_corner_m_s": slowest.is_finite().then_some(slowest),
        "closest_pair_m": patrol.min_separation.is_finite().then_some(patrol.min_separation),
        "contact_steps": patrol.contact_steps,
    })
}

fn main() -> ExitCode {
    let demo = Demo {
        name: "patrol",
        dt: 1.0 / 60.0,
        gravity: Vec3::ZERO,
        duration: 120.0,
        steps_per_frame: None,
        config: GuidanceConfig::default(),
        camera: Orbit {
            focus: Vec3::ZERO,
            radius: 18.0,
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
        app.add_systems(demo::PhysicsStep, measure.in_set(Measure));
    })
}
