//! `W` never rises: one body to a static goal, and past an obstacle.

use glam::{Quat, Vec3};
use hyperguide_field::{
    AngularWeight, Barrier, BodyState, FreeBody, Goal, ObstacleWrench, error_angle,
    error_quaternion,
};
use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::*;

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
