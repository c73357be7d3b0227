//! `GuidancePath` through the plugin: a six-waypoint patrol with 90° corners, flown
//! without stopping at a corner; `WaypointReached` for each waypoint, in order, to an
//! observer and as a message; a path that cannot be flown is rejected; a path of poses turns
//! through their attitudes.

use bevy::prelude::*;
use bevy_hyperguide::{GuidancePath, GuidanceRejected, GuidanceTelemetry, WaypointReached};
use bevy_rapier3d::prelude::*;

#[derive(Resource, Default)]
struct Passed(Vec<(usize, f32)>);

#[derive(Resource, Default)]
struct Rejected(Vec<String>);

fn app() -> App {
    let mut app = crate::headless_app();
    app.init_resource::<Passed>()
        .init_resource::<Rejected>()
        .add_observer(
            |reached: On<WaypointReached>,
             velocities: Query<&Velocity>,
             mut passed: ResMut<Passed>| {
                let speed = velocities
                    .get(reached.entity)
                    .map_or(0.0, |v| v.linear.length());
                passed.0.push((reached.index, speed));
            },
        )
        .add_observer(|e: On<GuidanceRejected>, mut seen: ResMut<Rejected>| {
            seen.0.push(e.error.clone());
        });
    crate::start_in_free_space(&mut app);
    app
}

#[test]
fn a_patrol_is_flown_without_stopping_at_its_corners() {
    let mut app = app();
    let waypoints = hyperguide_testing::staircase_patrol();
    let world = app.world_mut();
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::ZERO);
    world
        .entity_mut(ball)
        .insert((GuidancePath::from(waypoints), Velocity::default()));
    let coast = 1.0; // the default gains'
    let mut finished_at = None;
    for step in 0..120 * 60 {
        app.update();
        let world = app.world();
        let finished = world.resource::<Passed>().0.iter().any(|p| p.0 == 5);
        if finished && world.resource::<GuidanceTelemetry>().report.converged {
            finished_at = Some(step as f32 / 60.0);
            break;
        }
    }
    let passed = &app.world().resource::<Passed>().0;
    eprintln!("passed {passed:?}, converged at {finished_at:?} s");
    let order: Vec<usize> = passed.iter().map(|p| p.0).collect();
    assert_eq!(order, [1, 2, 3, 4, 5]);
    for &(k, speed) in &passed[..4] {
        assert!(speed > 0.5 * coast, "corner {k} at {speed} m/s");
    }
    assert!(finished_at.is_some(), "did not arrive at the last waypoint");
}

#[test]
fn a_path_that_cannot_be_flown_is_rejected() {
    let mut app = app();
    let world = app.world_mut();
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::ZERO);
    world
        .entity_mut(ball)
        .insert(GuidancePath::from(vec![Vec3::X]));
    for _ in 0..5 {
        app.update();
    }
    let rejected = &app.world().resource::<Rejected>().0;
    assert_eq!(rejected.len(), 1, "rejected once: {rejected:?}");
    assert!(rejected[0].contains("waypoints"), "{rejected:?}");
}

/// Changing a path's speed or lookahead on the way retunes it where the body is: the
/// waypoints are still passed once each, in order, and the goal leads the body by the new
/// lookahead. (A change of speed used to start the path over; one of lookahead, pass
/// radius or heading was ignored.)
#[test]
fn a_path_retuned_on_the_way_keeps_its_place() {
    let mut app = app();
    let world = app.world_mut();
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::ZERO);
    world.entity_mut(ball).insert((
        GuidancePath::from(hyperguide_testing::staircase_patrol()),
        Velocity::default(),
    ));
    let mut retuned = false;
    let mut leads = Vec::new();
    for _ in 0..120 * 60 {
        app.update();
        let world = app.world_mut();
        let passed: Vec<usize> = world.resource::<Passed>().0.iter().map(|p| p.0).collect();
        if !retuned && passed == [1] {
            let mut path = world.get_mut::<GuidancePath>(ball).unwrap();
            (path.lookahead, path.speed) = (2.0, Some(0.8));
            retuned = true;
        } else if retuned && passed.len() == 2 {
            // Along the third leg, away from its corners: the goal 2 m ahead.
            let goal = world
                .get::<bevy_hyperguide::GuidanceGoal>(ball)
                .unwrap()
                .position;
            let at = world.get::<Transform>(ball).unwrap().translation;
            leads.push(goal.distance(at));
        }
        if passed.len() == 5 {
            break;
        }
    }
    let order: Vec<usize> = app
        .world()
        .resource::<Passed>()
        .0
        .iter()
        .map(|p| p.0)
        .collect();
    assert_eq!(order, [1, 2, 3, 4, 5]);
    leads.sort_by(f32::total_cmp);
    let median = leads[leads.len() / 2];
    assert!((median - 2.0).abs() < 0.3, "the goal leads by {median} m");
}

/// A path rejected for its pass radius is tried again once that is fixed (it used to be
/// retried only when its waypoints changed).
#[test]
fn a_rejected_path_is_tried_again_once_fixed() {
    let mut app = app();
    let world = app.world_mut();
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::ZERO);
    let mut path = GuidancePath::from(vec![Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0)]);
    path.pass_radius = -1.0;
    world.entity_mut(ball).insert(path);
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(app.world().resource::<Rejected>().0.len(), 1);
    app.world_mut()
        .get_mut::<GuidancePath>(ball)
        .unwrap()
        .pass_radius = 0.5;
    for _ in 0..30 * 60 {
        app.update();
    }
    let world = app.world();
    assert_eq!(world.resource::<Rejected>().0.len(), 1, "rejected again");
    let order: Vec<usize> = world.resource::<Passed>().0.iter().map(|p| p.0).collect();
    assert_eq!(order, [1], "the fixed path was not flown");
}

/// Waypoint poses (`Vec<Transform>`): the goal turns through their attitudes, and the body
/// ends at the last one's, having turned half-way round by the middle waypoint.
#[test]
fn a_path_of_poses_turns_through_their_attitudes() {
    let mut app = app();
    let world = app.world_mut();
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::ZERO);
    let poses = vec![
        Transform::IDENTITY,
        Transform::from_xyz(3.0, 0.0, 0.0).with_rotation(Quat::from_rotation_y(0.8)),
        Transform::from_xyz(6.0, 0.0, 0.0).with_rotation(Quat::from_rotation_y(1.6)),
    ];
    world
        .entity_mut(ball)
        .insert((GuidancePath::from(poses), Velocity::default()));
    let mut at_middle = None;
    for _ in 0..60 * 60 {
        app.update();
        let world = app.world();
        let passed = &world.resource::<Passed>().0;
        let rotation = world.get::<Transform>(ball).unwrap().rotation;
        if at_middle.is_none() && passed.iter().any(|p| p.0 == 1) {
            at_middle = Some(rotation.angle_between(Quat::from_rotation_y(0.8)));
        }
        if passed.iter().any(|p| p.0 == 2) && world.resource::<GuidanceTelemetry>().report.converged
        {
            break;
        }
    }
    let end = app.world().get::<Transform>(ball).unwrap().rotation;
    let end = end.angle_between(Quat::from_rotation_y(1.6));
    let at_middle = at_middle.expect("the middle waypoint was not passed");
    eprintln!("off the middle waypoint's attitude by {at_middle} rad, the last's by {end} rad");
    assert!(
        at_middle < 0.2,
        "{at_middle} rad off at the middle waypoint"
    );
    assert!(end < 0.02, "{end} rad off at the end");
}
