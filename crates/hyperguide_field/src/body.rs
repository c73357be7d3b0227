//! A body's state, mass properties and goal, in the conventions of SPEC §1.

use glam::{Mat3, Quat, Vec3};

use crate::error::{ParameterError, finite, positive};

/// The kinematic state of a rigid body, world frame (rapier's conventions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// `r`, the centre of mass, m.
    pub position: Vec3,
    /// `ṙ`, m/s.
    pub velocity: Vec3,
    /// `q`, body to world.
    pub rotation: Quat,
    /// `ω`, in the world frame (rapier's `angvel()`), rad/s.
    pub angular_velocity: Vec3,
}

impl BodyState {
    /// A body at rest at the given pose.
    #[must_use]
    pub fn at_rest(position: Vec3, rotation: Quat) -> Self {
        Self {
            position,
            velocity: Vec3::ZERO,
            rotation,
            angular_velocity: Vec3::ZERO,
        }
    }
}

/// Mass and world-frame inertia of a rigid body.
///
/// `world_inverse_inertia` is given separately (rapier has it as
/// `effective_world_inv_inertia`) so that locked rotation axes, whose inverse inertia is
/// zero, need no matrix inversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// `m`, kg.
    pub mass: f32,
    /// `I = R I_body Rᵀ`, kg·m².
    pub world_inertia: Mat3,
    /// `I⁻¹` in the world frame (zero about locked axes), 1/(kg·m²).
    pub world_inverse_inertia: Mat3,
    /// The principal moments `I_k`, kg·m², along the axes of `principal_frame`.
    pub principal_inertia: Vec3,
    /// Maps the principal axes to the world: `I = R diag(I_k) Rᵀ` with `R` this rotation.
    pub principal_frame: Quat,
}

impl MassProperties {
    /// Mass properties from the principal inertia `I_body` (kg·m², along the axes of
    /// `principal_frame`, which maps those axes to the world).
    ///
    /// # Errors
    /// [`ParameterError`] naming `mass` or `principal_inertia.x|y|z` when one is not finite
    /// and positive.
    pub fn from_principal(
        mass: f32,
        principal_inertia: Vec3,
        principal_frame: Quat,
    ) -> Result<Self, ParameterError> {
        positive("mass", mass)?;
        positive("principal_inertia.x", principal_inertia.x)?;
        positive("principal_inertia.y", principal_inertia.y)?;
        positive("principal_inertia.z", principal_inertia.z)?;
        let r = Mat3::from_quat(principal_frame);
        Ok(Self {
            mass,
            world_inertia: r * Mat3::from_diagonal(principal_inertia) * r.transpose(),
            world_inverse_inertia: r
                * Mat3::from_diagonal(principal_inertia.recip())
                * r.transpose(),
            principal_inertia,
            principal_frame,
        })
    }

    /// The principal inertia of a uniform cuboid with the given half-extents, kg·m².
    #[must_use]
    pub fn cuboid_principal_inertia(mass: f32, half_extents: Vec3) -> Vec3 {
        let s = (2.0 * half_extents) * (2.0 * half_extents);
        mass / 12.0 * Vec3::new(s.y + s.z, s.x + s.z, s.x + s.y)
    }
}

/// A goal pose with optional feed-forward motion (moving goals, SPEC §1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    /// `r_G`, m.
    pub position: Vec3,
    /// `ṙ_G`, m/s (zero for a static goal).
    pub velocity: Vec3,
    /// `r̈_G`, m/s² (zero for a static goal).
    pub acceleration: Vec3,
    /// `q_G`, body to world. Expected to be normalised; see [`Goal::validate`].
    pub rotation: Quat,
}

impl Goal {
    /// A static goal pose.
    #[must_use]
    pub fn at(position: Vec3, rotation: Quat) -> Self {
        Self {
            position,
            velocity: Vec3::ZERO,
            acceleration: Vec3::ZERO,
            rotation,
        }
    }

    /// Checks that every component is finite and `rotation` is a unit quaternion
    /// (within 1e-3), and returns the goal with its rotation renormalised.
    ///
    /// # Errors
    /// [`ParameterError`] naming `position.x` … `rotation.w`, or `rotation` when its norm
    /// is off by more than 1e-3.
    pub fn validate(&self) -> Result<Self, ParameterError> {
        let fields = [
            ("position.x", self.position.x),
            ("position.y", self.position.y),
            ("position.z", self.position.z),
            ("velocity.x", self.velocity.x),
            ("velocity.y", self.velocity.y),
            ("velocity.z", self.velocity.z),
            ("acceleration.x", self.acceleration.x),
            ("acceleration.y", self.acceleration.y),
            ("acceleration.z", self.acceleration.z),
            ("rotation.x", self.rotation.x),
            ("rotation.y", self.rotation.y),
            ("rotation.z", self.rotation.z),
            ("rotation.w", self.rotation.w),
        ];
        for (field, value) in fields {
            finite(field, value)?;
        }
        let norm = self.rotation.length();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(ParameterError::OutOfRange {
                field: "rotation",
                value: norm,
                range: "unit norm (1 ± 1e-3)",
            });
        }
        Ok(Self {
            rotation: self.rotation / norm,
            ..*self
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_validation_names_the_field() {
        let goal = Goal::at(Vec3::new(0.0, f32::NAN, 0.0), Quat::IDENTITY);
        assert!(matches!(
            goal.validate(),
            Err(ParameterError::NotFinite {
                field: "position.y",
                ..
            })
        ));
        let skewed = Goal::at(Vec3::ZERO, Quat::from_xyzw(0.0, 0.0, 0.0, 2.0));
        assert!(matches!(
            skewed.validate(),
            Err(ParameterError::OutOfRange {
                field: "rotation",
                value: 2.0,
                ..
            })
        ));
        let nearly = Goal::at(Vec3::ZERO, Quat::from_xyzw(0.0, 0.0, 0.0, 1.0005));
        assert_eq!(nearly.validate().unwrap().rotation, Quat::IDENTITY);
    }

    #[test]
    fn mass_properties_are_checked_and_consistent() {
        assert!(matches!(
            MassProperties::from_principal(0.0, Vec3::ONE, Quat::IDENTITY),
            Err(ParameterError::NotPositive { field: "mass", .. })
        ));
        let frame = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.3);
        let inertia = MassProperties::cuboid_principal_inertia(10.0, Vec3::new(1.5, 0.1, 0.1));
        let mp = MassProperties::from_principal(10.0, inertia, frame).unwrap();
        let product = mp.world_inertia * mp.world_inverse_inertia;
        assert!(product.abs_diff_eq(Mat3::IDENTITY, 1e-4), "{product}");
    }
}
