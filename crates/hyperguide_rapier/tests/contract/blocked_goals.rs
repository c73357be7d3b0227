//! Issue 21, item 6: goals that cannot be reached are reported, and the escape does not
//! try forever. Each scene runs ten minutes and asserts that nothing touches.

use glam::Vec3;
use hyperguide_rapier::{GoalBlock, Guidance, StallReason, StepReport};
use hyperguide_testing::{self as common, ball, free_space, goal};
use rapier3d::parry::query;
use rapier3d::prelude::*;

/// What a run saw: the last report, the first time each body was stalled with a reason,
/// the closest a guided body's collider came to any other collider, and when the first
/// body first slowed below the stall speed.
struct Run {
    last: StepReport,
    first_reason: Vec<Option<(f64, StallReason)>>,
    closest: f32,
    slowed: Option<f64>,
}

fn run(world: &mut PhysicsWorld, guidance: &mut Guidance, seconds: f32) -> Run {
    let steps = (seconds / world.integration_parameters.dt).round() as usize;
    let mut first_reason = vec![None; guidance.handles().len()];
    let mut closest = f32::INFINITY;
    let stall_speed = guidance.config().tolerances.stall_speed;
    let mut slowed = None;
    for _ in 0..steps {
        let report = guidance.step_world(world);
        for (first, body) in first_reason.iter_mut().zip(&report.bodies) {
            if first.is_none() {
                *first = body.stall_reason.map(|reason| (report.time, reason));
            }
        }
        world.step();
        closest = closest.min(closest_to_guided(world, guidance));
        let report = guidance.report();
        if slowed.is_none() && report.time > 1.0 && report.bodies[0].speed <= stall_speed {
            slowed = Some(report.time);
        }
    }
    Run {
        last: guidance.report().clone(),
        first_reason,
        closest,
        slowed,
    }
}

/// The smallest distance between a guided body's collider and any collider of another
/// body (fixed obstacles may touch each other).
fn closest_to_guided(world: &PhysicsWorld, guidance: &Guidance) -> f32 {
    let mut closest = f32::INFINITY;
    for handle in guidance.handles() {
        for &mine in world.bodies[handle].colliders() {
            let a = &world.colliders[mine];
            for (_, b) in world.colliders.iter() {
                if b.parent() != Some(handle) {
                    let d = query::distance(a.position(), a.shape(), b.position(), b.shape());
                    closest = closest.min(d.unwrap());
                }
            }
        }
    }
    closest
}

/// A goal inside a fixed box is reported on the first step, as blocked by that box. The
/// body goes as near as its barrier lets it, makes no escape attempt, and its stall says
/// why, as soon as the stall detector's own bound allows (2.4 stall times after it slows
/// below the stall speed). It used to run the escape for ever (615 switches in 600 s).
#[test]
fn a_goal_inside_a_fixed_box_is_blocked() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    let (_, box_collider) = world.insert(
        RigidBodyBuilder::fixed().translation(Vec3::new(4.0, 0.0, 0.0)),
        ColliderBuilder::cuboid(1.0, 1.0, 1.0),
    );
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(4.0, 0.0, 0.0))
        .unwrap();
    let first = guidance.step_world(&mut world).bodies[0];
    assert_eq!(
        first.goal_blocked,
        Some(GoalBlock::Obstacle(box_collider)),
        "{first:?}"
    );
    let run = run(&mut world, &mut guidance, 600.0);
    let body = run.last.bodies[0];
    assert!(run.closest > 0.0, "touched: {}", run.closest);
    assert_eq!(body.escape_switches, 0, "{body:?}");
    assert_eq!(
        body.stall_reason,
        Some(StallReason::GoalBlocked),
        "{body:?}"
    );
    let stall_time = f64::from(guidance.config().tolerances.stall_time);
    let (since, _) = run.first_reason[0].unwrap();
    let slowed = run.slowed.unwrap();
    assert!(
        since <= slowed + 2.4 * stall_time,
        "stalled at {since} s, slow since {slowed} s"
    );
    assert_eq!(run.last.blocked_goals, 1);
}

/// Two balls of radius 0.25 m given goals 0.2 m apart: each goal is reported blocked by
/// the other's, neither touches, and each one that stalls says why.
#[test]
fn goals_too_close_to_each_other_are_blocked() {
    let mut world = free_space();
    let a = ball(&mut world, Vec3::new(-3.0, 0.0, 0.0));
    let b = ball(&mut world, Vec3::new(3.0, 0.5, 0.0));
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, a, goal(-0.1, 0.0, 0.0))
        .unwrap();
    guidance
        .register(&world.bodies, b, goal(0.1, 0.0, 0.0))
        .unwrap();
    let first = guidance.step_world(&mut world);
    assert_eq!(first.bodies[0].goal_blocked, Some(GoalBlock::Goal(b)));
    assert_eq!(first.bodies[1].goal_blocked, Some(GoalBlock::Goal(a)));
    let run = run(&mut world, &mut guidance, 600.0);
    assert!(run.closest > 0.0, "touched: {}", run.closest);
    for body in &run.last.bodies {
        assert_eq!(body.escape_switches, 0, "{body:?}");
        assert!(
            body.stall_reason
                .is_none_or(|r| r == StallReason::GoalBlocked),
            "{body:?}"
        );
    }
    assert!(
        run.first_reason.iter().any(Option::is_some),
        "neither reported a stall"
    );
    // Given a goal clear of the other's, a body is no longer blocked, and arrives.
    guidance.set_goal(b, goal(1.5, 0.0, 0.0)).unwrap();
    let run = run_until_settled(&mut world, &mut guidance);
    assert!(run.bodies.iter().all(|body| body.goal_blocked.is_none()));
    assert!(run.bodies[1].converged, "{:?}", run.bodies[1]);
}

