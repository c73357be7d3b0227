//! Docking through the plugin (`DockWith`): a ship docks with a port on a station turning
//! at 0.05 rad/s, `BodyDocked` is sent once, and no pair touches but the docking faces;
//! its status goes through the docking phases, and reads `StationLost` once the station
//! is gone.

use bevy::prelude::*;
use bevy_hyperguide::{
    BodyDocked, DockWith, GuidanceGains, GuidancePhase, GuidanceStatus, GuidanceTelemetry,
};
use bevy_rapier3d::prelude::*;
use hyperguide_rapier::DockingPhase;
use hyperguide_testing::ship;

#[derive(Resource, Default)]
struct Docked(Vec<Entity>);

fn collect(mut seen: ResMut<Docked>, mut docked: MessageReader<BodyDocked>) {
    seen.0.extend(docked.read().map(|m| m.0));
}

#[test]
fn a_ship_docks_with_a_turning_station_in_bevy() {
    let mut app = crate::headless_app();
    app.insert_resource(TimestepMode::Fixed {
        dt: 1.0 / 60.0,
        substeps: 1,
    })
    .init_resource::<Docked>()
    .init_resource::<ObservedDocks>()
    .add_systems(Last, collect);
    crate::start_in_free_space(&mut app);
    let gains = ship::TUNING.gains().unwrap();
    let world = app.world_mut();
    let station = world
        .spawn((
            RigidBody::KinematicVelocityBased,
            Velocity::angular(Vec3::new(0.0, 0.05, 0.0)),
            Collider::cuboid(1.0, 1.0, 1.0),
            Transform::default(),
        ))
        .id();
    let out_of_x = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let ship = world
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(
                ship::HALF_EXTENTS.x,
                ship::HALF_EXTENTS.y,
                ship::HALF_EXTENTS.z,
            ),
            ColliderMassProperties::Mass(ship::MASS),
            Transform::from_xyz(4.0, 1.0, -3.0).with_rotation(Quat::from_rotation_z(0.5)),
            GuidanceGains(gains),
            DockWith {
                face_radius: ship::FACE_RADIUS,
                ..DockWith::new(
                    station,
                    Transform::from_xyz(1.0, 0.0, 0.0).with_rotation(out_of_x),
                    Transform::from_xyz(ship::HALF_EXTENTS.x, 0.0, 0.0).with_rotation(out_of_x),
                )
            },
        ))
        .observe(|_: On<BodyDocked>, mut seen: ResMut<ObservedDocks>| seen.0 += 1)
        .id();
    let (mut docked_for, mut phases) = (0, Vec::new());
    for _ in 0..400 * 60 {
        app.update();
        let phase = app.world().get::<GuidanceStatus>(ship).unwrap().phase;
        if phases.last() != Some(&phase) {
            phases.push(phase);
        }
        let telemetry = app.world().resource::<GuidanceTelemetry>();
        assert_eq!(
            telemetry.report.overlapping_pairs, 0,
            "an unplanned contact"
        );
        let docking = telemetry.body(ship).and_then(|b| b.docking);
        if docking.is_some_and(|d| d.phase == DockingPhase::Docked) {
            docked_for += 1;
            if docked_for > 10 * 60 {
                break;
            }
        }
    }
    let world = app.world();
    let report = world
        .resource::<GuidanceTelemetry>()
        .body(ship)
        .unwrap()
        .docking
        .unwrap();
    eprintln!("{report:?}");
    assert_eq!(report.phase, DockingPhase::Docked, "{report:?}");
    assert!(
        report.relative_speed <= 0.01 && report.lateral_error <= 0.01,
        "{report:?}"
    );
    assert!(report.attitude_error_deg <= 0.5, "{report:?}");
    assert_eq!(world.resource::<Docked>().0, vec![ship], "BodyDocked once");
    assert_eq!(
        world.get::<GuidanceStatus>(ship).map(|s| s.phase),
        Some(GuidancePhase::Docked)
    );
    assert_eq!(
        world.resource::<ObservedDocks>().0,
        1,
        "the ship's observer saw it dock"
    );
    the_phases_go_in_order_and_end_with_the_station(&mut app, &phases, station, ship);
}

