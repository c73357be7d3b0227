//! Property tests of the rapier adapter on small random scenes: random shapes, poses,
//! goals, gains and limits, run for a few seconds. Every force is finite, within the
//! limits, and nothing panics.

use hyperguide_testing as common;

use glam::{Quat, Vec3};
use hyperguide_field::{ActuatorLimits, Goal, Tuning};
use hyperguide_rapier::{BodySettings, Guidance};
use proptest::prelude::*;
use rapier3d::prelude::*;

#[derive(Clone, Debug)]
struct BodyCase {
    start: Vec3,
    goal: Vec3,
    angle: f32,
    ball: bool,
    size: f32,
}

fn body() -> impl Strategy<Value = BodyCase> {
    let point =
        || (-3.0f32..3.0, -3.0f32..3.0, -3.0f32..3.0).prop_map(|(x, y, z)| Vec3::new(x, y, z));
    (point(), point(), -3.0f32..3.0, any::<bool>(), 0.05f32..0.5).prop_map(
        |(start, goal, angle, ball, size)| BodyCase {
            start,
            goal,
            angle,
            ball,
            size,
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    #[test]
    fn small_scenes_keep_forces_finite_and_limited(
        bodies in proptest::collection::vec(body(), 1..6),
        max_accel in 0.05f32..5.0,
        coast_speed in 0.05f32..5.0,
        max_force in 0.1f32..20.0,
        max_torque in 0.1f32..20.0,
    ) {
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::ZERO;
        let mut config = common::small_scene_config();
        config.default_settings = BodySettings {
            gains: Tuning { max_accel, coast_speed, smoothing_length: 1.0, ..Tuning::default() }.gains().unwrap(),
            limits: ActuatorLimits { max_force, max_torque },
            gravity_compensation: false,
            ..BodySettings::default()
        };
        let mut guidance = Guidance::new(config).unwrap();
        for case in &bodies {
            let collider = if case.ball {
                ColliderBuilder::ball(case.size)
            } else {
                ColliderBuilder::cuboid(case.size, case.size * 0.5, case.size * 0.3)
            };
            let handle = world.insert(RigidBodyBuilder::dynamic().translation(case.start), collider).0;
            let goal = Goal::at(case.goal, Quat::from_rotation_y(case.angle));
            guidance.register(&world.bodies, handle, goal).unwrap();
        }
        for _ in 0..120 {
            let report = guidance.step_world(&mut world);
            prop_assert!(report.w.is_finite());
            for (_, body) in world.bodies.iter() {
                let (f, t) = (body.user_force(), body.user_torque());
                prop_assert!(f.is_finite() && t.is_finite());
                prop_assert!(f.length() <= max_force * (1.0 + 1e-5), "{} > {}", f.length(), max_force);
                prop_assert!(t.length() <= max_torque * (1.0 + 1e-5));
            }
            world.step();
        }
    }
}
