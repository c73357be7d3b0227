//! Regression tests for the defects found in review, one each, named for what broke.

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, ParameterError};
use hyperguide_rapier::{
    Deflection, DropReason, Guidance, GuidanceConfig, GuidanceError, ParameterScope, StepReport,
};
use hyperguide_testing::{self as common, assert_close, free_space, goal};
use rand::{Rng, SeedableRng, rngs::StdRng};
use rapier3d::parry::query;
use rapier3d::prelude::*;

/// A user filter that rejects one collider of a guided–guided pair removes the pair
/// whichever side the list sees it from: the collider indices' order must not matter.
#[test]
fn the_obstacle_filter_applies_to_both_colliders_of_a_guided_pair() {
    for rejected_first in [true, false] {
        let mut world = free_space();
        let (first, first_collider) =
            world.insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.25));
        let (second, second_collider) = world.insert(
            RigidBodyBuilder::dynamic().translation(Vec3::new(0.7, 0.0, 0.0)),
            ColliderBuilder::ball(0.25),
        );
        let rejected = if rejected_first {
            first_collider
        } else {
            second_collider
        };
        let mut guidance = Guidance::new(common::small_scene_config())
            .unwrap()
            .with_filter(move |handle, _| handle != rejected);
        guidance
            .register(&world.bodies, first, goal(0.0, 0.0, 0.0))
            .unwrap();
        guidance
            .register(&world.bodies, second, goal(0.7, 0.0, 0.0))
            .unwrap();
        let report = guidance.step_world(&mut world);
        assert_eq!(
            report.pairs_evaluated, 0,
            "the filtered pair pushed (rejected collider first: {rejected_first})"
        );
        assert_eq!(guidance.candidate_pairs().len(), 0);
        // Both bodies sit at their goals: nothing pushes either.
        assert_eq!(world.bodies[first].user_force(), Vec3::ZERO);
        assert_eq!(world.bodies[second].user_force(), Vec3::ZERO);
    }
}

/// Pairs measured right at `d0`: the report counts a pair within `d0` exactly when its
/// measured distance is at most `d0`, so a reported pair never reads `≥ d0`, and a pair
/// that parry measures clearly inside `d0` is never missed. (The deflection is off, so
/// that `d0` is the reach.)
#[test]
fn pairs_at_the_influence_distance_are_reported_consistently() {
    let d0 = 0.3;
    let config = GuidanceConfig {
        barrier: Barrier::Firas {
            strength: 0.002,
            influence: d0,
        },
        deflection: Deflection::OFF,
        ..common::small_scene_config()
    };
    let mut rng = StdRng::seed_from_u64(4);
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..1500 {
        let beam = ColliderBuilder::cuboid(1.5, 0.1, 0.1);
        let random_rotation = |rng: &mut StdRng| {
            Quat::from_euler(
                glam::EulerRot::XYZ,
                rng.random_range(-3.1..3.1),
                rng.random_range(-3.1..3.1),
                rng.random_range(-3.1..3.1),
            )
        };
        let (q1, q2) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let direction = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize_or(Vec3::X);
        // Slide the second beam along `direction` until parry reads the target distance.
        let target = d0 * (1.0 + rng.random_range(-3e-3..3e-3));
        let shape = beam.shape.clone();
        let distance_at = |s: f32| {
            let p1 = Pose::from_parts(Vec3::ZERO, q1);
            let p2 = Pose::from_parts(direction * s, q2);
            query::distance(&p1, &*shape, &p2, &*shape).unwrap()
        };
        let (mut low, mut high) = (0.0f32, 4.0f32);
        for _ in 0..60 {
            let mid = 0.5 * (low + high);
            if distance_at(mid) < target {
                low = mid;
            } else {
                high = mid;
            }
        }
        let offset = 0.5 * (low + high);
        let reference = distance_at(offset);

        let mut world = free_space();
        let body = world
            .insert(
                RigidBodyBuilder::dynamic().rotation(q1.to_scaled_axis()),
                beam,
            )
            .0;
        world.insert(
            RigidBodyBuilder::fixed()
                .translation(direction * offset)
                .rotation(q2.to_scaled_axis()),
            ColliderBuilder::cuboid(1.5, 0.1, 0.1),
        );
        let mut guidance = Guidance::new(config).unwrap();
        guidance
            .register(
                &world.bodies,
                body,
                hyperguide_field::Goal::at(Vec3::ZERO, q1),
            )
            .unwrap();
        let report = guidance.step_world(&mut world);
        if report.pairs_evaluated > 0 {
            inside += 1;
            assert!(
                report.min_separation <= d0,
                "a pair reported within d0 reads {} m (parry: {reference} m)",
                report.min_separation
            );
        } else {
            outside += 1;
            assert!(
                reference > d0 * (1.0 - 2e-3),
                "a pair parry reads at {reference} m (< d0 = {d0}) was not reported"
            );
        }
    }
    eprintln!("pairs at d0: {inside} reported within, {outside} beyond");
    assert!(
        inside > 100 && outside > 100,
        "{inside} within, {outside} beyond"
    );
}

