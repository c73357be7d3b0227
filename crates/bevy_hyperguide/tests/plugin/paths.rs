//! `GuidancePath` through the plugin: a six-waypoint patrol with 90° corners, flown
//! without stopping at a corner; `WaypointReached` for each waypoint, in order, to an
//! observer and as a message; a path that cannot be flown is rejected.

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
