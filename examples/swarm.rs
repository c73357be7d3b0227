//! A thousand guided balls in a bevy app: a 10 × 10 × 10 lattice whose goals turn about
//! the vertical at 0.05 rad/s (each goal with its velocity and acceleration), drawn with one
//! shared mesh and material, so that bevy instances them. Headless, it runs one physics step
//! per frame and reports frames per second and the guidance's share of each frame.
//!
//! ```text
//! cargo run --release --example swarm                   # a window
//! cargo run --release --example swarm -- --headless     # target/swarm/summary.json
//! cargo run --release --example swarm -- --screenshot swarm.png
//! cargo run --release --example swarm -- --animation swarm.gif
//! ```
//!
//! Window keys as in the truss demo: Space pause/resume, N single step, R restart, G gizmos,
//! T time ×1/×10; drag to orbit, scroll to zoom.

#[path = "demo/mod.rs"]
mod demo;

use std::process::ExitCode;
use std::time::Instant;

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use demo::{Clock, Demo, Orbit, Steer, Tint};
use hyperguide::prelude::*;

const SIDE: usize = 10;
const SPACING: f32 = 1.5;
const SPIN: f32 = 0.05;
/// Frames before the timing starts: the first steps build the neighbour list.
const WARM_UP: usize = 60;
/// Goal errors count from here on, once the bodies have caught up with the turn, s.
const CAUGHT_UP: f32 = 10.0;

/// A body's place in the lattice at rest, m.
#[derive(Component)]
struct Home(Vec3);

/// Wall-clock stamps within a frame, and every frame's times, ms.
#[derive(Resource, Default)]
struct Timing {
    frame_start: Option<Instant>,
    guidance_start: Option<Instant>,
    /// Within the plugin's span: the end of `Register`, then of `Guide`.
    registered: Option<Instant>,
    guided: Option<Instant>,
    /// Per timed frame, the plugin's span in parts, ms: following and registering, the
    /// `Guide` system less the adapter's step, publishing.
    parts: Vec<[f64; 3]>,
    rapier_start: Option<Instant>,
    guidance_ms: f64,
    /// The adapter's own step within `guidance_ms`.
    step_ms: f64,
    rapier_ms: f64,
    frames: usize,
    /// The telemetry's step count at the last frame, to tell a new step.
    steps: u64,
    /// Per timed frame: (frame, guidance, rapier, the adapter's step) ms.
    samples: Vec<(f64, f64, f64, f64)>,
    worst_error: f32,
    contact_steps: u64,
}

fn spawn(world: &mut World) {
    let centre = 0.5 * (SIDE - 1) as f32 * SPACING;
    for i in 0..SIDE * SIDE * SIDE {
        let (x, y, z) = (i % SIDE, (i / SIDE) % SIDE, i / (SIDE * SIDE));
        let home = Vec3::new(x as f32, y as f32, z as f32) * SPACING - Vec3::splat(centre);
        world.spawn((
            Home(home),
            RigidBody::Dynamic,
            Collider::ball(0.25),
            ColliderMassProperties::Mass(1.0),
            Transform::from_translation(home),
            GuidanceGoal::new(home, Quat::IDENTITY),
            // One colour per layer: ten materials, each drawn as one batch.
            Tint(Color::hsl(36.0 * y as f32, 0.75, 0.55)),
        ));
    }
    world.insert_resource(Timing::default());
}

/// Every goal turns with the lattice, with its feed-forward.
fn turn_goals(clock: Res<Clock>, mut goals: Query<(&Home, &mut GuidanceGoal)>) {
    let turn = Quat::from_rotation_y(SPIN * clock.time());
    let rate = Vec3::new(0.0, SPIN, 0.0);
    for (home, mut goal) in &mut goals {
        let position = turn * home.0;
        *goal = GuidanceGoal {
            position,
            velocity: rate.cross(position),
            acceleration: rate.cross(rate.cross(position)),
            ..GuidanceGoal::new(position, Quat::IDENTITY)
        };
    }
}

fn frame_start(mut timing: ResMut<Timing>) {
    timing.frame_start = Some(Instant::now());
    timing.guidance_ms = 0.0;
    timing.step_ms = 0.0;
    timing.rapier_ms = 0.0;
}

fn frame_end(mut timing: ResMut<Timing>) {
    let Some(start) = timing.frame_start else {
        return;
    };
    timing.frames += 1;
    if timing.frames > WARM_UP {
        let sample = (
            start.elapsed().as_secs_f64() * 1e3,
            timing.guidance_ms,
            timing.rapier_ms,
            timing.step_ms,
        );
        timing.samples.push(sample);
    }
}

fn guidance_start(mut timing: ResMut<Timing>) {
    timing.guidance_start = Some(Instant::now());
}

fn registered(mut timing: ResMut<Timing>) {
    timing.registered = Some(Instant::now());
}

fn guided(mut timing: ResMut<Timing>) {
    timing.guided = Some(Instant::now());
}