/// Before any step, and in a step with no pair within `d0`, the closest separation is
/// `∞`, as documented, not 0.
#[test]
fn min_separation_is_infinite_when_no_pair_is_near() {
    assert_eq!(StepReport::default().min_separation, f32::INFINITY);
    let guidance = Guidance::new(common::small_scene_config()).unwrap();
    assert_eq!(guidance.report().min_separation, f32::INFINITY);
}

/// Under gravity without compensation, the reported command is what the body does:
/// gravity included.
#[test]
fn the_reported_acceleration_includes_gravity() {
    let mut world = free_space();
    world.gravity = Vec3::new(0.0, -9.81, 0.0);
    let body = common::ball(&mut world, Vec3::ZERO);
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(2.0, 0.0, 0.0))
        .unwrap();
    let before = world.bodies[body].linvel();
    let reported = guidance.step_world(&mut world).bodies[0].commanded_accel;
    world.step();
    let measured = (world.bodies[body].linvel() - before) / world.integration_parameters.dt;
    assert_close!(reported, measured, 1e-3, "reported vs Δv/dt");
    assert!(reported.y < -9.0, "{reported}");
}

/// Guidance-wide parameter errors say so, rather than naming an invalid body handle.
#[test]
fn guidance_wide_errors_name_the_guidance() {
    let mut config = common::small_scene_config();
    config.barrier = Barrier::Firas {
        strength: 0.002,
        influence: -1.0,
    };
    let error = Guidance::new(config).err().expect("rejected");
    assert!(
        matches!(
            error,
            GuidanceError::Parameter {
                scope: ParameterScope::Guidance,
                context: "barrier",
                source: ParameterError::NotPositive { .. } | ParameterError::OutOfRange { .. },
            }
        ),
        "{error:?}"
    );
    let text = error.to_string();
    assert!(
        text.contains("guidance configuration") && !text.contains("RigidBodyHandle"),
        "{text}"
    );
    assert!(
        std::error::Error::source(&error).is_some(),
        "the ParameterError is the source"
    );
}

/// Bodies that become unguidable in one step for different reasons are each dropped with
/// their own reason, once, and the others keep being guided.
#[test]
fn bodies_dropped_together_keep_their_reasons() {
    let mut world = free_space();
    let removed = common::ball(&mut world, Vec3::ZERO);
    let kept = common::ball(&mut world, Vec3::new(3.0, 0.0, 0.0));
    let frozen = common::ball(&mut world, Vec3::new(-3.0, 0.0, 0.0));
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    for (body, x) in [(removed, 0.0), (kept, 3.0), (frozen, -3.0)] {
        guidance
            .register(&world.bodies, body, goal(x, 1.0, 0.0))
            .unwrap();
    }
    common::run(&mut world, &mut guidance, 0.5);
    world.remove_body(removed);
    world.bodies[frozen].set_body_type(RigidBodyType::KinematicPositionBased, true);
    let report = guidance.step_world(&mut world).clone();
    let reasons: Vec<_> = report
        .dropped
        .iter()
        .map(|d| (d.handle, d.reason))
        .collect();
    assert_eq!(
        reasons,
        vec![
            (removed, DropReason::Removed),
            (frozen, DropReason::NotGuidable)
        ]
    );
    assert_eq!(report.bodies.len(), 1);
    assert_eq!(report.bodies[0].handle, kept);
    assert_eq!(guidance.handles().collect::<Vec<_>>(), vec![kept]);
    world.step();
    assert!(guidance.step_world(&mut world).dropped.is_empty());
}

