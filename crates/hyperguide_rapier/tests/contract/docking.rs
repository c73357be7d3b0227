//! Docking (SPEC §13): a body docks with a port on a station turning at 0.05 rad/s, to
//! the criteria, touching only at the docking faces; a collar beside the port
//! stays guarded; a body closing too fast is not allowed to touch.

use glam::{Quat, Vec3};
use hyperguide_rapier::{
    BodySettings, Docking, DockingPhase, Guidance, GuidanceConfig, GuidanceError,
};
use hyperguide_testing::free_space;
use hyperguide_testing::ship;
use rapier3d::math::Pose;
use rapier3d::parry::query;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

/// The station: a 2 m cube turning about y at `spin`, its port on the +x face, and a
/// collar (a 0.2 m box) standing 0.2 m out of that face, 0.75 m above the port: beside
/// the docked ship, just beyond `d0`.
struct Station {
    body: RigidBodyHandle,
    hull: ColliderHandle,
    collar: ColliderHandle,
    port: Pose,
}

fn station(world: &mut PhysicsWorld, spin: f32) -> Station {
    let (body, hull) = world.insert(
        RigidBodyBuilder::kinematic_velocity_based().angvel(Vec3::new(0.0, spin, 0.0)),
        ColliderBuilder::cuboid(1.0, 1.0, 1.0),
    );
    let collar = world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.1, 0.1, 0.1).translation(Vec3::new(1.1, 0.75, 0.0)),
        body,
        &mut world.bodies,
    );
    Station {
        body,
        hull,
        collar,
        // +z out of the +x face.
        port: Pose::from_parts(
            Vec3::new(1.0, 0.0, 0.0),
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        ),
    }
}

/// A 0.6 × 0.4 × 0.4 m, 10 kg ship; its docking face is its +x face.
fn ship(world: &mut PhysicsWorld, at: Vec3, rotation: Quat) -> (RigidBodyHandle, ColliderHandle) {
    world.insert(
        RigidBodyBuilder::dynamic()
            .translation(at)
            .rotation(rotation.to_scaled_axis()),
        ColliderBuilder::cuboid(
            ship::HALF_EXTENTS.x,
            ship::HALF_EXTENTS.y,
            ship::HALF_EXTENTS.z,
        )
        .mass(ship::MASS),
    )
}

/// The ship's +x face, `+z` out of it.
fn face() -> Pose {
    Pose::from_parts(
        Vec3::new(ship::HALF_EXTENTS.x, 0.0, 0.0),
        Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
    )
}

fn guidance() -> Guidance {
    let gains = ship::TUNING.gains().unwrap();
    Guidance::new(GuidanceConfig {
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..GuidanceConfig::default()
    })
    .unwrap()
}

/// A guidance with `ship` registered (with `settings`, or the defaults) and docking.
fn docking_guidance(
    world: &PhysicsWorld,
    ship: RigidBodyHandle,
    docking: Docking,
    settings: Option<BodySettings>,
) -> Guidance {
    let mut guidance = guidance();
    let settings = settings.unwrap_or(guidance.config().default_settings);
    let start = hyperguide_field::Goal::at(Vec3::ZERO, Quat::IDENTITY);
    guidance
        .register_with(&world.bodies, ship, start, settings)
        .unwrap();
    guidance
        .dock(&world.bodies, &world.colliders, ship, docking)
        .unwrap();
    guidance
}

fn distance(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle) -> f32 {
    let (a, b) = (&world.colliders[a], &world.colliders[b]);
    query::distance(a.position(), a.shape(), b.position(), b.shape()).unwrap()
}

