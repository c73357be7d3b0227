//! Never touch in the scenes games build (SPEC §11, "What the guarantee assumes"): a
//! game's own force on a guided body, the body's own damping, and a crate resting on a
//! shelf above it. Each scene broke the guarantee, or the goal, before its model.

use glam::Vec3;
use hyperguide_field::{ActuatorLimits, Barrier, Safety};
use hyperguide_rapier::{BodySettings, Guidance, GuidanceConfig};
use hyperguide_testing::{self as common, free_space, goal, min_distance_near_pairs};
use rapier3d::prelude::*;

/// A guided ball of radius 0.25 m at `at`, its force limited to `accel` m/s² times its
/// mass; its settings.
fn limited_ball(
    world: &mut PhysicsWorld,
    guidance: &Guidance,
    at: Vec3,
    accel: f32,
) -> (RigidBodyHandle, BodySettings) {
    let handle = common::ball(world, at);
    let mut settings = guidance.config().default_settings;
    settings.limits = ActuatorLimits {
        max_force: accel * world.bodies[handle].mass(),
        ..ActuatorLimits::default()
    };
    (handle, settings)
}

/// Runs `seconds` and returns the closest pass between any two colliders on different
/// bodies over the run, m.
fn closest_over(world: &mut PhysicsWorld, guidance: &mut Guidance, seconds: f32) -> f32 {
    let steps = (seconds / world.integration_parameters.dt).round() as usize;
    let mut closest = f32::INFINITY;
    for _ in 0..steps {
        guidance.step_world(world);
        world.step();
        closest = closest.min(min_distance_near_pairs(world, 1.0));
    }
    closest
}

/// The game pushes a guided ball toward a wall with a force of its own, 0.45 of the
/// actuator limit, its goal 0.6 m in front of the wall: the soft well near the goal gives
/// way to it. Before the filter counted the user's force (it predicted the ball's
/// acceleration without it), the ball was pushed to the wall and stayed there; now it
/// holds outside the margin.
#[test]
fn a_game_force_toward_a_wall_does_not_push_the_body_into_it() {
    let mut world = free_space();
    world.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::cuboid(0.1, 2.0, 2.0),
    );
    let mut guidance = Guidance::new(GuidanceConfig::default()).unwrap();
    let (ball, settings) = limited_ball(&mut world, &guidance, Vec3::new(6.0, 0.0, 0.0), 1.0);
    let wind = -0.45 * settings.limits.max_force * Vec3::X;
    world.bodies[ball].add_force(wind, true);
    guidance
        .register_with(&world.bodies, ball, goal(0.95, 0.0, 0.0), settings)
        .unwrap();
    let closest = closest_over(&mut world, &mut guidance, 60.0);
    let margin = Safety::default().margin;
    assert!(
        closest >= margin - 2e-3,
        "the wind pushed the ball to {closest} m of the wall (margin {margin} m)"
    );
    // The game's force is still on the body: the guidance swapped only its own.
    guidance.remove(&mut world.bodies, ball).unwrap();
    let user = world.bodies[ball].user_force();
    assert!((user - wind).length() < 1e-6, "{user} against {wind}");
}

