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

/// A goal pose with optional feed-forward motion (moving and turning goals, SPEC §12).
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
    /// `ω_G`, the goal frame's angular velocity in the world frame, rad/s (zero for a goal
    /// that does not turn).
    pub angular_velocity: Vec3,
    /// `ω̇_G`, world frame, rad/s² (zero for a goal that turns steadily or not at all).
    pub angular_acceleration: Vec3,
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
            angular_velocity: Vec3::ZERO,
            angular_acceleration: Vec3::ZERO,
        }
    }

    /// Whether the goal turns: only then does the attitude law carry the feed-forward
    /// terms of SPEC §12.
    #[must_use]
    pub fn is_turning(&self) -> bool {
        self.angular_velocity != Vec3::ZERO || self.angular_acceleration != Vec3::ZERO
    }

    /// The pose of a point fixed in the goal frame at `offset` (goal-frame coordinates),
    /// with its velocity and acceleration: `r_G + R_G o`, `ṙ_G + ω_G × ρ` and
    /// `r̈_G + ω̇_G × ρ + ω_G × (ω_G × ρ)` with `ρ = R_G o`. The rotation and its rates
    /// are the goal's own.
    #[must_use]
    pub fn offset_by(&self, offset: Vec3) -> Self {
        // Most bodies have their centre of mass at their origin; a game gives goals every
        // frame. (The sums below would only turn a -0.0 into 0.0.)
        if offset == Vec3::ZERO {
            return *self;
        }
        let rho = self.rotation * offset;
        let w = self.angular_velocity;
        Self {
            position: self.position + rho,
            velocity: self.velocity + w.cross(rho),
            acceleration: self.acceleration
                + self.angular_acceleration.cross(rho)
                + w.cross(w.cross(rho)),
            ..*self
        }
    }

    /// Checks that every component is finite and `rotation` is a unit quaternion
    /// (within 1e-3), and returns the goal with its rotation renormalised.
    ///
    /// # Errors
    /// [`ParameterError`] naming `position.x` … `angular_acceleration.z`, or `rotation`
    /// when its norm is off by more than 1e-3.
    pub fn validate(&self) -> Result<Self, ParameterError> {
        // Games give goals every frame: test the numbers at once, and name the field only
        // for a goal that fails. A NaN or an infinity in any term makes the sum one; a sum
        // of finite numbers that overflows only sends the test the slow way.
        let vectors = self.position
            + self.velocity
            + self.acceleration
            + self.angular_velocity
            + self.angular_acceleration;
        if !(vectors.element_sum() + self.rotation.to_array().iter().sum::<f32>()).is_finite() {
            self.first_not_finite()?;
        }
        let norm = self.rotation.length();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(ParameterError::OutOfRange {
                field: "rotation",
                value: norm,
                range: "unit norm (1 ± 1e-3)",
            });
        }
        Ok(self.with_unit_rotation())
    }

    /// The goal with its rotation divided by its norm, as [`Goal::validate`] returns a
    /// valid one: a goal given again can be compared with the one kept, to the bit.
    #[must_use]
    pub fn with_unit_rotation(&self) -> Self {
        Self {
            rotation: self.rotation / self.rotation.length(),
            ..*self
        }
    }

    /// The first field that is not finite, as an error.
    fn first_not_finite(&self) -> Result<(), ParameterError> {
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
            ("angular_velocity.x", self.angular_velocity.x),
            ("angular_velocity.y", self.angular_velocity.y),
            ("angular_velocity.z", self.angular_velocity.z),
            ("angular_acceleration.x", self.angular_acceleration.x),
            ("angular_acceleration.y", self.angular_acceleration.y),
            ("angular_acceleration.z", self.angular_acceleration.z),
        ];
        for (field, value) in fields {
            finite(field, value)?;
        }
        Ok(())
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
        let spinning = Goal {
            angular_velocity: Vec3::new(0.0, 0.0, f32::INFINITY),
            ..Goal::at(Vec3::ZERO, Quat::IDENTITY)
        };
        assert!(matches!(
            spinning.validate(),
            Err(ParameterError::NotFinite {
                field: "angular_velocity.z",
                ..
            })
        ));
        let nearly = Goal::at(Vec3::ZERO, Quat::from_xyzw(0.0, 0.0, 0.0, 1.0005));
        assert_eq!(nearly.validate().unwrap().rotation, Quat::IDENTITY);
    }

    /// Each of the 19 numbers, made NaN or infinite alone, is refused by its own name: the
    /// quick test of all of them at once lets none through. Finite numbers whose sum
    /// overflows are accepted.
    #[test]
    fn every_goal_field_is_checked() {
        let huge = Goal {
            velocity: Vec3::splat(f32::MAX),
            ..Goal::at(Vec3::splat(f32::MAX), Quat::IDENTITY)
        };
        assert_eq!(huge.validate().unwrap(), huge);
        let names = [
            "position",
            "velocity",
            "acceleration",
            "rotation",
            "angular_velocity",
            "angular_acceleration",
        ];
        let axes = ["x", "y", "z", "w"];
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            for (n, name) in names.iter().enumerate() {
                let count = if *name == "rotation" { 4 } else { 3 };
                for (a, axis) in axes.iter().enumerate().take(count) {
                    let mut goal = Goal::at(Vec3::ONE, Quat::IDENTITY);
                    match n {
                        0 => goal.position[a] = bad,
                        1 => goal.velocity[a] = bad,
                        2 => goal.acceleration[a] = bad,
                        3 => {
                            let mut q = goal.rotation.to_array();
                            q[a] = bad;
                            goal.rotation = Quat::from_array(q);
                        }
                        4 => goal.angular_velocity[a] = bad,
                        _ => goal.angular_acceleration[a] = bad,
                    }
                    let expected = format!("{name}.{axis}");
                    match goal.validate() {
                        Err(ParameterError::NotFinite { field, .. }) => {
                            assert_eq!(field, expected);
                        }
                        other => panic!("{expected} = {bad}: {other:?}"),
                    }
                }
            }
        }
    }

    /// A goal given again is compared with the one kept as `with_unit_rotation` makes it
    /// (the plugin's registration does): `validate` must return those bits exactly.
    #[test]
    fn a_valid_goal_is_its_unit_rotation_to_the_bit() {
        use crate::test_support::{random_rotation, random_vec};
        use rand::{Rng, SeedableRng, rngs::StdRng};
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..10_000 {
            // Off the unit norm by up to 1e-4, as a game's own arithmetic leaves it.
            let skew = 1.0 + rng.random_range(-1e-4..=1e-4);
            let goal = Goal::at(random_vec(&mut rng, 0.5), random_rotation(&mut rng) * skew);
            let valid = goal.validate().unwrap();
            let expected = goal.with_unit_rotation();
            assert_eq!(
                valid.rotation.to_array().map(f32::to_bits),
                expected.rotation.to_array().map(f32::to_bits),
                "{goal:?}"
            );
            assert_eq!(valid, expected);
        }
    }

    /// A point offset in a turning, accelerating goal frame moves as a point of a rigid
    /// body: its velocity and acceleration match central differences of its path.
    #[test]
    fn an_offset_point_moves_with_the_goal_frame() {
        let w0 = Vec3::new(0.1, 0.3, -0.2);
        let alpha = Vec3::new(-0.05, 0.02, 0.04);
        let a0 = Vec3::new(0.2, -0.1, 0.3);
        let offset = Vec3::new(1.0, -2.0, 0.5);
        // The frame at time t: constant α, so ω(t) = w0 + α t; the attitude is integrated
        // finely in f64, so that the differences below see the motion, not rounding.
        let frame = |t: f32| {
            let (w0, alpha) = (w0.as_dvec3(), alpha.as_dvec3());
            let (n, t) = (4000, f64::from(t));
            let h = t / f64::from(n);
            let mut q = glam::DQuat::IDENTITY;
            for k in 0..n {
                let w = w0 + alpha * ((f64::from(k) + 0.5) * h);
                q = (glam::DQuat::from_scaled_axis(w * h) * q).normalize();
            }
            Goal {
                position: (0.5 * a0.as_dvec3() * t * t).as_vec3(),
                velocity: (a0.as_dvec3() * t).as_vec3(),
                acceleration: a0,
                rotation: q.as_quat(),
                angular_velocity: (w0 + alpha * t).as_vec3(),
                angular_acceleration: alpha.as_vec3(),
            }
        };
        let (t, h) = (1.0, 2e-2);
        let at = frame(t).offset_by(offset);
        let p = |t| frame(t).offset_by(offset).position;
        let velocity = (p(t + h) - p(t - h)) / (2.0 * h);
        let acceleration = (p(t + h) - 2.0 * p(t) + p(t - h)) / (h * h);
        assert!(
            at.velocity.abs_diff_eq(velocity, 1e-3),
            "{} vs {velocity}",
            at.velocity
        );
        assert!(
            at.acceleration.abs_diff_eq(acceleration, 2e-2),
            "{} vs {acceleration}",
            at.acceleration
        );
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
