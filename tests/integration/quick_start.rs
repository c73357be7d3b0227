//! The README's bevy quick start is `examples/minimal.rs`, word for word, and it works: run
//! headless under bevy_rapier's default gravity, the beam arrives at its goal.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::RapierConfiguration;
use hyperguide::prelude::*;

#[path = "../../examples/minimal.rs"]
#[allow(dead_code, reason = "its main opens a window; the test runs the rest")]
mod minimal;

#[test]
fn the_readme_shows_the_minimal_example() {
    let readme = include_str!("../../README.md");
    let example = include_str!("../../examples/minimal.rs");
    let code: String = example
        .lines()
        .skip_while(|line| line.starts_with("//!") || line.is_empty())
        .map(|line| format!("{line}\n"))
        .collect();
    assert!(
        readme.contains(&format!("```rust,no_run\n{code}```")),
        "README.md's bevy quick start is not examples/minimal.rs (from its first `use` on)"
    );
}

#[test]
fn the_quick_start_arrives_under_default_gravity() {
    let dt = 1.0 / 60.0;
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            dt,
        )))
        .add_plugins(minimal::quick_start);
    app.update();
    let world = app.world_mut();
    let gravity = world
        .query::<&RapierConfiguration>()
        .single(world)
        .expect("bevy_rapier's default context")
        .gravity;
    assert_eq!(
        gravity,
        Vec3::new(0.0, -9.81, 0.0),
        "not bevy_rapier's default"
    );
    let (mut lowest, mut arrived_at) = (f32::INFINITY, None);
    for step in 0..120 * 60 {
        app.update();
        let world = app.world_mut();
        let (transform, goal) = world
            .query::<(&Transform, &GuidanceGoal)>()
            .single(world)
            .expect("the beam");
        lowest = lowest.min(transform.translation.y);
        let telemetry = world.resource::<GuidanceTelemetry>();
        if telemetry.report.converged {
            let error = transform.translation.distance(goal.position);
            assert!(error < 0.02, "converged {error} m from the goal");
            arrived_at = Some(step as f32 * dt);
            break;
        }
    }
    let arrived_at = arrived_at.expect("the beam did not arrive within 120 s");
    eprintln!("quick start: arrived at {arrived_at:.1} s, lowest y {lowest:.3} m");
    // Held up: it never sagged more than a few centimetres below its start.
    assert!(lowest > -0.05, "the beam fell to y = {lowest} m");
}
