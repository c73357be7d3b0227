//! Goals tied to entities (`GoalFollows`): a follower keeps station behind a circling,
//! turning target within a centimetre, in `Fixed` and `Variable` time steps; a chain
//! lags no step per link; and a despawned target is reported and its last goal held.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{
    BodyConverged, FollowTargetLost, GoalFollows, GuidanceGoal, GuidanceTelemetry, HyperguidePlugin,
};
use bevy_rapier3d::prelude::*;

const SPEED: f32 = 0.5;
const RADIUS: f32 = 5.0;

/// The target's velocity at time `t`: 0.5 m/s around a 5 m circle, facing along it.
fn circling(t: f32) -> Velocity {
    let rate = SPEED / RADIUS;
    let (s, c) = (rate * t).sin_cos();
    Velocity {
        linear: SPEED * Vec3::new(-s, 0.0, c),
        angular: Vec3::new(0.0, -rate, 0.0),
    }
}

#[derive(Component)]
struct Circling;

fn steer(time: Res<Time>, mut targets: Query<&mut Velocity, With<Circling>>) {
    for mut velocity in &mut targets {
        *velocity = circling(time.elapsed_secs());
    }
}

#[derive(Resource, Default)]
struct Seen {
    lost: Vec<FollowTargetLost>,
    converged: Vec<Entity>,
}

fn collect(
    mut seen: ResMut<Seen>,
    mut lost: MessageReader<FollowTargetLost>,
    mut converged: MessageReader<BodyConverged>,
) {
    seen.lost.extend(lost.read().copied());
    seen.converged.extend(converged.read().map(|m| m.0));
}

fn app(mode: TimestepMode) -> App {
    let mut config = hyperguide_testing::small_scene_config();
    config.default_settings.gains = hyperguide_field::Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        max_angular_accel: 0.5,
        coast_angular_speed: 0.5,
        reference_specific_inertia: None,
    }
    .gains()
    .unwrap();
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        RapierPhysicsPlugin::<NoUserData>::default(),
        HyperguidePlugin::default().with_config(config),
    ))
    .insert_resource(mode)
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 60.0,
    )))
    .init_resource::<Seen>()
    .add_systems(PreUpdate, steer)
    .add_systems(Last, collect);
    crate::start_in_free_space(&mut app);
    app
}

/// A kinematic target on the circle (no collider: nothing to keep clear of).
fn target(world: &mut World) -> Entity {
    world
        .spawn((
            RigidBody::KinematicVelocityBased,
            circling(0.0),
            Circling,
            Transform::from_xyz(RADIUS, 0.0, 0.0),
        ))
        .id()
}

/// A ball following `target` 2 m behind it, starting there.
fn follower(world: &mut World, target: Entity, at: Vec3) -> Entity {
    world
        .spawn((
            RigidBody::Dynamic,
            Collider::ball(0.25),
            Transform::from_translation(at),
            GoalFollows::new(target, BEHIND),
        ))
        .id()
}

const BEHIND: Transform = Transform::from_xyz(0.0, 0.0, -2.0);

fn pose(world: &World, entity: Entity) -> Transform {
    *world.get::<Transform>(entity).unwrap()
}

/// Where `follower` should be: 2 m behind `target`, as both stand now.
fn station_error(world: &World, target: Entity, follower: Entity) -> f32 {
    let target = pose(world, target);
    let station = target.translation + target.rotation * BEHIND.translation;
    pose(world, follower).translation.distance(station)
}

fn steady_error(mode: TimestepMode, vary_frames: bool) -> f32 {
    let mut app = app(mode);
    let world = app.world_mut();
    let target = target(world);
    let follower = follower(world, target, Vec3::new(RADIUS, 0.0, -2.0));
    let mut worst = 0.0f32;
    for frame in 0..180 * 60 {
        if vary_frames {
            // 1/50 s and 1/75 s frames in turn: the feed-forward sees uneven steps.
            let seconds = if frame % 2 == 0 {
                1.0 / 50.0
            } else {
                1.0 / 75.0
            };
            app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
                seconds,
            )));
        }
        app.update();
        if frame >= 120 * 60 {
            worst = worst.max(station_error(app.world(), target, follower));
        }
    }
    let telemetry = app.world().resource::<GuidanceTelemetry>();
    assert!(telemetry.body(follower).is_some(), "the follower is guided");
    worst
}

