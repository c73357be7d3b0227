//! The truss as a headless bevy app reaches the same final state as the pure-rapier
//! scenario run: one code path for the physics.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::{GuidanceState, GuidanceTelemetry, ScenarioEntities, ScenarioPlugins};
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use hyperguide_field::{error_angle, error_quaternion};
use hyperguide_rapier::scenario::truss;

#[test]
fn bevy_and_pure_rapier_reach_the_same_truss() {
    let scenario = truss();
    let mut pure = scenario.build().unwrap();
    let steps = pure.step_count();
    for _ in 0..steps {
        pure.step();
    }

    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        ScenarioPlugins::new(scenario.clone()).unwrap(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        scenario.dt,
    )));
    for _ in 0..steps {
        app.update();
    }
    let world = app.world_mut();
    assert_eq!(world.resource::<GuidanceTelemetry>().steps, steps as u64);
    assert!(world.resource::<GuidanceTelemetry>().report.converged);
    let entities = world.resource::<ScenarioEntities>().bodies.clone();
    let state = world.resource::<GuidanceState>();
    let handles: Vec<_> = entities.iter().map(|&e| state.handle(e).unwrap()).collect();
    let mut query = world.query_filtered::<&RapierRigidBodySet, With<DefaultRapierContext>>();
    let set = query.single(world).unwrap();
    let (mut worst_position, mut worst_angle) = (0.0f32, 0.0f32);
    for (i, handle) in handles.into_iter().enumerate() {
        let (bevy_body, rapier_body) = (&set.bodies[handle], &pure.world.bodies[pure.bodies[i]]);
        worst_position = worst_position.max(
            bevy_body
                .center_of_mass()
                .distance(rapier_body.center_of_mass()),
        );
        let angle = error_angle(error_quaternion(
            *bevy_body.rotation(),
            *rapier_body.rotation(),
        ));
        worst_angle = worst_angle.max(angle.to_degrees());
    }
    eprintln!("bevy vs pure rapier: {worst_position:e} m, {worst_angle:e}°");
    assert!(worst_position < 1e-4, "{worst_position} m apart");
    assert!(worst_angle < 0.01, "{worst_angle}° apart");
}
