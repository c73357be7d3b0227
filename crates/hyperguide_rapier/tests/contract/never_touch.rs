//! Never touch (SPEC §11): the braking-aware safety filter keeps every pair outside its
//! margin under actuator limits, on rapier's own integrator, from any start it can still
//! stop from, against a field that thrusts straight at the obstacle.

use glam::{Quat, Vec3};
use hyperguide_field::{ActuatorLimits, Barrier, Deflection, Goal, Safety, Tuning};
use hyperguide_rapier::{BodySettings, Escape, Guidance, GuidanceConfig};
use hyperguide_testing::traps::{
    CONTACT, Variant, crossing_beams, crossing_pair, run_guided, scene,
};
use proptest::prelude::*;
use rapier3d::parry::query;
use rapier3d::prelude::*;

/// A random convex shape a few tenths of a metre to a metre and a half across.
fn shape() -> impl Strategy<Value = SharedShape> {
    prop_oneof![
        (0.05f32..0.5).prop_map(SharedShape::ball),
        (0.05f32..0.8, 0.05f32..0.8, 0.05f32..0.8)
            .prop_map(|(x, y, z)| SharedShape::cuboid(x, y, z)),
        (0.05f32..0.6, 0.05f32..0.3).prop_map(|(h, r)| SharedShape::capsule_y(h, r)),
    ]
}

fn direction() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).try_normalize().unwrap_or(Vec3::X))
}

fn rotation() -> impl Strategy<Value = Quat> {
    (direction(), -3.0f32..3.0).prop_map(|(axis, angle)| Quat::from_axis_angle(axis, angle))
}

#[derive(Clone, Debug)]
struct Case {
    mover: SharedShape,
    obstacle: SharedShape,
    /// Both guided (each thrusting at the other), or the obstacle fixed.
    both_guided: bool,
    direction: Vec3,
    gap: f32,
    rotations: (Quat, Quat),
    /// The fraction of the fastest safe closing speed the mover starts with.
    speed_fraction: f32,
    /// The actuators' acceleration, m/s²; the field asks for several times more.
    accel: f32,
    dt: f32,
}

fn case() -> impl Strategy<Value = Case> {
    (
        shape(),
        shape(),
        any::<bool>(),
        direction(),
        0.3f32..4.0,
        (rotation(), rotation()),
        0.0f32..1.0,
        0.05f32..1.0,
        prop_oneof![Just(1.0 / 30.0), Just(1.0 / 60.0), Just(1.0 / 120.0)],
    )
        .prop_map(
            |(
                mover,
                obstacle,
                both_guided,
                direction,
                gap,
                rotations,
                speed_fraction,
                accel,
                dt,
            )| {
                Case {
                    mover,
                    obstacle,
                    both_guided,
                    direction,
                    gap,
                    rotations,
                    speed_fraction,
                    accel,
                    dt,
                }
            },
        )
}

/// Runs a case and returns the smallest exact separation seen over every step.
fn closest_pass(case: &Case) -> (f32, f32) {
    let safety = Safety::default();
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    world.integration_parameters.dt = case.dt;
    let (offset, gap) = place(case);
    let (q1, q2) = case.rotations;
    // The fastest closing speed the filter can still stop from (`h ≥ 0`), and a fraction
    // of it, all on the mover.
    let braking = case.accel * if case.both_guided { 2.0 } else { 1.0 };
    let room = gap - safety.margin - 0.05;
    let fastest = (2.0 * safety.braking_share * braking * room.max(0.0)).sqrt();
    let speed = case.speed_fraction * fastest;
    let mover_body = RigidBodyBuilder::dynamic()
        .pose(Pose::from_parts(case.direction * offset, q1))
        .linvel(-speed * case.direction);
    let (mover, mover_collider) = world.insert(
        mover_body,
        ColliderBuilder::new(case.mover.clone()).density(1000.0),
    );
    let obstacle_body = if case.both_guided {
        RigidBodyBuilder::dynamic()
    } else {
        RigidBodyBuilder::fixed()
    }
    .pose(Pose::from_parts(Vec3::ZERO, q2));
    let (obstacle, obstacle_collider) = world.insert(
        obstacle_body,
        ColliderBuilder::new(case.obstacle.clone()).density(1000.0),
    );
    let (mut guidance, gains) = thrusting_guidance(case, safety);
    let settings = |body: RigidBodyHandle, world: &PhysicsWorld| BodySettings {
        gains,
        limits: ActuatorLimits {
            max_force: world.bodies[body].mass() * case.accel,
            max_torque: f32::INFINITY,
        },
        gravity_compensation: false,
        ..BodySettings::default()
    };
    let far = 50.0 * case.direction;
    let mover_settings = settings(mover, &world);
    guidance
        .register_with(&world.bodies, mover, Goal::at(-far, q1), mover_settings)
        .unwrap();
    if case.both_guided {
        let obstacle_settings = settings(obstacle, &world);
        guidance
            .register_with(
                &world.bodies,
                obstacle,
                Goal::at(far, q2),
                obstacle_settings,
            )
            .unwrap();
    }
    let steps = (8.0 / case.dt) as usize;
    let mut closest = gap;
    for _ in 0..steps {
        guidance.step_world(&mut world);
        world.step();
        let (a, b) = (
            &world.colliders[mover_collider],
            &world.colliders[obstacle_collider],
        );
        let d = query::distance(a.position(), a.shape(), b.position(), b.shape()).unwrap();
        closest = closest.min(d);
    }
    (closest, gap)
}

