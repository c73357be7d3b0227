//! Bad input and faults at run time: typed errors, finite forces, nothing lost.
//! Each test names the class of fault it covers.

use hyperguide_testing::{self as common, free_space, goal};

use glam::{Quat, Vec3};
use hyperguide_field::{ActuatorLimits, Barrier, Goal, ParameterError};
use hyperguide_rapier::{BodySettings, DropReason, Guidance, GuidanceConfig, GuidanceError};
use rapier3d::prelude::*;

fn all_forces_finite(world: &PhysicsWorld) -> bool {
    world
        .bodies
        .iter()
        .all(|(_, b)| b.user_force().is_finite() && b.user_torque().is_finite())
}

/// Gains, limits and influence distances: non-finite, zero or negative values are typed
/// errors naming the field and the value.
#[test]
fn bad_gains_limits_and_influence_are_named() {
    let mut config = common::small_scene_config();
    config.barrier = Barrier::Firas {
        strength: 0.01,
        influence: 0.0,
    };
    assert!(matches!(
        Guidance::new(config),
        Err(GuidanceError::Parameter {
            context: "barrier",
            source: ParameterError::NotPositive {
                field: "influence",
                ..
            },
            ..
        })
    ));
    for (max_force, field) in [
        (0.0, "max_force"),
        (-1.0, "max_force"),
        (f32::NAN, "max_force"),
    ] {
        let mut config = common::small_scene_config();
        config.default_settings.limits = ActuatorLimits {
            max_force,
            ..ActuatorLimits::default()
        };
        let error = Guidance::new(config).err().expect("rejected").to_string();
        assert!(error.contains(field), "{error}");
    }
    let mut config = common::small_scene_config();
    config.default_settings.gains.position_gain = f32::INFINITY;
    let error = Guidance::new(config).err().expect("rejected").to_string();
    assert!(
        error.contains("position_gain") && error.contains("inf"),
        "{error}"
    );
    // Per-body settings are checked at registration.
    let mut world = free_space();
    let body = world
        .insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.2))
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    let mut settings = guidance.config().default_settings;
    settings.gains.angular_damping = hyperguide_field::AngularDamping::Uniform(-0.5);
    let error = guidance
        .register_with(&world.bodies, body, goal(1.0, 0.0, 0.0), settings)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("angular_damping") && error.contains("-0.5"),
        "{error}"
    );
}

/// Goals: non-finite components are rejected; quaternions are normalised when within 1e-3
/// of unit norm and rejected otherwise.
#[test]
fn goals_are_checked_and_normalised() {
    let mut world = free_space();
    let body = world
        .insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.2))
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    let skewed = Goal::at(Vec3::ONE, Quat::from_xyzw(0.0, 0.0, 0.0, 1.5));
    let error = guidance
        .register(&world.bodies, body, skewed)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("rotation") && error.contains("1.5"),
        "{error}"
    );
    let nan = Goal::at(Vec3::ONE, Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0));
    let error = guidance
        .register(&world.bodies, body, nan)
        .unwrap_err()
        .to_string();
    assert!(error.contains("rotation.x"), "{error}");
    let nearly = Goal::at(Vec3::ONE, Quat::from_xyzw(0.0, 0.0, 0.0, 1.0008));
    guidance.register(&world.bodies, body, nearly).unwrap();
    assert_eq!(guidance.goal(body).unwrap().rotation, Quat::IDENTITY);
}

/// Bodies: zero or negative mass is a typed error.
#[test]
fn massless_and_negative_mass_bodies_are_rejected() {
    let mut world = free_space();
    let negative = world
        .insert(
            RigidBodyBuilder::dynamic(),
            ColliderBuilder::ball(0.2).mass(-3.0),
        )
        .0;
    let zero = world
        .insert(
            RigidBodyBuilder::dynamic(),
            ColliderBuilder::ball(0.2).mass(0.0),
        )
        .0;
    let guidance = &mut Guidance::new(common::small_scene_config()).unwrap();
    for body in [negative, zero] {
        let result = guidance.register(&world.bodies, body, goal(1.0, 0.0, 0.0));
        assert!(
            matches!(result, Err(GuidanceError::NoMass { .. })),
            "{result:?}"
        );
    }
}

