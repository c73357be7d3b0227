//! The rapier adapter's contract: forces, sleeping, gravity, obstacles, bad input, and
//! bodies that disappear.

use glam::Vec3;
use hyperguide_rapier::{
    BodySettings, DropReason, Escape, Guidance, GuidanceConfig, GuidanceError, ObstacleModel,
};
use rapier3d::prelude::*;

use hyperguide_testing::{self as common, assert_close, ball, free_space, goal, run};

fn config() -> GuidanceConfig {
    common::small_scene_config()
}

#[test]
fn user_forces_stay_and_guidance_force_is_replaced_not_accumulated() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    world.bodies[body].add_force(Vec3::new(0.0, 0.0, 3.0), true);
    let mut guidance = Guidance::new(config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(5.0, 0.0, 0.0))
        .unwrap();
    let mass = world.bodies[body].mass();
    for _ in 0..3 {
        guidance.step_world(&mut world);
        let report = guidance.report().body(body).unwrap();
        let expected = Vec3::new(0.0, 0.0, 3.0) + mass * report.commanded_accel;
        let force = world.bodies[body].user_force();
        assert_close!(force, expected, 1e-5);
        world.step();
    }
    guidance.remove(&mut world.bodies, body).unwrap();
    let force = world.bodies[body].user_force();
    assert_close!(force, Vec3::new(0.0, 0.0, 3.0), 1e-5, "after removal");
}

#[test]
fn gravity_compensation_is_opt_in() {
    let mut world = PhysicsWorld::new();
    let held = ball(&mut world, Vec3::ZERO);
    let falling = ball(&mut world, Vec3::new(5.0, 0.0, 0.0));
    let mut guidance = Guidance::new(config()).unwrap();
    let compensated = BodySettings {
        gravity_compensation: true,
        ..guidance.config().default_settings
    };
    guidance
        .register_with(&world.bodies, held, goal(0.0, 1.0, 0.0), compensated)
        .unwrap();
    guidance
        .register(&world.bodies, falling, goal(5.0, 1.0, 0.0))
        .unwrap();
    run(&mut world, &mut guidance, 30.0);
    let report = guidance.report();
    assert!(report.body(held).unwrap().position_error < 0.01);
    // Uncompensated, the hyperbolic well's 0.5 m/s² cannot hold 9.81 m/s².
    assert!(world.bodies[falling].translation().y < -100.0);
}

#[test]
fn unconverged_bodies_never_sleep_and_goal_changes_wake_sleepers() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    let mut guidance = Guidance::new(config()).unwrap();
    // A goal 2 cm away: the body creeps, far below rapier's sleep threshold.
    guidance
        .register(&world.bodies, body, goal(0.02, 0.0, 0.0))
        .unwrap();
    for _ in 0..60 * 60 {
        guidance.step_world(&mut world);
        let converged = guidance.report().converged;
        assert!(
            converged || !world.bodies[body].is_sleeping(),
            "slept before converging"
        );
        world.step();
    }
    assert!(guidance.report().converged);
    run(&mut world, &mut guidance, 5.0);
    assert!(
        world.bodies[body].is_sleeping(),
        "a converged body may sleep"
    );
    guidance.set_goal(body, goal(1.0, 0.0, 0.0)).unwrap();
    run(&mut world, &mut guidance, 30.0);
    assert!(guidance.report().body(body).unwrap().position_error < 0.01);
}

