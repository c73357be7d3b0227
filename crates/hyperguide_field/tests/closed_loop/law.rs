//! The law's closed forms: bounded control, the coast speed, smoothness at the goal.

use glam::{Quat, Vec3};
use hyperguide_field::{AngularWeight, AttractiveShape, BodyState, Gains, Goal, ObstacleWrench};
use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::*;

/// Bounded control: from rest at distances up to 1e6 m, in every direction, the hyperbolic
/// law never asks for more than `a_max`, and asks for nearly all of it far away.
#[test]
fn hyperbolic_command_is_bounded_at_any_distance() {
    let gains = gains(AngularWeight::SpecificInertia);
    let mass = beam(BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY)).mass_properties();
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    let mut rng = StdRng::seed_from_u64(37);
    for _ in 0..1000 {
        let direction = random_start(&mut rng).position.normalize();
        let distance = 10f32.powf(rng.random_range(-2.0..6.0));
        let state = BodyState::at_rest(direction * distance, Quat::IDENTITY);
        let accel = gains
            .command(&state, &mass, &goal, &ObstacleWrench::default())
            .linear
            .length();
        assert!(
            accel <= gains.max_accel() * (1.0 + 1e-6),
            "{accel} m/s² at {distance} m"
        );
        if distance > 1e3 {
            assert!(accel > 0.999 * gains.max_accel());
        }
    }
}

/// Far from the goal the body accelerates as `v(t) = v_coast (1 - e^(-λt))` and settles at
/// `v_coast = λp / (λv λ)`, the paper's "nearly constant velocity".
#[test]
fn speed_settles_at_the_coast_speed() {
    let gains = gains(AngularWeight::SpecificInertia);
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    let mut body = beam(BodyState::at_rest(
        Vec3::new(-2000.0, 0.0, 0.0),
        Quat::IDENTITY,
    ));
    let coast = gains.coast_speed();
    for i in 1..=(60.0 / DT) as usize {
        step(&mut body, &gains, &goal, &ObstacleWrench::default());
        let t = i as f32 * DT;
        let closed_form = coast * (1.0 - (-gains.damping * t).exp());
        assert!(
            (body.state.velocity.x - closed_form).abs() < 0.01 * coast,
            "t = {t}: {} m/s, closed form {closed_form}",
            body.state.velocity.x
        );
    }
    let speed = body.state.velocity.length();
    assert!(
        (speed - coast).abs() < 0.01 * coast,
        "{speed} m/s, coast {coast}"
    );
}

/// The paper's claim of "smooth contact at the goal": the conic law's command jumps by
/// `2 a_max` across the goal, while the hyperbolic command is continuous and vanishes there.
#[test]
fn hyperbolic_command_is_continuous_at_the_goal_and_conic_is_not() {
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    let mass = beam(BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY)).mass_properties();
    let with_shape = |shape| Gains {
        shape,
        ..gains(AngularWeight::SpecificInertia)
    };
    let command_at = |gains: &Gains, x: f32| {
        let state = BodyState::at_rest(Vec3::new(x, 0.0, 0.0), Quat::IDENTITY);
        gains
            .command(&state, &mass, &goal, &ObstacleWrench::default())
            .linear
            .x
    };
    let conic = with_shape(AttractiveShape::Conic);
    let hyperbolic = with_shape(AttractiveShape::Hyperbolic {
        smoothing_length: 2.0,
    });
    for delta in [1e-2f32, 1e-4, 1e-6] {
        let jump = command_at(&conic, delta) - command_at(&conic, -delta);
        assert!(
            (jump + 2.0 * conic.max_accel()).abs() < 1e-3,
            "conic jump {jump} at ±{delta}"
        );
        let hyperbolic_jump =
            (command_at(&hyperbolic, delta) - command_at(&hyperbolic, -delta)).abs();
        assert!(hyperbolic_jump <= 2.0 * hyperbolic.max_accel() * delta / 2.0 * 1.001);
    }
    assert_eq!(command_at(&hyperbolic, 0.0), 0.0);
    assert_eq!(command_at(&conic, 0.0), 0.0);
}
