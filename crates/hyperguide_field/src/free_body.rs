//! A free rigid body with a semi-implicit Euler step: the closed-loop reference for tuning
//! gains offline and for checking the law against closed forms, without a physics engine.
//!
//! It integrates the full Euler equations, `I ω̇ = τ - ω × (I ω)`, so a torque from
//! [`AccelerationCommand::wrench`](crate::AccelerationCommand::wrench) with
//! `gyroscopic = true` reproduces the commanded `ω̇` exactly, as it does in rapier.

use glam::{Quat, Vec3};

use crate::actuation::Wrench;
use crate::body::{BodyState, MassProperties};
use crate::error::ParameterError;

/// A rigid body in free space (no gravity, no contacts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeBody {
    /// The current state.
    pub state: BodyState,
    /// `m`, kg.
    pub mass: f32,
    /// The principal inertia along the body axes, kg·m².
    pub principal_inertia: Vec3,
}

impl FreeBody {
    /// A body with the given mass and principal inertia.
    ///
    /// # Errors
    /// [`ParameterError`] naming `mass` or `principal_inertia.x|y|z` when not finite and
    /// positive.
    pub fn new(
        state: BodyState,
        mass: f32,
        principal_inertia: Vec3,
    ) -> Result<Self, ParameterError> {
        MassProperties::from_principal(mass, principal_inertia, Quat::IDENTITY)?;
        Ok(Self {
            state,
            mass,
            principal_inertia,
        })
    }

    /// The mass properties at the current attitude.
    #[must_use]
    pub fn mass_properties(&self) -> MassProperties {
        MassProperties::from_principal(self.mass, self.principal_inertia, self.state.rotation)
            .expect("validated in FreeBody::new")
    }

    /// Advances by `dt` seconds under `wrench`: velocities first, then poses from the new
    /// velocities (semi-implicit, as rapier integrates).
    pub fn step(&mut self, wrench: Wrench, dt: f32) {
        let mp = self.mass_properties();
        let s = &mut self.state;
        s.velocity += wrench.force / self.mass * dt;
        let w = s.angular_velocity;
        let angular_accel =
            mp.world_inverse_inertia * (wrench.torque - w.cross(mp.world_inertia * w));
        s.angular_velocity += angular_accel * dt;
        s.position += s.velocity * dt;
        s.rotation = (Quat::from_scaled_axis(s.angular_velocity * dt) * s.rotation).normalize();
    }
}
