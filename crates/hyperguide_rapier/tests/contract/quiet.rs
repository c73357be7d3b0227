//! Quiet bodies and pairs at rest (SPEC §8, §5): a body at rest to the bit, with no pair in
//! range and nothing changed, keeps last step's command, and a pair that has not moved its
//! measurement; anything that changes what they are computed from ends it, and the body is
//! guided as before.

use glam::Vec3;
use hyperguide_rapier::{Guidance, StepReport};
use hyperguide_testing::{self as common, ball, free_space, goal};
use rapier3d::prelude::*;

/// One physics step: the guidance, then rapier.
fn step(guidance: &mut Guidance, world: &mut PhysicsWorld) -> StepReport {
    let report = guidance.step_world(world).clone();
    world.step();
    report
}

/// Guides each body to its goal and steps `steps` times; the last report.
fn settle(
    world: &mut PhysicsWorld,
    goals: &[(RigidBodyHandle, Vec3)],
    steps: usize,
) -> (Guidance, StepReport) {
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    for &(handle, at) in goals {
        guidance
            .register(&world.bodies, handle, goal(at.x, at.y, at.z))
            .unwrap();
    }
    let mut report = StepReport::default();
    for _ in 0..steps {
        report = step(&mut guidance, world);
    }
    (guidance, report)
}

/// Two balls at rest at their goals, 2 m apart, stepped until rapier has them asleep (it
/// waits 2 s).
fn asleep() -> (PhysicsWorld, Guidance, [RigidBodyHandle; 2]) {
    let mut world = free_space();
    let bodies = [
        ball(&mut world, Vec3::ZERO),
        ball(&mut world, 2.0 * Vec3::X),
    ];
    let goals = [(bodies[0], Vec3::ZERO), (bodies[1], 2.0 * Vec3::X)];
    let (guidance, report) = settle(&mut world, &goals, 180);
    assert!(bodies.iter().all(|&h| world.bodies[h].is_sleeping()));
    assert_eq!(
        report.quiet_bodies, 2,
        "asleep at their goals, nothing changed"
    );
    (world, guidance, bodies)
}

/// A ball 0.8 mm from its goal, within its tolerances, stepped until rapier has it asleep
/// there and it is quiet; the last report.
fn asleep_short_of_its_goal() -> (PhysicsWorld, Guidance, RigidBodyHandle, StepReport) {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::new(0.0008, 0.0, 0.0));
    let (guidance, report) = settle(&mut world, &[(body, Vec3::ZERO)], 600);
    assert!(world.bodies[body].is_sleeping());
    assert_eq!(report.quiet_bodies, 1);
    (world, guidance, body, report)
}

#[test]
fn a_quiet_body_given_a_new_goal_goes_to_it() {
    let (mut world, mut guidance, [first, _]) = asleep();
    guidance.set_goal(first, goal(0.0, 0.6, 0.0)).unwrap();
    let report = step(&mut guidance, &mut world);
    assert_eq!(report.quiet_bodies, 1, "the other is still quiet");
    let moved = report.body(first).unwrap();
    assert!(moved.commanded_accel.y > 0.0, "{moved:?}");
    assert!(!world.bodies[first].is_sleeping(), "the guidance woke it");
    let mut report = report;
    for _ in 0..1200 {
        report = step(&mut guidance, &mut world);
    }
    let arrived = report.body(first).unwrap();
    assert!(arrived.converged, "{arrived:?}");
}

/// rapier moves a sleeping body the user places without waking it; the guidance sees the
/// new pose and brings it back.
#[test]
fn a_quiet_body_the_user_moves_is_guided_back() {
    let (mut world, mut guidance, [first, _]) = asleep();
    world.bodies[first].set_translation(Vec3::new(0.3, 0.0, 0.0), false);
    let report = step(&mut guidance, &mut world);
    assert_eq!(report.quiet_bodies, 1);
    let moved = report.body(first).unwrap();
    assert!((moved.position_error - 0.3).abs() < 1e-6, "{moved:?}");
    assert!(moved.commanded_accel.x < 0.0, "{moved:?}");
    let mut report = report;
    for _ in 0..1200 {
        report = step(&mut guidance, &mut world);
    }
    assert!(report.body(first).unwrap().converged);
    assert!(world.bodies[first].translation().length() < 0.01);
}

