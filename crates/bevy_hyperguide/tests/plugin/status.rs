//! `GuidanceStatus` on every guided entity, phase by phase, and the entity events that
//! observers see (`On<BodyConverged>`, `On<BodyStalled>`, `On<GuidanceRejected>`,
//! `On<GuidanceDropped>`), beside the messages.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{
    BodyConverged, BodyStalled, GuidanceDropped, GuidanceGoal, GuidancePhase, GuidanceRejected,
    GuidanceStatus, ScenarioEntities, ScenarioPlugins,
};
use hyperguide_rapier::Escape;
use hyperguide_testing::traps::scene;

/// What the observers saw, by event.
#[derive(Resource, Default)]
struct Seen {
    converged: Vec<Entity>,
    stalled: Vec<Entity>,
    rejected: Vec<Entity>,
    dropped: Vec<Entity>,
}

fn observe_everything(app: &mut App) {
    app.init_resource::<Seen>()
        .add_observer(|e: On<BodyConverged>, mut seen: ResMut<Seen>| seen.converged.push(e.0))
        .add_observer(|e: On<BodyStalled>, mut seen: ResMut<Seen>| seen.stalled.push(e.0))
        .add_observer(|e: On<GuidanceRejected>, mut seen: ResMut<Seen>| {
            seen.rejected.push(e.entity);
        })
        .add_observer(|e: On<GuidanceDropped>, mut seen: ResMut<Seen>| {
            seen.dropped.push(e.entity);
        });
}

/// Writes every goal with the value it has, every frame, as game code that sets its goals
/// each frame does.
fn rewrite_goals(mut goals: Query<&mut GuidanceGoal>) {
    for mut goal in &mut goals {
        // What `*goal = same` does to change detection.
        goal.set_changed();
    }
}

/// Runs the cup trap (seed 0) through the plugin, and returns every phase its body's status
/// went through, in order, and the body.
fn phases_in_the_cup(escape: Escape, seconds: f32) -> (Vec<GuidancePhase>, Entity, App) {
    phases_in_the_cup_with(escape, seconds, |_| {})
}

fn phases_in_the_cup_with(
    escape: Escape,
    seconds: f32,
    extra: impl FnOnce(&mut App),
) -> (Vec<GuidancePhase>, Entity, App) {
    let mut scenario = scene("cup", 0).scenario;
    scenario.escape = escape;
    let dt = scenario.dt;
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        ScenarioPlugins::new(scenario).unwrap(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        dt,
    )));
    observe_everything(&mut app);
    extra(&mut app);
    app.update();
    let body = app.world().resource::<ScenarioEntities>().bodies[0];
    let mut phases = Vec::new();
    for _ in 0..(seconds / dt) as usize {
        let phase = app.world().get::<GuidanceStatus>(body).unwrap().phase;
        if phases.last() != Some(&phase) {
            phases.push(phase);
        }
        if phase == GuidancePhase::Arrived {
            break;
        }
        app.update();
    }
    (phases, body, app)
}

#[test]
fn the_status_goes_through_moving_escaping_and_arrived() {
    let (phases, body, app) = phases_in_the_cup(Escape::default(), 300.0);
    eprintln!("{phases:?}");
    for phase in [
        GuidancePhase::Moving,
        GuidancePhase::Escaping,
        GuidancePhase::Arrived,
    ] {
        assert!(phases.contains(&phase), "never {phase:?}: {phases:?}");
    }
    let status = app.world().get::<GuidanceStatus>(body).unwrap();
    assert!(status.position_error <= 0.01, "{status:?}");
    assert_eq!(app.world().resource::<Seen>().converged, vec![body]);
}

/// Without the escape, a body whose goal is written every frame unchanged is still
/// reported stalled: each write used to start its stall detection over.
#[test]
fn a_goal_written_every_frame_unchanged_still_stalls() {
    let (phases, body, app) = phases_in_the_cup_with(Escape::OFF, 120.0, |app| {
        app.add_systems(Update, rewrite_goals);
    });
    assert!(phases.contains(&GuidancePhase::Stalled), "{phases:?}");
    assert_eq!(app.world().resource::<Seen>().stalled.first(), Some(&body));
}

#[test]
fn without_the_escape_the_cup_stalls_and_observers_see_it() {
    let (phases, body, app) = phases_in_the_cup(Escape::OFF, 120.0);
    eprintln!("{phases:?}");
    assert!(phases.contains(&GuidancePhase::Stalled), "{phases:?}");
    assert!(!phases.contains(&GuidancePhase::Escaping), "{phases:?}");
    assert_eq!(app.world().resource::<Seen>().stalled.first(), Some(&body));
}

#[test]
fn rejected_and_dropped_entities_are_announced_to_observers() {
    let mut app = crate::headless_app();
    observe_everything(&mut app);
    crate::start_in_free_space(&mut app);
    let world = app.world_mut();
    // No rigid body: rejected, and its status stays pending.
    let bodiless = world
        .spawn((Transform::default(), GuidanceGoal::default()))
        .id();
    let guided = crate::guided_ball(world, Vec3::ZERO, Vec3::X);
    for _ in 0..5 {
        app.update();
    }
    let world = app.world_mut();
    assert_eq!(world.resource::<Seen>().rejected, vec![bodiless]);
    assert_eq!(
        world.get::<GuidanceStatus>(bodiless).map(|s| s.phase),
        Some(GuidancePhase::Pending)
    );
    assert_eq!(
        world.get::<GuidanceStatus>(guided).map(|s| s.phase),
        Some(GuidancePhase::Moving)
    );
    world.despawn(guided);
    app.update();
    assert_eq!(app.world().resource::<Seen>().dropped, vec![guided]);
}

/// A goal inside a fixed box cannot be reached: the status says `Blocked`.
#[test]
fn a_goal_inside_a_box_is_blocked() {
    use bevy_rapier3d::prelude::{Collider, RigidBody};
    let mut app = crate::headless_app();
    crate::start_in_free_space(&mut app);
    let world = app.world_mut();
    world.spawn((
        RigidBody::Fixed,
        Collider::cuboid(1.0, 1.0, 1.0),
        Transform::from_xyz(4.0, 0.0, 0.0),
    ));
    let ball = crate::guided_ball(world, Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0));
    for _ in 0..10 {
        app.update();
    }
    assert_eq!(
        app.world().get::<GuidanceStatus>(ball).map(|s| s.phase),
        Some(GuidancePhase::Blocked)
    );
}