#[test]
fn bad_registrations_are_typed_errors() {
    let mut world = free_space();
    let fixed = world
        .insert(RigidBodyBuilder::fixed(), ColliderBuilder::ball(0.5))
        .0;
    let kinematic = world
        .insert(
            RigidBodyBuilder::kinematic_velocity_based(),
            ColliderBuilder::ball(0.5),
        )
        .0;
    let massless = world.bodies.insert(RigidBodyBuilder::dynamic());
    let body = ball(&mut world, Vec3::ZERO);
    let mut guidance = Guidance::new(config()).unwrap();
    let bodies = &world.bodies;
    assert!(matches!(
        guidance.register(bodies, fixed, goal(1.0, 0.0, 0.0)),
        Err(GuidanceError::NotDynamic {
            body_type: RigidBodyType::Fixed,
            ..
        })
    ));
    assert!(matches!(
        guidance.register(bodies, kinematic, goal(1.0, 0.0, 0.0)),
        Err(GuidanceError::NotDynamic { .. })
    ));
    assert!(matches!(
        guidance.register(bodies, massless, goal(1.0, 0.0, 0.0)),
        Err(GuidanceError::NoMass { .. })
    ));
    let missing = RigidBodyHandle::from_raw_parts(99, 0);
    assert_eq!(
        guidance.register(bodies, missing, goal(1.0, 0.0, 0.0)),
        Err(GuidanceError::UnknownBody(missing))
    );
    let error = guidance
        .register(bodies, body, goal(f32::INFINITY, 0.0, 0.0))
        .unwrap_err();
    assert!(error.to_string().contains("position.x"), "{error}");
    assert!(!guidance.is_guided(body));
    assert!(guidance.set_goal(body, goal(1.0, 0.0, 0.0)).is_err());
}

#[test]
fn removed_bodies_are_dropped_and_named() {
    let mut world = free_space();
    let (a, b) = (
        ball(&mut world, Vec3::ZERO),
        ball(&mut world, Vec3::X * 3.0),
    );
    let mut guidance = Guidance::new(config()).unwrap();
    guidance
        .register(&world.bodies, a, goal(0.0, 2.0, 0.0))
        .unwrap();
    guidance
        .register(&world.bodies, b, goal(3.0, 2.0, 0.0))
        .unwrap();
    run(&mut world, &mut guidance, 1.0);
    world.bodies.remove(
        a,
        &mut world.islands,
        &mut world.colliders,
        &mut world.impulse_joints,
        &mut world.multibody_joints,
        true,
    );
    let report = guidance.step_world(&mut world);
    assert_eq!(report.dropped.len(), 1);
    assert_eq!(report.dropped[0].handle, a);
    assert_eq!(report.dropped[0].reason, DropReason::Removed);
    assert_eq!(report.bodies.len(), 1);
    assert!(!guidance.is_guided(a) && guidance.is_guided(b));
}

/// Two guided balls heading for each other's goals, placed point-symmetrically: their pair
/// is measured once a step and pushes both, equally and oppositely, so the net force on the
/// pair stays zero (it would not if only one body felt the pair).
#[test]
fn guided_pair_is_measured_once_and_pushes_both() {
    let mut world = free_space();
    let offset = Vec3::new(0.4, 0.025, 0.0);
    let (a, b) = (ball(&mut world, -offset), ball(&mut world, offset));
    let mut guidance = Guidance::new(config()).unwrap();
    guidance
        .register(&world.bodies, a, goal(3.0, 0.0, 0.0))
        .unwrap();
    guidance
        .register(&world.bodies, b, goal(-3.0, 0.0, 0.0))
        .unwrap();
    guidance.step_world(&mut world);
    world.step();
    let report = guidance.step_world(&mut world).clone();
    assert_eq!(report.pairs_evaluated, 1);
    let barrier = guidance.config().barrier;
    assert!(report.min_separation < barrier.influence());
    let (fa, fb) = (world.bodies[a].user_force(), world.bodies[b].user_force());
    let net = fa + fb;
    assert!(
        net.length() < 1e-4 * fa.length().max(1e-3),
        "net force {net}"
    );
    let mut min = f32::INFINITY;
    for _ in 0..60 * 60 {
        min = min.min(guidance.step_world(&mut world).min_separation);
        world.step();
    }
    assert!(min > 0.0);
}