/// Ten metres from the origin, f32 cannot resolve the last millimetre of a slow approach:
/// a body that has converged there is still allowed to sleep.
#[test]
fn a_converged_body_far_from_the_origin_sleeps() {
    let mut world = free_space();
    let start = Vec3::new(10.0, 0.0, 0.0);
    let body = common::ball(&mut world, start);
    let mut guidance = Guidance::new(GuidanceConfig {
        default_settings: hyperguide_rapier::scenario::truss()
            .resolve()
            .unwrap()
            .config
            .default_settings,
        ..common::small_scene_config()
    })
    .unwrap();
    guidance
        .register(&world.bodies, body, goal(10.05, 0.0, 0.0))
        .unwrap();
    let mut converged_at = None;
    let mut slept_at = None;
    for step in 0..60 * 600 {
        let report = guidance.step_world(&mut world);
        if report.converged && converged_at.is_none() {
            converged_at = Some(step);
        }
        world.step();
        if world.bodies[body].is_sleeping() {
            slept_at = Some(step);
            break;
        }
    }
    let error = guidance.report().bodies[0].position_error;
    eprintln!("converged at step {converged_at:?}, asleep at {slept_at:?}, error {error} m");
    assert!(converged_at.is_some(), "never converged");
    assert!(slept_at.is_some(), "converged at {error} m but never slept");
}

/// Issue 21, hole 1: a body that compensates gravity with less force than its weight has
/// no braking at all. It used to get no safety constraint and no report (the flag was
/// judged at registration, without gravity); it is under-actuated every step, and its
/// filter, still on, says it cannot stop a pair that closes.
#[test]
fn a_body_without_braking_is_reported_and_still_filtered() {
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::new(0.0, -9.81, 0.0);
    let (body, _) = world.insert(
        RigidBodyBuilder::dynamic().linvel(Vec3::new(0.3, 0.0, 0.0)),
        ColliderBuilder::ball(0.25).mass(1.0),
    );
    world.insert(
        RigidBodyBuilder::fixed().translation(Vec3::new(1.0, 0.0, 0.0)),
        ColliderBuilder::cuboid(0.1, 1.0, 1.0),
    );
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    let settings = hyperguide_rapier::BodySettings {
        limits: hyperguide_field::ActuatorLimits {
            max_force: 5.0,
            max_torque: 1.0,
        },
        gravity_compensation: true,
        ..guidance.config().default_settings
    };
    guidance
        .register_with(&world.bodies, body, goal(0.0, 0.0, 0.0), settings)
        .unwrap();
    let report = guidance.step_world(&mut world);
    let body_report = report.bodies[0];
    assert!(body_report.under_actuated, "{body_report:?}");
    assert!(
        body_report.safety_active && body_report.infeasible,
        "{body_report:?}"
    );
    assert!(body_report.commanded_accel.is_finite());
}

/// Issue 21, hole 2: a body among more pairs than the filter keeps (8) used to drop the
/// farthest, silently. The least urgent are left out now, counted, and the body counts
/// as strained.
#[test]
fn pairs_the_filter_leaves_out_are_counted() {
    let mut world = free_space();
    let (body, _) = world.insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.25));
    // Twelve fixed balls round it, 4 cm off: each pair is inside twice the margin.
    for k in 0..12 {
        let angle = k as f32 * std::f32::consts::TAU / 12.0;
        let at = Vec3::new(angle.cos(), angle.sin(), 0.0) * (0.25 + 0.04 + 0.05);
        world.insert(
            RigidBodyBuilder::fixed().translation(at),
            ColliderBuilder::ball(0.05),
        );
    }
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    let settings = hyperguide_rapier::BodySettings {
        limits: hyperguide_field::ActuatorLimits {
            max_force: 0.5,
            max_torque: 1.0,
        },
        ..guidance.config().default_settings
    };
    guidance
        .register_with(&world.bodies, body, goal(0.0, 0.0, 1.0), settings)
        .unwrap();
    let report = guidance.step_world(&mut world);
    assert_eq!(
        report.bodies[0].unguarded_pairs, 4,
        "{:?}",
        report.bodies[0]
    );
    assert_eq!(report.unguarded_pairs, 4);
}