#[test]
fn a_body_docks_with_a_turning_station_touching_only_the_faces() {
    let mut world = free_space();
    let station = station(&mut world, 0.05);
    let (ship, ship_collider) = ship(
        &mut world,
        Vec3::new(5.0, 1.5, 3.0),
        Quat::from_rotation_z(0.7) * Quat::from_rotation_x(-0.4),
    );
    let docking = Docking {
        // Half the diagonal of the ship's 0.4 m square face, and a little.
        face_radius: ship::FACE_RADIUS,
        ..Docking::new(station.body, station.port, face())
    };
    let mut guidance = docking_guidance(&world, ship, docking, None);
    let dt = world.integration_parameters.dt;
    let (mut closest_collar, mut closest_hull_outside) = (f32::INFINITY, f32::INFINITY);
    let mut docked_at = None;
    let mut contact_steps = 0;
    for step in 0..(400.0 / dt) as usize {
        let report = guidance.step_world(&mut world);
        let docking = report.bodies[0].docking.unwrap();
        assert_eq!(
            report.overlapping_pairs, 0,
            "step {step}: an unplanned contact"
        );
        contact_steps += usize::from(report.docking_pairs > 0);
        world.step();
        closest_collar = closest_collar.min(distance(&world, ship_collider, station.collar));
        if docking.phase == DockingPhase::Approach {
            closest_hull_outside =
                closest_hull_outside.min(distance(&world, ship_collider, station.hull));
        }
        if docking.phase == DockingPhase::Docked && docked_at.is_none() {
            docked_at = Some(step as f32 * dt);
        }
        if docked_at.is_some_and(|t| step as f32 * dt > t + 20.0) {
            break;
        }
    }
    let report = guidance.docking(ship).copied().unwrap();
    eprintln!(
        "docked at {docked_at:?} s: {report:?}; collar ≥ {closest_collar:.3} m, hull outside \
         the corridor ≥ {closest_hull_outside:.3} m, {contact_steps} steps with the faces allowed to touch"
    );
    assert!(docked_at.is_some(), "never docked: {report:?}");
    // Still docked 20 s later, on the turning station, within the criteria.
    assert_eq!(report.phase, DockingPhase::Docked, "{report:?}");
    assert!(report.relative_speed <= 0.01, "{report:?}");
    assert!(report.lateral_error <= 0.01, "{report:?}");
    assert!(report.attitude_error_deg <= 0.5, "{report:?}");
    assert!(report.axial_gap.abs() <= 0.01, "{report:?}");
    assert!(
        closest_collar > 0.05,
        "the collar came within {closest_collar} m"
    );
    assert!(
        closest_hull_outside > 0.05,
        "touched the hull outside the corridor"
    );
    assert!(contact_steps > 0, "the faces never met");
}

/// A body in the corridor and aligned but closing faster than the contact speed is not
/// allowed to touch: with actuators of 0.2 m/s², the safety filter and the barrier stop it
/// short, 0.6 m from the port at 0.3 m/s.
#[test]
fn a_body_closing_too_fast_may_not_touch() {
    let mut world = free_space();
    let station = station(&mut world, 0.0);
    // Docked attitude: the ship's +x face against the port's +z (world +x): turned half
    // a turn about y. Its face 0.6 m out.
    let (ship, ship_collider) = ship(
        &mut world,
        Vec3::new(1.9, 0.0, 0.0),
        Quat::from_rotation_y(std::f32::consts::PI),
    );
    world.bodies[ship].set_linvel(Vec3::new(-0.3, 0.0, 0.0), true);
    let settings = BodySettings {
        limits: hyperguide_field::ActuatorLimits {
            max_force: 2.0,
            max_torque: 2.0,
        },
        ..guidance().config().default_settings
    };
    let docking = Docking::new(station.body, station.port, face());
    let mut guidance = docking_guidance(&world, ship, docking, Some(settings));
    let mut closest = f32::INFINITY;
    for _ in 0..600 {
        let report = guidance.step_world(&mut world);
        let docking = report.bodies[0].docking.unwrap();
        if docking.relative_speed > 0.06 {
            assert!(!docking.contact_allowed, "{docking:?}");
        }
        world.step();
        let speed = world.bodies[ship].linvel().length();
        if speed > 0.05 {
            closest = closest.min(distance(&world, ship_collider, station.hull));
        }
    }
    eprintln!("closest while faster than the contact speed: {closest:.3} m");
    assert!(closest > 0.04, "touched at speed: {closest} m");
}

