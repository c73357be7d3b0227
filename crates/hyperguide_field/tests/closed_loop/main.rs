//! The control law in closed loop with a free rigid body, checked against closed forms:
//! the Lyapunov function, bounded control, the coast speed and the goal's smoothness.
//!
//! | file | what |
//! |---|---|
//! | `main.rs` | the beam, the closed-loop step and `W`'s largest rise |
//! | `lyapunov.rs` | `W` never rises, with and without an obstacle |
//! | `law.rs` | bounded control, the coast speed, smoothness at the goal |
//! | `attitude.rs` | singular points, the gyroscopic term, per-axis damping |
//! | `moving_goals.rs` | goals that move, accelerate and turn |

mod attitude;
mod law;
mod lyapunov;
mod moving_goals;

use glam::{Quat, Vec3};
use hyperguide_field::{
    AccelerationCommand, AngularWeight, BodyState, FreeBody, Gains, Goal, MassProperties,
    ObstacleWrench, Tuning,
};
use rand::{Rng, rngs::StdRng};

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
