//! Priorities decide who gives way: in a head-on swap of two balls, the body of lower
//! priority does most of the sidestepping, and equal priorities share it.

use glam::{Quat, Vec3};
use hyperguide_field::Goal;
use hyperguide_rapier::{BodySettings, Guidance};
use rapier3d::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder};

/// Swaps two balls head-on along x, 1 cm off the line, with these priorities; returns each
/// one's largest distance from the line, m, and the closest pass.
fn swap(priorities: [f32; 2]) -> ([f32; 2], f32) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    let config = hyperguide_testing::small_scene_config();
    let mut guidance = Guidance::new(config).unwrap();
    let starts = [Vec3::new(-4.0, 0.005, 0.0), Vec3::new(4.0, -0.005, 0.0)];
    let bodies = starts.map(|at| {
        world
            .insert(
                RigidBodyBuilder::dynamic().translation(at),
                ColliderBuilder::ball(0.3).density(1000.0),
            )
            .0
    });
    for (k, &body) in bodies.iter().enumerate() {
        let settings = BodySettings {
            priority: priorities[k],
            ..config.default_settings
        };
        let goal = Goal::at(starts[1 - k], Quat::IDENTITY);
        guidance
            .register_with(&world.bodies, body, goal, settings)
            .unwrap();
    }
    let (mut lateral, mut closest) = ([0.0f32; 2], f32::INFINITY);
    for _ in 0..60 * 60 {
        let report = guidance.step_world(&mut world);
        closest = closest.min(report.min_separation);
        let converged = report.converged;
        world.step();
        for (k, &body) in bodies.iter().enumerate() {
            let p = world.bodies[body].translation();
            lateral[k] = lateral[k].max(p.y.hypot(p.z));
        }
        if converged {
            break;
        }
    }
    assert!(guidance.report().converged, "{priorities:?}: not swapped");
    (lateral, closest)
}

#[test]
fn the_body_of_lower_priority_gives_way() {
    let (equal, _) = swap([1.0, 1.0]);
    let (ranked, closest) = swap([10.0, 1.0]);
    eprintln!("equal: {equal:?}; 10 against 1: {ranked:?}, closest {closest} m");
    // Equals share the giving way.
    assert!(
        (equal[0] - equal[1]).abs() <= 0.25 * equal[0].max(equal[1]),
        "{equal:?}"
    );
    // The one of priority 1 does most of it: 1.7 × the other's since the deflection
    // turns only near head-on (past 30° the barrier, which knows no priority, takes over);
    // 2.5 × before.
    assert!(ranked[1] > 1.4 * ranked[0], "{ranked:?}");
    assert!(closest > 0.0);
}
