//! The recorder: what the demo measures each step, and the headless progress bar. Its
//! outputs (summary.json, trajectory.csv, steps.csv) are written by [`outputs`], and
//! profile.png by [`plot`].

mod outputs;
mod plot;

pub use outputs::{finish, summary};

use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{
    DefaultRapierContext, RapierContextColliders, RapierRigidBodySet,
};
use bevy_rapier3d::rapier::parry::query;
use bevy_rapier3d::rapier::prelude::{Collider, RigidBody, RigidBodySet};
use hyperguide::bevy::{GuidanceState, GuidanceTelemetry, ScenarioResource};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::RecordEvery;
use crate::demo::{self, Args, Clock, Demo, Measure, PhysicsStep};

/// Records every physics step, and shows the headless progress bar.
pub struct RecordPlugin;

impl Plugin for RecordPlugin {
    fn build(&self, app: &mut App) {
        // After the guidance publishes and before rapier steps.
        app.init_resource::<Recording>()
            .add_systems(PhysicsStep, record.in_set(Measure))
            .add_systems(Startup, start_progress_bar)
            .add_systems(Update, update_progress_bar.after(demo::advance));
    }
}

/// One body at one recorded step (the trajectory.csv row).
#[derive(Serialize, Clone, Debug)]
struct Row {
    t: f64,
    body: String,
    x: f32,
    y: f32,
    z: f32,
    qx: f32,
    qy: f32,
    qz: f32,
    qw: f32,
    vx: f32,
    vy: f32,
    vz: f32,
    wx: f32,
    wy: f32,
    wz: f32,
    ax: f32,
    ay: f32,
    az: f32,
}

/// One recorded step (the steps.csv row).
#[derive(Serialize, Clone, Copy, Debug)]
struct StepRow {
    t: f64,
    w: f64,
    min_separation_m: f32,
    max_accel_mps2: f32,
}

/// Everything measured since the (re)start.
#[derive(Resource, Default)]
pub struct Recording {
    rows: Vec<Row>,
    steps: Vec<StepRow>,
    step: u64,
    w0: Option<f64>,
    previous_w: Option<f64>,
    max_w_rise: f64,
    max_accel: f32,
    max_angular_accel: f32,
    time_to_assemble: Option<f64>,
    assembled: bool,
    /// The smallest distance over every pair of colliders (not only those the guidance
    /// measured), and the pair.
    closest_of_all: Option<(f32, String, String)>,
    /// Steps in which some pair touched or came closer than the safety margin, and the
    /// pairs that did.
    contact_steps: u64,
    contact_pairs: Vec<(String, String)>,
    safety_active_steps: u64,
    infeasible_steps: u64,
}

impl Recording {
    pub fn assembled(&self) -> bool {
        self.assembled
    }

    /// Steps in which some pair touched or came closer than the safety margin.
    pub fn contact_steps(&self) -> u64 {
        self.contact_steps
    }
}

/// The names of the bodies stalled in the latest step.
pub fn stalled_now(world: &World) -> Vec<String> {
    world
        .resource::<GuidanceTelemetry>()
        .bodies()
        .filter(|(_, body)| body.stalled)
        .map(|(entity, _)| name_in(world, Some(entity)))
        .collect()
}

/// A body's name, or `?`.
pub fn name_in(world: &World, entity: Option<Entity>) -> String {
    entity
        .and_then(|e| world.get::<Name>(e))
        .map_or_else(|| "?".to_owned(), |n| n.as_str().to_owned())
}

pub fn name_of(names: &Query<&Name>, entity: Option<Entity>) -> String {
    entity
        .and_then(|e| names.get(e).ok())
        .map_or_else(|| "?".to_owned(), |n| n.as_str().to_owned())
}