/// The status went through the docking's phases in order; with the station gone, the ship
/// holds its last goal, and says so.
fn the_phases_go_in_order_and_end_with_the_station(
    app: &mut App,
    phases: &[GuidancePhase],
    station: Entity,
    ship: Entity,
) {
    eprintln!("{phases:?}");
    let order = [
        GuidancePhase::DockingApproach,
        GuidancePhase::DockingClosing,
        GuidancePhase::Docked,
    ];
    let mut next = order.iter().peekable();
    for phase in phases {
        next.next_if_eq(&phase);
    }
    assert!(next.peek().is_none(), "not in order: {phases:?}");
    app.world_mut().despawn(station);
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(
        app.world().get::<GuidanceStatus>(ship).map(|s| s.phase),
        Some(GuidancePhase::StationLost)
    );
}

/// How many times the ship's own observer saw `BodyDocked`.
#[derive(Resource, Default)]
struct ObservedDocks(u32);

/// A `DockWith` whose station has no rigid body is rejected once, by name, not every frame;
/// fixed, it docks.
#[test]
fn a_docking_without_a_station_body_is_rejected_once() {
    use bevy_hyperguide::GuidanceRejected;

    #[derive(Resource, Default)]
    struct Rejections(Vec<String>);
    let mut app = crate::headless_app();
    app.init_resource::<Rejections>().add_systems(
        Last,
        |mut seen: ResMut<Rejections>, mut rejected: MessageReader<GuidanceRejected>| {
            seen.0.extend(rejected.read().map(|r| r.error.clone()));
        },
    );
    crate::start_in_free_space(&mut app);
    let world = app.world_mut();
    let nothing = world.spawn(Transform::default()).id();
    let ship = world
        .spawn((
            RigidBody::Dynamic,
            Collider::ball(0.3),
            Transform::from_xyz(3.0, 0.0, 0.0),
            DockWith::new(nothing, Transform::default(), Transform::default()),
        ))
        .id();
    for _ in 0..30 {
        app.update();
    }
    let rejections = &app.world().resource::<Rejections>().0;
    assert_eq!(rejections.len(), 1, "{rejections:?}");
    assert!(
        rejections[0].contains("no rapier rigid body"),
        "{rejections:?}"
    );
    let world = app.world_mut();
    let station = world
        .spawn((RigidBody::Fixed, Collider::cuboid(1.0, 1.0, 1.0)))
        .id();
    world.get_mut::<DockWith>(ship).unwrap().station = station;
    for _ in 0..3 {
        app.update();
    }
    let telemetry = app.world().resource::<GuidanceTelemetry>();
    let docking = telemetry.body(ship).and_then(|b| b.docking);
    assert!(docking.is_some(), "docking after the fix");
    assert_eq!(app.world().resource::<Rejections>().0.len(), 1);
    // The port's collider named by an entity that has none: rejected, by name; named by
    // the station's own collider entity, it docks again.
    app.world_mut()
        .get_mut::<DockWith>(ship)
        .unwrap()
        .port_collider = Some(nothing);
    for _ in 0..3 {
        app.update();
    }
    let rejections = &app.world().resource::<Rejections>().0;
    assert_eq!(rejections.len(), 2, "{rejections:?}");
    assert!(
        rejections[1].contains("port_collider") && rejections[1].contains("no rapier collider"),
        "{rejections:?}"
    );
    app.world_mut()
        .get_mut::<DockWith>(ship)
        .unwrap()
        .port_collider = Some(station);
    for _ in 0..3 {
        app.update();
    }
    let telemetry = app.world().resource::<GuidanceTelemetry>();
    assert!(telemetry.body(ship).and_then(|b| b.docking).is_some());
    assert_eq!(app.world().resource::<Rejections>().0.len(), 2);
}