/// A beam made of two colliders (a compound body) avoids a fixed post with both parts,
/// under the barrier alone (the escape would steer it clear of the post).
#[test]
fn compound_bodies_avoid_obstacles_with_every_collider() {
    let mut world = free_space();
    let body = world
        .bodies
        .insert(RigidBodyBuilder::dynamic().translation(Vec3::new(-4.0, 0.0, 0.0)));
    for x in [-0.6, 0.6] {
        world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(0.5, 0.1, 0.1).translation(Vec3::new(x, 0.0, 0.0)),
            body,
            &mut world.bodies,
        );
    }
    let post = world
        .insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::cuboid(0.2, 0.2, 2.0),
        )
        .1;
    let mut guidance = Guidance::new(GuidanceConfig {
        escape: Escape::OFF,
        ..config()
    })
    .unwrap();
    guidance
        .register(&world.bodies, body, goal(4.0, 0.3, 0.0))
        .unwrap();
    let mut touched_post = f32::INFINITY;
    for _ in 0..120 * 60 {
        let report = guidance.step_world(&mut world);
        if report
            .min_separation_pair
            .is_some_and(|pair| pair.collider2 == post)
        {
            touched_post = touched_post.min(report.min_separation);
        }
        world.step();
    }
    assert!(touched_post < 0.5, "the post was never within d0");
    assert!(touched_post > 0.0, "contact with the post");
    assert!(guidance.report().converged);
}

/// Sensors, colliders that collision groups keep apart, and colliders the user's filter
/// rejects exert no push.
#[test]
fn sensors_groups_and_filters_exclude_obstacles() {
    let mut world = free_space();
    let body = world
        .insert(
            RigidBodyBuilder::dynamic(),
            ColliderBuilder::ball(0.25).collision_groups(InteractionGroups::new(
                Group::GROUP_1,
                Group::ALL,
                InteractionTestMode::And,
            )),
        )
        .0;
    let sensor = world
        .insert(
            RigidBodyBuilder::fixed().translation(Vec3::new(0.6, 0.0, 0.0)),
            ColliderBuilder::ball(0.2).sensor(true),
        )
        .1;
    let apart = InteractionGroups::new(Group::GROUP_2, Group::GROUP_2, InteractionTestMode::And);
    world.insert(
        RigidBodyBuilder::fixed().translation(Vec3::new(0.0, 0.6, 0.0)),
        ColliderBuilder::ball(0.2).collision_groups(apart),
    );
    let filtered = world
        .insert(
            RigidBodyBuilder::fixed().translation(Vec3::new(0.0, 0.0, 0.6)),
            ColliderBuilder::ball(0.2),
        )
        .1;
    let mut guidance = Guidance::new(config())
        .unwrap()
        .with_filter(move |handle, _| handle != filtered);
    guidance
        .register(&world.bodies, body, goal(0.0, 0.0, 0.0))
        .unwrap();
    let report = guidance.step_world(&mut world);
    assert_eq!(report.pairs_evaluated, 0);
    // The sensor is not even a candidate.
    assert!(guidance.candidate_pairs().all(|(_, other)| other != sensor));
    assert_eq!(world.bodies[body].user_force(), Vec3::ZERO);
    // Without the filter, the third ball pushes.
    let mut unfiltered = Guidance::new(config()).unwrap();
    unfiltered
        .register(&world.bodies, body, goal(0.0, 0.0, 0.0))
        .unwrap();
    assert_eq!(unfiltered.step_world(&mut world).pairs_evaluated, 1);
}

