//! The harness every example shares, the truss demo's included: one command line, clock,
//! window, keys and HUD, and a `summary.json`.
//!
//! An example describes itself as a [`Demo`]: how to spawn its scene, what its HUD says,
//! what its summary holds, and when it is done. Its own systems go in [`Steer`] (before
//! bevy_rapier reads the scene) and [`Measure`] (after the guidance, before rapier steps).

mod animation;
mod overlay;
mod view;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use bevy::app::ScheduleRunnerPlugin;
use bevy::ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy::prelude::*;
use bevy::window::ExitCondition;
use bevy_rapier3d::plugin::RapierContextInitialization;
use bevy_rapier3d::prelude::*;
use bevy_rapier3d::rapier::prelude::IntegrationParameters;
use clap::Parser;
use hyperguide::bevy::{HyperguidePlugin, HyperguideSystems};
use hyperguide::field::{ActuatorLimits, Tuning};
use hyperguide::rapier::{BodySettings, GuidanceConfig};

#[allow(
    unused_imports,
    reason = "not every example uses every part of the harness"
)]
pub use self::{
    overlay::Caption,
    view::{Focus, Orbit, Tint},
};

/// The command line every example takes.
#[derive(Parser, Debug, Clone, Resource)]
pub struct Args {
    /// Run the same app with no window, as fast as the CPU allows.
    #[arg(long)]
    pub headless: bool,
    /// Where to write summary.json (default `target/<example>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Window mode: simulate as fast as possible, save a PNG of the window when done,
    /// and exit.
    #[arg(long, value_name = "FILE")]
    pub screenshot: Option<PathBuf>,
    /// Window mode: simulate as fast as possible, save an animated GIF of the run (60
    /// frames evenly spaced in simulated time, at half the window's size), and exit.
    #[arg(long, value_name = "FILE.gif")]
    pub animation: Option<PathBuf>,
}

impl Args {
    /// A window that simulates as fast as it draws, to take pictures.
    pub fn taking_pictures(&self) -> bool {
        self.screenshot.is_some() || self.animation.is_some()
    }
}

/// One example.
#[derive(Resource, Clone)]
pub struct Demo {
    /// Its name: the window title, the HUD and `target/<name>`.
    pub name: &'static str,
    /// The physics step, s.
    pub dt: f32,
    /// The world's gravity, m/s².
    pub gravity: Vec3,
    /// Simulated seconds to run.
    pub duration: f32,
    /// Physics steps per frame when headless, or `None` for as many as fit in 30 ms (as in
    /// the screenshot mode). The swarm measures frames, one step each.
    pub steps_per_frame: Option<u32>,
    /// The guidance's settings.
    pub config: GuidanceConfig,
    /// Where the camera starts.
    pub camera: Orbit,
    /// Spawns the scene (and resets the example's own resources): at startup and on R.
    pub spawn: fn(&mut World),
    /// The example's lines of the HUD.
    pub hud: fn(&World) -> String,
    /// The summary, written to `summary.json` when done.
    pub summary: fn(&World) -> serde_json::Value,
    /// Done before `duration` (e.g. docked and held): the run ends.
    pub done: fn(&World) -> bool,
    /// After `summary.json`: the example's other outputs, in the output directory, and its
    /// verdict; an error fails a headless run (exit code 1).
    pub finish: fn(&mut World, &Path) -> Result<(), String>,
}

/// A [`Demo::finish`] with nothing more to write, that never fails the run.
#[allow(dead_code, reason = "the truss has a verdict of its own")]
pub fn nothing_more(_: &mut World, _: &Path) -> Result<(), String> {
    Ok(())
}

/// The schedule that holds one physics step: the example's steering, bevy_rapier, the
/// guidance, and the example's measurements.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct PhysicsStep;

/// Before bevy_rapier reads the scene: set kinematic targets' velocities here.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Steer;

/// After the guidance, before rapier steps: the state the guidance just saw.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Measure;

