//! The lattice assembly scene of the benchmarks and of the adapter's scaling tests: N
//! bodies on a jittered cubic grid fly to a second grid, shifted half a cell, so that
//! every body has neighbours within `d0` for the whole run.

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, Tuning};
use hyperguide_rapier::scenario::{
    BodySpec, GainsSpec, LimitsSpec, MassSpec, ObstacleSpec, PoseSpec, Scenario, ShapeSpec,
};
use rand::{Rng, SeedableRng, rngs::StdRng};

/// The grid spacing, m. With `d0 = 0.5 m`, every beam and capsule is within `d0` of at
/// least two face neighbours, and a ball of about half of its six.
pub const LATTICE_SPACING: f32 = 0.8;

/// The shapes of a lattice's bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatticeShapes {
    /// Beams (0.6 × 0.2 × 0.2 m cuboids), balls (radius 0.15 m) and capsules (radius
    /// 0.1 m, 0.6 m long), in turn, so that face neighbours always differ.
    Mixed,
    /// Balls only (radius 0.15 m): the sphere-agent scene of the peer comparison.
    Balls,
    /// The mixed shapes in one layer on a floor, under gravity (see [`floor_lattice`]).
    MixedOnFloor,
    /// The mixed shapes at rest at their goals, apart (see [`resting_lattice`]).
    MixedAtRest,
}

/// `count` bodies of 1 kg on a cubic grid of [`LATTICE_SPACING`], each jittered by up to
/// 5 cm and 5° (seeded by `seed`), flying to the grid shifted by half a cell: up `y` and
/// `z`, and along `+x` or `-x` in alternate `z` layers, so that the layers shear past each
/// other. Goals are as close as starts, so neighbours still push at the goals: the scene
/// measures cost, and need not converge.
#[must_use]
pub fn lattice(count: usize, shapes: LatticeShapes, seed: u64) -> Scenario {
    let side = (1..).find(|s| s * s * s >= count).unwrap_or(1);
    let mut rng = StdRng::seed_from_u64(seed);
    let a = LATTICE_SPACING;
    let bodies = (0..count)
        .map(|n| {
            let (i, j, k) = (n % side, (n / side) % side, n / (side * side));
            let cell = a * Vec3::new(i as f32, j as f32, k as f32);
            let jitter = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-0.05..0.05)));
            let axis = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
            let tilt = Quat::from_axis_angle(
                axis.try_normalize().unwrap_or(Vec3::X),
                rng.random_range(-5f32..5.0).to_radians(),
            );
            let shear = if k % 2 == 0 { 1.0 } else { -1.0 };
            let kind = match shapes {
                LatticeShapes::Mixed | LatticeShapes::MixedOnFloor | LatticeShapes::MixedAtRest => {
                    (i + j + k) % 3
                }
                LatticeShapes::Balls => 1,
            };
            let start = PoseSpec {
                position: cell + jitter,
                rotation: tilt,
            };
            let goal = PoseSpec {
                position: cell + 0.5 * a * Vec3::new(shear, 1.0, 1.0),
                rotation: Quat::IDENTITY,
            };
            body(n, mixed_shape(kind), start, goal, false)
        })
        .collect();
    let gains = GainsSpec::Tuning(Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        ..Tuning::default()
    });
    let barrier = Barrier::Firas {
        strength: 0.01,
        influence: 0.5,
    };
    Scenario {
        description: format!(
            "{count} bodies ({shapes:?}) shift half a cell on a {a} m lattice (benchmark scene)."
        ),
        duration: 20.0,
        limits: LimitsSpec {
            max_force: Some(2.0),
            max_torque: Some(2.0),
        },
        ..Scenario::new(format!("lattice-{count}"), gains, barrier, bodies)
    }
}

/// The spacing of [`resting_lattice`], m: every gap is wider than `d0`, and the closest
/// neighbours (a beam's end and a ball, a capsule's end and a ball: 0.55 m) are listed as
/// candidates.
pub const RESTING_SPACING: f32 = 1.0;