/// Winds over many scenes: a wall, a ball 3–6 m from it, its goal 0.3–1 m in front of the
/// wall, and a game's force of up to half the actuator limit, within 60° of straight at
/// the wall. The full guidance keeps the margin in every seed; the law alone (no filter)
/// is pushed into the wall in some, which the test counts, so that the scenes test
/// something.
#[test]
fn winds_toward_walls_never_push_a_body_into_them() {
    use hyperguide_field::Deflection;
    use hyperguide_rapier::Escape;
    use rand::{Rng, SeedableRng, rngs::StdRng};
    let margin = Safety::default().margin;
    let run = |seed: u64, full: bool| {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut world = free_space();
        world.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::cuboid(0.1, 3.0, 3.0),
        );
        let mut config = GuidanceConfig::default();
        if !full {
            (config.safety, config.deflection, config.escape) =
                (Safety::OFF, Deflection::OFF, Escape::OFF);
        }
        let mut guidance = Guidance::new(config).unwrap();
        let start = Vec3::new(rng.random_range(3.0..6.0), rng.random_range(-1.0..1.0), 0.0);
        let (ball, settings) = limited_ball(&mut world, &guidance, start, 1.0);
        let tilt = rng.random_range(-1.0..1.0f32) * 60f32.to_radians();
        let strength = rng.random_range(0.0..0.5) * settings.limits.max_force;
        let wind = strength * Vec3::new(-tilt.cos(), tilt.sin(), 0.0);
        world.bodies[ball].add_force(wind, true);
        let at = 0.1 + 0.25 + rng.random_range(0.3..1.0);
        guidance
            .register_with(&world.bodies, ball, goal(at, 0.0, 0.0), settings)
            .unwrap();
        closest_over(&mut world, &mut guidance, 40.0)
    };
    let seeds = 0..40;
    let failing: Vec<_> = seeds
        .clone()
        .filter(|&seed| run(seed, true) < margin - 2e-3)
        .collect();
    let plain = seeds
        .filter(|&seed| run(seed, false) < margin - 2e-3)
        .count();
    eprintln!("within the margin: full guidance {failing:?}; the law alone {plain} of 40");
    assert!(failing.is_empty(), "seeds within the margin: {failing:?}");
    assert!(
        plain > 0,
        "the scenes no longer push the law alone into the wall"
    );
}

/// A drone hovers 0.2 m under a crate that rests, awake, on a thin shelf (the shelf left
/// out of the guidance, as a game leaves out what it builds its level of). The crate does
/// not fall: the shelf holds it. Before the filter judged an unguided body's acceleration
/// by what it did (it took gravity alone), it braked the drone for a crate falling at g,
/// and the drone sank 0.4 m from its goal, with no flag.
#[test]
fn a_crate_resting_on_a_shelf_does_not_push_the_body_under_it() {
    let mut world = PhysicsWorld::new();
    let shelf = world
        .insert(
            RigidBodyBuilder::fixed().translation(Vec3::new(0.0, 1.0, 0.0)),
            ColliderBuilder::cuboid(1.0, 0.02, 1.0),
        )
        .1;
    world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vec3::new(0.0, 1.22, 0.0))
            .can_sleep(false),
        ColliderBuilder::cuboid(0.2, 0.2, 0.2),
    );
    // A barrier too weak to matter at 0.2 m: what moves the drone is the filter alone.
    let config = GuidanceConfig {
        barrier: Barrier::Firas {
            strength: 1e-6,
            influence: 0.3,
        },
        ..GuidanceConfig::default()
    };
    let mut guidance = Guidance::new(config)
        .unwrap()
        .with_filter(move |handle, _| handle != shelf);
    let hover = Vec3::new(0.0, 1.0 - 0.02 - 0.2 - 0.25, 0.0);
    let (drone, mut settings) = limited_ball(&mut world, &guidance, hover, 1.0);
    settings.gravity_compensation = true;
    settings.limits.max_force += 9.81 * world.bodies[drone].mass();
    guidance
        .register_with(
            &world.bodies,
            drone,
            goal(hover.x, hover.y, hover.z),
            settings,
        )
        .unwrap();
    common::run(&mut world, &mut guidance, 10.0);
    let sunk = hover.y - world.bodies[drone].translation().y;
    assert!(sunk.abs() < 0.01, "the drone sank {sunk} m");
}

/// A pair parry cannot measure (a ball over voxel terrain: parry 0.30 has no distance
/// query for voxels) is not guarded, so the guarantee does not hold there: the body says
/// so, every step it is within reach, not only the step's count.
#[test]
fn a_pair_parry_cannot_measure_is_reported_on_the_body() {
    let mut world = free_space();
    let cells: Vec<_> = (-4..4)
        .flat_map(|x| (-4..4).map(move |z| glam::IVec3::new(x, 0, z)))
        .collect();
    world.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::voxels(Vec3::splat(0.5), &cells),
    );
    let mut guidance = Guidance::new(GuidanceConfig::default()).unwrap();
    let ball = common::ball(&mut world, Vec3::new(0.0, 0.75, 0.0));
    guidance
        .register(&world.bodies, ball, goal(1.0, 0.75, 0.0))
        .unwrap();
    let report = guidance.step_world(&mut world);
    assert!(report.unsupported_pairs > 0, "{report:?}");
    assert_eq!(
        report.bodies[0].unmeasured_pairs as usize,
        report.unsupported_pairs
    );
}