/// Locked rotations (zero inertia about some axes) work: the body is still guided, and
/// the guidance commands no torque about the locked axes.
#[test]
fn locked_rotation_axes_get_no_torque() {
    let mut world = free_space();
    let rotation = Quat::from_rotation_x(0.5) * Quat::from_rotation_y(0.4);
    let partly = world
        .insert(
            RigidBodyBuilder::dynamic()
                .rotation(rotation.to_scaled_axis())
                .enabled_rotations(false, true, false),
            ColliderBuilder::cuboid(0.6, 0.2, 0.1),
        )
        .0;
    let fully = world
        .insert(
            RigidBodyBuilder::dynamic()
                .translation(Vec3::new(0.0, 3.0, 0.0))
                .lock_rotations(),
            ColliderBuilder::cuboid(0.6, 0.2, 0.1),
        )
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, partly, goal(2.0, 0.0, 0.0))
        .unwrap();
    guidance
        .register(
            &world.bodies,
            fully,
            Goal::at(Vec3::new(2.0, 3.0, 0.0), Quat::from_rotation_z(1.0)),
        )
        .unwrap();
    for _ in 0..60 * 40 {
        let report = guidance.step_world(&mut world);
        for body in &report.bodies {
            assert!(body.commanded_angular_accel.is_finite());
        }
        let torque = world.bodies[partly].user_torque();
        assert!(
            torque.x.abs() < 1e-6 && torque.z.abs() < 1e-6,
            "torque {torque}"
        );
        assert_eq!(world.bodies[fully].user_torque(), Vec3::ZERO);
        world.step();
    }
    let report = guidance.report();
    assert!(report.body(partly).unwrap().position_error < 0.01);
    assert!(report.body(fully).unwrap().position_error < 0.01);
}

/// Overlap: bodies that start interpenetrating get a finite push along the contact normal,
/// the overlap is reported, and the pair separates. (The push at `d <= 0` is the barrier's
/// largest; actuator limits keep it to what the bodies can do, so they then settle.)
#[test]
fn overlapping_start_is_reported_pushed_apart_and_finite() {
    let mut world = free_space();
    let mut config = common::small_scene_config();
    config.default_settings.limits.max_force = 0.5;
    let a = world
        .insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.3))
        .0;
    let b = world
        .insert(
            RigidBodyBuilder::dynamic().translation(Vec3::new(0.4, 0.0, 0.0)),
            ColliderBuilder::ball(0.3),
        )
        .0;
    let mut guidance = Guidance::new(config).unwrap();
    guidance
        .register(&world.bodies, a, goal(-1.0, 0.0, 0.0))
        .unwrap();
    guidance
        .register(&world.bodies, b, goal(1.5, 0.0, 0.0))
        .unwrap();
    let report = guidance.step_world(&mut world);
    assert_eq!(report.overlapping_pairs, 1);
    assert!(report.min_separation < 0.0);
    let (fa, fb) = (world.bodies[a].user_force(), world.bodies[b].user_force());
    assert!(fa.is_finite() && fb.is_finite());
    assert!(
        fa.x < 0.0 && fb.x > 0.0,
        "pushed apart along the normal: {fa}, {fb}"
    );
    world.step();
    let mut separated = false;
    for _ in 0..60 * 40 {
        let report = guidance.step_world(&mut world);
        assert!(all_forces_finite(&world));
        separated |= report.overlapping_pairs == 0;
        world.step();
    }
    assert!(separated);
    assert!(guidance.report().converged);
}

