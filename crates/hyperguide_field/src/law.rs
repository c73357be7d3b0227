//! The control law (corrected Eq. 15), its Lyapunov function, and the conversion to a
//! force and torque (SPEC §2–§5).

use glam::Vec3;

use crate::attitude::{attitude_gradient, attitude_potential, error_quaternion};
use crate::barrier::Barrier;
use crate::body::{BodyState, Goal, MassProperties};
use crate::error::{ParameterError, non_negative_or_infinite};
use crate::gains::{AngularWeight, Gains};

/// The generalised obstacle force and torque on one body, `-∂V_obs/∂r` and the torque of
/// `-∂V_obs` about the centre of mass, accumulated over its pairs (SPEC §5).
///
/// In units of the potential: divide by `λv` for an acceleration (m/s² when `λv = 1`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObstacleWrench {
    /// `Σ -φ'(d) n`.
    pub force: Vec3,
    /// `Σ (p - c) × (-φ'(d) n)`, about the centre of mass.
    pub torque: Vec3,
}

impl ObstacleWrench {
    /// Adds one pair's push `force` acting at `witness`, for a body whose centre of mass is
    /// `centre`. The force at the witness point is what makes a beam turn out of the way
    /// instead of only backing off.
    pub fn add(&mut self, force: Vec3, witness: Vec3, centre: Vec3) {
        self.force += force;
        self.torque += (witness - centre).cross(force);
    }

    /// Adds the pair at separation `distance` with unit normal `normal` (pointing from the
    /// other collider toward this body), acting at `witness`.
    pub fn add_pair(
        &mut self,
        barrier: &Barrier,
        distance: f32,
        normal: Vec3,
        witness: Vec3,
        centre: Vec3,
    ) {
        self.add(barrier.pair_force(distance, normal), witness, centre);
    }
}

/// The commanded linear and angular acceleration of one body.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AccelerationCommand {
    /// `r̈_cmd`, m/s².
    pub linear: Vec3,
    /// `ω̇_cmd`, world frame, rad/s².
    pub angular: Vec3,
}

/// A force and a torque about the centre of mass, world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// N.
    pub force: Vec3,
    /// N·m.
    pub torque: Vec3,
}

/// Per-body actuator limits. `f32::INFINITY` (the default) means no limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorLimits {
    /// The largest force magnitude, N.
    pub max_force: f32,
    /// The largest torque magnitude, N·m.
    pub max_torque: f32,
}

impl Default for ActuatorLimits {
    fn default() -> Self {
        Self {
            max_force: f32::INFINITY,
            max_torque: f32::INFINITY,
        }
    }
}

/// A wrench after actuator limits, and whether each part was scaled down.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Actuation {
    /// The wrench to apply.
    pub wrench: Wrench,
    /// The force was scaled down to `max_force`.
    pub force_saturated: bool,
    /// The torque was scaled down to `max_torque`.
    pub torque_saturated: bool,
}

impl ActuatorLimits {
    /// Checks that both limits are positive or infinite.
    ///
    /// # Errors
    /// [`ParameterError`] naming `max_force` or `max_torque` when it is NaN, zero or negative.
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (field, value) in [
            ("max_force", self.max_force),
            ("max_torque", self.max_torque),
        ] {
            if non_negative_or_infinite(field, value)? == 0.0 {
                return Err(ParameterError::NotPositive { field, value });
            }
        }
        Ok(())
    }

    /// Scales the force and the torque, each along its own direction, so that neither
    /// exceeds its limit, and reports which were scaled. Never clips silently.
    #[must_use]
    pub fn apply(&self, wrench: Wrench) -> Actuation {
        let (force, force_saturated) = scale_to(wrench.force, self.max_force);
        let (torque, torque_saturated) = scale_to(wrench.torque, self.max_torque);
        Actuation {
            wrench: Wrench { force, torque },
            force_saturated,
            torque_saturated,
        }
    }
}

fn scale_to(v: Vec3, limit: f32) -> (Vec3, bool) {
    let length = v.length();
    if length > limit {
        (v * (limit / length), true)
    } else {
        (v, false)
    }
}