/// Where the mover starts along `case.direction` so that its shape is `case.gap` from the
/// obstacle at the origin, and the gap there: (offset, gap).
fn place(case: &Case) -> (f32, f32) {
    let (q1, q2) = case.rotations;
    let probe = |offset: f32| {
        query::distance(
            &Pose::from_parts(case.direction * offset, q1),
            &*case.mover.0,
            &Pose::from_parts(Vec3::ZERO, q2),
            &*case.obstacle.0,
        )
        .unwrap_or(0.0)
    };
    let mut offset = case.gap;
    for _ in 0..40 {
        let d = probe(offset);
        if (d - case.gap).abs() < 1e-4 {
            break;
        }
        offset += case.gap - d;
    }
    (offset, probe(offset))
}

/// A guidance whose field thrusts at the other body with several times what the actuators
/// give, and whose barrier is too weak to matter: only the filter stands in the way.
fn thrusting_guidance(case: &Case, safety: Safety) -> (Guidance, hyperguide_field::Gains) {
    let gains = Tuning {
        max_accel: 4.0 * case.accel,
        coast_speed: 10.0,
        smoothing_length: 0.5,
        ..Tuning::default()
    }
    .gains()
    .unwrap();
    let config = GuidanceConfig {
        barrier: Barrier::Firas {
            strength: 1e-9,
            influence: 0.3,
        },
        deflection: Deflection::OFF,
        escape: Escape::OFF,
        safety,
        ..GuidanceConfig::default()
    };
    (Guidance::new(config).unwrap(), gains)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    /// From every start that can still stop (`h ≥ 0`), with the field thrusting straight
    /// at the other body and the actuators weaker than the gains, the pair never comes
    /// within the margin `d_s` (less 2 mm for parry's f32 distances).
    #[test]
    fn no_pair_comes_within_the_margin(case in case()) {
        let (closest, start) = closest_pass(&case);
        let margin = Safety::default().margin;
        prop_assert!(
            closest >= margin.min(start) - 2e-3,
            "closest pass {closest} m (from {start} m) under margin {margin} m"
        );
    }
}

/// The scene: two 10 kg beams with the truss's gains and 0.05 N of force each
/// (a quarter of `a_max`), head-on and crossing at right angles, 20 m apart. Without the
/// filter they touch; with it, no pair comes within `d_s`, and both arrive.
#[test]
fn beams_under_tight_actuators_never_touch() {
    let margin = Safety::default().margin;
    for directions in [
        &[Vec3::X, Vec3::NEG_X][..],
        &[Vec3::X, Vec3::Z],
        &[Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z],
    ] {
        let trap = crossing_beams(directions, 10.0, 0.05);
        let exact = run_guided(&trap, Variant::Exact, None);
        let full = run_guided(&trap, Variant::Full, None);
        eprintln!(
            "{} ways: exact {exact:?}\n  full {full:?}",
            directions.len()
        );
        assert!(full.arrived, "did not arrive: {full:?}");
        assert!(!full.contact && full.min_separation > margin, "{full:?}");
        if directions.len() == 2 && directions[1] == Vec3::NEG_X {
            assert!(
                exact.contact,
                "the exact law already kept head-on beams apart"
            );
        }
    }
}

/// trapbench's `tight` family, first seeds: head-on, crossing and 4-way crossings with
/// actuators at ¼ to ½ of `a_max`.
#[test]
fn the_tight_family_never_touches() {
    let margin = Safety::default().margin;
    for seed in 0..6 {
        let trap = scene("tight", seed);
        let full = run_guided(&trap, Variant::Full, None);
        assert!(full.arrived, "tight {seed}: {full:?}");
        assert!(
            !full.contact && full.min_separation > margin.max(CONTACT),
            "tight {seed}: {full:?}"
        );
    }
}

/// The scene: two 3 m beams crossing at a right angle, 5 cm apart in height, with
/// 0.05 N and 0.05 N·m, and its neighbours (other angles, in one plane, a tenth of the
/// gains). The beams roll about their long axes, and a rolling box's closest corner jumps
/// to the next one, which turns in: before the pair was taken to close by its witness
/// points' turning speeds whatever their direction, the end of one slid into the side of
/// the other at t ≈ 119 s. No pair comes within `d_s` (less 2 mm); the scene
/// arrives.
#[test]
fn beams_crossing_nearly_in_one_plane_never_touch() {
    let margin = Safety::default().margin;
    for degrees in [45.0f32, 90.0, 135.0] {
        for height in [0.0, 0.05] {
            for limit in [0.05, 0.02] {
                let trap = crossing_pair(degrees.to_radians(), height, limit, limit);
                let full = run_guided(&trap, Variant::Full, None);
                let scene = format!("{degrees}°, {height} m apart, {limit} N and N·m");
                assert!(
                    !full.contact && full.min_separation >= margin - 2e-3,
                    "{scene}: {full:?}"
                );
                if degrees == 90.0 && height == 0.05 && limit == 0.05 {
                    assert!(full.arrived, "{scene}: did not arrive: {full:?}");
                }
            }
        }
    }
}
