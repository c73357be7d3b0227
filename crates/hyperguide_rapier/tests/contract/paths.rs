//! Paths (`PathFollower`): a patrol of six waypoints with 90° corners is flown without
//! stopping at any corner, and finished in good time; waypoint attitudes are turned through.

use std::f32::consts::FRAC_PI_2;

use glam::{Quat, Vec3};
use hyperguide_field::Goal;
use hyperguide_rapier::{Guidance, PathFollower, PathHeading};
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

/// Waypoint poses: the goal turns from one waypoint's attitude to the next along each
/// segment, and its angular feed-forward is that turn's rate (checked against a finite
/// difference of the goal's attitude); a beam flown along them passes each waypoint
/// turned as the waypoint says.
#[test]
fn waypoint_attitudes_are_turned_through() {
    let waypoints = vec![
        Vec3::ZERO,
        Vec3::new(4.0, 0.0, 0.0),
        Vec3::new(4.0, 0.0, 4.0),
        Vec3::new(8.0, 0.0, 4.0),
    ];
    let attitudes = vec![
        Quat::IDENTITY,
        Quat::from_rotation_y(FRAC_PI_2),
        Quat::from_rotation_y(FRAC_PI_2) * Quat::from_rotation_x(FRAC_PI_2),
        Quat::from_rotation_z(0.3),
    ];
    let speed = 0.4;
    let follower = PathFollower::new(waypoints.clone(), speed, 1.0, 0.3)
        .unwrap()
        .with_heading(PathHeading::Waypoints(attitudes.clone()))
        .unwrap();
    // The feed-forward against the attitude's rate, on the middle of each segment.
    for (a, b) in [(0, 1), (1, 2), (2, 3)] {
        let along = (waypoints[b] - waypoints[a]).normalize();
        let middle = waypoints[a].lerp(waypoints[b], 0.4);
        let h = 0.01;
        let now = follower.clone().goal(middle).goal;
        let next = follower.clone().goal(middle + h * along).goal;
        let (axis, angle) = (next.rotation * now.rotation.inverse()).to_axis_angle();
        let rate = axis * angle / (h / speed);
        assert!(
            (rate - now.angular_velocity).length() < 2e-2 * now.angular_velocity.length(),
            "segment {a}: feed-forward {} against {rate}",
            now.angular_velocity
        );
    }
    // Flown: a 2 m beam passes each corner within 15° of its attitude, taken where it comes
    // nearest the corner, and ends at the last one's. It cuts each corner by about half its
    // lookahead, which puts it ~0.36 m along one segment or the other: 8° of a 90° turn
    // over 4 m, before any lag.
    let mut path = follower;
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    let (beam, _) = world.insert(
        RigidBodyBuilder::dynamic(),
        ColliderBuilder::cuboid(1.0, 0.1, 0.1).density(100.0),
    );
    let mut guidance = Guidance::new(hyperguide_testing::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, beam, Goal::at(Vec3::ZERO, Quat::IDENTITY))
        .unwrap();
    // Per corner: (distance, attitude error in degrees) where the beam came nearest it.
    let mut nearest = [(f32::INFINITY, 0.0_f32); 2];
    let (mut converged, mut lag) = (false, 0.0_f32);
    for _ in 0..60 * 120 {
        let body = &world.bodies[beam];
        for (corner, nearest) in nearest.iter_mut().enumerate() {
            let distance = body.translation().distance(waypoints[corner + 1]);
            if distance < nearest.0 {
                let error = body.rotation().angle_between(attitudes[corner + 1]);
                *nearest = (distance, error.to_degrees());
            }
        }
        let next = path.goal(body.translation());
        lag = lag.max(
            body.rotation()
                .angle_between(next.goal.rotation)
                .to_degrees(),
        );
        guidance.move_goal(beam, next.goal).unwrap();
        let report = guidance.step_world(&mut world);
        world.step();
        if next.finished && report.converged {
            converged = true;
            break;
        }
    }
    let last = world.bodies[beam].rotation().angle_between(attitudes[3]);
    eprintln!(
        "nearest each corner (m, degrees off): {nearest:?}; at the end {}°; lag at most {lag}°",
        last.to_degrees()
    );
    assert!(converged, "did not finish the path");
    for (corner, (_, error)) in nearest.iter().enumerate() {
        assert!(*error < 15.0, "corner {} passed {error}° off", corner + 1);
    }
    assert!(last.to_degrees() < 1.0, "ended {}° off", last.to_degrees());
}

#[test]
fn waypoint_attitudes_are_checked() {
    let path = PathFollower::new(vec![Vec3::ZERO, Vec3::X], 1.0, 1.0, 0.5).unwrap();
    let error = path
        .clone()
        .with_heading(PathHeading::Waypoints(vec![Quat::IDENTITY]))
        .unwrap_err();
    assert!(error.to_string().contains("heading.waypoints"), "{error}");
    let error = path
        .clone()
        .with_heading(PathHeading::Waypoints(vec![
            Quat::IDENTITY,
            Quat::from_xyzw(0.0, 0.0, 0.0, 2.0),
        ]))
        .unwrap_err();
    assert!(error.to_string().contains("heading"), "{error}");
    let error = path
        .with_heading(PathHeading::Along {
            forward: Vec3::ZERO,
        })
        .unwrap_err();
    assert!(error.to_string().contains("heading.forward"), "{error}");
}