/// Removed and non-finite bodies are dropped from guidance and reported; the others keep
/// finite forces.
#[test]
fn non_finite_body_is_dropped_and_reported() {
    let mut world = free_space();
    let sick = world
        .insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.2))
        .0;
    let healthy = world
        .insert(
            RigidBodyBuilder::dynamic().translation(Vec3::new(0.6, 0.0, 0.0)),
            ColliderBuilder::ball(0.2),
        )
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, sick, goal(-2.0, 0.0, 0.0))
        .unwrap();
    guidance
        .register(&world.bodies, healthy, goal(2.0, 0.0, 0.0))
        .unwrap();
    guidance.step_world(&mut world);
    world.step();
    world.bodies[sick].set_linvel(Vec3::new(f32::NAN, 0.0, 0.0), true);
    let report = guidance.step_world(&mut world);
    assert_eq!(report.dropped.len(), 1);
    assert_eq!(report.dropped[0].handle, sick);
    assert_eq!(report.dropped[0].reason, DropReason::NonFinite);
    assert!(all_forces_finite(&world));
    assert_eq!(
        world.bodies[sick].user_force(),
        Vec3::ZERO,
        "its guidance force is taken off"
    );
    // A body that stops being dynamic is dropped too.
    world.bodies[healthy].set_body_type(RigidBodyType::Fixed, true);
    let report = guidance.step_world(&mut world);
    assert_eq!(report.dropped[0].reason, DropReason::NotGuidable);
    assert_eq!(guidance.handles().len(), 0);
}

/// Timestep spikes (dt of 0.1 s, and one step of 1 s) keep the forces finite and within the
/// actuator limits.
#[test]
fn timestep_spikes_keep_forces_finite_and_limited() {
    let mut world = free_space();
    let limits = ActuatorLimits {
        max_force: 2.0,
        max_torque: 0.5,
    };
    let mut config: GuidanceConfig = common::small_scene_config();
    config.default_settings = BodySettings {
        limits,
        ..config.default_settings
    };
    let mut guidance = Guidance::new(config).unwrap();
    let mut bodies = Vec::new();
    for i in 0..6 {
        let at = Vec3::new(i as f32 * 0.7, 0.0, 0.0);
        let body = world
            .insert(
                RigidBodyBuilder::dynamic().translation(at),
                ColliderBuilder::cuboid(0.3, 0.1, 0.1),
            )
            .0;
        guidance
            .register(
                &world.bodies,
                body,
                Goal::at(Vec3::new(3.5 - at.x, 1.0, 0.0), Quat::from_rotation_z(2.0)),
            )
            .unwrap();
        bodies.push(body);
    }
    for step in 0..600 {
        world.integration_parameters.dt = match step {
            300 => 1.0,
            s if s % 3 == 0 => 0.1,
            _ => 1.0 / 60.0,
        };
        guidance.step_world(&mut world);
        for &body in &bodies {
            let (f, t) = (
                world.bodies[body].user_force(),
                world.bodies[body].user_torque(),
            );
            assert!(f.is_finite() && t.is_finite(), "step {step}");
            assert!(f.length() <= limits.max_force * (1.0 + 1e-5));
            assert!(t.length() <= limits.max_torque * (1.0 + 1e-5));
        }
        world.step();
    }
}

/// Huge distances: a body 1e6 m from its goal gets a finite, bounded command, and says
/// that f32 no longer resolves its margin there (0.06 m spacing against 5 mm).
#[test]
fn body_a_million_metres_away_gets_a_bounded_command() {
    let mut world = free_space();
    let body = world
        .insert(
            RigidBodyBuilder::dynamic().translation(Vec3::new(1e6, -1e6, 1e6)),
            ColliderBuilder::ball(0.5),
        )
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(0.0, 0.0, 0.0))
        .unwrap();
    let a_max = guidance.config().default_settings.gains.max_accel();
    for _ in 0..120 {
        let report = guidance.step_world(&mut world);
        assert!(report.max_accel.is_finite() && report.max_accel <= a_max * (1.0 + 1e-5));
        assert!(report.w.is_finite());
        assert!(report.bodies[0].imprecise);
        world.step();
    }
}

/// 10,000 bodies in a 1.5 m cube, many overlapping: no panic, finite forces.
#[test]
fn ten_thousand_bodies_in_a_tiny_volume_stay_finite() {
    let mut world = free_space();
    let mut config = common::small_scene_config();
    config.barrier = Barrier::Firas {
        strength: 1e-4,
        influence: 0.02,
    };
    let mut guidance = Guidance::new(config).unwrap();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32 * 1.5
    };
    for _ in 0..10_000 {
        let at = Vec3::new(next(), next(), next());
        let body = world
            .insert(
                RigidBodyBuilder::dynamic().translation(at),
                ColliderBuilder::ball(0.03),
            )
            .0;
        guidance
            .register(&world.bodies, body, goal(next(), next(), next()))
            .unwrap();
    }
    for _ in 0..2 {
        let report = guidance.step_world(&mut world);
        assert!(report.w.is_finite() && report.max_accel.is_finite());
        assert!(report.pairs_evaluated > 0);
        assert!(all_forces_finite(&world));
        world.step();
    }
}

