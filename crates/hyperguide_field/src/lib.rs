//! # hyperguide_field
//!
//! The potential-field math of [hyperguide](https://github.com/hyperguide/hyperguide):
//! Badawy & McInnes, *Robot Motion Planning using Hyperboloid Potential Functions*
//! (WCE 2007), in the corrected form of the project's spec,
//! [`docs/SPEC.md`](https://github.com/hyperguide/hyperguide/blob/main/docs/SPEC.md):
//! every "SPEC §n" in these docs is a section of that file. Pure `glam` 0.32 (the math
//! types rapier 0.35-glamx and bevy 0.19 share); no physics engine, and no allocation on
//! the per-body path.
//!
//! ## Quick start
//!
//! ```
//! use glam::{Quat, Vec3};
//! use hyperguide_field::{BodyState, FreeBody, Goal, ObstacleWrench, Tuning};
//!
//! // 0.5 m/s² at most, coasting at 0.5 m/s, parabolic within 2 m (no overshoot).
//! let gains = Tuning { max_accel: 0.5, coast_speed: 0.5, smoothing_length: 2.0, ..Tuning::default() }
//!     .gains_without_overshoot()?;
//! let goal = Goal::at(Vec3::new(10.0, 0.0, 0.0), Quat::from_rotation_z(1.0));
//! let start = BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY);
//! let mut body = FreeBody::new(start, 10.0, Vec3::new(0.1, 7.5, 7.5))?;
//!
//! for _ in 0..60 * 120 {
//!     let mass = body.mass_properties();
//!     let command = gains.command(&body.state, &mass, &goal, &ObstacleWrench::default());
//!     body.step(command.wrench(&body.state, &mass, true), 1.0 / 60.0);
//! }
//! assert!(body.state.position.distance(goal.position) < 1e-3);
//! # Ok::<(), hyperguide_field::ParameterError>(())
//! ```
//!
//! ## The equations
//!
//! With `e = r - r_G`, `ė = ṙ - ṙ_G`, `q_e = q ⊗ q_G⁻¹` (`q̄_e` its vector part, `q4` its
//! scalar part) and `λv = 1`, the units are:
//!
//! | quantity | formula | unit |
//! |---|---|---|
//! | hyperbolic well (Eq. 7) | `V = λp (√(ℓ² + \|e\|²) - ℓ)` | m²/s² |
//! | its gradient (erratum: a vector) | `∇V = λp e / √(ℓ² + \|e\|²)` | m/s² |
//! | attitude well (Eq. 10) | `V_rot = λq \|q̄_e\|² = λq sin²(θ/2)` | m²/s² |
//! | pair barrier (FIRAS) | `φ(d) = ½ k (1/d - 1/d0)²`, `d < d0` | m²/s² |
//! | obstacle force on `i` | `F_obs = -φ'(d) n` at the witness point `p_i` | m/s² |
//! | obstacle torque on `i` | `τ_obs = (p_i - c_i) × F_obs` | m²/s² |
//! | translation (Eq. 15-a) | `r̈ = r̈_G - ∇V/λv - λ ė + F_obs/λv` | m/s² |
//! | rotation (Eq. 15-b) | `Λ ω̇ = -λq q4 q̄_e + τ_obs - Λ K ω`, `Λ = I/m` | m²/s² |
//! | force | `F = m r̈` | N |
//! | torque | `τ = I ω̇ + ω × (I ω)` | N·m |
//! | Lyapunov function | `W = Σ (V + ½λv\|ė\|² + V_rot + ½ωᵀΛω) + Σ_pairs φ` | m²/s² |
//! | its rate (static goals) | `dW/dt = -Σ (λ λv \|ė\|² + ωᵀΛKω) ≤ 0` | m²/s³ |
//! | bounded control | `a_max = λp / λv` | m/s² |
//! | coast speed | `v_coast = λp / (λv λ)` | m/s |
//! | near-goal loop | `ωn = √(a_max/ℓ)`, `ζ = λ / (2ωn)`; no overshoot iff `ℓ ≥ 4 v_coast²/a_max` | 1/s |
//!
//! ## Errata to the paper, in short
//!
//! - **Eqs. 8, 9, 11, 14, 15-a.** The gradient of the hyperbolic well is printed as the
//!   scalar `λp / √(1 + |r - r_G|²)`. Differentiating Eq. 7 gives the *vector*
//!   `λp (r - r_G) / √(1 + |r - r_G|²)`: without the factor `r - r_G` the "force" has no
//!   direction. [`AttractiveShape::gradient`] is the vector form.
//! - **Eq. 15-b.** The damping term is printed `λω ω`, reusing the kinetic weight as a
//!   damping gain; nothing in Eq. 14 derives that. Any positive gain `κ` makes
//!   `dW_rot/dt = -κ λω |ω|²` non-positive, so the damping has its own gain,
//!   [`Gains::angular_damping`]. By default it is a damping ratio per principal axis
//!   ([`AngularDamping::Ratio`]), since one `κ` leaves a beam's roll nearly undamped.
//! - **`λω` as a tensor.** Any symmetric positive-definite weight keeps `W` non-increasing;
//!   the specific inertia `I/m` ([`AngularWeight::SpecificInertia`]) makes the obstacle
//!   torque act like the real torque of the obstacle force at the witness point.
//! - **Singular points.** The conic law's `∇V(0)` is defined as 0; the attitude law's
//!   restoring term `λq q4 q̄_e` is exactly 0 at `θ = π` and unchanged by `q → -q`; the
//!   FIRAS barrier is evaluated at `d0 · MIN_DISTANCE_FRACTION` when `d ≤ 0`.
//!
//! ## Modules
//!
//! One idea per file: [`attractive`] wells, [`attitude`], pair [`barrier`]s,
//! [`superquadric`] obstacles, the [`gains`] with the law and `W`, their friendly
//! [`tuning`], [`actuation`] (wrenches and actuator limits), the zero-work gyroscopic
//! [`deflection`], the braking-aware [`safety`] filter, the [`body`] state, a
//! reference [`free_body`] integrator, and (the `nalgebra` feature) `From` conversions
//! for nalgebra poses and vectors.

pub mod actuation;
pub mod attitude;
pub mod attractive;
pub mod barrier;
pub mod body;
pub mod deflection;
pub mod error;
pub mod free_body;
pub mod gains;
#[cfg(feature = "nalgebra")]
pub mod nalgebra;
pub mod safety;
#[cfg(feature = "serde")]
mod serde_compat;
pub mod superquadric;
pub mod tuning;

#[cfg(test)]
mod test_support;

pub use actuation::{AccelerationCommand, Actuation, ActuatorLimits, ObstacleWrench, Wrench};
pub use attitude::{
    attitude_gradient, attitude_potential, error_angle, error_quaternion, relative_angular_velocity,
};
pub use attractive::AttractiveShape;
pub use barrier::{Barrier, MIN_DISTANCE_FRACTION};
pub use body::{BodyState, Goal, MassProperties};
pub use deflection::Deflection;
pub use error::ParameterError;
pub use free_body::FreeBody;
pub use gains::{AngularDamping, AngularWeight, Gains, LyapunovBody, lyapunov};
pub use safety::Safety;
pub use superquadric::{RadialDistance, Superquadric};
pub use tuning::Tuning;
