//! The attitude law: its singular points, the gyroscopic term, per-axis damping.

use glam::{Quat, Vec3};
use hyperguide_field::{
    AngularWeight, AttractiveShape, BodyState, FreeBody, Gains, Goal, MassProperties,
    ObstacleWrench, error_angle, error_quaternion,
};

use crate::*;

/// No NaN or infinity at `e = 0`, at `θ = π`, or for `q` against `-q`; and the command
/// for `-q` is the command for `q`.
#[test]
fn singular_points_give_finite_commands() {
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    for shape in [
        AttractiveShape::Parabolic,
        AttractiveShape::Conic,
        AttractiveShape::Hyperbolic {
            smoothing_length: 1.0,
        },
    ] {
        for weight in [AngularWeight::SpecificInertia, AngularWeight::Scalar(2.0)] {
            let gains = Gains {
                shape,
                ..gains(weight)
            };
            for rotation in [
                Quat::IDENTITY,
                Quat::from_rotation_x(std::f32::consts::PI),
                Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), std::f32::consts::PI),
                Quat::from_rotation_z(2.0),
            ] {
                let body = beam(BodyState::at_rest(Vec3::ZERO, rotation));
                let mass = body.mass_properties();
                let flipped = BodyState {
                    rotation: -rotation,
                    ..body.state
                };
                let command = gains.command(&body.state, &mass, &goal, &ObstacleWrench::default());
                let flipped_command =
                    gains.command(&flipped, &mass, &goal, &ObstacleWrench::default());
                let wrench = command.wrench(&body.state, &mass, true);
                assert!(command.linear.is_finite() && command.angular.is_finite());
                assert!(wrench.force.is_finite() && wrench.torque.is_finite());
                assert!(gains.energy(&body.state, &mass, &goal).is_finite());
                assert_eq!(command, flipped_command, "{shape:?} {rotation}");
            }
        }
    }
}

/// A body started exactly at `θ = π` from its goal sits on an unstable equilibrium: the
/// command there is finite (zero restoring torque), and the slightest offset lets it turn
/// the short way home.
#[test]
fn half_turn_start_is_finite_and_leaves_with_a_nudge() {
    let gains = gains(AngularWeight::SpecificInertia);
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    let mut body = beam(BodyState::at_rest(
        Vec3::ZERO,
        Quat::from_rotation_y(std::f32::consts::PI - 1e-3),
    ));
    for _ in 0..(600.0 / DT) as usize {
        let command = step(&mut body, &gains, &goal, &ObstacleWrench::default());
        assert!(command.angular.is_finite());
    }
    let angle = error_angle(error_quaternion(body.state.rotation, goal.rotation)).to_degrees();
    assert!(angle < 0.05, "still {angle}° off");
}

/// The torque `I ω̇ + ω × Iω` makes a spinning, non-spherical body follow the commanded
/// `ω̇` exactly; without the gyroscopic term it does not (SPEC §4).
#[test]
fn gyroscopic_term_makes_the_body_follow_the_command() {
    let gains = gains(AngularWeight::SpecificInertia);
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    let spinning = BodyState {
        angular_velocity: Vec3::new(0.4, -0.3, 0.5),
        ..BodyState::at_rest(Vec3::ONE, Quat::from_rotation_x(0.6))
    };
    let body = beam(spinning);
    let mass = body.mass_properties();
    let command = gains.command(&body.state, &mass, &goal, &ObstacleWrench::default());
    let w = spinning.angular_velocity;
    // Euler's equations in closed form: without the term, -I⁻¹(ω × Iω) adds to the command.
    let gyroscopic_accel = -(mass.world_inverse_inertia * w.cross(mass.world_inertia * w));
    assert!(gyroscopic_accel.length() > 0.01 * command.angular.length());
    for (gyroscopic, expected) in [
        (true, command.angular),
        (false, command.angular + gyroscopic_accel),
    ] {
        let mut body = body;
        body.step(command.wrench(&body.state, &mass, gyroscopic), DT);
        let achieved = (body.state.angular_velocity - w) / DT;
        assert!(
            (achieved - expected).length() < 1e-3 * expected.length(),
            "gyroscopic = {gyroscopic}: achieved {achieved}, expected {expected}"
        );
    }
}

/// The truss beam's attitude loop: 3 × 0.2 × 0.2 m, 10 kg, `λq = 0.02`, `λω = I/m`, with
/// the given damping.
fn truss_beam_gains(damping: hyperguide_field::AngularDamping) -> Gains {
    Gains {
        position_gain: 0.02,
        velocity_weight: 1.0,
        damping: 0.02 / 0.15,
        shape: AttractiveShape::Hyperbolic {
            smoothing_length: 4.5,
        },
        attitude_gain: 0.02,
        angular_weight: AngularWeight::SpecificInertia,
        angular_damping: damping,
    }
}

/// The overshoot of a 20° step response about principal axis `axis` of a truss beam,
/// as a fraction of the step.
fn attitude_overshoot(gains: &Gains, axis: Vec3) -> f32 {
    let inertia = MassProperties::cuboid_principal_inertia(10.0, Vec3::new(0.1, 0.1, 1.5));
    let step = 20f32.to_radians();
    let start = BodyState::at_rest(Vec3::ZERO, Quat::from_axis_angle(axis, step));
    let mut body = FreeBody::new(start, 10.0, inertia).unwrap();
    let goal = Goal::at(Vec3::ZERO, Quat::IDENTITY);
    let mut overshoot = 0.0f32;
    for _ in 0..(300.0 / DT) as usize {
        let mass = body.mass_properties();
        let command = gains.command(&body.state, &mass, &goal, &ObstacleWrench::default());
        body.step(command.wrench(&body.state, &mass, true), DT);
        let q_e = error_quaternion(body.state.rotation, goal.rotation);
        let signed = 2.0 * Vec3::new(q_e.x, q_e.y, q_e.z).dot(axis).atan2(q_e.w);
        overshoot = overshoot.max(-signed / step);
    }
    overshoot
}

/// With a damping ratio per principal axis, a beam's step responses about every
/// principal axis overshoot by at most 5 %, the long-axis roll included; one uniform `κ`
/// tuned for the transverse axes leaves the roll ringing (SPEC §3).
#[test]
fn every_principal_axis_of_a_beam_is_damped_alike() {
    use hyperguide_field::AngularDamping;
    let per_axis = truss_beam_gains(AngularDamping::Ratio(1.0));
    let uniform = truss_beam_gains(AngularDamping::Uniform(0.12));
    for (name, axis) in [("x", Vec3::X), ("y", Vec3::Y), ("roll (z)", Vec3::Z)] {
        let overshoot = attitude_overshoot(&per_axis, axis);
        eprintln!(
            "axis {name}: overshoot {:.2} % per axis, {:.2} % uniform κ",
            100.0 * overshoot,
            100.0 * attitude_overshoot(&uniform, axis)
        );
        assert!(overshoot <= 0.05, "axis {name} overshoots by {overshoot}");
    }
    let roll = attitude_overshoot(&uniform, Vec3::Z);
    assert!(
        roll > 0.5,
        "uniform κ should ring about the roll axis: {roll}"
    );
}