/// Issue 21, hole 4: a kinematic platform, moved by position, speeding up toward a body
/// holding its goal. The filter used to take it at its velocity; with its acceleration
/// estimated (from its next pose and the last step's velocity), the body gives way in
/// time and no pair comes within the margin.
#[test]
fn an_accelerating_kinematic_body_is_braked_for() {
    let mut world = free_space();
    let dt = world.integration_parameters.dt;
    let (body, body_collider) = world.insert(
        RigidBodyBuilder::dynamic(),
        ColliderBuilder::ball(0.25).mass(1.0),
    );
    let start = Vec3::new(4.0, 0.0, 0.0);
    let (platform, platform_collider) = world.insert(
        RigidBodyBuilder::kinematic_position_based().translation(start),
        ColliderBuilder::cuboid(0.25, 1.0, 1.0),
    );
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    let settings = hyperguide_rapier::BodySettings {
        limits: hyperguide_field::ActuatorLimits {
            max_force: 1.0,
            max_torque: 1.0,
        },
        ..guidance.config().default_settings
    };
    guidance
        .register_with(&world.bodies, body, goal(0.0, 0.0, 0.0), settings)
        .unwrap();
    let margin = guidance.config().safety.margin;
    let accel = 0.3;
    let mut closest = f32::INFINITY;
    for k in 0..(12.0 / dt) as usize {
        let t = (k + 1) as f32 * dt;
        let at = start - Vec3::X * (0.5 * accel * t * t);
        world.bodies[platform].set_next_kinematic_translation(at);
        guidance.step_world(&mut world);
        world.step();
        let (a, b) = (
            &world.colliders[body_collider],
            &world.colliders[platform_collider],
        );
        closest =
            closest.min(query::distance(a.position(), a.shape(), b.position(), b.shape()).unwrap());
    }
    assert!(
        closest >= margin - 2e-3,
        "closest pass {closest} m, margin {margin} m"
    );
}

/// Issue 21: a body without a force limit used to have no filter (it counted on unlimited
/// braking), so an unguided body coming at it crossed its margin; the best it had was a
/// report (the `moving` family without force limits came within `d_s` in 31 of 200 seeds).
/// Unlimited braking still cannot undo a step: the filter holds the pair to closing at `γ`
/// times its room, and the body gets out of the way of a box coming at 2 m/s, keeping
/// the margin. The same box at rest leaves it alone.
#[test]
fn a_body_without_a_force_limit_keeps_the_margin_from_an_unguided_body() {
    for speed in [0.0, 2.0] {
        let mut world = free_space();
        let dt = world.integration_parameters.dt;
        let (body, body_collider) = world.insert(
            RigidBodyBuilder::dynamic(),
            ColliderBuilder::ball(0.25).mass(1.0),
        );
        let (_, box_collider) = world.insert(
            RigidBodyBuilder::kinematic_velocity_based()
                .translation(Vec3::new(1.5, 0.0, 0.0))
                .linvel(Vec3::new(-speed, 0.0, 0.0)),
            ColliderBuilder::cuboid(0.25, 1.0, 1.0),
        );
        let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
        guidance
            .register(&world.bodies, body, goal(0.0, 0.0, 0.0))
            .unwrap();
        let margin = guidance.config().safety.margin;
        let (mut closest, mut active, mut unguarded) = (f32::INFINITY, 0, 0);
        for _ in 0..(2.0 / dt) as usize {
            let report = &guidance.step_world(&mut world).bodies[0];
            active += usize::from(report.safety_active);
            unguarded += report.unguarded_pairs;
            world.step();
            let (a, b) = (
                &world.colliders[body_collider],
                &world.colliders[box_collider],
            );
            let d = query::distance(a.position(), a.shape(), b.position(), b.shape()).unwrap();
            closest = closest.min(d);
        }
        eprintln!("at {speed} m/s: closest {closest} m, {active} steps filtered");
        assert_eq!(unguarded, 0, "pairs left out");
        if speed == 0.0 {
            assert_eq!(active, 0, "a box at rest moved the body");
        } else {
            assert!(
                active > 0 && closest >= margin - 2e-3,
                "closest {closest} m"
            );
        }
    }
}