/// [`lattice`]'s mixed bodies at rest at their goals, [`RESTING_SPACING`] apart: idle
/// units at their posts, with no pair within `d0`. rapier puts them to sleep after its
/// `time_until_sleep` (2 s), and a guidance step then has nothing new to compute.
#[must_use]
pub fn resting_lattice(count: usize) -> Scenario {
    let side = (1..).find(|s| s * s * s >= count).unwrap_or(1);
    let bodies = (0..count)
        .map(|n| {
            let (i, j, k) = (n % side, (n / side) % side, n / (side * side));
            let post = PoseSpec {
                position: RESTING_SPACING * Vec3::new(i as f32, j as f32, k as f32),
                rotation: Quat::IDENTITY,
            };
            body(n, mixed_shape((i + j + k) % 3), post, post, false)
        })
        .collect();
    let mut scenario = lattice(0, LatticeShapes::Mixed, 0);
    scenario.name = format!("resting-lattice-{count}");
    scenario.description = format!(
        "{count} bodies at rest at their goals, {RESTING_SPACING} m apart (benchmark scene)."
    );
    scenario.bodies = bodies;
    scenario
}

/// The name of [`floor_lattice`]'s floor, which the guidance's filter leaves out.
pub const FLOOR: &str = "floor";

/// [`lattice`]'s mixed bodies in one square layer lying on a floor under gravity, so that
/// rapier's narrow phase and solver have a contact per body. Each body's weight is
/// compensated (actuators of 12 N) and its goal is half a cell away (along `+x` or `-x`
/// in alternate rows, and `+z`): the bodies slide along the floor in contact with it,
/// next to their neighbours. Beams and capsules lie along `x`.
#[must_use]
pub fn floor_lattice(count: usize, seed: u64) -> Scenario {
    let side = (1..).find(|s| s * s >= count).unwrap_or(1);
    let mut rng = StdRng::seed_from_u64(seed);
    let a = LATTICE_SPACING;
    let lying = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let bodies = (0..count)
        .map(|n| {
            let (i, j) = (n % side, n / side);
            let kind = (i + j) % 3;
            // Resting on the floor: beams and capsules lie along `x`.
            let (height, rotation) = match kind {
                0 => (0.1, Quat::IDENTITY),
                1 => (0.15, Quat::IDENTITY),
                _ => (0.1, lying),
            };
            let jitter = Vec3::new(
                rng.random_range(-0.05..0.05),
                0.0,
                rng.random_range(-0.05..0.05),
            );
            let cell = Vec3::new(a * i as f32, height, a * j as f32);
            let shear = if j % 2 == 0 { 1.0 } else { -1.0 };
            let start = PoseSpec {
                position: cell + jitter,
                rotation,
            };
            let goal = PoseSpec {
                position: cell + 0.5 * a * Vec3::new(shear, 0.0, 1.0),
                rotation,
            };
            body(n, mixed_shape(kind), start, goal, true)
        })
        .collect();
    let half = 0.5 * a * side as f32 + 2.0;
    let mut scenario = lattice(0, LatticeShapes::Mixed, seed);
    scenario.name = format!("floor-lattice-{count}");
    scenario.description =
        format!("{count} bodies on a floor under gravity slide half a cell (benchmark scene).");
    scenario.gravity = Vec3::new(0.0, -9.81, 0.0);
    // Enough force to carry the weight (9.81 N) and steer: with the lattice's 2 N, the
    // beams would rest on the floor, held by friction.
    scenario.limits.max_force = Some(12.0);
    scenario.bodies = bodies;
    scenario.obstacles = vec![ObstacleSpec {
        name: FLOOR.into(),
        shape: ShapeSpec::Cuboid {
            half_extents: Vec3::new(half, 0.5, half),
        },
        pose: PoseSpec {
            position: Vec3::new(half - 2.0, -0.5, half - 2.0),
            rotation: Quat::IDENTITY,
        },
    }];
    scenario
}

/// Shape `kind` of the mixed lattice: a beam (0.6 × 0.2 × 0.2 m), a ball (radius 0.15 m) or
/// a capsule (radius 0.1 m, 0.6 m long, along its `y`).
fn mixed_shape(kind: usize) -> ShapeSpec {
    match kind {
        0 => ShapeSpec::Cuboid {
            half_extents: Vec3::new(0.3, 0.1, 0.1),
        },
        1 => ShapeSpec::Ball { radius: 0.15 },
        _ => ShapeSpec::Capsule {
            half_height: 0.2,
            radius: 0.1,
        },
    }
}

/// Lattice body `n`: 1 kg, at rest, with the scene's gains and limits.
fn body(
    n: usize,
    shape: ShapeSpec,
    start: PoseSpec,
    goal: PoseSpec,
    gravity_compensation: bool,
) -> BodySpec {
    BodySpec {
        name: format!("b{n}"),
        shape,
        mass: MassSpec::Total(1.0),
        start,
        velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
        goal,
        gains: None,
        limits: None,
        gravity_compensation,
    }
}