/// Before the first physics step rapier's BVH is empty; the guidance searches a fresh
/// tree instead, so an obstacle already within `d0` pushes from the very first step.
#[test]
fn first_step_searches_a_fresh_tree() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    world.insert(
        RigidBodyBuilder::fixed().translation(Vec3::new(0.7, 0.0, 0.0)),
        ColliderBuilder::ball(0.25),
    );
    let mut guidance = Guidance::new(config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(0.0, 0.0, 0.0))
        .unwrap();
    let report = guidance.step_world(&mut world);
    assert!(report.rebuilt_search_tree);
    assert_eq!(report.pairs_evaluated, 1);
    assert!(
        world.bodies[body].user_force().x < 0.0,
        "pushed away from the obstacle"
    );
    world.step();
    assert!(!guidance.step_world(&mut world).rebuilt_search_tree);
}

/// Under the paper's law alone, a ball whose goal lies straight behind a wall settles in
/// the field's local minimum in front of it; that is reported as a stall, not left silent.
#[test]
fn local_minimum_is_reported_as_a_stall() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::new(-3.0, 0.0, 0.0));
    world.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::cuboid(0.2, 2.0, 2.0),
    );
    let mut guidance = Guidance::new(GuidanceConfig {
        escape: Escape::OFF,
        ..config()
    })
    .unwrap();
    guidance
        .register(&world.bodies, body, goal(3.0, 0.0, 0.0))
        .unwrap();
    let mut stalled_at = None;
    for step in 0..120 * 60 {
        let report = guidance.step_world(&mut world);
        assert!(report.min_separation > 0.0);
        if report.stalled && stalled_at.is_none() {
            stalled_at = Some(step);
        }
        world.step();
    }
    assert!(stalled_at.is_some(), "the stall was never reported");
    assert!(!guidance.report().converged);
}

/// The paper's superquadric model agrees with exact distances for spheres, and is not
/// conservative for crossing beams (SPEC §6): it reads them apart while they intersect.
#[test]
fn superquadric_model_matches_spheres_and_misreads_crossing_beams() {
    let mut world = free_space();
    let a = world
        .insert(RigidBodyBuilder::fixed(), ColliderBuilder::ball(0.5))
        .1;
    let b = world
        .insert(
            RigidBodyBuilder::fixed().translation(Vec3::new(1.3, 0.0, 0.0)),
            ColliderBuilder::ball(0.4),
        )
        .1;
    let paper = ObstacleModel::Superquadric { roundness: 0.1 };
    let dispatcher = world.narrow_phase.query_dispatcher();
    let (ca, cb) = (&world.colliders[a], &world.colliders[b]);
    let exact = ObstacleModel::Exact
        .separation(dispatcher, ca, cb, 10.0)
        .unwrap()
        .unwrap();
    let approximate = paper.separation(dispatcher, ca, cb, 10.0).unwrap().unwrap();
    assert_close!(exact.distance, 0.4, 1e-5);
    assert_close!(approximate.distance, exact.distance, 1e-4);

    // Two 4 × 0.2 × 0.2 m beams crossing at 45°, the second centred 1 m off the first: they
    // intersect near x = -1, but the first beam's point nearest the second's centre is
    // well outside the second's superquadric.
    let beam = || ColliderBuilder::cuboid(2.0, 0.1, 0.1);
    let c1 = world.insert(RigidBodyBuilder::fixed(), beam()).1;
    let c2 = world
        .insert(
            RigidBodyBuilder::fixed()
                .translation(Vec3::new(0.0, 1.0, 0.0))
                .rotation(Vec3::Z * std::f32::consts::FRAC_PI_4),
            beam(),
        )
        .1;
    let (b1, b2) = (&world.colliders[c1], &world.colliders[c2]);
    let dispatcher = world.narrow_phase.query_dispatcher();
    let exact = ObstacleModel::Exact
        .separation(dispatcher, b1, b2, 10.0)
        .unwrap()
        .unwrap();
    let approximate = paper.separation(dispatcher, b1, b2, 10.0).unwrap().unwrap();
    assert!(
        exact.distance < 0.0,
        "the beams intersect: {}",
        exact.distance
    );
    assert!(
        approximate.distance > 0.0,
        "paper model: {}",
        approximate.distance
    );
}