/// A quiet body whose neighbour comes within `d0` is pushed again: the pair in range ends
/// the quiet.
#[test]
fn a_quiet_body_is_pushed_by_a_neighbour_that_comes_close() {
    let (mut world, mut guidance, [first, second]) = asleep();
    // The balls' surfaces end up 0.4 m apart, within d0 = 0.5 m.
    guidance.set_goal(second, goal(0.9, 0.0, 0.0)).unwrap();
    let mut pushed = false;
    for _ in 0..1200 {
        let report = step(&mut guidance, &mut world);
        let held = report.body(first).unwrap();
        pushed |= held.commanded_accel.x < 0.0;
    }
    assert!(pushed, "the barrier never pushed the first ball");
    assert!(
        world.bodies[first].translation().x < -1e-3,
        "the first ball did not make way: {}",
        world.bodies[first].translation()
    );
}

/// A body rapier put to sleep within its tolerances, short of its goal, whose tolerances are
/// then tightened: its force is what it was, but it is no longer settled, so the guidance
/// wakes it to go on.
#[test]
fn a_quiet_body_short_of_tightened_tolerances_is_woken() {
    let (mut world, mut guidance, body, report) = asleep_short_of_its_goal();
    let error = report.body(body).unwrap().position_error;
    assert!(error > 0.0, "it fell asleep short of its goal");
    let tolerances = hyperguide_rapier::Tolerances {
        position: 0.5 * error,
        ..guidance.config().tolerances
    };
    guidance.set_tolerances(tolerances).unwrap();
    let report = guidance.step_world(&mut world).clone();
    assert_eq!(report.quiet_bodies, 0, "its tolerances changed");
    assert!(!world.bodies[body].is_sleeping(), "not woken: {report:?}");
}

/// What every body shares (the gravity, the substep, the tolerances) is compared once per
/// step: when the gravity is switched on under two quiet bodies, neither is quiet, and each
/// report counts its weight in the acceleration it will have.
#[test]
fn quiet_bodies_under_new_gravity_are_not_quiet() {
    let (mut world, mut guidance, bodies) = asleep();
    world.gravity = Vec3::new(0.0, -9.81, 0.0);
    let report = guidance.step_world(&mut world).clone();
    assert_eq!(report.quiet_bodies, 0, "the gravity changed");
    for handle in bodies {
        let body = report.body(handle).unwrap();
        assert!(
            (body.commanded_accel - world.gravity).length() < 1e-3,
            "{body:?}"
        );
    }
}

/// A sleeping body keeps last step's reading only while everything it is read from is as
/// it was: given more mass at its centre without being woken, it is read again, and the
/// force that holds it short of its goal grows with its mass. (Each field's part is
/// checked in `snapshot.rs`.)
#[test]
fn a_sleeping_body_given_mass_is_read_again() {
    let (mut world, mut guidance, body, _) = asleep_short_of_its_goal();
    let (mass, force) = (world.bodies[body].mass(), world.bodies[body].user_force());
    assert!(force.x < 0.0, "held short of its goal: {force}");
    let rapier_body = &mut world.bodies[body];
    rapier_body
        .set_additional_mass_properties(MassProperties::new(Vec3::ZERO, mass, Vec3::ZERO), false);
    rapier_body.recompute_mass_properties_from_colliders(&world.colliders);
    assert!(rapier_body.is_sleeping(), "not woken");
    assert_eq!(rapier_body.mass(), 2.0 * mass);
    let report = guidance.step_world(&mut world).clone();
    assert_eq!(report.quiet_bodies, 0, "its mass changed");
    let heavier = world.bodies[body].user_force();
    assert!(
        (heavier - 2.0 * force).length() <= 1e-6 * force.length(),
        "{heavier} against {force}"
    );
}

