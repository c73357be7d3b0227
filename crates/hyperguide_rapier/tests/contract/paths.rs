//! Paths (`PathFollower`): a patrol of six waypoints with 90° corners is flown without
//! stopping at any corner, and finished in good time.

use glam::{Quat, Vec3};
use hyperguide_field::Goal;
use hyperguide_rapier::{Guidance, PathFollower};
use rapier3d::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder};

#[test]
fn a_patrol_with_square_corners_does_not_stop_at_them() {
    let waypoints = hyperguide_testing::staircase_patrol();
    let length: f32 = waypoints.windows(2).map(|w| w[0].distance(w[1])).sum();
    let config = hyperguide_testing::small_scene_config();
    let coast = config.default_settings.gains.coast_speed();
    let mut path = PathFollower::new(waypoints, coast, 1.0, 0.5).unwrap();
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    let (ball, _) = world.insert(
        RigidBodyBuilder::dynamic(),
        ColliderBuilder::ball(0.25).density(1000.0),
    );
    let mut guidance = Guidance::new(config).unwrap();
    guidance
        .register(&world.bodies, ball, Goal::at(Vec3::ZERO, Quat::IDENTITY))
        .unwrap();
    let dt = world.integration_parameters.dt;
    let (mut passed, mut finished_at, mut slowest) = (Vec::new(), None, f32::INFINITY);
    for step in 0..(3.0 * length / coast / dt) as usize {
        let position = world.bodies[ball].translation();
        let next = path.goal(position);
        guidance.move_goal(ball, next.goal).unwrap();
        if let Some(k) = next.passed {
            passed.push((k, world.bodies[ball].linvel().length()));
        }
        // Between the first corner and the last, it never slows below half its cruise.
        if (1..4).contains(&passed.len()) {
            slowest = slowest.min(world.bodies[ball].linvel().length());
        }
        if next.finished {
            finished_at = Some(step as f32 * dt);
            break;
        }
        guidance.step_world(&mut world);
        world.step();
    }
    eprintln!(
        "passed {passed:?}; slowest {slowest} m/s between corners; finished at {finished_at:?} s"
    );
    let corners: Vec<usize> = passed.iter().map(|p| p.0).collect();
    assert_eq!(
        corners,
        [1, 2, 3, 4, 5],
        "each waypoint passed once, in order"
    );
    for &(k, speed) in &passed[..4] {
        assert!(speed > 0.5 * coast, "corner {k} at {speed} m/s");
    }
    assert!(slowest > 0.5 * coast, "slowed to {slowest} m/s");
    let finished_at = finished_at.expect("not finished");
    assert!(
        finished_at <= 1.3 * length / coast,
        "finished at {finished_at} s, 1.3 × {length} m / {coast} m/s = {} s",
        1.3 * length / coast
    );
}

#[test]
fn bad_paths_are_typed_errors() {
    assert!(PathFollower::new(vec![Vec3::ZERO], 1.0, 1.0, 0.5).is_err());
    let error = PathFollower::new(vec![Vec3::ZERO, Vec3::NAN], 1.0, 1.0, 0.5).unwrap_err();
    assert!(error.to_string().contains("waypoints"), "{error}");
    let error = PathFollower::new(vec![Vec3::ZERO, Vec3::X], 0.0, 1.0, 0.5).unwrap_err();
    assert!(error.to_string().contains("speed"), "{error}");
}

/// A looped path goes round and round: the waypoints come by in order, the first again
/// after the last, and it never finishes.
#[test]
fn a_looped_path_goes_round() {
    let square = vec![
        Vec3::ZERO,
        Vec3::new(4.0, 0.0, 0.0),
        Vec3::new(4.0, 4.0, 0.0),
        Vec3::new(0.0, 4.0, 0.0),
    ];
    let mut path = PathFollower::new(square, 0.5, 1.0, 0.5).unwrap();
    path.looped = true;
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    let (ball, _) = world.insert(
        RigidBodyBuilder::dynamic(),
        ColliderBuilder::ball(0.25).density(1000.0),
    );
    let mut guidance = Guidance::new(hyperguide_testing::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, ball, Goal::at(Vec3::ZERO, Quat::IDENTITY))
        .unwrap();
    let mut passed = Vec::new();
    for _ in 0..60 * 90 {
        let next = path.goal(world.bodies[ball].translation());
        assert!(!next.finished);
        passed.extend(next.passed);
        guidance.move_goal(ball, next.goal).unwrap();
        guidance.step_world(&mut world);
        world.step();
    }
    eprintln!("{passed:?}");
    assert!(passed.len() >= 5, "{passed:?}");
    for (k, &waypoint) in passed.iter().enumerate() {
        assert_eq!(waypoint, (k + 1) % 4, "{passed:?}");
    }
}