impl Gains {
    /// The corrected Eq. 15: the commanded accelerations of one body.
    ///
    /// | motion | law |
    /// |---|---|
    /// | translation (15-a) | `r̈ = r̈_G - ∇V(e)/λv - λ ė + F_obs/λv` |
    /// | rotation (15-b), scalar `λω` | `ω̇ = -(λq/λω) q4 q̄_e - κ ω + τ_obs/λω` |
    /// | rotation (15-b), `λω = I/m` | `ω̇ = m I⁻¹ (-λq q4 q̄_e + τ_obs) - κ ω` |
    ///
    /// # Arguments
    /// * `state`, `mass`: the body now (`mass` is used only with
    ///   [`AngularWeight::SpecificInertia`]).
    /// * `goal`: the goal pose and its feed-forward velocity and acceleration.
    /// * `obstacle`: the generalised obstacle wrench accumulated over the body's pairs.
    ///
    /// # Returns
    /// Finite accelerations for finite inputs, including at `e = 0` and `θ = π`.
    #[must_use]
    pub fn command(
        &self,
        state: &BodyState,
        mass: &MassProperties,
        goal: &Goal,
        obstacle: &ObstacleWrench,
    ) -> AccelerationCommand {
        let e = state.position - goal.position;
        let e_dot = state.velocity - goal.velocity;
        let linear = goal.acceleration
            - (self.shape.gradient(self.position_gain, e) - obstacle.force) / self.velocity_weight
            - self.damping * e_dot;

        let q_e = error_quaternion(state.rotation, goal.rotation);
        let generalised_torque = obstacle.torque - attitude_gradient(self.attitude_gain, q_e);
        let weighted = match self.angular_weight {
            AngularWeight::Scalar(weight) => generalised_torque / weight,
            AngularWeight::SpecificInertia => {
                mass.mass * (mass.world_inverse_inertia * generalised_torque)
            }
        };
        AccelerationCommand {
            linear,
            angular: weighted - self.angular_damping * state.angular_velocity,
        }
    }

    /// One body's part of the Lyapunov function:
    /// `V(e) + ½ λv |ė|² + λq |q̄_e|² + ½ ωᵀ λω ω`.
    #[must_use]
    pub fn energy(&self, state: &BodyState, mass: &MassProperties, goal: &Goal) -> f32 {
        let e = state.position - goal.position;
        let e_dot = state.velocity - goal.velocity;
        let w = state.angular_velocity;
        let rotational_kinetic = match self.angular_weight {
            AngularWeight::Scalar(weight) => 0.5 * weight * w.length_squared(),
            AngularWeight::SpecificInertia => 0.5 * w.dot(mass.world_inertia * w) / mass.mass,
        };
        self.shape.value(self.position_gain, e)
            + 0.5 * self.velocity_weight * e_dot.length_squared()
            + attitude_potential(
                self.attitude_gain,
                error_quaternion(state.rotation, goal.rotation),
            )
            + rotational_kinetic
    }
}

impl AccelerationCommand {
    /// The force and torque that produce this command on a rigid body (SPEC §4):
    /// `F = m r̈`, `τ = I ω̇ + ω × (I ω)`.
    ///
    /// Pass `gyroscopic = true` when the integrator applies gyroscopic forces (rapier's
    /// default); the `ω × Iω` term then cancels them, so the body follows `ω̇` exactly.
    ///
    /// About a world axis whose inverse inertia is zero (a locked rotation, as rapier
    /// represents it), the torque is exactly zero.
    #[must_use]
    pub fn wrench(&self, state: &BodyState, mass: &MassProperties, gyroscopic: bool) -> Wrench {
        let w = state.angular_velocity;
        let mut torque = mass.world_inertia * self.angular;
        if gyroscopic {
            torque += w.cross(mass.world_inertia * w);
        }
        let inverse = &mass.world_inverse_inertia;
        let free =
            Vec3::new(inverse.x_axis.x, inverse.y_axis.y, inverse.z_axis.z).cmpne(Vec3::ZERO);
        Wrench {
            force: mass.mass * self.linear,
            torque: Vec3::select(free, torque, Vec3::ZERO),
        }
    }
}

/// One guided body, as [`lyapunov`] sees it.
#[derive(Clone, Copy, Debug)]
pub struct LyapunovBody<'a> {
    /// Its gains.
    pub gains: &'a Gains,
    /// Its state.
    pub state: &'a BodyState,
    /// Its mass properties.
    pub mass: &'a MassProperties,
    /// Its goal.
    pub goal: &'a Goal,
}

/// The Lyapunov function of a set of bodies and pairs (SPEC §5):
/// `W = Σ_bodies (W_trans + W_rot) + Σ_pairs φ(d_ij)`, accumulated in f64.
///
/// Each pair is counted once. For static goals and obstacles, `dW/dt ≤ 0` under the law.
#[must_use]
pub fn lyapunov<'a>(
    bodies: impl IntoIterator<Item = LyapunovBody<'a>>,
    barrier: &Barrier,
    separations: impl IntoIterator<Item = f32>,
) -> f64 {
    let bodies: f64 = bodies
        .into_iter()
        .map(|b| f64::from(b.gains.energy(b.state, b.mass, b.goal)))
        .sum();
    let pairs: f64 = separations
        .into_iter()
        .map(|d| f64::from(barrier.value(d)))
        .sum();
    bodies + pairs
}
