//! The smallest pure-rapier program that guides a few bodies: three boxes cross paths
//! around a fixed post, using rapier's plain sets and `PhysicsPipeline`, without bevy.
//!
//! Run with `cargo run --release --example rapier_only`.

use glam::{Quat, Vec3};
use hyperguide::prelude::*;
use rapier3d::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let params = IntegrationParameters::default();
    let (mut pipeline, mut islands) = (PhysicsPipeline::new(), IslandManager::new());
    let (mut broad_phase, mut narrow_phase) = (DefaultBroadPhase::new(), NarrowPhase::new());
    let (mut impulse_joints, mut multibody_joints) =
        (ImpulseJointSet::new(), MultibodyJointSet::new());
    let mut ccd = CCDSolver::new();
    let gravity = Vec3::ZERO;

    let post = bodies.insert(RigidBodyBuilder::fixed());
    colliders.insert_with_parent(ColliderBuilder::cylinder(1.0, 0.3), post, &mut bodies);

    // 1 m/s² at most, coasting at 1 m/s, no overshoot; a FIRAS barrier within 0.5 m.
    let gains = Tuning::default().gains_without_overshoot()?;
    let mut guidance = Guidance::new(GuidanceConfig {
        barrier: Barrier::Firas {
            strength: 0.02,
            influence: 0.5,
        },
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..GuidanceConfig::default()
    })?;

    // Two boxes swap ends past the post; a third crosses both paths.
    let trips = [
        (Vec3::new(-4.0, 0.0, 0.2), Vec3::new(4.0, 0.0, -0.2)),
        (Vec3::new(4.0, 0.0, -0.2), Vec3::new(-4.0, 0.0, 0.2)),
        (Vec3::new(0.3, 0.0, 4.0), Vec3::new(0.0, 0.0, -4.0)),
    ];
    for (start, goal) in trips {
        let body = bodies.insert(RigidBodyBuilder::dynamic().translation(start));
        colliders.insert_with_parent(ColliderBuilder::cuboid(0.6, 0.2, 0.2), body, &mut bodies);
        guidance.register(&bodies, body, Goal::at(goal, Quat::from_rotation_y(1.0)))?;
    }

    let mut closest = f32::INFINITY;
    for step in 0..60 * 60 {
        // Guidance first, with the same sets, then the physics step.
        let report = guidance.step(
            &params,
            gravity,
            &mut bodies,
            &colliders,
            &broad_phase,
            &narrow_phase,
        );
        closest = closest.min(report.min_separation);
        if step % 120 == 0 || report.converged || report.stalled {
            println!(
                "t = {:5.1} s  W = {:8.4}  max error {:.3} m  stalled: {}",
                report.time,
                report.w,
                report.max_position_error(),
                report.stalled
            );
        }
        if report.converged || report.stalled {
            let outcome = if report.converged {
                "arrived"
            } else {
                "stalled"
            };
            println!("{outcome}; closest pass {closest:.3} m");
            break;
        }
        pipeline.step(
            gravity,
            &params,
            &mut islands,
            &mut broad_phase,
            &mut narrow_phase,
            &mut bodies,
            &mut colliders,
            &mut impulse_joints,
            &mut multibody_joints,
            &mut ccd,
            &(),
            &(),
        );
    }
    Ok(())
}