/// How fast simulated time runs, and how far it has.
#[derive(Resource, Debug)]
pub struct Clock {
    pub paused: bool,
    /// Simulated seconds per wall second, or `None` for as fast as possible.
    pub speed: Option<f64>,
    pub single_steps: u32,
    /// Stop at this step count until released (the animation mode waits there for a frame).
    pub hold_at: Option<u64>,
    owed: f64,
    /// Steps since the (re)start.
    pub steps: u64,
    pub dt: f32,
    /// The summary was written.
    pub finished: bool,
}

impl Clock {
    /// Simulated time of the state before the coming step, s.
    pub fn time(&self) -> f32 {
        self.steps as f32 * self.dt
    }

    pub(crate) fn restart(&mut self) {
        self.steps = 0;
        self.owed = 0.0;
        self.finished = false;
    }
}

/// The settings the examples with balls share: 0.5 m/s² at most, coasting at 0.5 m/s,
/// critically damped, with 2 N and 1 N·m actuators (a 1 kg ball brakes at 2 m/s²).
#[allow(dead_code, reason = "not every example guides balls")]
pub fn ball_config() -> GuidanceConfig {
    let gains = Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        ..Tuning::default()
    }
    .gains_without_overshoot()
    .expect("a critically damped tuning");
    GuidanceConfig {
        default_settings: BodySettings {
            gains,
            limits: ActuatorLimits {
                max_force: 2.0,
                max_torque: 1.0,
            },
            ..BodySettings::default()
        },
        ..GuidanceConfig::default()
    }
}

/// Runs `demo` with the command line's arguments; `setup` adds the example's systems.
#[allow(dead_code, reason = "the truss parses a command line of its own")]
pub fn run(demo: Demo, setup: impl FnOnce(&mut App)) -> ExitCode {
    run_with(demo, Args::parse(), setup)
}

/// [`run`] with these arguments.
pub fn run_with(demo: Demo, args: Args, setup: impl FnOnce(&mut App)) -> ExitCode {
    let mut app = App::new();
    if args.headless {
        app.add_plugins((
            MinimalPlugins.set(ScheduleRunnerPlugin::run_loop(Duration::ZERO)),
            TransformPlugin,
        ));
    } else {
        app.add_plugins(DefaultPlugins.set(WindowPlugin {
            primary_window: Some(Window {
                title: format!("hyperguide: {}", demo.name),
                resolution: (1280u32, 720u32).into(),
                ..default()
            }),
            exit_condition: ExitCondition::OnPrimaryClosed,
            ..default()
        }));
        app.add_plugins((
            view::ViewPlugin,
            overlay::OverlayPlugin,
            animation::AnimationPlugin,
        ));
    }
    let real_time = !args.headless && !args.taking_pictures();
    let rapier = RapierPhysicsPlugin::<NoUserData>::default()
        .with_custom_initialization(
            RapierContextInitialization::InitializeDefaultRapierContext {
                integration_parameters: IntegrationParameters {
                    dt: demo.dt,
                    ..IntegrationParameters::default()
                },
                rapier_configuration: {
                    let mut configuration = RapierConfiguration::new(1.0);
                    configuration.gravity = demo.gravity;
                    configuration
                },
            },
        )
        .in_schedule(PhysicsStep);
    let guidance = HyperguidePlugin::default()
        .with_config(demo.config)
        .in_schedule(PhysicsStep);
    // Thousands of short runs per second: the single-threaded executor's dispatch is far
    // cheaper than the multi-threaded one's for a schedule this small.
    app.init_schedule(PhysicsStep)
        .edit_schedule(PhysicsStep, |schedule| {
            schedule.set_executor(SingleThreadedExecutor::default());
        })
        .add_plugins((rapier, guidance))
        .insert_resource(TimestepMode::Fixed {
            dt: demo.dt,
            substeps: 1,
        })
        .configure_sets(PhysicsStep, Steer.before(PhysicsSet::SyncBackend))
        .configure_sets(
            PhysicsStep,
            Measure
                .after(HyperguideSystems::Publish)
                .before(PhysicsSet::StepSimulation),
        )
        .insert_resource(Clock {
            paused: false,
            speed: real_time.then_some(1.0),
            single_steps: 0,
            hold_at: None,
            owed: 0.0,
            steps: 0,
            dt: demo.dt,
            finished: false,
        })
        .insert_resource(demo.clone())
        .insert_resource(args)
        .add_systems(Startup, spawn_scene)
        .add_systems(Update, advance);
    setup(&mut app);
    match app.run() {
        AppExit::Success => ExitCode::SUCCESS,
        AppExit::Error(_) => ExitCode::FAILURE,
    }
}