fn guidance_end(mut timing: ResMut<Timing>, telemetry: Res<GuidanceTelemetry>, clock: Res<Clock>) {
    let marks = (timing.guidance_start, timing.registered, timing.guided);
    if let (Some(start), Some(registered), Some(guided)) = marks
        && timing.frames >= WARM_UP
    {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        let step = ms(telemetry.step_time);
        let parts = [
            ms(registered - start),
            ms(guided - registered) - step,
            ms(guided.elapsed()),
        ];
        timing.parts.push(parts);
    }
    if let Some(start) = timing.guidance_start.take() {
        timing.guidance_ms += start.elapsed().as_secs_f64() * 1e3;
    }
    if telemetry.steps != timing.steps {
        timing.steps = telemetry.steps;
        timing.step_ms += telemetry.step_time.as_secs_f64() * 1e3;
    }
    let report = &telemetry.report;
    timing.contact_steps += u64::from(report.overlapping_pairs > 0);
    if clock.time() >= CAUGHT_UP {
        timing.worst_error = timing.worst_error.max(report.max_position_error());
    }
}

fn rapier_start(mut timing: ResMut<Timing>) {
    timing.rapier_start = Some(Instant::now());
}

fn rapier_end(mut timing: ResMut<Timing>) {
    if let Some(start) = timing.rapier_start.take() {
        timing.rapier_ms += start.elapsed().as_secs_f64() * 1e3;
    }
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied()
}

fn hud(world: &World) -> String {
    let timing = world.resource::<Timing>();
    match timing.samples.last() {
        Some(&(frame, guidance, rapier, _)) => format!(
            "{} bodies   frame {frame:.2} ms: guidance {guidance:.2} ms, rapier {rapier:.2} ms   worst goal error {:.3} m",
            SIDE * SIDE * SIDE,
            timing.worst_error
        ),
        None => format!(
            "{} bodies   (frame times from frame {WARM_UP} on)",
            SIDE * SIDE * SIDE
        ),
    }
}

fn summary(world: &World) -> serde_json::Value {
    let timing = world.resource::<Timing>();
    let frames: Vec<f64> = timing.samples.iter().map(|s| s.0).collect();
    let share = |k: usize| median(timing.samples.iter().map(|s| [s.1, s.2][k] / s.0).collect());
    let frame = median(frames);
    serde_json::json!({
        "bodies": SIDE * SIDE * SIDE,
        "timed_frames": timing.samples.len(),
        "physics_steps_per_frame": 1,
        "median_frame_ms": frame,
        "frames_per_second": frame.map(|ms| 1e3 / ms),
        "median_guidance_ms": median(timing.samples.iter().map(|s| s.1).collect()),
        "median_rapier_step_ms": median(timing.samples.iter().map(|s| s.2).collect()),
        "median_guidance_share": share(0),
        "median_rapier_share": share(1),
        "median_adapter_step_ms": median(timing.samples.iter().map(|s| s.3).collect()),
        "median_plugin_overhead_ms": median(timing.samples.iter().map(|s| s.1 - s.3).collect()),
        "median_plugin_overhead_of_step": median(timing.samples.iter().map(|s| (s.1 - s.3) / s.3).collect()),
        "median_follow_and_register_ms": median(timing.parts.iter().map(|p| p[0]).collect()),
        "median_guide_system_less_step_ms": median(timing.parts.iter().map(|p| p[1]).collect()),
        "median_publish_ms": median(timing.parts.iter().map(|p| p[2]).collect()),
        "worst_goal_error_m": timing.worst_error,
        "goal_error_from_s": CAUGHT_UP,
        "contact_steps": timing.contact_steps,
        "note": "headless: no rendering in the frame; the guidance share counts the plugin's systems (follow, register, guide, publish); the plugin's overhead is that less the adapter's step (GuidanceTelemetry::step_time)",
    })
}

fn main() -> ExitCode {
    let demo = Demo {
        name: "swarm",
        dt: 1.0 / 60.0,
        gravity: Vec3::ZERO,
        duration: 20.0,
        steps_per_frame: Some(1),
        config: demo::ball_config(),
        camera: Orbit {
            focus: Vec3::ZERO,
            radius: 32.0,
            yaw: 0.6,
            pitch: -0.45,
        },
        spawn,
        hud,
        summary,
        done: |_| false,
        finish: demo::nothing_more,
    };
    demo::run(demo, |app| {
        app.add_systems(First, frame_start)
            .add_systems(Last, frame_end)
            .add_systems(
                demo::PhysicsStep,
                (
                    turn_goals.in_set(Steer),
                    // The plugin's span starts after rapier's sync, as its sets do.
                    guidance_start
                        .after(PhysicsSet::SyncBackend)
                        .before(HyperguideSystems::Follow),
                    registered
                        .after(HyperguideSystems::Register)
                        .before(HyperguideSystems::Guide),
                    guided
                        .after(HyperguideSystems::Guide)
                        .before(HyperguideSystems::Publish),
                    guidance_end.after(HyperguideSystems::Publish),
                    rapier_start
                        .after(guidance_end)
                        .before(PhysicsSet::StepSimulation),
                    rapier_end.after(PhysicsSet::StepSimulation),
                ),
            );
    })
}
