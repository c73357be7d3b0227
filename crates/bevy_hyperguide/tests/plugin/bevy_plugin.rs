//! The bevy plugin on a small headless scene: goals changed at run time, an entity
//! despawned while guided, and entities that cannot be guided; in every timestep mode.

use hyperguide_testing as common;

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{
    BodyConverged, GuidanceDropped, GuidanceGoal, GuidanceRejected, GuidanceTelemetry,
    HyperguidePlugin,
};
use bevy_rapier3d::prelude::*;
use hyperguide_field::Barrier;
use hyperguide_rapier::DropReason;

#[derive(Resource, Default)]
struct Seen {
    converged: Vec<Entity>,
    dropped: Vec<GuidanceDropped>,
    rejected: Vec<GuidanceRejected>,
}

fn collect(
    mut seen: ResMut<Seen>,
    mut converged: MessageReader<BodyConverged>,
    mut dropped: MessageReader<GuidanceDropped>,
    mut rejected: MessageReader<GuidanceRejected>,
) {
    seen.converged.extend(converged.read().map(|m| m.0));
    seen.dropped.extend(dropped.read().copied());
    seen.rejected.extend(rejected.read().cloned());
}

enum Schedule {
    PostUpdate(TimestepMode),
    Fixed,
}

fn app(schedule: Schedule) -> App {
    let config = common::small_scene_config();
    let (rapier, guidance) = (
        RapierPhysicsPlugin::<NoUserData>::default(),
        HyperguidePlugin::default().with_config(config),
    );
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin));
    match schedule {
        Schedule::PostUpdate(mode) => {
            app.add_plugins((rapier, guidance)).insert_resource(mode);
        }
        Schedule::Fixed => {
            app.add_plugins((rapier.in_fixed_schedule(), guidance.in_fixed_schedule()))
                .insert_resource(TimestepMode::Fixed {
                    dt: 1.0 / 64.0,
                    substeps: 1,
                });
        }
    }
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 60.0,
    )))
    .init_resource::<Seen>()
    .add_systems(Last, collect);
    crate::start_in_free_space(&mut app);
    app
}

fn run(app: &mut App, seconds: f32) {
    for _ in 0..(seconds * 60.0) as usize {
        app.update();
    }
}

fn scene(schedule: Schedule) {
    let mut app = app(schedule);
    let world = app.world_mut();
    let ball = crate::guided_ball;
    let mover = ball(world, Vec3::ZERO, Vec3::new(3.0, 0.0, 0.0));
    let doomed = ball(world, Vec3::new(-3.0, 3.0, 0.0), Vec3::new(3.0, 3.0, 0.0));
    // Other bodies cross the mover's path: a guided ball coming the other way.
    let crosser = ball(world, Vec3::new(3.0, 0.1, 0.0), Vec3::new(0.0, 0.1, 0.0));
    let bodyless = world
        .spawn(GuidanceGoal::new(Vec3::ONE, Quat::IDENTITY))
        .id();
    let fixed = world
        .spawn((
            RigidBody::Fixed,
            Collider::ball(0.2),
            Transform::from_xyz(0.0, -3.0, 0.0),
            GuidanceGoal::new(Vec3::ONE, Quat::IDENTITY),
        ))
        .id();

    run(&mut app, 3.0);
    app.world_mut().despawn(doomed);
    run(&mut app, 3.0);
    {
        let seen = app.world().resource::<Seen>();
        assert_eq!(
            seen.dropped,
            vec![GuidanceDropped {
                entity: doomed,
                reason: DropReason::Removed
            }]
        );
        let rejected: Vec<Entity> = seen.rejected.iter().map(|r| r.entity).collect();
        assert!(
            rejected.contains(&bodyless) && rejected.contains(&fixed),
            "{rejected:?}"
        );
        let telemetry = app.world().resource::<GuidanceTelemetry>();
        assert!(telemetry.body(doomed).is_none());
        assert_eq!(telemetry.bodies().count(), 2);
        // After the roster changed, each report still carries its own entity.
        for (entity, report) in telemetry.bodies() {
            let body = app.world().get::<RapierRigidBodyHandle>(entity).unwrap();
            assert_eq!(body.0, report.handle, "{entity}");
        }
    }

    // A new goal at run time.
    app.world_mut()
        .entity_mut(mover)
        .insert(GuidanceGoal::new(Vec3::new(3.0, 2.0, 0.0), Quat::IDENTITY));
    run(&mut app, 40.0);
    let telemetry = app.world().resource::<GuidanceTelemetry>();
    let report = telemetry.body(mover).unwrap();
    assert!(report.converged, "{report:?}");
    assert!(telemetry.report.min_separation > 0.0);
    let transform = app.world().get::<Transform>(mover).unwrap();
    hyperguide_testing::assert_close!(transform.translation, Vec3::new(3.0, 2.0, 0.0), 0.01);
    let seen = app.world().resource::<Seen>();
    assert!(seen.converged.contains(&mover) && seen.converged.contains(&crosser));
}