fn spawn_scene(world: &mut World) {
    let spawn = world.resource::<Demo>().spawn;
    spawn(world);
}

/// Runs the physics schedule as many times as the clock owes this frame, then ends the
/// run once the example is done or its time is up.
pub fn advance(world: &mut World) {
    // Wall time per frame for physics when not in real time; the screenshot mode spends
    // more, since a frame rendered in software is what costs there.
    let budget = if world.resource::<Args>().taking_pictures() {
        Duration::from_millis(500)
    } else {
        Duration::from_millis(30)
    };
    let delta = f64::from(world.resource::<Time<bevy::time::Real>>().delta_secs());
    let demo = world.resource::<Demo>().clone();
    let headless = world.resource::<Args>().headless;
    let wanted = {
        let mut clock = world.resource_mut::<Clock>();
        if clock.finished {
            return;
        }
        if clock.paused {
            u64::from(std::mem::take(&mut clock.single_steps))
        } else if let Some(speed) = clock.speed {
            // Never owe more than a quarter second, so a slow frame does not snowball.
            clock.owed = (clock.owed + delta * speed).min(0.25 * speed);
            let steps = (clock.owed / f64::from(demo.dt)).floor();
            clock.owed -= steps * f64::from(demo.dt);
            steps as u64
        } else if headless {
            demo.steps_per_frame.map_or(u64::MAX, u64::from)
        } else {
            u64::MAX
        }
    };
    let start = Instant::now();
    let mut done = 0;
    let total = (demo.duration / demo.dt).round() as u64;
    let hold_at = world.resource::<Clock>().hold_at.unwrap_or(u64::MAX);
    while done < wanted && world.resource::<Clock>().steps < hold_at {
        let over = world.resource::<Clock>().steps >= total || (demo.done)(world);
        if over {
            finish(world);
            return;
        }
        world.run_schedule(PhysicsStep);
        world.resource_mut::<Clock>().steps += 1;
        done += 1;
        if wanted == u64::MAX && start.elapsed() > budget {
            break;
        }
    }
}

/// Writes `summary.json`, prints it, and ends a headless run (a window stays open,
/// paused; the screenshot mode takes its picture first).
fn finish(world: &mut World) {
    let demo = world.resource::<Demo>().clone();
    let args = world.resource::<Args>().clone();
    world.resource_mut::<Clock>().finished = true;
    let mut summary = (demo.summary)(world);
    summary["example"] = demo.name.into();
    summary["simulated_s"] = world.resource::<Clock>().time().into();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target").join(demo.name));
    let text = serde_json::to_string_pretty(&summary).expect("a JSON value");
    let written = std::fs::create_dir_all(&out)
        .and_then(|()| std::fs::write(out.join("summary.json"), &text));
    println!("{text}");
    let verdict = written
        .map_err(|error| format!("cannot write {}: {error}", out.display()))
        .and_then(|()| (demo.finish)(world, &out));
    if let Err(error) = &verdict {
        eprintln!("error: {error}");
    }
    if args.headless || verdict.is_err() {
        world.write_message(if verdict.is_ok() {
            AppExit::Success
        } else {
            AppExit::error()
        });
    }
}
