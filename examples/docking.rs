//! A ship docks with a port on a station that turns at 0.05 rad/s: it lines up at the
//! corridor's mouth, closes along the port's axis at 3 cm/s, and its docking face meets the
//! port's face, the only contact allowed. A collar beside the port stays guarded. The summary
//! has the issue's arrival criteria.
//!
//! ```text
//! cargo run --release --example docking                   # a window
//! cargo run --release --example docking -- --headless     # target/docking/summary.json
//! cargo run --release --example docking -- --screenshot docking.png
//! cargo run --release --example docking -- --animation docking.gif
//! ```
//!
//! Window keys as in the truss demo: Space pause/resume, N single step, R restart, G gizmos,
//! T time ×1/×10; drag to orbit, scroll to zoom.

#[path = "demo/mod.rs"]
mod demo;

use std::f32::consts::FRAC_PI_2;
use std::process::ExitCode;

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use demo::{Caption, Clock, Demo, Measure, Orbit, Tint};
use hyperguide::prelude::*;
use hyperguide::rapier::{Corridor, DockingReport};
use hyperguide_testing::ship;

/// The station's turn, rad/s.
const SPIN: f32 = 0.05;
/// How long the ship must hold docked before the run ends, s.
const HOLD: f32 = 20.0;

#[derive(Resource, Default)]
struct Log {
    ship: Option<Entity>,
    docked_at: Option<f32>,
    last: Option<DockingReport>,
    closest_unplanned: f32,
    contact_steps: u64,
    face_contact_steps: u64,
    time: f32,
}

fn spawn(world: &mut World) {
    let station = world
        .spawn((
            RigidBody::KinematicVelocityBased,
            Velocity::angular(Vec3::new(0.0, SPIN, 0.0)),
            Collider::cuboid(1.0, 1.0, 1.0),
            Tint(Color::srgb(0.6, 0.62, 0.7)),
            Transform::default(),
        ))
        .id();
    // A collar beside the port, 0.75 m above it: part of the station, not to be touched.
    world.spawn((
        Collider::cuboid(0.1, 0.1, 0.1),
        Transform::from_xyz(1.1, 0.75, 0.0),
        ChildOf(station),
        Caption("collar (guarded)".into()),
    ));
    // Where the captions of the port and the corridor's mouth sit, turning with it.
    world.spawn((
        Transform::from_xyz(1.0, -0.45, 0.0),
        ChildOf(station),
        Caption("port".into()),
    ));
    world.spawn((
        Transform::from_xyz(1.0 + Corridor::default().length, -0.45, 0.0),
        ChildOf(station),
        Caption("corridor's mouth".into()),
    ));
    let out_of_x = Quat::from_rotation_y(FRAC_PI_2);
    let gains = ship::TUNING.gains().expect("positive gains");
    let ship = world
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(
                ship::HALF_EXTENTS.x,
                ship::HALF_EXTENTS.y,
                ship::HALF_EXTENTS.z,
            ),
            ColliderMassProperties::Mass(ship::MASS),
            Transform::from_xyz(6.0, 1.5, -5.0).with_rotation(Quat::from_rotation_z(0.6)),
            GuidanceGains(gains),
            DockWith {
                face_radius: ship::FACE_RADIUS,
                ..DockWith::new(
                    station,
                    Transform::from_xyz(1.0, 0.0, 0.0).with_rotation(out_of_x),
                    Transform::from_xyz(ship::HALF_EXTENTS.x, 0.0, 0.0).with_rotation(out_of_x),
                )
            },
        ))
        .id();
    world.insert_resource(Log {
        ship: Some(ship),
        closest_unplanned: f32::INFINITY,
        ..Log::default()
    });
}

