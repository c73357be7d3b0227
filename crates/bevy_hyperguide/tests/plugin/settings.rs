//! Settings at run time: `GuidanceSettings` reaches the guidance (turning the safety
//! filter off and on changes the report; a bad value is refused and put back), and
//! colliders are left out by `IgnoredByGuidance` and by a filter closure; priorities and
//! influence distances reach the guidance.

use std::sync::Arc;

use bevy::prelude::*;
use bevy_hyperguide::{
    GuidanceLimits, GuidanceSettings, GuidanceState, GuidanceTelemetry, IgnoredByGuidance,
};
use bevy_rapier3d::prelude::*;
use hyperguide_field::ActuatorLimits;
use hyperguide_rapier::Safety;

fn app() -> App {
    let mut app = crate::headless_app();
    crate::start_in_free_space(&mut app);
    app
}

/// Steps `n` times and returns the steps in which the filter changed some command.
fn safety_active_steps(app: &mut App, n: usize) -> usize {
    (0..n)
        .filter(|_| {
            app.update();
            app.world()
                .resource::<GuidanceTelemetry>()
                .report
                .safety_active
                > 0
        })
        .count()
}

#[test]
fn turning_the_safety_filter_off_and_on_changes_the_report() {
    let mut app = app();
    let world = app.world_mut();
    // A ball closing on a wall at 1 m/s, whose actuators cannot stop it in time: the
    // filter brakes it from the first step.
    world.spawn((
        RigidBody::Fixed,
        Collider::cuboid(0.1, 2.0, 2.0),
        Transform::from_xyz(3.0, 0.0, 0.0),
    ));
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::new(6.0, 0.0, 0.0));
    world.entity_mut(ball).insert((
        Velocity::linear(Vec3::X),
        GuidanceLimits(ActuatorLimits {
            max_force: 0.01,
            max_torque: 1.0,
        }),
    ));
    assert!(safety_active_steps(&mut app, 10) >= 9);
    app.world_mut().resource_mut::<GuidanceSettings>().safety = Safety::OFF;
    assert_eq!(safety_active_steps(&mut app, 10), 0);
    let state = app.world().resource::<GuidanceState>();
    assert!(!state.guidance().config().safety.enabled);
    app.world_mut().resource_mut::<GuidanceSettings>().safety = Safety::default();
    assert!(safety_active_steps(&mut app, 10) >= 9);
    // A bad value is refused, and the resource says what the guidance runs with.
    app.world_mut()
        .resource_mut::<GuidanceSettings>()
        .safety
        .margin = -1.0;
    app.update();
    let world = app.world();
    assert_eq!(
        world.resource::<GuidanceSettings>().safety,
        Safety::default()
    );
    assert_eq!(
        world.resource::<GuidanceState>().guidance().config().safety,
        Safety::default()
    );
}

/// Pairs measured this step, after `n` steps.
fn pairs_after(app: &mut App, n: usize) -> usize {
    for _ in 0..n {
        app.update();
    }
    app.world()
        .resource::<GuidanceTelemetry>()
        .report
        .pairs_evaluated
}

