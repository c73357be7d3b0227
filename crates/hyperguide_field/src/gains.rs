//! The raw gains of the corrected Eq. 15, and the law itself: the commanded accelerations
//! of one body and its part of the Lyapunov function `W` (SPEC §2, §3, §5).

use glam::Vec3;

use crate::actuation::{AccelerationCommand, ObstacleWrench};
use crate::attitude::{
    attitude_gradient, attitude_potential, error_quaternion, relative_angular_velocity,
};
use crate::attractive::AttractiveShape;
use crate::barrier::Barrier;
use crate::body::{BodyState, Goal, MassProperties};
use crate::error::{ParameterError, positive};

/// The weight `λω` of the rotational kinetic term `½ ωᵀ λω ω`.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AngularWeight {
    /// A scalar `λω`, as printed in the paper (dimensionless when `λv = 1`).
    Scalar(f32),
    /// The specific inertia `Λ = I / m` (m²), the recommended choice (SPEC §3): the
    /// obstacle force then turns the body exactly as a real force at the witness point
    /// would, just as it already moves it.
    SpecificInertia,
}

/// The rotational damping `K` of the law, `ω̇ = … - K ω` (erratum 15-b, SPEC §3).
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AngularDamping {
    /// One `κ` for every axis, 1/s. With `λω = I/m` the damping ratio then differs per
    /// principal axis: a beam's roll about its long axis is barely damped.
    Uniform(f32),
    /// The damping ratio `ζ` of the near-goal attitude loop about every principal axis:
    /// `K = R diag(κ_k) Rᵀ` in the body's principal frame, with `κ_k = 2 ζ ωn,k` and
    /// `ωn,k = √(λq / (2 Λ_k))` (`Λ_k = I_k / m`, or the scalar `λω`). `Λ K` is symmetric
    /// positive-definite, so `dW/dt = -ωᵀ Λ K ω ≤ 0` still holds. The default, `ζ = 1`.
    Ratio(f32),
}

/// The raw gains of the corrected Eq. 15, with the paper's symbols.
///
/// | field | symbol | unit (`λv = 1`) | role |
/// |---|---|---|---|
/// | `position_gain` | `λp` | m/s² (parabolic: 1/s²) | depth of the attractive well |
/// | `velocity_weight` | `λv` | 1 | weight of `½ |ė|²` in `W` |
/// | `damping` | `λ` | 1/s | translational damping |
/// | `shape` | | | parabolic, conic or hyperbolic (with `ℓ`, m) |
/// | `attitude_gain` | `λq` | m²/s² (scalar `λω`: 1/s²) | depth of the attitude well |
/// | `angular_weight` | `λω` | m² or 1 | weight of `½ ωᵀλω ω` in `W` |
/// | `angular_damping` | `K` | 1/s, or a ratio | rotational damping (erratum 15-b) |
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// `λp`.
    pub position_gain: f32,
    /// `λv`.
    pub velocity_weight: f32,
    /// `λ`.
    pub damping: f32,
    /// The translational well and its smoothing length `ℓ`.
    pub shape: AttractiveShape,
    /// `λq`.
    pub attitude_gain: f32,
    /// `λω`.
    pub angular_weight: AngularWeight,
    /// `K`. Scenario files of the last release gave a bare number, `κ`: it still loads,
    /// as [`AngularDamping::Uniform`], with a warning.
    #[cfg_attr(
        feature = "serde",
        serde(
            serialize_with = "crate::serde_compat::serialize_angular_damping",
            deserialize_with = "crate::serde_compat::angular_damping"
        )
    )]
    pub angular_damping: AngularDamping,
}

impl Default for Gains {
    /// [`Tuning::default`](crate::Tuning::default): critically damped, 1 m/s² and 1 m/s,
    /// 1 rad/s² and 0.5 rad/s.
    fn default() -> Self {
        Self {
            position_gain: 1.0,
            velocity_weight: 1.0,
            damping: 1.0,
            shape: AttractiveShape::Hyperbolic {
                smoothing_length: 4.0,
            },
            attitude_gain: 2.0,
            angular_weight: AngularWeight::Scalar(1.0),
            angular_damping: AngularDamping::Ratio(1.0),
        }
    }
}

