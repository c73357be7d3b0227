//! Regression tests for the plugin's defects found in review.

use std::time::Duration;

use crate::guided_ball;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{
    GuidanceDropped, GuidanceGoal, GuidanceState, GuidanceTelemetry, HyperguidePlugin,
    ScenarioPlugins,
};
use bevy_rapier3d::prelude::*;
use hyperguide_rapier::scenario::{ScenarioError, ShapeSpec, truss};

/// A headless app with the small-scene guidance, free space, in `mode`, advancing
/// `frame` seconds per update.
fn app(mode: TimestepMode, frame: f32) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        RapierPhysicsPlugin::<NoUserData>::default(),
        HyperguidePlugin::default().with_config(hyperguide_testing::small_scene_config()),
    ))
    .insert_resource(mode)
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        frame,
    )));
    crate::start_in_free_space(&mut app);
    app
}

/// An entity whose rapier body is replaced between two steps (its body and collider
/// handles removed in one frame, so bevy_rapier removes both and builds them anew) is
/// guided under the new handle only: no spurious drop, and removing its goal still stops
/// the guidance.
#[test]
fn an_entity_re_added_under_a_new_handle_is_guided_once() {
    let fixed = TimestepMode::Fixed {
        dt: 1.0 / 60.0,
        substeps: 1,
    };
    let mut app = app(fixed, 1.0 / 60.0);
    let ball = guided_ball(app.world_mut(), Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0));
    for _ in 0..10 {
        app.update();
    }
    let old = app
        .world()
        .resource::<GuidanceState>()
        .handle(ball)
        .unwrap();
    app.world_mut()
        .entity_mut(ball)
        .remove::<(RapierRigidBodyHandle, RapierColliderHandle)>();
    let mut dropped = Vec::new();
    for _ in 0..10 {
        app.update();
        let messages = app.world().resource::<Messages<GuidanceDropped>>();
        dropped.extend(messages.iter_current_update_messages().copied());
    }
    let state = app.world().resource::<GuidanceState>();
    let new = state.handle(ball).expect("still guided");
    assert_ne!(new, old, "bevy_rapier built a new body");
    assert!(dropped.is_empty(), "spurious drops: {dropped:?}");
    assert_eq!(state.guidance().handles().collect::<Vec<_>>(), vec![new]);
    assert_eq!(state.entity(new), Some(ball));
    assert_eq!(state.entity(old), None);

    app.world_mut().entity_mut(ball).remove::<GuidanceGoal>();
    app.update();
    let state = app.world().resource::<GuidanceState>();
    assert_eq!(
        state.guidance().handles().count(),
        0,
        "the goal's removal stopped it"
    );
}

/// With `TimestepMode::Interpolated`, bevy_rapier runs zero, one or several steps per
/// frame of `dt · time_scale` each; the guidance's clock (the report's time, and with it
/// the stall timers) follows the simulated time, not the frame count.
#[test]
fn interpolated_timesteps_advance_the_guidance_by_the_simulated_time() {
    for (frame, time_scale) in [(1.0 / 30.0, 1.0), (1.0 / 30.0, 0.5), (1.0 / 120.0, 1.0)] {
        let dt = 1.0 / 60.0;
        let mode = TimestepMode::Interpolated {
            dt,
            time_scale,
            substeps: 1,
        };
        let mut app = app(mode, frame);
        guided_ball(app.world_mut(), Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0));
        let frames = 120;
        for _ in 0..frames {
            app.update();
        }
        let telemetry = app.world().resource::<GuidanceTelemetry>();
        // The report's time is that of the state its last step read: every frame but the
        // last has been simulated (the render time is within one dt of the simulation's).
        let simulated = f64::from(frame) * f64::from(frames - 1) * f64::from(time_scale);
        let reported = telemetry.report.time;
        eprintln!(
            "frame {frame} s, time scale {time_scale}: guidance at {reported} s, simulated {simulated} s"
        );
        assert!(
            (reported - simulated).abs() <= f64::from(2.0 * dt + frame),
            "the guidance's clock reads {reported} s after {simulated} s of simulation"
        );
    }
}

/// A paused game (a time scale of 0, so bevy_rapier steps by 0 s, or a fixed `dt` of 0)
/// holds in every timestep mode: the guidance steps nothing, its report says why, and the
/// body stays where it was. (`Interpolated` with a `dt` of 0 itself is left out:
/// bevy_rapier's own loop over the steps it owes never ends on it.)
#[test]
fn a_paused_game_holds_and_the_report_says_why() {
    let paused = [
        TimestepMode::Variable {
            max_dt: 1.0 / 60.0,
            time_scale: 0.0,
            substeps: 1,
        },
        TimestepMode::Interpolated {
            dt: 1.0 / 60.0,
            time_scale: 0.0,
            substeps: 1,
        },
        TimestepMode::Fixed {
            dt: 0.0,
            substeps: 1,
        },
    ];
    for mode in paused {
        let mut app = app(mode, 1.0 / 60.0);
        let ball = guided_ball(app.world_mut(), Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0));
        for _ in 0..30 {
            app.update();
        }
        let telemetry = app.world().resource::<GuidanceTelemetry>();
        assert!(
            matches!(
                telemetry.report.refused,
                Some(hyperguide_rapier::Refusal::Timestep { dt }) if dt == 0.0
            ),
            "{mode:?}: {:?}",
            telemetry.report.refused
        );
        assert_eq!(telemetry.report.time, 0.0, "{mode:?}");
        let at = app.world().get::<Transform>(ball).unwrap().translation;
        assert_eq!(at, Vec3::ZERO, "{mode:?}");
    }
}

/// A scenario that cannot be built is refused before anything is spawned, and the error
/// names the part.
#[test]
fn a_bad_scenario_is_refused_before_anything_is_spawned() {
    let mut scenario = truss();
    scenario.bodies[3].shape = ShapeSpec::ConvexHull {
        points: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
    };
    let Err(error) = ScenarioPlugins::new(scenario) else {
        panic!("a flat hull was accepted");
    };
    let ScenarioError::Build { field, .. } = &error else {
        panic!("{error:?}");
    };
    assert!(field.starts_with("bodies[3]"), "{error}");
    assert!(std::error::Error::source(&error).is_some(), "{error}");
}
