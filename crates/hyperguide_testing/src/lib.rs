//! Fixtures shared by hyperguide's tests, in one place: contact checks that do not trust
//! the guidance, the small scenes the adapter and plugin tests share, and
//! [`assert_close!`]; the benchmarks' lattice, the docking ship and the trap scenes. Not
//! published.

pub mod lattice;
pub mod ship;
pub mod trapbench;
pub mod traps;

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, Goal, Tuning};
use hyperguide_rapier::{BodySettings, GuidanceConfig};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::query;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

/// Asserts that two numbers, or two `glam` vectors, are within `tol` of each other
/// (absolute; the distance for vectors), and prints both and the difference otherwise.
///
/// ```
/// hyperguide_testing::assert_close!(1.0, 1.0 + 1e-7, 1e-6);
/// hyperguide_testing::assert_close!(glam::Vec3::X, glam::Vec3::X * 1.000_001, 1e-5, "unit x");
/// ```
#[macro_export]
macro_rules! assert_close {
    ($actual:expr, $expected:expr, $tol:expr $(,)?) => {
        $crate::assert_close!($actual, $expected, $tol, "")
    };
    ($actual:expr, $expected:expr, $tol:expr, $($context:tt)+) => {{
        let (actual, expected, tol) = ($actual, $expected, $tol);
        let difference = $crate::Distance::distance_to(&actual, &expected);
        assert!(
            difference <= tol,
            "{} = {:?}, expected {:?} within {:e}: off by {:e}. {}",
            stringify!($actual),
            actual,
            expected,
            tol,
            difference,
            format_args!($($context)+),
        );
    }};
}

/// How far apart two values are, for [`assert_close!`].
pub trait Distance {
    /// The absolute difference, or the distance for vectors.
    fn distance_to(&self, other: &Self) -> f64;
}

impl Distance for f32 {
    fn distance_to(&self, other: &Self) -> f64 {
        f64::from((self - other).abs())
    }
}

impl Distance for f64 {
    fn distance_to(&self, other: &Self) -> f64 {
        (self - other).abs()
    }
}

impl Distance for Vec3 {
    fn distance_to(&self, other: &Self) -> f64 {
        f64::from(self.distance(*other))
    }
}

/// The smallest exact parry distance over *every* pair of colliders on different bodies
/// (not only the pairs the guidance looked at), with the pair.
pub fn min_distance_over_all_pairs(
    world: &PhysicsWorld,
) -> (f32, Option<(ColliderHandle, ColliderHandle)>) {
    let colliders: Vec<_> = world.colliders.iter().collect();
    let mut best = (f32::INFINITY, None);
    for (a, (h1, c1)) in colliders.iter().enumerate() {
        for (h2, c2) in &colliders[a + 1..] {
            if c1.parent().is_some() && c1.parent() == c2.parent() {
                continue;
            }
            let d = query::distance(c1.position(), c1.shape(), c2.position(), c2.shape())
                .expect("test shapes are all supported by parry");
            if d < best.0 {
                best = (d, Some((*h1, *h2)));
            }
        }
    }
    best
}

/// How many of rapier's narrow-phase pairs have an active contact.
pub fn active_contacts(world: &PhysicsWorld) -> usize {
    world
        .narrow_phase
        .contact_pairs()
        .filter(|p| p.has_any_active_contact())
        .count()
}

/// The smallest exact distance over every pair of colliders on different bodies whose
/// AABBs come within `margin` of each other; pairs farther apart cannot touch, so the
/// result is `min(margin, true minimum)` and is positive exactly when nothing touches.
pub fn min_distance_near_pairs(world: &PhysicsWorld, margin: f32) -> f32 {
    let colliders: Vec<_> = world
        .colliders
        .iter()
        .map(|(_, c)| (c, c.compute_aabb()))
        .collect();
    let mut best = margin;
    for (a, (c1, aabb1)) in colliders.iter().enumerate() {
        for (c2, aabb2) in &colliders[a + 1..] {
            if (c1.parent().is_some() && c1.parent() == c2.parent())
                || !aabb1.loosened(margin).intersects(aabb2)
            {
                continue;
            }
            let d = query::distance(c1.position(), c1.shape(), c2.position(), c2.shape())
                .expect("test shapes are all supported by parry");
            best = best.min(d);
        }
    }
    best
}

/// The small-scene guidance settings the adapter and plugin tests share: 0.5 m/s² at most,
/// coasting at 0.5 m/s, critically damped; a FIRAS barrier within 0.5 m.
pub fn small_scene_config() -> GuidanceConfig {
    let gains = Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        ..Tuning::default()
    }
    .gains_without_overshoot()
    .expect("a critically damped tuning");
    GuidanceConfig {
        barrier: Barrier::Firas {
            strength: 0.01,
            influence: 0.5,
        },
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..GuidanceConfig::default()
    }
}

/// A rapier world without gravity.
pub fn free_space() -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    world
}

/// A random direction: a point of the cube `[-1, 1]³`, normalised (`x` at the centre).
pub fn random_axis(rng: &mut rand::rngs::StdRng) -> Vec3 {
    use rand::Rng;
    Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
    .try_normalize()
    .unwrap_or(Vec3::X)
}

/// A static goal at `(x, y, z)` with the identity attitude.
pub fn goal(x: f32, y: f32, z: f32) -> Goal {
    Goal::at(Vec3::new(x, y, z), Quat::IDENTITY)
}

/// A dynamic ball of radius 0.25 m at `at`.
pub fn ball(world: &mut PhysicsWorld, at: Vec3) -> RigidBodyHandle {
    world
        .insert(
            RigidBodyBuilder::dynamic().translation(at),
            ColliderBuilder::ball(0.25),
        )
        .0
}

/// Runs `seconds` of guidance and physics at the world's `dt`.
pub fn run(world: &mut PhysicsWorld, guidance: &mut hyperguide_rapier::Guidance, seconds: f32) {
    let steps = (seconds / world.integration_parameters.dt).round() as usize;
    for _ in 0..steps {
        guidance.step_world(world);
        world.step();
    }
}

/// The paths tests' patrol: six waypoints in a staircase, five 5 m legs with 90° corners
/// between them (25 m).
#[must_use]
pub fn staircase_patrol() -> Vec<Vec3> {
    vec![
        Vec3::ZERO,
        Vec3::new(5.0, 0.0, 0.0),
        Vec3::new(5.0, 5.0, 0.0),
        Vec3::new(10.0, 5.0, 0.0),
        Vec3::new(10.0, 10.0, 0.0),
        Vec3::new(15.0, 10.0, 0.0),
    ]
}