fn measure(clock: Res<Clock>, mut log: ResMut<Log>, telemetry: Res<GuidanceTelemetry>) {
    let report = &telemetry.report;
    log.time = clock.time();
    // The report leaves the docking faces out of these: they are the unplanned contacts.
    log.closest_unplanned = log.closest_unplanned.min(report.min_separation);
    log.contact_steps += u64::from(report.overlapping_pairs > 0);
    log.face_contact_steps += u64::from(report.docking_pairs > 0);
    let docking = log.ship.and_then(|ship| telemetry.body(ship)?.docking);
    if let Some(docking) = docking {
        if docking.phase == DockingPhase::Docked && log.docked_at.is_none() {
            log.docked_at = Some(clock.time());
        }
        log.last = Some(docking);
    }
}

fn hud(world: &World) -> String {
    let log = world.resource::<Log>();
    match log.last {
        Some(d) => format!(
            "{:?}   lateral {:.4} m   gap {:.4} m   relative speed {:.4} m/s   attitude {:.3} deg   contacts elsewhere {}",
            d.phase,
            d.lateral_error,
            d.axial_gap,
            d.relative_speed,
            d.attitude_error_deg,
            log.contact_steps
        ),
        None => "waiting for the first step".to_owned(),
    }
}

fn summary(world: &World) -> serde_json::Value {
    let log = world.resource::<Log>();
    let last = log.last;
    serde_json::json!({
        "station_spin_rad_s": SPIN,
        "docked": log.docked_at.is_some(),
        "docked_at_s": log.docked_at,
        "phase": last.map(|d| format!("{:?}", d.phase)),
        "lateral_error_m": last.map(|d| d.lateral_error),
        "axial_gap_m": last.map(|d| d.axial_gap),
        "relative_speed_m_s": last.map(|d| d.relative_speed),
        "attitude_error_deg": last.map(|d| d.attitude_error_deg),
        "closest_unplanned_pair_m": log.closest_unplanned.is_finite().then_some(log.closest_unplanned),
        "contact_steps": log.contact_steps,
        "face_contact_steps": log.face_contact_steps,
    })
}

/// The approach corridor: a cylinder of the corridor's radius along the port's axis, out
/// to its mouth.
fn draw_corridor(mut gizmos: Gizmos, docks: Query<&DockWith>, stations: Query<&GlobalTransform>) {
    for dock in &docks {
        let Ok(station) = stations.get(dock.station) else {
            continue;
        };
        let port = station.compute_transform() * dock.port;
        let axis = port.rotation * Vec3::Z;
        let corridor = dock.corridor;
        let colour = Color::srgba(0.3, 0.9, 0.6, 0.8);
        let rim = |along: f32| Isometry3d::new(port.translation + along * axis, port.rotation);
        for along in [0.0, 0.5, 1.0] {
            gizmos.circle(rim(along * corridor.length), corridor.radius, colour);
        }
        for k in 0..4 {
            let side = port.rotation * (Quat::from_rotation_z(k as f32 * FRAC_PI_2) * Vec3::X);
            let start = port.translation + corridor.radius * side;
            gizmos.line(start, start + corridor.length * axis, colour);
        }
    }
}

fn main() -> ExitCode {
    let demo = Demo {
        name: "docking",
        dt: 1.0 / 60.0,
        gravity: Vec3::ZERO,
        duration: 400.0,
        steps_per_frame: None,
        config: GuidanceConfig::default(),
        camera: Orbit {
            focus: Vec3::new(1.5, 0.0, 0.0),
            radius: 9.0,
            yaw: 0.9,
            pitch: -0.45,
        },
        spawn,
        hud,
        summary,
        done: |world| {
            let log = world.resource::<Log>();
            log.docked_at.is_some_and(|t| log.time > t + HOLD)
        },
        finish: demo::nothing_more,
    };
    demo::run(demo, |app| {
        app.add_systems(demo::PhysicsStep, measure.in_set(Measure))
            // Drawn only in a window (a headless run has no gizmos).
            .add_systems(
                Update,
                draw_corridor.run_if(resource_exists::<bevy::gizmos::config::GizmoConfigStore>),
            );
    })
}
