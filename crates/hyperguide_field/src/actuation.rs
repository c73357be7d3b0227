//! What the law's accelerations become on a body: the obstacle wrench it reads, the
//! command it produces, the force and torque that realise it, and the actuator limits
//! (SPEC §4, §5).

use glam::Vec3;

use crate::body::{BodyState, MassProperties};
use crate::error::{ParameterError, non_negative_or_infinite};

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
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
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
    if length.is_infinite() && limit.is_finite() && !v.is_nan() {
        // `v · (limit / ∞)` would be `∞ · 0 = NaN`: an infinite request is one at the
        // limit along its infinite components.
        let direction = Vec3::select(v.abs().cmpeq(Vec3::INFINITY), v.signum(), Vec3::ZERO);
        (direction.normalize() * limit, true)
    } else if length > limit {
        (v * (limit / length), true)
    } else {
        (v, false)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// An infinite request is scaled to the limit along its infinite part; it used to
    /// become NaN (`∞ · 0`).
    #[test]
    fn an_infinite_request_is_one_at_the_limit() {
        let limits = ActuatorLimits {
            max_force: 2.0,
            max_torque: 1.0,
        };
        let out = limits.apply(Wrench {
            force: Vec3::new(f32::INFINITY, 3.0, 0.0),
            torque: Vec3::new(0.0, f32::NEG_INFINITY, f32::NEG_INFINITY),
        });
        assert_eq!(out.wrench.force, Vec3::new(2.0, 0.0, 0.0));
        let t = out.wrench.torque;
        assert!(
            (t - Vec3::new(0.0, -1.0, -1.0) / 2f32.sqrt()).length() < 1e-6,
            "{t}"
        );
        assert!(out.force_saturated && out.torque_saturated);
    }
}