#[test]
fn a_follower_keeps_station_behind_a_turning_target_in_fixed_steps() {
    let worst = steady_error(
        TimestepMode::Fixed {
            dt: 1.0 / 60.0,
            substeps: 1,
        },
        false,
    );
    eprintln!("fixed steps: {worst:.5} m off station");
    assert!(worst <= 0.01, "{worst} m off station");
}

#[test]
fn a_follower_keeps_station_behind_a_turning_target_in_variable_steps() {
    let worst = steady_error(
        TimestepMode::Variable {
            max_dt: 1.0 / 30.0,
            time_scale: 1.0,
            substeps: 1,
        },
        true,
    );
    eprintln!("variable steps: {worst:.5} m off station");
    assert!(worst <= 0.01, "{worst} m off station");
}

/// `A` follows `B`, which follows `C`, spawned in that order. Each step, `A`'s goal is
/// `B`'s pose from just before that step (as `B`'s is `C`'s), not from the step before:
/// one step of lag would put it `v dt` ≈ 8 mm off. Then `C` is despawned: `B` is told,
/// holds its last goal and arrives there, and `A` still follows `B`.
#[test]
fn a_chain_lags_no_step_per_link_and_a_lost_target_is_held() {
    let mut app = app(TimestepMode::Fixed {
        dt: 1.0 / 60.0,
        substeps: 1,
    });
    let world = app.world_mut();
    let a = world.spawn_empty().id();
    let b = world.spawn_empty().id();
    let c = target(world);
    world.entity_mut(b).insert((
        RigidBody::Dynamic,
        Collider::ball(0.25),
        Transform::from_xyz(RADIUS, 0.0, -2.0),
        GoalFollows::new(c, BEHIND),
    ));
    world.entity_mut(a).insert((
        RigidBody::Dynamic,
        Collider::ball(0.25),
        Transform::from_xyz(RADIUS, 0.0, -4.0),
        GoalFollows::new(b, BEHIND),
    ));
    let mut worst_lag = 0.0f32;
    for frame in 0..60 * 60 {
        let before = [b, c].map(|e| pose(app.world(), e));
        app.update();
        if frame > 10 {
            for (follower, leader) in [(a, before[0]), (b, before[1])] {
                let goal = app.world().get::<GuidanceGoal>(follower).unwrap();
                let station = leader.translation + leader.rotation * BEHIND.translation;
                worst_lag = worst_lag.max(goal.position.distance(station));
            }
        }
    }
    eprintln!("goal vs the leader's pose before the step: {worst_lag:e} m");
    assert!(worst_lag < 1e-4, "a link lags: {worst_lag} m");

    let held = *app.world().get::<GuidanceGoal>(b).unwrap();
    app.world_mut().despawn(c);
    for _ in 0..60 * 60 {
        app.update();
    }
    let world = app.world();
    let seen = world.resource::<Seen>();
    assert_eq!(
        seen.lost,
        vec![FollowTargetLost {
            entity: b,
            target: c
        }]
    );
    assert!(world.get::<GoalFollows>(b).is_none(), "B no longer follows");
    let goal = world.get::<GuidanceGoal>(b).unwrap();
    assert_eq!(goal.velocity, Vec3::ZERO, "B's goal is at rest");
    assert!(
        goal.position.distance(held.position) < 0.02,
        "held near where C was lost"
    );
    assert!(seen.converged.contains(&b), "B arrived at its held goal");
    assert!(world.get::<GoalFollows>(a).is_some(), "A still follows B");
    assert!(
        station_error(world, b, a) < 0.01,
        "A keeps station behind B"
    );
}
