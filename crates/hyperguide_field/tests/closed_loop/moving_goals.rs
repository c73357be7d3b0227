//! Goals that move, accelerate and turn (SPEC §12).

use glam::{Quat, Vec3};
use hyperguide_field::{
    AngularWeight, BodyState, FreeBody, Gains, Goal, ObstacleWrench, error_angle, error_quaternion,
};
use rand::{SeedableRng, rngs::StdRng};

use crate::*;

/// A goal frame moving with constant linear and angular acceleration, `ω_G(t) = w0 + α t`
/// with `α` not parallel to `w0`. Its attitude is integrated finely in f64, so that the
/// goal handed to the law is exact to f32 rounding.
struct TurningGoal {
    position: glam::DVec3,
    velocity: glam::DVec3,
    acceleration: glam::DVec3,
    rotation: glam::DQuat,
    angular_velocity: glam::DVec3,
    angular_acceleration: glam::DVec3,
}

impl TurningGoal {
    fn goal(&self) -> Goal {
        Goal {
            position: self.position.as_vec3(),
            velocity: self.velocity.as_vec3(),
            acceleration: self.acceleration.as_vec3(),
            rotation: self.rotation.as_quat(),
            angular_velocity: self.angular_velocity.as_vec3(),
            angular_acceleration: self.angular_acceleration.as_vec3(),
        }
    }

    fn advance(&mut self, dt: f32) {
        let substeps = 50;
        let h = f64::from(dt) / f64::from(substeps);
        for _ in 0..substeps {
            let mid = self.angular_velocity + 0.5 * h * self.angular_acceleration;
            self.rotation = (glam::DQuat::from_scaled_axis(mid * h) * self.rotation).normalize();
            self.angular_velocity += h * self.angular_acceleration;
            self.position += h * self.velocity + 0.5 * h * h * self.acceleration;
            self.velocity += h * self.acceleration;
        }
    }
}

/// SPEC §12: with the goal's feed-forward, `W` in error coordinates never rises along a
/// goal that moves, accelerates and turns with a changing axis, for both kinds of `λω`
/// (with `λω = I/m` only thanks to the term that cancels the turn of `Λ`), and the body
/// ends on the moving goal.
#[test]
fn lyapunov_function_never_rises_on_a_turning_accelerating_goal() {
    for weight in [AngularWeight::SpecificInertia, AngularWeight::Scalar(1.0)] {
        let gains = gains(weight);
        let mut rng = StdRng::seed_from_u64(31);
        for start in 0..6 {
            let mut path = TurningGoal {
                position: glam::DVec3::new(1.0, -2.0, 0.5),
                velocity: glam::DVec3::new(0.1, 0.05, 0.0),
                acceleration: glam::DVec3::new(0.0, 0.002, -0.001),
                rotation: glam::DQuat::from_rotation_y(0.8),
                angular_velocity: glam::DVec3::new(0.0, 0.15, 0.05),
                angular_acceleration: glam::DVec3::new(0.002, 0.0, -0.001),
            };
            let mut body = beam(random_start(&mut rng));
            let energy = |body: &FreeBody, goal: &Goal| {
                f64::from(gains.energy(&body.state, &body.mass_properties(), goal))
            };
            let mut monitor = RiseMonitor::new(energy(&body, &path.goal()));
            for _ in 0..(300.0 / DT) as usize {
                step(&mut body, &gains, &path.goal(), &ObstacleWrench::default());
                path.advance(DT);
                monitor.record(energy(&body, &path.goal()));
            }
            let goal = path.goal();
            let position_error = body.state.position.distance(goal.position);
            let angle_error =
                error_angle(error_quaternion(body.state.rotation, goal.rotation)).to_degrees();
            assert!(
                monitor.max_relative_rise <= W_RISE_TOLERANCE,
                "{weight:?} start {start}: W rose by {:e} of W(0)",
                monitor.max_relative_rise
            );
            assert!(
                position_error < 2e-3 && angle_error < 0.1,
                "{weight:?} start {start}: {position_error} m and {angle_error}° off"
            );
        }
    }
}