/// A pair whose colliders have not moved keeps its measurement; one whose obstacle moved
/// is measured again, even by less than the neighbour list's skin.
#[test]
fn a_quiet_pair_is_measured_again_when_its_obstacle_moves() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    // A fixed wall 0.52 m from the ball: listed (within d0 + skin), beyond d0 = 0.5 m.
    let wall = world.colliders.insert(
        ColliderBuilder::cuboid(0.1, 1.0, 1.0).translation(Vec3::new(0.25 + 0.52 + 0.1, 0.0, 0.0)),
    );
    let (mut guidance, report) = settle(&mut world, &[(body, Vec3::ZERO)], 180);
    assert_eq!((report.candidate_pairs, report.pairs_evaluated), (1, 0));
    assert_eq!(report.quiet_pairs, 1, "nothing moved");
    // 4 cm closer: within d0, and less than half the skin, so the list is not rebuilt.
    world.colliders[wall].set_translation(Vec3::new(0.25 + 0.48 + 0.1, 0.0, 0.0));
    let report = guidance.step_world(&mut world).clone();
    assert!(!report.candidates_rebuilt);
    assert_eq!(report.quiet_pairs, 0, "the wall moved");
    assert_eq!(report.pairs_evaluated, 1, "the wall is within d0 now");
    assert!(report.body(body).unwrap().commanded_accel.x < 0.0);
}

/// A pair whose colliders are where they were, but whose motion changed, is measured again
/// at once: a kinematic ball set moving toward a quiet one is guarded in the very step its
/// velocity is set, before it has moved.
#[test]
fn a_quiet_pair_is_measured_again_when_its_motion_changes() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    let (mover, _) = world.insert(
        RigidBodyBuilder::kinematic_velocity_based().translation(Vec3::new(1.05, 0.0, 0.0)),
        ColliderBuilder::ball(0.25),
    );
    let (mut guidance, report) = settle(&mut world, &[(body, Vec3::ZERO)], 180);
    assert_eq!(report.quiet_pairs, 1, "nothing moved");
    assert_eq!(report.body(body).unwrap().commanded_accel, Vec3::ZERO);
    world.bodies[mover].set_linvel(Vec3::new(-3.0, 0.0, 0.0), true);
    let report = guidance.step_world(&mut world).clone();
    let guarded = report.body(body).unwrap();
    assert!(
        guarded.safety_active && guarded.commanded_accel != Vec3::ZERO,
        "{guarded:?}"
    );
    assert_eq!(report.quiet_pairs, 0, "the pair's motion changed");
}

/// The neighbour list sees the colliders change even where nothing moved: one added near
/// a quiet body is listed the next step, and one removed as another is added where it was
/// is unlisted while the new one is listed. The count is the same and nothing moved: only
/// the removed one's slot tells (rapier gives its index to the new one, under a new
/// generation).
#[test]
fn the_list_sees_a_collider_added_and_one_swapped_for_another() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    let (mut guidance, report) = settle(&mut world, &[(body, Vec3::ZERO)], 180);
    assert_eq!(report.candidate_pairs, 0, "nothing near");
    // A fixed wall 0.3 m from the ball (within d0 = 0.5 m), added between two steps.
    let wall = |half_width: f32| {
        ColliderBuilder::cuboid(half_width, 1.0, 1.0).translation(Vec3::new(0.65, 0.0, 0.0))
    };
    let first = world.colliders.insert(wall(0.1));
    let report = guidance.step_world(&mut world).clone();
    assert!(report.candidates_rebuilt, "a collider was added");
    assert_eq!((report.candidate_pairs, report.pairs_evaluated), (1, 1));
    assert_eq!(report.min_separation_pair.unwrap().collider2, first);
    assert!(
        (report.min_separation - 0.3).abs() < 1e-4,
        "{}",
        report.min_separation
    );
    // The wall removed, and a thicker one put where it was, in the same step.
    world
        .colliders
        .remove(first, &mut world.islands, &mut world.bodies, false);
    let second = world.colliders.insert(wall(0.2));
    assert_eq!(
        second.0.into_raw_parts().0,
        first.0.into_raw_parts().0,
        "the same index"
    );
    let report = guidance.step_world(&mut world).clone();
    assert!(report.candidates_rebuilt, "the colliders changed");
    assert_eq!(report.candidate_pairs, 1);
    assert_eq!(report.min_separation_pair.unwrap().collider2, second);
    assert!(
        (report.min_separation - 0.2).abs() < 1e-4,
        "{}",
        report.min_separation
    );
}
