//! The control law in closed loop with a free rigid body, checked against closed forms:
//! the Lyapunov function, bounded control, the coast speed and the goal's smoothness.

use glam::{Quat, Vec3};
use hyperguide_field::{
    AccelerationCommand, AngularWeight, AttractiveShape, Barrier, BodyState, FreeBody, Gains, Goal,
    MassProperties, ObstacleWrench, Tuning, error_angle, error_quaternion,
};
use rand::{Rng, SeedableRng, rngs::StdRng};

const DT: f32 = 1.0 / 60.0;

/// A 3 × 0.4 × 0.2 m, 10 kg beam: three different principal inertias.
fn beam(state: BodyState) -> FreeBody {
    let inertia = MassProperties::cuboid_principal_inertia(10.0, Vec3::new(1.5, 0.2, 0.1));
    FreeBody::new(state, 10.0, inertia).unwrap()
}

fn random_start(rng: &mut StdRng) -> BodyState {
    let unit = |rng: &mut StdRng| {
        Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
    };
    let axis = unit(rng).normalize();
    BodyState {
        position: unit(rng) * 20.0,
        velocity: unit(rng) * 0.3,
        rotation: Quat::from_axis_angle(axis, rng.random_range(0.0..3.1)),
        angular_velocity: unit(rng) * 0.3,
    }
}

fn gains(weight: AngularWeight) -> Gains {
    let reference = match weight {
        AngularWeight::Scalar(_) => None,
        // The beam's largest principal I/m: (3² + 0.4²)/12.
        AngularWeight::SpecificInertia => Some(0.763),
    };
    Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        max_angular_accel: 0.2,
        coast_angular_speed: 0.2,
        reference_specific_inertia: reference,
    }
    .gains()
    .unwrap()
}

/// One closed-loop step: the command for `obstacle`, applied with the gyroscopic term.
fn step(
    body: &mut FreeBody,
    gains: &Gains,
    goal: &Goal,
    obstacle: &ObstacleWrench,
) -> AccelerationCommand {
    let mass = body.mass_properties();
    let command = gains.command(&body.state, &mass, goal, obstacle);
    body.step(command.wrench(&body.state, &mass, true), DT);
    command
}

/// The largest step-to-step rise of `W`, relative to `W` at the start.
struct RiseMonitor {
    initial: f64,
    previous: f64,
    max_relative_rise: f64,
}

impl RiseMonitor {
    fn new(w: f64) -> Self {
        Self {
            initial: w,
            previous: w,
            max_relative_rise: 0.0,
        }
    }
    fn record(&mut self, w: f64) {
        self.max_relative_rise = self
            .max_relative_rise
            .max((w - self.previous) / self.initial);
        self.previous = w;
    }
}

/// Tolerance on a step-to-step rise of `W`, relative to `W(0)`: semi-implicit Euler at
/// 1/60 s and f32 state make `W` wobble by far less than this; a sign error in any term of
/// the law makes it rise by orders of magnitude more.
const W_RISE_TOLERANCE: f64 = 1e-5;

/// A single body, static goal, full 6-DoF law, non-spherical inertia, 10 random starts,
/// 600 s at 1/60 s, with both kinds of `λω`.
#[test]
fn lyapunov_function_never_rises_and_the_body_arrives() {
    for weight in [AngularWeight::SpecificInertia, AngularWeight::Scalar(1.0)] {
        let gains = gains(weight);
        let mut rng = StdRng::seed_from_u64(29);
        for start in 0..10 {
            let goal = Goal::at(Vec3::new(1.0, -2.0, 0.5), Quat::from_rotation_y(0.8));
            let mut body = beam(random_start(&mut rng));
            let mut monitor = RiseMonitor::new(f64::from(gains.energy(
                &body.state,
                &body.mass_properties(),
                &goal,
            )));
            for _ in 0..(600.0 / DT) as usize {
                step(&mut body, &gains, &goal, &ObstacleWrench::default());
                monitor.record(f64::from(gains.energy(
                    &body.state,
                    &body.mass_properties(),
                    &goal,
                )));
            }
            let position_error = body.state.position.distance(goal.position);
            let angle_error =
                error_angle(error_quaternion(body.state.rotation, goal.rotation)).to_degrees();
            assert!(
                monitor.max_relative_rise <= W_RISE_TOLERANCE,
                "{weight:?} start {start}: W rose by {:e} of W(0)",
                monitor.max_relative_rise
            );
            assert!(
                position_error < 1e-3,
                "{weight:?} start {start}: {position_error} m off"
            );
            assert!(
                angle_error < 0.05,
                "{weight:?} start {start}: {angle_error}° off"
            );
        }
    }
}

/// A collision sphere of the body, off its centre of mass, so that the obstacle's push
/// also turns the body.
const PROBE_OFFSET: Vec3 = Vec3::new(1.2, 0.0, 0.0);
const PROBE_RADIUS: f32 = 0.2;

/// The closed-form separation of the body's probe sphere from a static sphere obstacle,
/// with the unit normal from the obstacle toward the body and the body's witness point.
fn separation(state: &BodyState, centre: Vec3, radius: f32) -> (f32, Vec3, Vec3) {
    let probe = state.position + state.rotation * PROBE_OFFSET;
    let normal = (probe - centre).normalize();
    let distance = probe.distance(centre) - radius - PROBE_RADIUS;
    (distance, normal, probe - PROBE_RADIUS * normal)
}

/// The same closed loop with one static sphere obstacle next to the straight-line path:
/// the pair enters `W` through `φ`, so `W` still never rises, the body never touches the
/// obstacle, and it still arrives.
#[test]
fn lyapunov_function_never_rises_past_an_obstacle() {
    let barrier = Barrier::Firas {
        strength: 0.01,
        influence: 1.0,
    };
    let gains = gains(AngularWeight::SpecificInertia);
    let (centre, radius) = (Vec3::new(0.0, 0.3, 0.0), 0.5);
    let mut rng = StdRng::seed_from_u64(31);
    let mut interacted = 0;
    for start in 0..10 {
        let goal = Goal::at(Vec3::new(8.0, 0.0, 0.0), Quat::IDENTITY);
        let begin = Vec3::new(
            -8.0,
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        );
        let mut body = beam(BodyState::at_rest(
            begin,
            Quat::from_rotation_z(rng.random_range(-1.0..1.0)),
        ));
        let energy = |body: &FreeBody| {
            let (d, ..) = separation(&body.state, centre, radius);
            f64::from(gains.energy(&body.state, &body.mass_properties(), &goal))
                + f64::from(barrier.value(d))
        };
        let mut monitor = RiseMonitor::new(energy(&body));
        let mut min_distance = f32::INFINITY;
        for _ in 0..(600.0 / DT) as usize {
            let (d, normal, witness) = separation(&body.state, centre, radius);
            min_distance = min_distance.min(d);
            let mut obstacle = ObstacleWrench::default();
            obstacle.add(barrier.pair_force(d, normal), witness, body.state.position);
            step(&mut body, &gains, &goal, &obstacle);
            monitor.record(energy(&body));
        }
        if min_distance < barrier.influence() {
            interacted += 1;
        }
        assert!(
            min_distance > 0.0,
            "start {start}: contact ({min_distance} m)"
        );
        assert!(
            monitor.max_relative_rise <= W_RISE_TOLERANCE,
            "start {start}: W rose by {:e} of W(0)",
            monitor.max_relative_rise
        );
        assert!(
            body.state.position.distance(goal.position) < 1e-3,
            "start {start} did not arrive"
        );
    }
    assert_eq!(
        interacted, 10,
        "every start must pass within d0 of the obstacle"
    );
}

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
