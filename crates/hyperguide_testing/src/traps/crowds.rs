//! Bodies that trap each other: swaps through a common centre, tight crowds, beams
//! crossing, and the truss in a random order.

use std::f32::consts::{PI, TAU};

use glam::{Quat, Vec3};
use hyperguide_rapier::scenario::{BodySpec, LimitsSpec, MassSpec, PoseSpec, Scenario, truss};
use rand::Rng;
use rand::rngs::StdRng;

use super::Scene;
use super::build::{Kind, TUNING, body, finish, scenario, yaw};

/// 4 to 16 bodies going to antipodal points of a circle (or, in every third jittered
/// seed, a sphere). Even seeds are balls only, odd seeds other shapes. Half the seeds are
/// exactly symmetric (one shape, even spacing, no jitter); the others are jittered by up
/// to 20 cm, and the odd ones among them mix shapes.
pub(super) fn swap(rng: &mut StdRng, seed: u64) -> Scene {
    let count = rng.random_range(4..=16usize);
    let symmetric = seed % 4 < 2;
    let balls = seed.is_multiple_of(2);
    let sphere = seed.is_multiple_of(3) && !symmetric;
    let one = Kind::random(rng);
    let kinds: Vec<Kind> = (0..count)
        .map(|_| match (balls, symmetric) {
            (true, _) => Kind::Ball,
            (false, true) => one,
            (false, false) => Kind::random(rng),
        })
        .collect();
    let largest = kinds.iter().map(|k| k.radius()).fold(0.0, f32::max);
    // Room on the circle: neighbours start clear of each other's deflection range.
    let radius = (count as f32 * (2.0 * largest + 1.5) / TAU).max(6.0);
    let bodies = (0..count)
        .map(|i| {
            let direction = if sphere {
                fibonacci(i, count)
            } else {
                let angle = TAU * i as f32 / count as f32;
                Vec3::new(angle.cos(), 0.0, angle.sin())
            };
            let jitter = if symmetric {
                Vec3::ZERO
            } else {
                0.2 * Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            };
            let start = radius * direction + jitter;
            let rotation = if kinds[i] == Kind::Ball || symmetric {
                Quat::IDENTITY
            } else {
                yaw(rng)
            };
            body(format!("b{i}"), kinds[i], start, -start, rotation)
        })
        .collect();
    finish(scenario(format!("swap {seed}"), bodies, Vec::new()))
}

/// `count` bodies of one kind, evenly spaced on a horizontal circle, each going to the
/// opposite point: the exactly symmetric swap, where every body meets every other at the
/// centre at once.
#[must_use]
pub fn symmetric_swap(count: usize, kind: Kind) -> Scene {
    let radius = (count as f32 * (2.0 * kind.radius() + 1.5) / TAU).max(6.0);
    let bodies = (0..count)
        .map(|i| {
            let angle = TAU * i as f32 / count as f32;
            let start = radius * Vec3::new(angle.cos(), 0.0, angle.sin());
            body(format!("b{i}"), kind, start, -start, Quat::IDENTITY)
        })
        .collect();
    finish(scenario(
        format!("symmetric swap of {count}"),
        bodies,
        Vec::new(),
    ))
}

fn fibonacci(i: usize, count: usize) -> Vec3 {
    let golden = PI * (3.0 - 5.0f32.sqrt());
    let y = 1.0 - 2.0 * (i as f32 + 0.5) / count as f32;
    let r = (1.0 - y * y).sqrt();
    let theta = golden * i as f32;
    Vec3::new(r * theta.cos(), y, r * theta.sin())
}

/// Beams head-on, crossing at right angles, or four ways, whose actuators give only ¼ to ½
/// of the gains' `a_max`.
pub(super) fn tight(rng: &mut StdRng, seed: u64) -> Scene {
    let share = rng.random_range(0.25..0.5f32);
    let half = rng.random_range(8.0..12.0f32);
    let directions: &[Vec3] = match seed % 3 {
        0 => &[Vec3::X, Vec3::NEG_X],
        1 => &[Vec3::X, Vec3::Z],
        _ => &[Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z],
    };
    // 10 kg at `share` of 1 m/s²; torque for the same angular share.
    let limits = LimitsSpec {
        max_force: Some(10.0 * TUNING.max_accel * share),
        max_torque: Some(7.5 * TUNING.max_angular_accel * share),
    };
    let bodies = beams_through_the_centre(directions, half, limits);
    let mut scenario = scenario(format!("tight {seed}"), bodies, Vec::new());
    scenario.description = format!("actuators at {:.0} % of a_max", 100.0 * share);
    finish(scenario)
}

/// Beams from `-half · d` to `half · d` for each direction `d`, all through the centre,
/// with these limits.
fn beams_through_the_centre(directions: &[Vec3], half: f32, limits: LimitsSpec) -> Vec<BodySpec> {
    directions
        .iter()
        .enumerate()
        .map(|(i, &d)| BodySpec {
            limits: Some(limits),
            ..body(
                format!("beam {i}"),
                Kind::Beam,
                -half * d,
                half * d,
                Quat::IDENTITY,
            )
        })
        .collect()
}