#[test]
fn bad_dockings_are_typed_errors() {
    let mut world = free_space();
    let station = station(&mut world, 0.0);
    let (ship, _) = ship(&mut world, Vec3::new(4.0, 0.0, 0.0), Quat::IDENTITY);
    let mut guidance = guidance();
    let docking = Docking::new(station.body, station.port, face());
    assert_eq!(
        guidance.dock(&world.bodies, &world.colliders, ship, docking),
        Err(GuidanceError::NotGuided(ship))
    );
    guidance
        .register(
            &world.bodies,
            ship,
            hyperguide_field::Goal::at(Vec3::ZERO, Quat::IDENTITY),
        )
        .unwrap();
    assert_eq!(
        guidance.dock(
            &world.bodies,
            &world.colliders,
            ship,
            Docking {
                station: ship,
                ..docking
            }
        ),
        Err(GuidanceError::DockingWithItself(ship))
    );
    let mut slow = docking;
    slow.corridor.approach_speed = 0.5;
    let error = guidance
        .dock(&world.bodies, &world.colliders, ship, slow)
        .unwrap_err();
    assert!(
        error.to_string().contains("corridor.approach_speed") && error.to_string().contains("0.5"),
        "{error}"
    );
    let mut bad = docking;
    bad.face_radius = f32::NAN;
    assert!(
        guidance
            .dock(&world.bodies, &world.colliders, ship, bad)
            .unwrap_err()
            .to_string()
            .contains("face_radius")
    );
    assert!(guidance.docking(ship).is_none(), "no docking after errors");
}

/// The station vanishes mid-approach: the body is told (the phase says so) and holds
/// its last goal, at rest, and keeps being guided.
#[test]
fn a_lost_station_is_reported_and_the_goal_held() {
    let mut world = free_space();
    let station = station(&mut world, 0.05);
    let (ship, _) = ship(&mut world, Vec3::new(5.0, 0.0, 0.0), Quat::IDENTITY);
    let docking = Docking::new(station.body, station.port, face());
    let mut guidance = docking_guidance(&world, ship, docking, None);
    for _ in 0..120 {
        guidance.step_world(&mut world);
        world.step();
    }
    let held = *guidance.goal(ship).unwrap();
    world.remove_body(station.body);
    for _ in 0..60 * 60 {
        guidance.step_world(&mut world);
        world.step();
    }
    let report = guidance.report().body(ship).copied().unwrap();
    assert_eq!(report.docking.unwrap().phase, DockingPhase::StationLost);
    let goal = guidance.goal(ship).unwrap();
    assert_eq!(goal.position, held.position);
    assert_eq!(goal.velocity, Vec3::ZERO);
    assert!(report.position_error < 0.01, "{report:?}");
}

/// Issue 21, hole 5: a station whose velocity is not finite gave the docking body a NaN
/// goal, and a NaN command. The station is lost instead: the body holds its last goal, and
/// its command stays finite.
#[test]
fn a_station_that_is_not_finite_is_lost() {
    let mut world = free_space();
    let station = station(&mut world, 0.05);
    let (ship, _) = ship(&mut world, Vec3::new(4.0, 0.0, 0.0), Quat::IDENTITY);
    let docking = Docking::new(station.body, station.port, face());
    let mut guidance = docking_guidance(&world, ship, docking, None);
    guidance.step_world(&mut world);
    world.bodies[station.body].set_angvel(Vec3::new(0.0, f32::NAN, 0.0), true);
    let report = guidance.step_world(&mut world);
    let body = report.bodies[0];
    assert!(body.commanded_accel.is_finite(), "{body:?}");
    assert_eq!(
        guidance.docking(ship).map(|d| d.phase),
        Some(DockingPhase::StationLost)
    );
    assert!(guidance.goal(ship).unwrap().position.is_finite());
}