fn run_until_settled(world: &mut PhysicsWorld, guidance: &mut Guidance) -> StepReport {
    common::run(world, guidance, 120.0);
    guidance.report().clone()
}

/// A ball shut in a fixed cage with its goal outside: no route exists. Its escape gives
/// up after `max_attempts` attempts that bring it no nearer, instead of replanning twice a
/// second for ever, and its stall says so.
#[test]
fn a_body_with_no_way_out_stops_trying() {
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    let (half, thickness) = (1.0, 0.1);
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        for side in [-1.0, 1.0] {
            let extents = Vec3::splat(half + thickness) - axis * half;
            world.insert(
                RigidBodyBuilder::fixed().translation(axis * side * (half + thickness)),
                ColliderBuilder::cuboid(extents.x, extents.y, extents.z),
            );
        }
    }
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    guidance
        .register(&world.bodies, body, goal(5.0, 0.0, 0.0))
        .unwrap();
    let run = run(&mut world, &mut guidance, 600.0);
    let report = run.last.bodies[0];
    let max_attempts = guidance.config().escape.max_attempts;
    assert!(run.closest > 0.0, "touched: {}", run.closest);
    assert!(report.goal_blocked.is_none(), "{report:?}");
    // Each attempt is at most two switches (a start and an end).
    assert!(
        report.escape_switches <= 2 * max_attempts + 2,
        "{} switches",
        report.escape_switches
    );
    assert_eq!(
        report.stall_reason,
        Some(StallReason::EscapeExhausted),
        "{report:?}"
    );
}

/// Goals given again at every step (a game writing each goal each frame) are checked where
/// they are now, not where the kept trees last had them. Thirty cuboids and balls get new
/// random goals in a 3 m box every step, 200 steps in a row, beside a fixed wall: each
/// step's blocks equal a check of every pair, with the first blocking goal in registration
/// order reported. The goals' tree is refitted between checks, not rebuilt, so this fails if
/// a refit misses a goal that moved.
#[test]
fn goals_given_every_step_are_checked_where_they_are() {
    use hyperguide_field::Goal;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    let mut world = free_space();
    let (_, wall) = world.insert(
        RigidBodyBuilder::fixed().translation(Vec3::new(0.0, -1.6, 0.0)),
        ColliderBuilder::cuboid(2.0, 0.1, 2.0),
    );
    let mut guidance = Guidance::new(common::small_scene_config()).unwrap();
    let mut rng = StdRng::seed_from_u64(24);
    let mut handles = Vec::new();
    for k in 0..30 {
        let at = Vec3::new(k as f32, 10.0, 0.0);
        let handle = if k % 2 == 0 {
            ball(&mut world, at)
        } else {
            let half = Vec3::new(0.4, 0.1, 0.2);
            let builder = ColliderBuilder::cuboid(half.x, half.y, half.z);
            world
                .insert(RigidBodyBuilder::dynamic().translation(at), builder)
                .0
        };
        guidance
            .register(&world.bodies, handle, goal(at.x, at.y, at.z))
            .unwrap();
        handles.push(handle);
    }
    let margin = guidance.config().safety.margin;
    let (mut blocked_by_goals, mut blocked_by_wall) = (0, 0);
    for _ in 0..200 {
        let goals: Vec<Goal> = handles
            .iter()
            .map(|_| {
                let position = Vec3::new(
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                );
                let axis = Vec3::new(rng.random(), rng.random(), rng.random()) + Vec3::splat(0.1);
                let rotation =
                    glam::Quat::from_axis_angle(axis.normalize(), rng.random_range(0.0..6.0));
                Goal::at(position, rotation)
            })
            .collect();
        for (&handle, &goal) in handles.iter().zip(&goals) {
            guidance.set_goal(handle, goal).unwrap();
        }
        let report = guidance.step_world(&mut world);
        // Every collider at its body's goal pose (each body's centre of mass is its origin).
        let placed: Vec<(Pose, &dyn Shape)> = handles
            .iter()
            .zip(&goals)
            .map(|(&handle, goal)| {
                let collider = &world.colliders[world.bodies[handle].colliders()[0]];
                (
                    Pose::from_parts(goal.position, goal.rotation),
                    collider.shape(),
                )
            })
            .collect();
        let wall_collider = &world.colliders[wall];
        for (i, &(pose, shape)) in placed.iter().enumerate() {
            let on_wall = query::intersection_test(
                &pose,
                shape,
                wall_collider.position(),
                wall_collider.shape(),
            )
            .unwrap();
            let expected = if on_wall {
                blocked_by_wall += 1;
                Some(GoalBlock::Obstacle(wall))
            } else {
                placed
                    .iter()
                    .enumerate()
                    .find(|&(j, &(other, other_shape))| {
                        j != i
                            && query::distance(&pose, shape, &other, other_shape).unwrap() < margin
                    })
                    .map(|(j, _)| {
                        blocked_by_goals += 1;
                        GoalBlock::Goal(handles[j])
                    })
            };
            assert_eq!(report.bodies[i].goal_blocked, expected, "body {i}");
        }
    }
    // The scene blocks often enough to test both kinds.
    assert!(
        blocked_by_goals > 500 && blocked_by_wall > 200,
        "{blocked_by_goals} {blocked_by_wall}"
    );
}