/// Sleeping: a settled body that the user wakes, and one whose goal changes while asleep,
/// are guided again.
#[test]
fn woken_and_re_goaled_sleepers_are_guided() {
    let mut world = free_space();
    let body = world
        .insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.2))
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(0.5, 0.0, 0.0))
        .unwrap();
    let run = |world: &mut PhysicsWorld, guidance: &mut Guidance, steps: usize| {
        for _ in 0..steps {
            guidance.step_world(world);
            world.step();
        }
    };
    run(&mut world, &mut guidance, 60 * 40);
    assert!(world.bodies[body].is_sleeping());
    world.bodies[body].wake_up(true);
    world.bodies[body].set_linvel(Vec3::new(0.0, 0.3, 0.0), true);
    run(&mut world, &mut guidance, 60 * 40);
    assert!(guidance.report().body(body).unwrap().position_error < 0.01);
    assert!(world.bodies[body].is_sleeping());
    guidance.set_goal(body, goal(-1.0, 0.0, 0.0)).unwrap();
    run(&mut world, &mut guidance, 60 * 40);
    assert!(guidance.report().body(body).unwrap().position_error < 0.01);
}

/// A timestep that is not finite and positive (a paused game's 0, a negative or NaN one)
/// steps nothing: the report says so, the forces on the body and the clock are as they
/// were, and the next good step guides as before. Before, such a `dt` was stepped like
/// any other: the guidance's clock went back, or became NaN, and nothing said so.
#[test]
fn a_timestep_that_is_not_positive_steps_nothing_and_says_so() {
    let mut world = free_space();
    let body = common::ball(&mut world, Vec3::ZERO);
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(2.0, 0.0, 0.0))
        .unwrap();
    common::run(&mut world, &mut guidance, 0.5);
    let (force, time) = (world.bodies[body].user_force(), guidance.report().time);
    let good = world.integration_parameters.dt;
    for dt in [0.0, -1.0 / 60.0, f32::NAN, f32::INFINITY] {
        world.integration_parameters.dt = dt;
        let report = guidance.step_world(&mut world);
        match report.refused {
            Some(hyperguide_rapier::Refusal::Timestep { dt: given }) => {
                assert_eq!(given.to_bits(), dt.to_bits());
            }
            other => panic!("dt = {dt}: {other:?}"),
        }
        assert_eq!(report.time, time, "dt = {dt}: the clock moved");
        assert_eq!(world.bodies[body].user_force(), force, "dt = {dt}");
    }
    world.integration_parameters.dt = good;
    let report = guidance.step_world(&mut world);
    assert_eq!(report.refused, None);
    assert!(report.time > time && report.bodies.len() == 1);
    assert!(!report.bodies[0].imprecise, "at the origin");
    assert!(all_forces_finite(&world));
}

/// A state so far out that the field's arithmetic overflows (a goal 6e38 m away) gives a
/// command that is not finite: it never reaches rapier, and the body says so. Before, the
/// body's force came out NaN.
#[test]
fn a_command_that_is_not_finite_is_withheld_and_reported() {
    let mut world = free_space();
    let body = world
        .insert(
            RigidBodyBuilder::dynamic().translation(Vec3::new(3e38, 0.0, 0.0)),
            ColliderBuilder::ball(0.25),
        )
        .0;
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(-3e38, 0.0, 0.0))
        .unwrap();
    let report = guidance.step_world(&mut world);
    assert_eq!(report.withheld_commands, 1);
    assert!(report.bodies[0].command_withheld);
    assert!(
        all_forces_finite(&world),
        "{}",
        world.bodies[body].user_force()
    );
}
