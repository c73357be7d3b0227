//! The paper's numerical result: seven beams assemble into a Warren truss (SPEC §7),
//! guided by hyperguide's bevy plugin over bevy_rapier3d.
//!
//! ```text
//! cargo run --release --example truss                    # a window
//! cargo run --release --example truss -- --headless      # no window, as fast as the CPU allows
//! cargo run --release --example truss -- --scenario my.ron --out target/mine
//! cargo run --release --example truss -- --dump-scenario > truss.json
//! cargo run --release --example truss -- --screenshot truss.png
//! ```
//!
//! Window keys: Space pause/resume, N single step, R restart, G toggle gizmos, T time ×1/×10;
//! drag with the left mouse button to orbit, scroll to zoom.

mod record;
mod view;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use bevy::app::ScheduleRunnerPlugin;
use bevy::ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy::prelude::*;
use bevy::window::ExitCondition;
use bevy_rapier3d::prelude::PhysicsSet;
use clap::Parser;
use hyperguide::bevy::{HyperguideSystems, ScenarioPlugins, ScenarioResource};
use hyperguide::rapier::scenario::{Scenario, truss};

/// Seven beams assemble into a Warren truss under hyperguide.
#[derive(Parser, Debug, Clone, Resource)]
#[command(version, about)]
struct Args {
    /// Run the same app with no window, as fast as the CPU allows.
    #[arg(long)]
    headless: bool,
    /// Load a JSON or RON scenario instead of the built-in truss.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Print the built-in truss scenario as JSON and exit.
    #[arg(long)]
    dump_scenario: bool,
    /// Where to write summary.json, trajectory.csv, steps.csv and profile.png.
    #[arg(long, value_name = "DIR", default_value = "target/truss")]
    out: PathBuf,
    /// Record every Nth step in trajectory.csv and steps.csv.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
    /// Window mode: simulate as fast as possible, save a PNG of the window once assembled,
    /// and exit.
    #[arg(long, value_name = "FILE")]
    screenshot: Option<PathBuf>,
}

/// The schedule that holds one physics step: bevy_rapier, hyperguide and the recorder.
/// [`advance`] runs it as many times per frame as the clock asks.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
struct PhysicsStep;

/// How fast simulated time runs.
#[derive(Resource, Debug)]
struct Clock {
    paused: bool,
    /// Simulated seconds per wall second, or `None` for as fast as possible.
    speed: Option<f64>,
    single_steps: u32,
    /// Wall time owed to the simulation, s.
    owed: f64,
    /// Steps since the (re)start, and the scenario's total.
    steps: u64,
    total: u64,
}

impl Clock {
    fn finished(&self) -> bool {
        self.steps >= self.total
    }
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    if args.dump_scenario {
        println!("{}", truss().to_json());
        return std::process::ExitCode::SUCCESS;
    }
    let scenario = match &args.scenario {
        Some(path) => match Scenario::from_path(path) {
            Ok(scenario) => scenario,
            Err(error) => {
                eprintln!("error: {error}");
                return std::process::ExitCode::FAILURE;
            }
        },
        None => truss(),
    };
    let total = scenario.step_count() as u64;
    let title = format!("hyperguide: {}", scenario.name);
    let plugins = match ScenarioPlugins::new(scenario) {
        Ok(plugins) => plugins.in_schedule(PhysicsStep),
        Err(error) => {
            eprintln!("error: {error}");
            return std::process::ExitCode::FAILURE;
        }
    };

    let mut app = App::new();
    if args.headless {
        app.add_plugins((
            MinimalPlugins.set(ScheduleRunnerPlugin::run_loop(Duration::ZERO)),
            TransformPlugin,
        ));
    } else {
        app.add_plugins(DefaultPlugins.set(WindowPlugin {
            primary_window: Some(Window {
                title,
                resolution: (1280u32, 720u32).into(),
                ..default()
            }),
            exit_condition: ExitCondition::OnPrimaryClosed,
            ..default()
        }));
        app.add_plugins(view::ViewPlugin);
    }
    let speed = if args.headless || args.screenshot.is_some() {
        None
    } else {
        Some(1.0)
    };
    // Thousands of short runs per second: the single-threaded executor's dispatch is far
    // cheaper than the multi-threaded one's for a schedule this small.
    app.init_schedule(PhysicsStep)
        .edit_schedule(PhysicsStep, |schedule| {
            schedule.set_executor(SingleThreadedExecutor::default());
        })
        .add_plugins((plugins, record::RecordPlugin))
        .configure_sets(
            PhysicsStep,
            record::Record
                .after(HyperguideSystems::Publish)
                .before(PhysicsSet::StepSimulation),
        )
        .insert_resource(Clock {
            paused: false,
            speed,
            single_steps: 0,
            owed: 0.0,
            steps: 0,
            total,
        })
        .insert_resource(args)
        .add_systems(Update, advance);
    match app.run() {
        AppExit::Success => std::process::ExitCode::SUCCESS,
        AppExit::Error(_) => std::process::ExitCode::FAILURE,
    }
}

/// Runs the physics schedule as many times as the clock owes this frame: real time ×1 or
/// ×10, or as many steps as fit in 30 ms of wall time (headless and screenshot modes).
fn advance(world: &mut World) {
    const BUDGET: Duration = Duration::from_millis(30);
    let delta = f64::from(world.resource::<Time<Real>>().delta_secs());
    let dt = f64::from(world.resource::<ScenarioResource>().scenario.dt);
    let wanted = {
        let mut clock = world.resource_mut::<Clock>();
        if clock.finished() {
            return;
        }
        if clock.paused {
            std::mem::take(&mut clock.single_steps) as u64
        } else if let Some(speed) = clock.speed {
            // Never owe more than a quarter second, so a slow frame does not snowball.
            clock.owed = (clock.owed + delta * speed).min(0.25 * speed);
            let steps = (clock.owed / dt).floor();
            clock.owed -= steps * dt;
            steps as u64
        } else {
            u64::MAX
        }
    };
    let start = Instant::now();
    let mut done = 0;
    while done < wanted && !world.resource::<Clock>().finished() {
        world.run_schedule(PhysicsStep);
        world.resource_mut::<Clock>().steps += 1;
        done += 1;
        if wanted == u64::MAX && start.elapsed() > BUDGET {
            break;
        }
    }
    // Screenshot mode stops at assembly, so it writes its outputs then.
    let screenshot_done = world.resource::<Args>().screenshot.is_some()
        && world.resource::<record::Recording>().assembled();
    if world.resource::<Clock>().finished() || screenshot_done {
        record::finish(world);
    }
}