/// The scene for the safety filter: 10 kg beams with the truss's gains, barrier
/// and time step, from `-half · d` to `half · d` for each direction `d` (head-on, crossing,
/// four ways), each with `max_force` N (0.05 N is a quarter of the truss's `a_max`).
#[must_use]
pub fn crossing_beams(directions: &[Vec3], half: f32, max_force: f32) -> Scene {
    let truss = truss();
    let limits = LimitsSpec {
        max_force: Some(max_force),
        max_torque: Some(max_force),
    };
    let bodies = beams_through_the_centre(directions, half, limits);
    let scenario = Scenario {
        name: format!("{} beams at {max_force} N", directions.len()),
        bodies,
        ..truss
    };
    finish(scenario)
}

/// Two 10 kg beams with the truss's gains crossing each other's path broadside, their
/// long axes `angle` apart (radians, about the vertical) and their planes `height` apart,
/// each with `max_force` N and `max_torque` N·m: the scene for the filter on the
/// whole wrench (at a right angle, 5 cm apart, 0.05 N and 0.05 N·m, the beams roll and
/// the end of one came into the side of the other).
#[must_use]
pub fn crossing_pair(angle: f32, height: f32, max_force: f32, max_torque: f32) -> Scene {
    let limits = LimitsSpec {
        max_force: Some(max_force),
        max_torque: Some(max_torque),
    };
    finish(crossing_scenario(angle, height, Kind::Beam, |_| limits))
}

/// The truss's `a_max` (its gains' largest acceleration), m/s².
const TRUSS_MAX_ACCEL: f32 = 0.02;

/// A beam and a beam or a capsule crossing at a random angle from 30° to 180° (below, the
/// two share most of a path and start overlapping), 0–0.2 m apart in height,
/// each with force and torque limits at a tenth to a quarter of the truss's `a_max` for
/// its mass (the same figure in N·m as in N, as in the scene).
pub(super) fn crossing(rng: &mut StdRng, seed: u64) -> Scene {
    let angle = rng.random_range(PI / 6.0..PI);
    let height = rng.random_range(0.0..0.2f32);
    let share = rng.random_range(0.1..0.25f32);
    let second = if seed.is_multiple_of(2) {
        Kind::Beam
    } else {
        Kind::Capsule
    };
    let mut scenario = crossing_scenario(angle, height, second, |kind| {
        let MassSpec::Total(mass) = kind.mass() else {
            unreachable!("every kind has a total mass")
        };
        let limit = mass * TRUSS_MAX_ACCEL * share;
        LimitsSpec {
            max_force: Some(limit),
            max_torque: Some(limit),
        }
    });
    scenario.name = format!("crossing {seed}");
    scenario.description = format!(
        "a beam and a {second:?} at {:.0}°, {height:.2} m apart, actuators at {:.0} % of a_max",
        angle.to_degrees(),
        100.0 * share
    );
    finish(scenario)
}

/// The truss's scenario with a beam flying along x (long along z) and a `second` body,
/// turned by `angle` about the vertical and lifted by `height`, flying along its own
/// broadside through the same point; `limits` for each kind.
fn crossing_scenario(
    angle: f32,
    height: f32,
    second: Kind,
    limits: impl Fn(Kind) -> LimitsSpec,
) -> Scenario {
    let half = 10.0;
    let turned = Quat::from_rotation_y(angle);
    // A capsule is long along its local y: lay it down along the turned z, as the beam.
    let lying = if second == Kind::Capsule {
        turned * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)
    } else {
        turned
    };
    let across = turned * Vec3::X;
    let lift = height * Vec3::Y;
    let mut other = body(
        "body 1".to_owned(),
        second,
        lift - half * across,
        lift + half * across,
        lying,
    );
    other.start.rotation = lying;
    let bodies = vec![
        BodySpec {
            limits: Some(limits(Kind::Beam)),
            ..body(
                "beam 0".to_owned(),
                Kind::Beam,
                -half * Vec3::X,
                half * Vec3::X,
                Quat::IDENTITY,
            )
        },
        BodySpec {
            limits: Some(limits(second)),
            ..other
        },
    ];
    Scenario {
        name: format!(
            "beam and {second:?} crossing at {:.0}°, {height} m apart",
            angle.to_degrees()
        ),
        bodies,
        ..truss()
    }
}

/// The truss (SPEC §7), its beams starting in a random order along the start line.
pub(super) fn truss_order(rng: &mut StdRng, seed: u64) -> Scene {
    let mut scenario = truss();
    scenario.name = format!("truss {seed}");
    let mut starts: Vec<PoseSpec> = scenario.bodies.iter().map(|b| b.start).collect();
    for i in (1..starts.len()).rev() {
        starts.swap(i, rng.random_range(0..=i));
    }
    for (body, start) in scenario.bodies.iter_mut().zip(starts) {
        body.start = start;
    }
    finish(scenario)
}
