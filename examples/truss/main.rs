//! The paper's numerical result: seven beams assemble into a Warren truss (SPEC §7),
//! guided by hyperguide's bevy plugin over bevy_rapier3d, on the examples' own harness
//! (`examples/demo/`).
//!
//! ```text
//! cargo run --release --example truss                    # a window
//! cargo run --release --example truss -- --headless      # no window, as fast as the CPU allows
//! cargo run --release --example truss -- --scenario my.ron --out target/mine
//! cargo run --release --example truss -- --dump-scenario > truss.json
//! cargo run --release --example truss -- --screenshot truss.png
//! cargo run --release --example truss -- --animation truss.gif
//! ```
//!
//! Window keys: Space pause/resume, N single step, R restart, G toggle gizmos, T time ×1/×10;
//! drag with the left mouse button to orbit, scroll to zoom.

#[path = "../demo/mod.rs"]
mod demo;
mod record;

use std::path::PathBuf;
use std::process::ExitCode;

use bevy::prelude::*;
use clap::Parser;
use demo::{Demo, Orbit};
use hyperguide::bevy::spawn_scenario;
use hyperguide::prelude::*;
use hyperguide::rapier::scenario::{Scenario, truss};
use record::{Recording, stalled_now};

/// Seven beams assemble into a Warren truss under hyperguide.
#[derive(Parser, Debug, Clone)]
#[command(version, about)]
struct TrussArgs {
    #[command(flatten)]
    common: demo::Args,
    /// Load a JSON or RON scenario instead of the built-in truss.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Print the built-in truss scenario as JSON and exit.
    #[arg(long)]
    dump_scenario: bool,
    /// Record every Nth step in trajectory.csv and steps.csv.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
}

/// Every how many steps the recorder keeps a row.
#[derive(Resource, Clone, Copy)]
pub struct RecordEvery(pub u64);

fn main() -> ExitCode {
    let args = TrussArgs::parse();
    if args.dump_scenario {
        println!("{}", truss().to_json());
        return ExitCode::SUCCESS;
    }
    let scenario = match &args.scenario {
        Some(path) => match Scenario::from_path(path) {
            Ok(scenario) => scenario,
            Err(error) => {
                eprintln!("error: {error}");
                return ExitCode::FAILURE;
            }
        },
        None => truss(),
    };
    let resolved = match scenario.resolve() {
        Ok(resolved) => resolved,
        Err(error) => {
            eprintln!("error: {error}");
            return ExitCode::FAILURE;
        }
    };
    // Framing the truss (x 0..8, y 0..3.5) and the start line at y = -10; the screenshot,
    // taken once assembled, frames the truss alone.
    let camera = if args.common.screenshot.is_some() {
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
    let demo = Demo {
        name: "truss",
        dt: scenario.dt,
        gravity: scenario.gravity,
        duration: scenario.duration,
        steps_per_frame: None,
        config: resolved.config,
        camera,
        spawn,
        hud,
        summary: record::summary,
        // The pictures end with the assembled truss; a headless run goes on to the end.
        done: |world| {
            world.resource::<demo::Args>().taking_pictures()
                && world.resource::<Recording>().assembled()
        },
        finish: record::finish,
    };
    let record_every = RecordEvery(args.record_every);
    demo::run_with(demo, args.common, |app| {
        app.insert_resource(ScenarioResource { scenario, resolved })
            .insert_resource(record_every)
            .add_plugins(record::RecordPlugin);
    })
}

/// Spawns the scenario's bodies and obstacles, and starts the recording over (at startup
/// and on R).
fn spawn(world: &mut World) {
    let resolved = world.resource::<ScenarioResource>().resolved.clone();
    let entities = spawn_scenario(&mut world.commands(), &resolved);
    world.flush();
    world.insert_resource(entities);
    world.insert_resource(Recording::default());
}

/// The HUD's line: `W`, the closest pair the guidance measured, and the status.
fn hud(world: &World) -> String {
    let report = &world.resource::<GuidanceTelemetry>().report;
    let recording = world.resource::<Recording>();
    let stalled = stalled_now(world);
    let status = if recording.assembled() {
        "assembled".to_owned()
    } else if !stalled.is_empty() {
        format!("stalled: {}", stalled.join(", "))
    } else {
        "assembling".to_owned()
    };
    let scenario = &world.resource::<ScenarioResource>().scenario;
    let separation = if report.min_separation.is_finite() {
        format!("{:.3} m", report.min_separation)
    } else {
        format!("> {:.2} m", scenario.barrier.influence())
    };
    // The harness shows the demo's name; a scenario from a file shows its own.
    let name = if scenario.name == "truss" {
        String::new()
    } else {
        format!("{}   ", scenario.name)
    };
    format!(
        "{name}W = {:.5}   min separation {separation}   status: {status}",
        report.w
    )
}