impl Gains {
    /// Checks that every gain is finite and positive.
    ///
    /// # Errors
    /// [`ParameterError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("position_gain", self.position_gain)?;
        positive("velocity_weight", self.velocity_weight)?;
        positive("damping", self.damping)?;
        self.shape.validate()?;
        positive("attitude_gain", self.attitude_gain)?;
        if let AngularWeight::Scalar(weight) = self.angular_weight {
            positive("angular_weight", weight)?;
        }
        match self.angular_damping {
            AngularDamping::Uniform(kappa) => positive("angular_damping", kappa)?,
            AngularDamping::Ratio(zeta) => positive("angular_damping.ratio", zeta)?,
        };
        Ok(())
    }

    /// `a_max = λp / λv`: the largest attractive acceleration of a conic or hyperbolic well.
    #[must_use]
    pub fn max_accel(&self) -> f32 {
        self.position_gain / self.velocity_weight
    }

    /// `v_coast = λp / (λv λ)`: the steady speed far from the goal (conic or hyperbolic).
    #[must_use]
    pub fn coast_speed(&self) -> f32 {
        self.max_accel() / self.damping
    }

    /// The corrected Eq. 15: the commanded accelerations of one body.
    ///
    /// | motion | law |
    /// |---|---|
    /// | translation (15-a) | `r̈ = r̈_G - ∇V(e)/λv - λ ė + F_obs/λv` |
    /// | rotation (15-b), scalar `λω` | `ω̇ = -(λq/λω) q4 q̄_e - K ω + τ_obs/λω` |
    /// | rotation (15-b), `λω = I/m` | `ω̇ = m I⁻¹ (-λq q4 q̄_e + τ_obs) - K ω` |
    ///
    /// For a goal that turns ([`Goal::is_turning`]), `ω` in the damping becomes the
    /// relative rate `Ω = ω - R(q_e) ω_G`, and the feed-forward
    /// `R(q_e) ω̇_G + Ω × R(q_e) ω_G` (and, with `λω = I/m`, `-I⁻¹ (R(q_e) ω_G × I Ω)`,
    /// which cancels the turn of `Λ` in `W`) is added (SPEC §12).
    ///
    /// # Arguments
    /// * `state`, `mass`: the body now (`mass` is used with
    ///   [`AngularWeight::SpecificInertia`] and [`AngularDamping::Ratio`]).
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
        let angular = if goal.is_turning() {
            let carried = q_e * goal.angular_velocity;
            let relative =
                relative_angular_velocity(state.angular_velocity, q_e, goal.angular_velocity);
            let mut feed_forward = q_e * goal.angular_acceleration + relative.cross(carried);
            if self.angular_weight == AngularWeight::SpecificInertia {
                // Λ = I/m turns with the body, so ½ Ωᵀ Λ̇ Ω = Ω · (R ω_G × Λ Ω) enters dW/dt
                // unless the law cancels it.
                feed_forward -=
                    mass.world_inverse_inertia * carried.cross(mass.world_inertia * relative);
            }
            feed_forward + weighted - self.damp(mass, relative)
        } else {
            weighted - self.damp(mass, state.angular_velocity)
        };
        AccelerationCommand { linear, angular }
    }

    /// `K ω`, the rotational damping term.
    fn damp(&self, mass: &MassProperties, w: Vec3) -> Vec3 {
        let zeta = match self.angular_damping {
            AngularDamping::Uniform(kappa) => return kappa * w,
            AngularDamping::Ratio(zeta) => zeta,
        };
        match self.angular_weight {
            AngularWeight::Scalar(weight) => {
                2.0 * zeta * (self.attitude_gain / (2.0 * weight)).sqrt() * w
            }
            AngularWeight::SpecificInertia => {
                // κ_k = 2 ζ √(λq m / (2 I_k)) about each principal axis; an axis without
                // inertia cannot be torqued, and gets none.
                let scale = 2.0 * zeta * (0.5 * self.attitude_gain * mass.mass).sqrt();
                let inertia = mass.principal_inertia;
                let kappa = Vec3::select(
                    inertia.cmpgt(Vec3::ZERO),
                    scale / inertia.max(Vec3::splat(f32::MIN_POSITIVE)).powf(0.5),
                    Vec3::ZERO,
                );
                let frame = mass.principal_frame;
                frame * (kappa * (frame.inverse() * w))
            }
        }
    }

    /// One body's part of the Lyapunov function:
    /// `V(e) + ½ λv |ė|² + λq |q̄_e|² + ½ Ωᵀ λω Ω`, with `Ω` the angular velocity relative
    /// to the goal frame (`ω` for a goal that does not turn).
    #[must_use]
    pub fn energy(&self, state: &BodyState, mass: &MassProperties, goal: &Goal) -> f32 {
        let e = state.position - goal.position;
        let e_dot = state.velocity - goal.velocity;
        let q_e = error_quaternion(state.rotation, goal.rotation);
        let w = relative_angular_velocity(state.angular_velocity, q_e, goal.angular_velocity);
        let rotational_kinetic = match self.angular_weight {
            AngularWeight::Scalar(weight) => 0.5 * weight * w.length_squared(),
            AngularWeight::SpecificInertia => 0.5 * w.dot(mass.world_inertia * w) / mass.mass,
        };
        self.shape.value(self.position_gain, e)
            + 0.5 * self.velocity_weight * e_dot.length_squared()
            + attitude_potential(self.attitude_gain, q_e)
            + rotational_kinetic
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