/// Issue targets: a goal circling at 0.5 m/s on a 5 m radius, facing along its path (so
/// turning at 0.1 rad/s), and a goal spinning at 0.2 rad/s about a tilted axis. The worst
/// error over the last 60 s of 240 s, with the full feed-forward and with none (the goal
/// handed to the law as a pose only).
fn steady_tracking_errors(feed_forward: bool) -> (f32, f32) {
    let gains = gains(AngularWeight::SpecificInertia);
    let (radius, speed) = (5.0f32, 0.5f32);
    let rate = speed / radius;
    let spin_axis = Vec3::new(0.3, 1.0, 0.2).normalize();
    let spin = 0.2f32;
    let goal_at = |t: f32| {
        let (s, c) = (rate * t).sin_cos();
        let circling = Goal {
            position: radius * Vec3::new(c, s, 0.0),
            velocity: speed * Vec3::new(-s, c, 0.0),
            acceleration: -speed * rate * Vec3::new(c, s, 0.0),
            rotation: Quat::from_rotation_z(rate * t),
            angular_velocity: Vec3::new(0.0, 0.0, rate),
            angular_acceleration: Vec3::ZERO,
        };
        let spinning = Goal {
            angular_velocity: spin * spin_axis,
            ..Goal::at(Vec3::ZERO, Quat::from_axis_angle(spin_axis, spin * t))
        };
        [circling, spinning].map(|goal| {
            if feed_forward {
                goal
            } else {
                Goal::at(goal.position, goal.rotation)
            }
        })
    };
    let starts = goal_at(0.0);
    let mut bodies = starts.map(|g| beam(BodyState::at_rest(g.position, g.rotation)));
    let (mut position_error, mut angle_error) = (0.0f32, 0.0f32);
    for i in 0..(240.0 / DT) as usize {
        let t = i as f32 * DT;
        let goals = goal_at(t);
        if t >= 180.0 {
            position_error =
                position_error.max(bodies[0].state.position.distance(goals[0].position));
            angle_error = angle_error.max(
                error_angle(error_quaternion(
                    bodies[1].state.rotation,
                    goals[1].rotation,
                ))
                .to_degrees(),
            );
        }
        for (body, goal) in bodies.iter_mut().zip(&goals) {
            step(body, &gains, goal, &ObstacleWrench::default());
        }
    }
    (position_error, angle_error)
}

#[test]
fn moving_and_turning_goals_are_tracked_with_feed_forward() {
    let (position, angle) = steady_tracking_errors(true);
    let (position_plain, angle_plain) = steady_tracking_errors(false);
    println!(
        "steady tracking error: circle {position:.5} m (no feed-forward {position_plain:.4} m), \
         spin {angle:.4}° (no feed-forward {angle_plain:.3}°)"
    );
    assert!(position <= 0.01, "circling goal: {position} m behind");
    assert!(angle <= 0.5, "spinning goal: {angle}° behind");
    // Without feed-forward the law lags: the feed-forward is what meets the targets.
    assert!(position_plain > 0.01, "{position_plain} m");
    assert!(angle_plain > 0.5, "{angle_plain}°");
}

/// SPEC §12, the rate itself: at the goal's position, with an attitude error and a
/// relative rate, `dW/dt = -κ Ωᵀ Λ Ω` (uniform `K = κ`, `λω = I/m`) while the goal turns
/// fast about a changing axis. Measured over 10 ms of fine steps and compared with the
/// trapezoid of the closed form: the term that cancels the turn of `Λ` is needed for this
/// (without it the rate is off by `Ω · (R ω_G × Λ Ω)`), though the damping hides its
/// absence in `W`'s trend.
#[test]
fn lyapunov_rate_matches_the_closed_form_on_a_turning_goal() {
    let kappa = 0.05;
    let gains = Gains {
        angular_damping: hyperguide_field::AngularDamping::Uniform(kappa),
        ..gains(AngularWeight::SpecificInertia)
    };
    let rate = |body: &FreeBody, goal: &Goal| {
        let mass = body.mass_properties();
        let q_e = error_quaternion(body.state.rotation, goal.rotation);
        let omega = hyperguide_field::relative_angular_velocity(
            body.state.angular_velocity,
            q_e,
            goal.angular_velocity,
        );
        -f64::from(kappa * omega.dot(mass.world_inertia * omega) / mass.mass)
    };
    let mut rng = StdRng::seed_from_u64(37);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let start = random_start(&mut rng);
        let mut path = TurningGoal {
            position: start.position.as_dvec3(),
            velocity: glam::DVec3::ZERO,
            acceleration: glam::DVec3::ZERO,
            rotation: glam::DQuat::from_rotation_x(0.4),
            angular_velocity: (random_start(&mut rng).angular_velocity * 3.0).as_dvec3(),
            angular_acceleration: (random_start(&mut rng).angular_velocity * 0.5).as_dvec3(),
        };
        let mut body = beam(BodyState {
            velocity: Vec3::ZERO,
            angular_velocity: start.angular_velocity * 2.0,
            ..start
        });
        let energy = |body: &FreeBody, goal: &Goal| {
            f64::from(gains.energy(&body.state, &body.mass_properties(), goal))
        };
        let (w0, r0) = (energy(&body, &path.goal()), rate(&body, &path.goal()));
        let (h, n) = (1e-4f32, 100);
        for _ in 0..n {
            let goal = path.goal();
            let mass = body.mass_properties();
            let command = gains.command(&body.state, &mass, &goal, &ObstacleWrench::default());
            body.step(command.wrench(&body.state, &mass, true), h);
            path.advance(h);
        }
        let (w1, r1) = (energy(&body, &path.goal()), rate(&body, &path.goal()));
        let measured = (w1 - w0) / f64::from(h * n as f32);
        let predicted = 0.5 * (r0 + r1);
        worst = worst.max((measured - predicted).abs() / predicted.abs().max(1e-3));
    }
    assert!(
        worst < 0.05,
        "dW/dt off the closed form by {worst:.3} of it"
    );
}