#[test]
fn plugin_guides_with_variable_timestep() {
    scene(Schedule::PostUpdate(TimestepMode::Variable {
        max_dt: 1.0 / 60.0,
        time_scale: 1.0,
        substeps: 1,
    }));
}

#[test]
fn plugin_guides_with_fixed_timestep() {
    scene(Schedule::PostUpdate(TimestepMode::Fixed {
        dt: 1.0 / 60.0,
        substeps: 2,
    }));
}

#[test]
fn plugin_guides_in_fixed_update() {
    scene(Schedule::Fixed);
}

#[test]
fn invalid_configuration_is_an_error_before_build() {
    let plugin = HyperguidePlugin::default().with_barrier(Barrier::Firas {
        strength: -1.0,
        influence: 0.5,
    });
    let error = plugin.validate().unwrap_err().to_string();
    assert!(
        error.contains("strength") && error.contains("-1"),
        "{error}"
    );
}

/// rapier gives a removed body's index to the next body made. An entity whose rigid body
/// is removed, its goal kept, in the frame in which a new guided entity's body takes that
/// index, is still reported dropped, and the new entity is guided under its own handle.
#[test]
fn a_body_removed_as_a_new_one_takes_its_index_is_still_reported() {
    let mut app = app(Schedule::PostUpdate(TimestepMode::Fixed {
        dt: 1.0 / 60.0,
        substeps: 1,
    }));
    let ball = crate::guided_ball;
    let first = ball(app.world_mut(), Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0));
    run(&mut app, 0.5);
    let handle = |app: &App, entity| {
        app.world()
            .get::<RapierRigidBodyHandle>(entity)
            .map(|h| h.0)
    };
    let old = handle(&app, first).unwrap();
    app.world_mut().entity_mut(first).remove::<RigidBody>();
    let second = ball(
        app.world_mut(),
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::new(2.0, 3.0, 0.0),
    );
    app.update();
    let new = handle(&app, second).unwrap();
    assert_eq!(
        (new.0.into_raw_parts().0, handle(&app, first)),
        (old.0.into_raw_parts().0, None),
        "the new body did not take the removed one's index ({old:?}, {new:?})"
    );
    run(&mut app, 0.5);
    let seen = app.world().resource::<Seen>();
    assert_eq!(
        seen.dropped,
        vec![GuidanceDropped {
            entity: first,
            reason: DropReason::Removed
        }]
    );
    let telemetry = app.world().resource::<GuidanceTelemetry>();
    let state = app.world().resource::<bevy_hyperguide::GuidanceState>();
    assert_eq!(state.entity(new), Some(second));
    assert_eq!((state.handle(first), state.entity(old)), (None, None));
    assert_eq!(telemetry.body(second).map(|b| b.handle), Some(new));
}
