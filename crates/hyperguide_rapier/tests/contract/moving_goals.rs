//! Moving and turning goals in rapier (SPEC §12): the goal's feed-forward tracks a goal on
//! a circle and a spinning goal to the targets, for a body whose centre of mass is
//! off its frame, through `centre_of_mass_goal` and `Guidance::move_goal`.

use glam::{Quat, Vec3};
use hyperguide_field::{Goal, Tuning, error_angle, error_quaternion};
use hyperguide_rapier::{BodySettings, Guidance, GuidanceConfig, centre_of_mass_goal};
use hyperguide_testing::free_space;
use rapier3d::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle};

/// A 3 × 0.2 × 0.2 m, 10 kg beam whose collider sits 0.4 m off the body's frame, so the
/// centre of mass does too.
fn offset_beam(world: &mut PhysicsWorld, goal: &Goal) -> RigidBodyHandle {
    world
        .insert(
            RigidBodyBuilder::dynamic()
                .translation(goal.position)
                .rotation(goal.rotation.to_scaled_axis()),
            ColliderBuilder::cuboid(1.5, 0.1, 0.1)
                .translation(Vec3::new(0.0, 0.4, 0.0))
                .mass(10.0),
        )
        .0
}

fn guidance() -> Guidance {
    let gains = Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        max_angular_accel: 0.2,
        coast_angular_speed: 0.2,
        reference_specific_inertia: Some(0.753),
    }
    .gains()
    .unwrap();
    Guidance::new(GuidanceConfig {
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..GuidanceConfig::default()
    })
    .unwrap()
}

/// The worst position and attitude errors of the body's frame over the last 60 s of
/// 240 s, following `frame_goal(t)` with its feed-forward, or with none (the pose only).
fn track(frame_goal: impl Fn(f32) -> Goal, feed_forward: bool) -> (f32, f32) {
    let mut world = free_space();
    let start = frame_goal(0.0);
    let handle = offset_beam(&mut world, &start);
    let mut guidance = guidance();
    let dt = world.integration_parameters.dt;
    let com_goal = |world: &PhysicsWorld, t: f32| {
        let goal = frame_goal(t);
        let goal = if feed_forward {
            goal
        } else {
            Goal::at(goal.position, goal.rotation)
        };
        centre_of_mass_goal(&world.bodies[handle], goal)
    };
    guidance
        .register(&world.bodies, handle, com_goal(&world, 0.0))
        .unwrap();
    let (mut position, mut attitude) = (0.0f32, 0.0f32);
    for i in 0..(240.0 / dt) as usize {
        let t = i as f32 * dt;
        guidance.move_goal(handle, com_goal(&world, t)).unwrap();
        if t >= 180.0 {
            let body = &world.bodies[handle];
            let goal = frame_goal(t);
            position = position.max(body.translation().distance(goal.position));
            attitude = attitude
                .max(error_angle(error_quaternion(*body.rotation(), goal.rotation)).to_degrees());
        }
        guidance.step_world(&mut world);
        world.step();
    }
    (position, attitude)
}

/// 0.5 m/s on a 5 m circle, facing along the path: the goal turns at 0.1 rad/s.
fn circling(t: f32) -> Goal {
    let (radius, speed) = (5.0, 0.5);
    let rate = speed / radius;
    let (s, c) = (rate * t).sin_cos();
    Goal {
        position: radius * Vec3::new(c, 0.0, s),
        velocity: speed * Vec3::new(-s, 0.0, c),
        acceleration: -speed * rate * Vec3::new(c, 0.0, s),
        rotation: Quat::from_rotation_y(-rate * t),
        angular_velocity: Vec3::new(0.0, -rate, 0.0),
        angular_acceleration: Vec3::ZERO,
    }
}

/// In place, spinning at 0.2 rad/s about a tilted axis.
fn spinning(t: f32) -> Goal {
    let axis = Vec3::new(0.3, 1.0, 0.2).normalize();
    Goal {
        angular_velocity: 0.2 * axis,
        ..Goal::at(
            Vec3::new(1.0, 2.0, 3.0),
            Quat::from_axis_angle(axis, 0.2 * t),
        )
    }
}

#[test]
fn a_circling_goal_is_tracked_within_a_centimetre() {
    let (error, _) = track(circling, true);
    let (plain, _) = track(circling, false);
    eprintln!("circle: {error:.4} m with feed-forward, {plain:.3} m without");
    assert!(error <= 0.01, "{error} m behind");
    assert!(plain > 0.01, "without feed-forward: {plain} m");
}

#[test]
fn a_spinning_goal_is_tracked_within_half_a_degree() {
    let (offset, error) = track(spinning, true);
    let (_, plain) = track(spinning, false);
    eprintln!("spin: {error:.4}° ({offset:.4} m) with feed-forward, {plain:.2}° without");
    assert!(error <= 0.5, "{error}° behind");
    assert!(offset <= 0.01, "the off-centre frame drifts {offset} m");
    assert!(plain > 0.5, "without feed-forward: {plain}°");
}