/// Issue 21, hole 3: the exemption was decided by where the witness points lay, so a
/// station collider flush with the port's plane, within the face radius, was exempt too,
/// and a touch there was invisible. Only the pair of the face's and the port's colliders
/// is exempt now: a plate flush with the port, 2 cm beside where the docked ship's edge
/// would be, is guarded like any obstacle, and the ship keeps the margin from it.
#[test]
fn a_station_collider_flush_with_the_port_stays_guarded() {
    let mut world = free_space();
    let station = station(&mut world, 0.0);
    // Its outer face in the port's plane (x = 1), from 2 cm above the docked ship's top.
    let plate = world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.05, 0.1, 0.3).translation(Vec3::new(
            0.95,
            ship::HALF_EXTENTS.y + 0.02 + 0.1,
            0.0,
        )),
        station.body,
        &mut world.bodies,
    );
    let (ship, ship_collider) = ship(&mut world, Vec3::new(3.0, 0.0, 0.0), Quat::IDENTITY);
    let docking = Docking {
        face_radius: ship::FACE_RADIUS,
        ..Docking::new(station.body, station.port, face())
    };
    let mut guidance = docking_guidance(&world, ship, docking, None);
    let margin = guidance.config().safety.margin;
    let (mut closest_plate, mut allowed_steps) = (f32::INFINITY, 0);
    for _ in 0..(200.0 / world.integration_parameters.dt) as usize {
        let report = guidance.step_world(&mut world);
        allowed_steps += usize::from(report.bodies[0].docking.unwrap().contact_allowed);
        world.step();
        closest_plate = closest_plate.min(distance(&world, ship_collider, plate));
    }
    eprintln!("plate ≥ {closest_plate:.4} m; contact allowed in {allowed_steps} steps");
    assert!(allowed_steps > 0, "the ship never reached the corridor");
    assert!(
        closest_plate >= margin - 2e-3,
        "the plate came within {closest_plate} m"
    );
}

/// The collider of each face is found, or named, or refused with a typed error: a
/// station whose two colliders both meet the port's centre, a named collider that is not
/// the station's, and a compound port collider.
#[test]
fn the_faces_colliders_are_told_or_refused() {
    let mut world = free_space();
    let station = station(&mut world, 0.0);
    let (ship, ship_collider) = ship(&mut world, Vec3::new(4.0, 0.0, 0.0), Quat::IDENTITY);
    let mut guidance = docking_guidance(
        &world,
        ship,
        Docking::new(station.body, station.port, face()),
        None,
    );
    let docking = Docking::new(station.body, station.port, face());
    let refused = |guidance: &mut Guidance, world: &PhysicsWorld, docking: Docking| match guidance
        .dock(&world.bodies, &world.colliders, ship, docking)
    {
        Err(GuidanceError::DockingCollider { which, why, .. }) => format!("{which}: {why}"),
        other => panic!("{other:?}"),
    };
    // Named: the ship's collider as the port's.
    let why = refused(
        &mut guidance,
        &world,
        docking.with_colliders(ship_collider, ship_collider),
    );
    assert!(
        why.contains("port's collider") && why.contains("not one of"),
        "{why}"
    );
    // A second collider of the station meeting the port's centre.
    let second = world.colliders.insert_with_parent(
        ColliderBuilder::ball(0.1).translation(Vec3::new(1.0, 0.0, 0.0)),
        station.body,
        &mut world.bodies,
    );
    let why = refused(&mut guidance, &world, docking);
    assert!(why.contains("2 colliders meet"), "{why}");
    // Naming the hull settles it.
    guidance
        .dock(
            &world.bodies,
            &world.colliders,
            ship,
            docking.with_colliders(ship_collider, station.hull),
        )
        .unwrap();
    // A compound port collider is refused.
    world.remove_collider(second);
    let compound = ColliderBuilder::compound(vec![
        (
            Pose::IDENTITY,
            rapier3d::prelude::SharedShape::cuboid(0.05, 0.3, 0.3),
        ),
        (
            Pose::from_translation(Vec3::new(0.0, 0.5, 0.0)),
            rapier3d::prelude::SharedShape::cuboid(0.05, 0.1, 0.1),
        ),
    ])
    .translation(Vec3::new(1.0, 0.0, 0.0));
    let compound = world
        .colliders
        .insert_with_parent(compound, station.body, &mut world.bodies);
    let why = refused(
        &mut guidance,
        &world,
        docking.with_colliders(ship_collider, compound),
    );
    assert!(why.contains("compound"), "{why}");
}
