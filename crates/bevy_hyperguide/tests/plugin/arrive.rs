//! Always arrive, and never touch, through the bevy plugin (SPEC §10, §11): the adapter's
//! wall, cup, symmetric swap and tight crossings as headless apps, with the same scenes
//! and the same verdicts.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{GuidanceTelemetry, ScenarioPlugins};
use hyperguide_rapier::Safety;
use hyperguide_testing::traps::{CONTACT, Kind, Scene, crossing_beams, scene, symmetric_swap};

/// What a scene did in a bevy app, run to its deadline or its arrival.
struct Verdict {
    arrived: bool,
    min_separation: f32,
    overlaps: usize,
    stalled_steps: usize,
    escape_switches: u64,
}

fn run_in_bevy(scene: &Scene) -> Verdict {
    let dt = scene.scenario.dt;
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        ScenarioPlugins::new(scene.scenario.clone()).unwrap(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        dt,
    )));
    let mut verdict = Verdict {
        arrived: false,
        min_separation: f32::INFINITY,
        overlaps: 0,
        stalled_steps: 0,
        escape_switches: 0,
    };
    for _ in 0..(scene.deadline() / dt).ceil() as usize {
        app.update();
        let report = &app.world().resource::<GuidanceTelemetry>().report;
        verdict.min_separation = verdict.min_separation.min(report.min_separation);
        verdict.overlaps += report.overlapping_pairs;
        verdict.stalled_steps += usize::from(report.stalled);
        verdict.escape_switches = verdict.escape_switches.max(report.escape_switches);
        if report.converged {
            verdict.arrived = true;
            break;
        }
    }
    verdict
}

#[test]
fn a_wall_and_a_cup_in_the_way_are_escaped_in_bevy() {
    for trap in [scene("wall", 0), scene("wall", 1), scene("cup", 0)] {
        let verdict = run_in_bevy(&trap);
        let name = &trap.scenario.name;
        assert!(verdict.arrived, "{name}: did not arrive");
        assert!(
            verdict.min_separation > CONTACT && verdict.overlaps == 0,
            "{name}: contact"
        );
        assert_eq!(verdict.stalled_steps, 0, "{name}: stalled");
        assert!(
            verdict.escape_switches >= 2,
            "{name}: no route taken and left"
        );
    }
}

#[test]
fn a_symmetric_swap_resolves_in_bevy() {
    let verdict = run_in_bevy(&symmetric_swap(8, Kind::Ball));
    assert!(verdict.arrived, "did not arrive");
    assert!(
        verdict.min_separation > 0.05 && verdict.overlaps == 0,
        "too close"
    );
    assert_eq!(verdict.stalled_steps, 0);
}

/// Beams under tight actuators (the head-on pair at 0.05 N, and trapbench's
/// 4-way crossing): the safety filter keeps every pair outside its margin, in bevy too.
#[test]
fn tight_beams_never_touch_in_bevy() {
    let margin = Safety::default().margin;
    for trap in [
        crossing_beams(&[Vec3::X, Vec3::NEG_X], 10.0, 0.05),
        scene("tight", 2),
    ] {
        let verdict = run_in_bevy(&trap);
        let name = &trap.scenario.name;
        assert!(verdict.arrived, "{name}: did not arrive");
        assert!(
            verdict.min_separation > margin && verdict.overlaps == 0,
            "{name}: {} m",
            verdict.min_separation
        );
    }
}