fn record(
    mut recording: ResMut<Recording>,
    telemetry: Res<GuidanceTelemetry>,
    state: Res<GuidanceState>,
    scenario: Res<ScenarioResource>,
    every: Res<RecordEvery>,
    context: Query<(&RapierRigidBodySet, &RapierContextColliders), With<DefaultRapierContext>>,
    names: Query<&Name>,
) {
    let Ok((set, colliders)) = context.single() else {
        return;
    };
    let r = &mut *recording;
    let report = &telemetry.report;
    record_contacts(
        r,
        report,
        colliders,
        &set.bodies,
        &names,
        scenario.scenario.safety.margin,
    );
    let t = r.step as f64 * f64::from(scenario.scenario.dt);
    let w0 = *r.w0.get_or_insert(report.w);
    if let Some(previous) = r.previous_w
        && w0 > 0.0
    {
        r.max_w_rise = r.max_w_rise.max((report.w - previous) / w0);
    }
    r.previous_w = Some(report.w);
    r.max_accel = r.max_accel.max(report.max_accel);
    r.max_angular_accel = r.max_angular_accel.max(report.max_angular_accel);
    if report.converged && !r.assembled {
        r.assembled = true;
        r.time_to_assemble = Some(t);
    }
    if r.step.is_multiple_of(every.0) {
        r.steps.push(StepRow {
            t,
            w: report.w,
            min_separation_m: report.min_separation,
            max_accel_mps2: report.max_accel,
        });
        for (entity, report) in telemetry.bodies() {
            let Some(body) = state.handle(entity).and_then(|h| set.bodies.get(h)) else {
                continue;
            };
            let (p, q, v, w, a) = (
                body.center_of_mass(),
                *body.rotation(),
                body.linvel(),
                body.angvel(),
                report.commanded_accel,
            );
            r.rows.push(Row {
                t,
                body: name_of(&names, Some(entity)),
                x: p.x,
                y: p.y,
                z: p.z,
                qx: q.x,
                qy: q.y,
                qz: q.z,
                qw: q.w,
                vx: v.x,
                vy: v.y,
                vz: v.z,
                wx: w.x,
                wy: w.y,
                wz: w.z,
                ax: a.x,
                ay: a.y,
                az: a.z,
            });
        }
    }
    r.step += 1;
}

/// Every pair of colliders measured exactly, this step: the closest of all, and the
/// pairs that touch or are closer than the safety margin `d_s` (a contact, whether or not
/// the guidance saw it). Pairs of two fixed colliders (a cup built of boxes that touch)
/// are the scene, not a contact, and are left out. Up to 64 colliders; beyond, the
/// guidance's own measure, which only holds pairs with a guided body.
fn record_contacts(
    r: &mut Recording,
    report: &hyperguide::rapier::StepReport,
    colliders: &RapierContextColliders,
    bodies: &RigidBodySet,
    names: &Query<&Name>,
    margin: f32,
) {
    let fixed = |c: &Collider| {
        c.parent()
            .and_then(|h| bodies.get(h))
            .is_none_or(RigidBody::is_fixed)
    };
    let set = &colliders.colliders;
    let name = |handle| name_of(names, colliders.collider_entity(handle));
    let mut closest: Option<(f32, _, _)> = None;
    let mut touching = Vec::new();
    if set.len() <= 64 {
        let all: Vec<_> = set.iter().collect();
        for (i, (h1, c1)) in all.iter().enumerate() {
            for (h2, c2) in &all[i + 1..] {
                if (c1.parent().is_some() && c1.parent() == c2.parent()) || (fixed(c1) && fixed(c2))
                {
                    continue;
                }
                let Ok(d) = query::distance(c1.position(), c1.shape(), c2.position(), c2.shape())
                else {
                    continue;
                };
                if closest.as_ref().is_none_or(|c| d < c.0) {
                    closest = Some((d, *h1, *h2));
                }
                if d < margin {
                    touching.push((*h1, *h2));
                }
            }
        }
    } else if let Some(pair) = report.min_separation_pair {
        closest = Some((report.min_separation, pair.collider1, pair.collider2));
        if report.min_separation < margin || report.overlapping_pairs > 0 {
            touching.push((pair.collider1, pair.collider2));
        }
    }
    if let Some((d, a, b)) = closest
        && r.closest_of_all.as_ref().is_none_or(|c| d < c.0)
    {
        r.closest_of_all = Some((d, name(a), name(b)));
    }
    if !touching.is_empty() {
        r.contact_steps += 1;
        for (a, b) in touching {
            let pair = (name(a), name(b));
            if !r.contact_pairs.contains(&pair) {
                r.contact_pairs.push(pair);
            }
        }
    }
    r.safety_active_steps += u64::from(report.safety_active > 0);
    r.infeasible_steps += u64::from(report.infeasible > 0);
}

/// The headless progress bar.
#[derive(Resource)]
struct Progress(ProgressBar);

fn start_progress_bar(mut commands: Commands, args: Res<Args>, demo: Res<Demo>) {
    if !args.headless {
        return;
    }
    let bar = ProgressBar::new((demo.duration / demo.dt).round() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    commands.insert_resource(Progress(bar));
}

fn update_progress_bar(bar: Option<Res<Progress>>, clock: Res<Clock>, recording: Res<Recording>) {
    if let Some(bar) = bar {
        bar.0.set_position(clock.steps);
        if recording.assembled() {
            bar.0.set_message("assembled");
        }
    }
}
