//! Two bodies keep station behind a target that flies a figure-eight and turns to face its
//! way: one with the target's motion as feed-forward (`GoalFollows`, the default), one
//! with its pose alone. The summary has both tracking errors.
//!
//! ```text
//! cargo run --release --example follow                    # a window
//! cargo run --release --example follow -- --headless      # no window; target/follow/summary.json
//! cargo run --release --example follow -- --screenshot follow.png
//! cargo run --release --example follow -- --animation follow.gif
//! ```
//!
//! Window keys as in the truss demo: Space pause/resume, N single step, R restart, G gizmos,
//! T time ×1/×10; drag to orbit, scroll to zoom.

#[path = "demo/mod.rs"]
mod demo;

use std::process::ExitCode;

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use demo::{Caption, Clock, Demo, Focus, Measure, Orbit, Steer, Tint};
use hyperguide::prelude::*;

/// The figure-eight: `(A sin θ, 0, B sin 2θ)` with `θ = ω t`, at 0.42–0.59 m/s.
const A: f32 = 6.0;
const B: f32 = 3.0;
const OMEGA: f32 = 0.07;
/// Errors are counted from here on, once the followers have caught up, s.
const SETTLED: f32 = 60.0;

/// Where the followers keep station, in the target's frame (its +z is its heading).
const WITH: Vec3 = Vec3::new(1.5, 0.0, -1.5);
const WITHOUT: Vec3 = Vec3::new(-1.5, 0.0, -1.5);

#[derive(Component)]
struct Target;

#[derive(Resource, Default)]
struct Tracking {
    target: Option<Entity>,
    followers: [Option<Entity>; 2],
    /// Station errors since `SETTLED`, with and without feed-forward, m.
    errors: [Vec<f32>; 2],
    min_separation: f32,
    contact_steps: u64,
}

/// The target's velocity and heading rate at time `t`.
fn flight(t: f32) -> (Vec3, f32, Vec3) {
    let theta = OMEGA * t;
    let velocity = OMEGA * Vec3::new(A * theta.cos(), 0.0, 2.0 * B * (2.0 * theta).cos());
    let accel = OMEGA * OMEGA * Vec3::new(-A * theta.sin(), 0.0, -4.0 * B * (2.0 * theta).sin());
    let heading = velocity.x.atan2(velocity.z);
    let turn = (velocity.z * accel.x - velocity.x * accel.z) / velocity.length_squared();
    (velocity, heading, Vec3::new(0.0, turn, 0.0))
}

fn spawn(world: &mut World) {
    let (_, heading, _) = flight(0.0);
    let facing = Quat::from_rotation_y(heading);
    let target = world
        .spawn((
            Target,
            Focus,
            RigidBody::KinematicVelocityBased,
            Velocity::zero(),
            Collider::ball(0.3),
            Tint(Color::srgb(0.25, 0.5, 0.95)),
            Transform::from_rotation(facing),
            Caption("target".into()),
        ))
        .id();
    let follower = |world: &mut World, offset: Vec3, feed_forward: bool| {
        world
            .spawn((
                RigidBody::Dynamic,
                Collider::ball(0.3),
                ColliderMassProperties::Mass(1.0),
                Transform::from_translation(facing * offset),
                Caption(
                    if feed_forward {
                        "with feed-forward"
                    } else {
                        "without feed-forward"
                    }
                    .into(),
                ),
                if feed_forward {
                    GoalFollows::new(target, Transform::from_translation(offset))
                } else {
                    GoalFollows::new(target, Transform::from_translation(offset))
                        .without_feed_forward()
                },
            ))
            .id()
    };
    let followers = [
        Some(follower(world, WITH, true)),
        Some(follower(world, WITHOUT, false)),
    ];
    world.insert_resource(Tracking {
        target: Some(target),
        followers,
        min_separation: f32::INFINITY,
        ..Tracking::default()
    });
}

fn steer(clock: Res<Clock>, mut target: Query<&mut Velocity, With<Target>>) {
    let (velocity, _, turn) = flight(clock.time());
    for mut v in &mut target {
        *v = Velocity {
            linear: velocity,
            angular: turn,
        };
    }
}

fn measure(
    clock: Res<Clock>,
    mut tracking: ResMut<Tracking>,
    telemetry: Res<GuidanceTelemetry>,
    poses: Query<&Transform>,
) {
    let tracking = &mut *tracking;
    let report = &telemetry.report;
    tracking.min_separation = tracking.min_separation.min(report.min_separation);
    tracking.contact_steps += u64::from(report.overlapping_pairs > 0);
    if clock.time() < SETTLED {
        return;
    }
    let Some(Ok(target)) = tracking.target.map(|t| poses.get(t)) else {
        return;
    };
    for (k, offset) in [WITH, WITHOUT].into_iter().enumerate() {
        if let Some(Ok(follower)) = tracking.followers[k].map(|f| poses.get(f)) {
            let station = target.translation + target.rotation * offset;
            tracking.errors[k].push(follower.translation.distance(station));
        }
    }
}

fn statistics(errors: &[f32]) -> serde_json::Value {
    let mut sorted = errors.to_vec();
    sorted.sort_by(f32::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied();
    let max = sorted.last().copied();
    serde_json::json!({ "median_error_m": median, "max_error_m": max, "samples": sorted.len() })
}

fn hud(world: &World) -> String {
    let tracking = world.resource::<Tracking>();
    let last = |k: usize| {
        tracking.errors[k]
            .last()
            .map_or("-".to_owned(), |e| format!("{e:.4} m"))
    };
    format!(
        "station error with feed-forward {}   without {}   (from t = {SETTLED} s)",
        last(0),
        last(1)
    )
}

fn summary(world: &World) -> serde_json::Value {
    let tracking = world.resource::<Tracking>();
    serde_json::json!({
        "path": format!("figure-eight ({A} sin θ, 0, {B} sin 2θ), θ = {OMEGA} t; 0.42–0.59 m/s"),
        "settled_from_s": SETTLED,
        "feed_forward": statistics(&tracking.errors[0]),
        "no_feed_forward": statistics(&tracking.errors[1]),
        "closest_pair_m": tracking.min_separation.is_finite().then_some(tracking.min_separation),
        "contact_steps": tracking.contact_steps,
    })
}

fn main() -> ExitCode {
    let demo = Demo {
        name: "follow",
        dt: 1.0 / 60.0,
        gravity: Vec3::ZERO,
        duration: 180.0,
        steps_per_frame: None,
        config: demo::ball_config(),
        camera: Orbit {
            focus: Vec3::ZERO,
            radius: 9.0,
            yaw: 0.5,
            pitch: -0.8,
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
