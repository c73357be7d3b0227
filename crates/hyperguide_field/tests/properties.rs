//! Property tests of the law over random states, goals, gains, limits and obstacle
//! wrenches: every output is finite, commands stay within the limits, nothing panics.
//! 10,000 cases.

use glam::{Quat, Vec3};
use hyperguide_field::{
    ActuatorLimits, AngularWeight, BodyState, Deflection, Gains, Goal, MassProperties,
    ObstacleWrench, Tuning,
};
use proptest::prelude::*;

fn vec3(scale: f32) -> impl Strategy<Value = Vec3> {
    (-scale..=scale, -scale..=scale, -scale..=scale).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn rotation() -> impl Strategy<Value = Quat> {
    (vec3(1.0), 0.0f32..std::f32::consts::TAU).prop_map(|(axis, angle)| {
        Quat::from_axis_angle(axis.try_normalize().unwrap_or(Vec3::X), angle)
    })
}

fn gains() -> impl Strategy<Value = Gains> {
    (
        1e-3f32..1e2,
        1e-3f32..1e2,
        1e-2f32..1e2,
        1e-3f32..1e2,
        1e-3f32..1e2,
        proptest::option::of(1e-4f32..1e3),
    )
        .prop_map(|(a, v, l, alpha, w, reference)| {
            Tuning {
                max_accel: a,
                coast_speed: v,
                smoothing_length: l,
                max_angular_accel: alpha,
                coast_angular_speed: w,
                reference_specific_inertia: reference,
            }
            .gains()
            .expect("positive finite tuning")
        })
}

fn state() -> impl Strategy<Value = BodyState> {
    (vec3(1e6), vec3(1e2), rotation(), vec3(10.0)).prop_map(
        |(position, velocity, rotation, angular_velocity)| BodyState {
            position,
            velocity,
            rotation,
            angular_velocity,
        },
    )
}

fn mass() -> impl Strategy<Value = MassProperties> {
    (1e-2f32..1e4, vec3(1.0), rotation()).prop_map(|(mass, shape, frame)| {
        let principal = (shape.abs() + Vec3::splat(1e-2)) * mass;
        MassProperties::from_principal(mass, principal, frame).expect("positive mass and inertia")
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn law_outputs_are_finite_and_within_limits(
        gains in gains(),
        scalar_weight in proptest::option::of(1e-2f32..1e2),
        state in state(),
        mass in mass(),
        goal_position in vec3(1e6),
        goal_velocity in vec3(10.0),
        goal_rotation in rotation(),
        obstacle_force in vec3(1e3),
        obstacle_torque in vec3(1e3),
        max_force in 1e-2f32..1e4,
        max_torque in 1e-2f32..1e4,
    ) {
        let gains = match scalar_weight {
            Some(w) => Gains { angular_weight: AngularWeight::Scalar(w), ..gains },
            None => gains,
        };
        prop_assert!(gains.validate().is_ok());
        let goal = Goal { velocity: goal_velocity, ..Goal::at(goal_position, goal_rotation) };
        let obstacle = ObstacleWrench { force: obstacle_force, torque: obstacle_torque };
        let command = gains.command(&state, &mass, &goal, &obstacle);
        prop_assert!(command.linear.is_finite() && command.angular.is_finite(), "{command:?}");
        let wrench = command.wrench(&state, &mass, true);
        prop_assert!(wrench.force.is_finite() && wrench.torque.is_finite());
        let limits = ActuatorLimits { max_force, max_torque };
        let actuation = limits.apply(wrench);
        prop_assert!(actuation.wrench.force.length() <= max_force * (1.0 + 1e-5));
        prop_assert!(actuation.wrench.torque.length() <= max_torque * (1.0 + 1e-5));
        prop_assert_eq!(actuation.force_saturated, wrench.force.length() > max_force);
        let energy = gains.energy(&state, &mass, &goal);
        prop_assert!(energy.is_finite() && energy >= 0.0, "W = {}", energy);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    /// The gyroscopic deflection does no work: its acceleration is normal to `ė` for every
    /// pair geometry and every saturation, so it leaves `dW/dt` as the law has it.
    #[test]
    fn the_deflection_does_no_work(
        e_dot in vec3(10.0),
        normals in proptest::collection::vec((vec3(1.0), 0.0f32..3.0, vec3(5.0)), 1..6),
        up in vec3(1.0),
        max_accel in 1e-3f32..1e2,
    ) {
        let deflection = Deflection {
            up: up.try_normalize().unwrap_or(Vec3::Y),
            ..Deflection::default()
        };
        let turn: Vec3 = normals
            .iter()
            .map(|&(n, d, v)| deflection.turn_rate(d, n.try_normalize().unwrap_or(Vec3::X), v))
            .sum();
        let a = Deflection::acceleration(turn, e_dot, max_accel);
        prop_assert!(a.is_finite());
        prop_assert!(a.length() <= max_accel * (1.0 + 1e-5));
        // Power per unit mass, against the size of the terms: zero up to f32 rounding.
        let power = a.dot(e_dot);
        prop_assert!(power.abs() <= 1e-5 * (1.0 + a.length() * e_dot.length()), "a · ė = {power}");
    }

    /// A pair's turn rate is the same, to the bit, from either end: the normal and the
    /// relative velocity both change sign (the other end's velocity less this one's,
    /// which differs from the negated one in the sign of its zeros). The guidance computes
    /// it once per pair and gives it to both bodies.
    #[test]
    fn a_pair_turns_the_same_from_either_end(
        first in vec3(5.0),
        second in vec3(5.0),
        normal in vec3(1.0),
        distance in -0.5f32..3.0,
        up in vec3(1.0),
        axis_aligned in 0usize..4,
    ) {
        let deflection = Deflection {
            up: up.try_normalize().unwrap_or(Vec3::Y),
            ..Deflection::default()
        };
        // Normals along a world axis or `up` too, where the axis construction branches.
        let normal = match axis_aligned {
            0 => Vec3::X,
            1 => Vec3::Y,
            2 => deflection.up,
            _ => normal.try_normalize().unwrap_or(Vec3::Z),
        };
        // Velocities with equal components, for the zeros of their difference.
        let second = Vec3::new(first.x, second.y, second.z);
        let one = deflection.turn_rate(distance, normal, first - second);
        let other = deflection.turn_rate(distance, -normal, second - first);
        prop_assert_eq!(one.to_array().map(f32::to_bits), other.to_array().map(f32::to_bits));
    }
}
