//! Scenario files as bevy assets: a `*.scenario.json` loaded by the `AssetServer` spawns
//! its scene; the file edited and reloaded (what bevy's file watcher does on a save) sends
//! the same body to its new goal, with the new settings; a body more spawns the scene
//! afresh; a file that fails to load leaves the scene as it was.

use std::path::{Path, PathBuf};
use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_hyperguide::prelude::*;
use bevy_rapier3d::prelude::{NoUserData, RapierPhysicsPlugin};
use hyperguide_rapier::scenario::{BodySpec, GainsSpec, MassSpec, PoseSpec, Scenario, ShapeSpec};

/// One ball from the origin to `goal`, in free space, with this safety margin.
fn scenario(goal: Vec3, margin: f32) -> Scenario {
    let ball = BodySpec {
        name: "ball".into(),
        shape: ShapeSpec::Ball { radius: 0.25 },
        mass: MassSpec::Total(1.0),
        start: PoseSpec {
            position: Vec3::ZERO,
            rotation: Quat::IDENTITY,
        },
        velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
        goal: PoseSpec {
            position: goal,
            rotation: Quat::IDENTITY,
        },
        gains: None,
        limits: None,
        gravity_compensation: false,
    };
    let mut scenario = Scenario::new(
        "reloaded",
        GainsSpec::Tuning(Tuning::game(2.0)),
        Barrier::default(),
        vec![ball],
    );
    scenario.safety.margin = margin;
    scenario
}

fn app(dir: &Path) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.display().to_string(),
            ..default()
        },
        TransformPlugin,
        RapierPhysicsPlugin::<NoUserData>::default(),
        HyperguidePlugin::default(),
        ScenarioAssetPlugin,
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 60.0,
    )));
    app
}

/// Runs until the scene's one body has arrived within 5 cm of `goal`; returns it.
fn arrive(app: &mut App, scene: Entity, goal: Vec3) -> Entity {
    for _ in 0..60 * 30 {
        app.update();
        let world = app.world();
        let Some(&body) = world
            .get::<ScenarioSceneEntities>(scene)
            .unwrap()
            .bodies
            .first()
        else {
            continue;
        };
        if let Some(at) = world.get::<Transform>(body)
            && at.translation.distance(goal) < 0.05
        {
            return body;
        }
    }
    panic!("did not arrive at {goal}");
}

#[test]
fn a_scenario_file_loads_and_reloads_in_place() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("hyperguide-asset-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("ball.scenario.json");
    std::fs::write(&file, scenario(Vec3::new(2.0, 0.0, 0.0), 0.05).to_json()).unwrap();
    let mut app = app(&dir);
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load::<ScenarioAsset>("ball.scenario.json");
    let scene = app.world_mut().spawn(ScenarioScene(handle.clone())).id();
    let body = arrive(&mut app, scene, Vec3::new(2.0, 0.0, 0.0));
    assert_eq!(
        app.world().resource::<GuidanceSettings>().safety.margin,
        0.05
    );

    // Edited: a new goal and a wider margin. The same entity flies on to it.
    std::fs::write(&file, scenario(Vec3::new(-1.0, 1.0, 0.0), 0.08).to_json()).unwrap();
    app.world()
        .resource::<AssetServer>()
        .reload("ball.scenario.json");
    let moved = arrive(&mut app, scene, Vec3::new(-1.0, 1.0, 0.0));
    assert_eq!(moved, body, "the body was spawned afresh");
    assert_eq!(
        app.world().resource::<GuidanceSettings>().safety.margin,
        0.08
    );

    // A body more: the scene is spawned afresh, with both.
    let mut two = scenario(Vec3::new(-1.0, 1.0, 0.0), 0.08);
    let mut second = two.bodies[0].clone();
    second.name = "second".into();
    second.start.position = Vec3::new(0.0, -2.0, 0.0);
    second.goal.position = Vec3::new(1.0, -2.0, 0.0);
    two.bodies.push(second);
    std::fs::write(&file, two.to_json()).unwrap();
    app.world()
        .resource::<AssetServer>()
        .reload("ball.scenario.json");
    let bodies = |app: &App| {
        let entities = app.world().get::<ScenarioSceneEntities>(scene).unwrap();
        entities.bodies.len()
    };
    for _ in 0..60 {
        if bodies(&app) == 2 {
            break;
        }
        app.update();
    }
    assert_eq!(bodies(&app), 2, "not reloaded");
    let respawned = arrive(&mut app, scene, Vec3::new(-1.0, 1.0, 0.0));
    assert_ne!(respawned, body);
    assert!(
        app.world().get_entity(body).is_err(),
        "the old body is still there"
    );
    let body = respawned;

    // Broken: the scene stays as it was.
    std::fs::write(&file, "{ \"name\": ").unwrap();
    app.world()
        .resource::<AssetServer>()
        .reload("ball.scenario.json");
    for _ in 0..30 {
        app.update();
    }
    let state = app.world().resource::<AssetServer>().load_state(&handle);
    assert!(state.is_failed(), "the broken file loaded: {state:?}");
    let entities = app.world().get::<ScenarioSceneEntities>(scene).unwrap();
    assert_eq!(entities.bodies[0], body);
    assert_eq!(entities.bodies.len(), 2);
    let goal = app.world().get::<GuidanceGoal>(body).unwrap().position;
    assert_eq!(goal, Vec3::new(-1.0, 1.0, 0.0));
    std::fs::remove_dir_all(&dir).unwrap();
}
