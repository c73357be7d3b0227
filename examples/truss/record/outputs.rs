//! The demo's outputs: summary.json's contents (the harness writes it), trajectory.csv and
//! steps.csv, then profile.png, and the one-line summary it prints.

use std::path::Path;

use bevy::prelude::*;
use hyperguide::bevy::{GuidanceState, GuidanceTelemetry, ScenarioResource};
use serde::Serialize;

use super::{Progress, Recording, name_in, plot, stalled_now};
use crate::demo::Clock;

/// summary.json. The flags and extremes are latched over the run (`assembled` stays true
/// once every beam converged, the minima, maxima and counts are over every step);
/// `stalled` and the final errors are the last step's.
#[derive(Serialize)]
struct Summary<'a> {
    scenario: &'a str,
    /// Every beam converged at some step (latched).
    assembled: bool,
    /// Assembled, and no contact on the way.
    clean: bool,
    time_to_assemble_s: Option<f64>,
    /// Over every step and every pair of colliders.
    min_separation_m: Option<f32>,
    min_separation_pair: Option<[&'a str; 2]>,
    /// Steps in which some pair touched or came closer than the safety margin, and the
    /// pairs that did.
    contacts: Contacts<'a>,
    /// Steps in which the safety filter changed some body's command.
    safety_active_steps: u64,
    /// Steps in which some body's safety constraints could not all be met.
    infeasible_steps: u64,
    max_accel_mps2: f32,
    max_angular_accel_radps2: f32,
    final_max_position_error_m: f32,
    final_max_attitude_error_deg: f32,
    max_w_rise: f64,
    /// The beams stalled in the last step.
    stalled: Vec<String>,
    /// Every stall on the way: which beam, from when, until when (`null`: still).
    stall_history: Vec<StallSpan>,
    /// Routes around static colliders started, replanned and ended, over all beams.
    escape_switches: u64,
    steps: u64,
}

#[derive(Serialize)]
struct Contacts<'a> {
    steps: u64,
    pairs: Vec<[&'a str; 2]>,
}

#[derive(Serialize)]
struct StallSpan {
    body: String,
    since_s: f64,
    until_s: Option<f64>,
}

/// Writes the outputs once, prints the summary, and in headless mode exits.
/// summary.json's contents.
pub fn summary(world: &World) -> serde_json::Value {
    let scenario = &world.resource::<ScenarioResource>().scenario;
    let telemetry = world.resource::<GuidanceTelemetry>();
    let state = world.resource::<GuidanceState>();
    let stall_history = state
        .guidance()
        .stall_history()
        .iter()
        .map(|event| StallSpan {
            body: name_in(world, state.entity(event.handle)),
            since_s: event.since,
            until_s: event.until,
        })
        .collect();
    let recording = world.resource::<Recording>();
    let summary = Summary {
        scenario: &scenario.name,
        assembled: recording.assembled,
        clean: recording.assembled && recording.contact_steps == 0,
        time_to_assemble_s: recording.time_to_assemble,
        min_separation_m: recording.closest_of_all.as_ref().map(|m| m.0),
        min_separation_pair: recording
            .closest_of_all
            .as_ref()
            .map(|m| [m.1.as_str(), m.2.as_str()]),
        contacts: Contacts {
            steps: recording.contact_steps,
            pairs: recording
                .contact_pairs
                .iter()
                .map(|(a, b)| [a.as_str(), b.as_str()])
                .collect(),
        },
        safety_active_steps: recording.safety_active_steps,
        infeasible_steps: recording.infeasible_steps,
        max_accel_mps2: recording.max_accel,
        max_angular_accel_radps2: recording.max_angular_accel,
        final_max_position_error_m: telemetry.report.max_position_error(),
        final_max_attitude_error_deg: telemetry.report.max_attitude_error_deg(),
        max_w_rise: recording.max_w_rise,
        stalled: stalled_now(world),
        stall_history,
        escape_switches: telemetry.report.escape_switches,
        steps: world.resource::<Clock>().steps,
    };
    serde_json::to_value(&summary).expect("a summary is JSON")
}

/// After summary.json: trajectory.csv, steps.csv and profile.png, the one-line summary,
/// and the verdict: a run with a contact fails, so that a script or CI can rely on the exit
/// code.
pub fn finish(world: &mut World, out: &Path) -> Result<(), String> {
    if let Some(bar) = world.get_resource::<Progress>() {
        bar.0.finish_and_clear();
    }
    let duration = world.resource::<ScenarioResource>().scenario.duration;
    let recording = world.resource::<Recording>();
    write_tables(recording, duration, out)
        .map_err(|error| format!("could not write outputs to {}: {error}", out.display()))?;
    println!("{}", one_line(&summary(world)));
    println!("outputs written to {}", out.display());
    let contact_steps = recording.contact_steps();
    if contact_steps > 0 {
        return Err(format!(
            "contact: {contact_steps} steps with a pair touching or closer than the safety margin (see summary.json `contacts`)"
        ));
    }
    Ok(())
}

/// The summary in one line, as the demo prints it.
fn one_line(summary: &serde_json::Value) -> String {
    let number = |key: &str| summary[key].as_f64();
    let text = format!(
        "{}: {} at {} | closest pass {} | peak accel {:.4} m/s² | final errors {:.4} m, {:.3}° | max W rise {:.2e} | {} steps",
        summary["scenario"].as_str().unwrap_or("?"),
        if summary["assembled"] == true {
            "assembled"
        } else {
            "NOT assembled"
        },
        number("time_to_assemble_s").map_or("-".into(), |t| format!("{t:.1} s")),
        number("min_separation_m").map_or("-".into(), |d| format!("{d:.3} m")),
        number("max_accel_mps2").unwrap_or(f64::NAN),
        number("final_max_position_error_m").unwrap_or(f64::NAN),
        number("final_max_attitude_error_deg").unwrap_or(f64::NAN),
        number("max_w_rise").unwrap_or(f64::NAN),
        summary["steps"],
    );
    let stalled: Vec<&str> = summary["stalled"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(serde_json::Value::as_str)
        .collect();
    if stalled.is_empty() {
        text
    } else {
        format!("{text} | stalled: {}", stalled.join(", "))
    }
}

/// `trajectory.csv`, `steps.csv` and `profile.png` (the run lasts `duration`, s).
fn write_tables(
    recording: &Recording,
    duration: f32,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut csv = csv::Writer::from_path(out.join("trajectory.csv"))?;
    for row in &recording.rows {
        csv.serialize(row)?;
    }
    csv.flush()?;
    let mut csv = csv::Writer::from_path(out.join("steps.csv"))?;
    for row in &recording.steps {
        csv.serialize(row)?;
    }
    csv.flush()?;
    let profile: Vec<plot::Sample> = recording
        .rows
        .iter()
        .map(|r| plot::Sample {
            t: r.t,
            body: &r.body,
            speed: Vec3::new(r.vx, r.vy, r.vz).length(),
            accel: Vec3::new(r.ax, r.ay, r.az).length(),
        })
        .collect();
    plot::profile(&profile, duration, &out.join("profile.png"))?;
    Ok(())
}
