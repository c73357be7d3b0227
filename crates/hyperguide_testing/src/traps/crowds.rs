//! Bodies that trap each other: swaps through a common centre, tight crowds, beams
//! crossing, and the truss in a random order.

use std::f32::consts::{PI, TAU};

use glam::{Quat, Vec3};
use hyperguide_rapier::scenario::{BodySpec, LimitsSpec, MassSpec, PoseSpec, Scenario, truss};
use rand::Rng;
use rand::rngs::StdRng;

use super::Scene;
use super::build::{Kind, TUNING, body, finish, plate, scenario, yaw};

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
            let jitter = jitter(rng, !symmetric);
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

/// `count` balls to antipodal points of a circle (or a sphere) about the origin, neighbours
/// 1.2 m apart (clear of each other's influence), at least 4 m out. Even seeds are
/// exactly symmetric, the whole crowd turned by a random angle; odd seeds move each start
/// by up to 20 cm along each axis (the goal stays the antipode of the point on the circle).
pub(super) fn antipodal(rng: &mut StdRng, seed: u64, count: usize, sphere: bool) -> Scene {
    let spacing = 1.2;
    let radius = if sphere {
        // Fibonacci points are about 0.9 √(4π / N) radii apart.
        spacing * (count as f32 / (4.0 * PI)).sqrt() / 0.9
    } else {
        count as f32 * spacing / TAU
    }
    .max(4.0);
    let turn = if sphere {
        Quat::from_euler(
            glam::EulerRot::YXZ,
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
        )
    } else {
        Quat::from_rotation_y(rng.random_range(-PI..PI))
    };
    let bodies = (0..count)
        .map(|i| {
            let direction = turn
                * if sphere {
                    fibonacci(i, count)
                } else {
                    let angle = TAU * i as f32 / count as f32;
                    Vec3::new(angle.cos(), 0.0, angle.sin())
                };
            let jitter = jitter(rng, !seed.is_multiple_of(2));
            let point = radius * direction;
            body(
                format!("b{i}"),
                Kind::Ball,
                point + jitter,
                -point,
                Quat::IDENTITY,
            )
        })
        .collect();
    let shape = if sphere { "sphere" } else { "circle" };
    finish(scenario(
        format!("{shape} of {count}, seed {seed}"),
        bodies,
        Vec::new(),
    ))
}

/// 8 to 24 balls in a block on one side of a wall, each going to its mirror image on the
/// other side, through one door 1.6–2.4 m square in the wall's middle: the crowd must file
/// through. Starts are jittered by up to 10 cm.
pub(super) fn door(rng: &mut StdRng, seed: u64) -> Scene {
    let count = rng.random_range(8..=24usize);
    let door = rng.random_range(1.6..2.4f32);
    let (half, thick) = (8.0, 0.05);
    // The wall at z = 0 (its normal along z), as four plates round the door.
    let side = 0.5 * (half - 0.5 * door);
    let obstacles = vec![
        plate(
            "above",
            Vec3::new(0.0, 0.5 * door + side, 0.0),
            Quat::IDENTITY,
            Vec3::new(half, side, thick),
        ),
        plate(
            "below",
            Vec3::new(0.0, -0.5 * door - side, 0.0),
            Quat::IDENTITY,
            Vec3::new(half, side, thick),
        ),
        plate(
            "left",
            Vec3::new(-0.5 * door - side, 0.0, 0.0),
            Quat::IDENTITY,
            Vec3::new(side, 0.5 * door, thick),
        ),
        plate(
            "right",
            Vec3::new(0.5 * door + side, 0.0, 0.0),
            Quat::IDENTITY,
            Vec3::new(side, 0.5 * door, thick),
        ),
    ];
    let columns = (count as f32).sqrt().ceil() as usize;
    let spacing = 1.2;
    let bodies = (0..count)
        .map(|i| {
            let (row, column) = ((i / columns) as f32, (i % columns) as f32);
            let across = spacing * (column - 0.5 * (columns - 1) as f32);
            let up = spacing * (row - 0.5 * ((count - 1) / columns) as f32);
            let deep = 4.0 + spacing * rng.random_range(0..3) as f32;
            let jitter = 0.1
                * Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    0.0,
                );
            let start = Vec3::new(across, up, -deep) + jitter;
            let goal = Vec3::new(across, up, deep);
            body(format!("b{i}"), Kind::Ball, start, goal, Quat::IDENTITY)
        })
        .collect();
    let mut scenario = scenario(format!("door {seed}"), bodies, obstacles);
    scenario.description = format!("{count} balls through a {door:.1} m door");
    finish(scenario)
}

/// 9 to 49 balls change formation: from a square grid 1.5 m apart to a ring (even seeds)
/// or back, each to a ring point drawn at random.
pub(super) fn reform(rng: &mut StdRng, seed: u64) -> Scene {
    let columns = rng.random_range(3..=7usize);
    let count = columns * columns;
    let spacing = 1.5;
    let grid: Vec<Vec3> = (0..count)
        .map(|i| {
            let (row, column) = ((i / columns) as f32, (i % columns) as f32);
            let centre = 0.5 * (columns - 1) as f32;
            spacing * Vec3::new(column - centre, 0.0, row - centre)
        })
        .collect();
    // The ring as long as the grid's perimeter allows, and clear of it.
    let radius = (count as f32 * spacing / TAU).max(spacing * columns as f32 * 0.75);
    // Each ball to a ring point drawn at random (no assignment planned, as a game that
    // just hands out places would): paths cross inside the ring.
    let step = TAU / count as f32;
    let turn = rng.random_range(0.0..step);
    let mut places: Vec<usize> = (0..count).collect();
    for i in (1..count).rev() {
        places.swap(i, rng.random_range(0..=i));
    }
    let ring: Vec<Vec3> = places
        .iter()
        .map(|&k| {
            let angle = turn + step * k as f32;
            radius * Vec3::new(angle.cos(), 0.0, angle.sin())
        })
        .collect();
    let outward = seed.is_multiple_of(2);
    let bodies = (0..count)
        .map(|i| {
            let (start, goal) = if outward {
                (grid[i], ring[i])
            } else {
                (ring[i], grid[i])
            };
            body(format!("b{i}"), Kind::Ball, start, goal, Quat::IDENTITY)
        })
        .collect();
    let mut scenario = scenario(format!("reform {seed}"), bodies, Vec::new());
    scenario.description = format!(
        "{count} balls from a {} to a {}",
        if outward { "grid" } else { "ring" },
        if outward { "ring" } else { "grid" }
    );
    finish(scenario)
}

/// Up to 20 cm along each axis when `on`, drawn from `rng`; nothing (and no draw) when not.
fn jitter(rng: &mut StdRng, on: bool) -> Vec3 {
    if !on {
        return Vec3::ZERO;
    }
    0.2 * Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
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