#[test]
fn ignored_colliders_and_a_filter_closure_leave_obstacles_out() {
    let mut app = app();
    let world = app.world_mut();
    let wall = world
        .spawn((
            RigidBody::Fixed,
            Collider::cuboid(0.1, 1.0, 1.0),
            Transform::from_xyz(0.6, 0.0, 0.0),
        ))
        .id();
    crate::guided_ball(world, Vec3::ZERO, Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(pairs_after(&mut app, 3), 1, "the wall is within d0");
    app.world_mut().entity_mut(wall).insert(IgnoredByGuidance);
    assert_eq!(pairs_after(&mut app, 2), 0, "ignored");
    app.world_mut()
        .entity_mut(wall)
        .remove::<IgnoredByGuidance>();
    assert_eq!(pairs_after(&mut app, 2), 1, "an obstacle again");
    app.world_mut()
        .resource_mut::<GuidanceState>()
        .set_obstacle_filter(Some(Arc::new(|_, collider| {
            collider.shape().as_cuboid().is_none()
        })));
    assert_eq!(
        pairs_after(&mut app, 2),
        0,
        "the closure leaves cuboids out"
    );
    app.world_mut()
        .resource_mut::<GuidanceState>()
        .set_obstacle_filter(None);
    assert_eq!(pairs_after(&mut app, 2), 1);
}

/// `GoalFollows::target` and `DockWith::station` are mapped when a scene is loaded (or an
/// entity cloned into another world), as bevy maps every `#[entities]` field.
#[test]
fn entity_fields_are_mapped() {
    use bevy::ecs::entity::EntityHashMap;
    use bevy_hyperguide::{DockWith, GoalFollows};
    let mut world = World::new();
    let (old, new) = (world.spawn_empty().id(), world.spawn_empty().id());
    let mut map = EntityHashMap::default();
    map.insert(old, new);
    let mut follows = GoalFollows::new(old, Transform::default());
    <GoalFollows as Component>::map_entities(&mut follows, &mut map);
    assert_eq!(follows.target, new);
    let mut dock = DockWith::new(old, Transform::default(), Transform::default());
    <DockWith as Component>::map_entities(&mut dock, &mut map);
    assert_eq!(dock.station, new);
}

/// `GuidancePriority` reaches the guidance: head-on, the ball of priority 1 gives way to
/// the one of priority 10 (the adapter's test measures the same scene in pure rapier).
#[test]
fn the_entity_of_lower_priority_gives_way() {
    use bevy_hyperguide::GuidancePriority;
    let mut app = app();
    let world = app.world_mut();
    let high = crate::guided_ball(world, Vec3::new(-4.0, 0.005, 0.0), Vec3::new(4.0, 0.0, 0.0));
    let low = crate::guided_ball(
        world,
        Vec3::new(4.0, -0.005, 0.0),
        Vec3::new(-4.0, 0.0, 0.0),
    );
    world.entity_mut(high).insert(GuidancePriority(10.0));
    world.entity_mut(low).insert(GuidancePriority(1.0));
    let mut lateral = [0.0f32; 2];
    for _ in 0..60 * 60 {
        app.update();
        let world = app.world();
        for (k, entity) in [high, low].into_iter().enumerate() {
            let p = world.get::<Transform>(entity).unwrap().translation;
            lateral[k] = lateral[k].max(p.y.hypot(p.z));
        }
        if world.resource::<GuidanceTelemetry>().report.converged {
            break;
        }
    }
    eprintln!("priority 10 and 1: {lateral:?}");
    assert!(app.world().resource::<GuidanceTelemetry>().report.converged);
    // 1.6 × since the deflection turns only near head-on (the barrier, which knows no
    // priority, takes over past 30°); 2 × and more before.
    assert!(lateral[1] > 1.4 * lateral[0], "{lateral:?}");
}

/// `GuidanceInfluence` reaches the guidance: a ball whose straight line passes 0.4 m from
/// a post, beyond the plugin's `d0` of 0.3 m, flies its line (the safety filter may
/// measure the post, but nothing pushes); with an influence of 1 m the barrier pushes the
/// ball off its line, and the report's closest pass is the one flown. Removing the
/// component gives the body the plugin's `d0` back.
#[test]
fn an_entity_keeps_its_own_influence_distance() {
    use bevy_hyperguide::GuidanceInfluence;
    let closest_pass = |influence: Option<f32>| {
        let mut app = app();
        let world = app.world_mut();
        world.spawn((
            RigidBody::Fixed,
            Collider::ball(0.25),
            Transform::from_xyz(0.0, 0.9, 0.0),
        ));
        let ball = crate::guided_ball(world, Vec3::new(-4.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 0.0));
        if let Some(d0) = influence {
            world.entity_mut(ball).insert(GuidanceInfluence(d0));
        }
        let (mut closest, mut reported) = (f32::INFINITY, f32::INFINITY);
        for _ in 0..60 * 40 {
            app.update();
            let p = app.world().get::<Transform>(ball).unwrap().translation;
            closest = closest.min(p.distance(Vec3::new(0.0, 0.9, 0.0)) - 0.5);
            let report = &app.world().resource::<GuidanceTelemetry>().report;
            reported = reported.min(report.min_separation);
        }
        let handle = app.world().get::<RapierRigidBodyHandle>(ball).unwrap().0;
        let settings = |app: &App| {
            app.world()
                .resource::<GuidanceState>()
                .guidance()
                .settings(handle)
                .unwrap()
                .influence
        };
        assert_eq!(settings(&app), influence);
        app.world_mut()
            .entity_mut(ball)
            .remove::<GuidanceInfluence>();
        app.update();
        assert_eq!(settings(&app), None, "removed, but kept");
        (closest, reported)
    };
    let ((plain, plain_seen), (wide, wide_seen)) = (closest_pass(None), closest_pass(Some(1.0)));
    eprintln!(
        "closest pass: {plain} m with the plugin's d0 (seen {plain_seen}), {wide} m with 1 m (seen {wide_seen})"
    );
    assert!(
        (plain - 0.4).abs() < 1e-3,
        "pushed within the plugin's d0: {plain} (seen {plain_seen})"
    );
    assert!(
        (wide_seen - wide).abs() < 0.01,
        "{wide_seen} against {wide}"
    );
    assert!(wide > plain + 1e-3, "{wide} against {plain}: not pushed");
}

/// A frame in which only goals change is the common one, and registration takes it as a
/// goal change: a setting given, changed or removed in a frame that also writes the goal
/// must still reach the guidance.
#[test]
fn settings_changed_while_the_goal_moves_every_frame_reach_the_guidance() {
    use bevy_hyperguide::{GravityCompensation, GuidanceGoal, GuidanceInfluence, GuidancePriority};
    let mut app = app();
    let ball = crate::guided_ball(app.world_mut(), Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0));
    app.update();
    let handle = app.world().get::<RapierRigidBodyHandle>(ball).unwrap().0;
    let step = |app: &mut App, change: &dyn Fn(&mut EntityWorldMut)| {
        let mut entity = app.world_mut().entity_mut(ball);
        entity.get_mut::<GuidanceGoal>().unwrap().position.x += 1e-3;
        change(&mut entity);
        app.update();
        let state = app.world().resource::<GuidanceState>();
        *state.guidance().settings(handle).unwrap()
    };
    let defaults = step(&mut app, &|_| {});
    let limits = ActuatorLimits {
        max_force: 3.0,
        max_torque: 2.0,
    };
    let given = step(&mut app, &|e| {
        e.insert((
            GuidancePriority(5.0),
            GuidanceInfluence(0.75),
            GuidanceLimits(limits),
            GravityCompensation,
        ));
    });
    assert_eq!(
        (given.priority, given.influence, given.limits),
        (5.0, Some(0.75), limits)
    );
    assert!(given.gravity_compensation);
    let changed = step(&mut app, &|e| {
        e.get_mut::<GuidancePriority>().unwrap().0 = 2.0;
    });
    assert_eq!(changed.priority, 2.0);
    let unchanged = step(&mut app, &|_| {});
    assert_eq!(unchanged, changed);
    let removed = step(&mut app, &|e| {
        e.remove::<(
            GuidancePriority,
            GuidanceInfluence,
            GuidanceLimits,
            GravityCompensation,
        )>();
    });
    assert_eq!(removed, defaults);
}
