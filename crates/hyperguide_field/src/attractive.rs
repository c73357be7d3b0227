//! Translational attractive potentials (SPEC §2; the paper's Eqs. 1, 4 and 7).

use glam::Vec3;

use crate::error::{ParameterError, positive};

/// The shape of the translational well `V(e)`, with `e = r - r_G`.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AttractiveShape {
    /// `V = ½ λp |e|²` (Eq. 1). The force grows without bound with distance.
    Parabolic,
    /// `V = λp |e|` (Eq. 4). Bounded, but the direction is singular at the goal;
    /// this crate defines `∇V(0) = 0`.
    Conic,
    /// `V = λp (√(ℓ² + |e|²) - ℓ)` (Eq. 7 with `ℓ = 1 m`): parabolic inside the smoothing
    /// length `ℓ`, conic outside, smooth everywhere and `|∇V| < λp`.
    Hyperbolic {
        /// `ℓ`, in metres.
        smoothing_length: f32,
    },
}

impl Default for AttractiveShape {
    /// The paper's Eq. 7: hyperbolic with `ℓ = 1 m`.
    fn default() -> Self {
        Self::Hyperbolic {
            smoothing_length: 1.0,
        }
    }
}

impl AttractiveShape {
    /// Checks the smoothing length of the hyperbolic shape.
    ///
    /// # Errors
    /// [`ParameterError`] naming `smoothing_length` when it is not finite and positive.
    pub fn validate(&self) -> Result<(), ParameterError> {
        if let Self::Hyperbolic { smoothing_length } = *self {
            positive("smoothing_length", smoothing_length)?;
        }
        Ok(())
    }

    /// `V(e)` for the gain `λp`.
    #[must_use]
    pub fn value(&self, gain: f32, e: Vec3) -> f32 {
        let r = robust_length(e);
        match *self {
            Self::Parabolic => 0.5 * gain * r * r,
            Self::Conic => gain * r,
            // √(ℓ² + r²) - ℓ, written so that it does not cancel near the goal.
            Self::Hyperbolic { smoothing_length } => {
                let l = smoothing_length;
                let hyp = l.hypot(r);
                gain * r * (r / (hyp + l))
            }
        }
    }

    /// The vector gradient `∇V(e)` for the gain `λp` (erratum to Eqs. 8–15-a: it is a vector).
    ///
    /// Finite everywhere; `∇V(0) = 0` for every shape.
    #[must_use]
    pub fn gradient(&self, gain: f32, e: Vec3) -> Vec3 {
        match *self {
            Self::Parabolic => gain * e,
            Self::Conic => {
                let r = robust_length(e);
                if r > 0.0 { e * (gain / r) } else { Vec3::ZERO }
            }
            Self::Hyperbolic { smoothing_length } => {
                e * (gain / smoothing_length.hypot(robust_length(e)))
            }
        }
    }
}

/// `|e|` without overflow of the squares, so that distances up to `f32::MAX` stay finite.
fn robust_length(e: Vec3) -> f32 {
    let scale = e.abs().max_element();
    if scale > 0.0 && scale.is_finite() {
        scale * (e / scale).length()
    } else {
        scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{central_difference_gradient, random_vec, rounding_tolerance};
    use rand::{Rng, SeedableRng, rngs::StdRng};

    const SHAPES: [AttractiveShape; 3] = [
        AttractiveShape::Parabolic,
        AttractiveShape::Conic,
        AttractiveShape::Hyperbolic {
            smoothing_length: 2.5,
        },
    ];

    /// Analytic gradients against central differences at 1,000 random points per shape,
    /// at least 0.5 m from the goal (the conic singularity). Step 1e-2 m; tolerance 1e-3
    /// relative to `max(|∇V|, λp)`, plus the f32 rounding of the difference quotient.
    #[test]
    fn gradients_match_central_differences() {
        let mut rng = StdRng::seed_from_u64(7);
        for shape in SHAPES {
            for _ in 0..1000 {
                let gain = rng.random_range(0.1..3.0);
                let e = random_vec(&mut rng, 20.0);
                if e.length() < 0.5 {
                    continue;
                }
                let analytic = shape.gradient(gain, e);
                let h = 1e-2;
                let numeric = central_difference_gradient(|p| shape.value(gain, p), e, h);
                let tolerance = 1e-3 * analytic.length().max(gain)
                    + rounding_tolerance(shape.value(gain, e), h);
                assert!(
                    (analytic - numeric).length() <= tolerance,
                    "{shape:?} at {e}: analytic {analytic}, numeric {numeric}"
                );
            }
        }
    }

    #[test]
    fn every_shape_is_finite_and_zero_at_the_goal() {
        for shape in SHAPES {
            assert_eq!(shape.value(1.0, Vec3::ZERO), 0.0);
            assert_eq!(shape.gradient(1.0, Vec3::ZERO), Vec3::ZERO);
        }
    }

    /// Bounded control: `|∇V| < λp` for the hyperbolic well out to 1e6 m and beyond.
    #[test]
    fn hyperbolic_gradient_is_bounded_by_the_gain_at_any_distance() {
        let shape = AttractiveShape::Hyperbolic {
            smoothing_length: 1.0,
        };
        let mut rng = StdRng::seed_from_u64(11);
        for exponent in -3..=30 {
            let dir = random_vec(&mut rng, 1.0).normalize();
            let e = dir * 10f32.powi(exponent);
            let g = shape.gradient(0.5, e);
            assert!(g.is_finite(), "non-finite at 1e{exponent} m");
            assert!(
                g.length() <= 0.5 * (1.0 + 1e-6),
                "|∇V| = {} at 1e{exponent} m",
                g.length()
            );
            assert!(
                shape.value(0.5, e).is_finite(),
                "V not finite at 1e{exponent} m"
            );
        }
    }

    /// The hyperbolic well is parabolic (stiffness λp/ℓ) inside ℓ and conic (slope λp) far out.
    #[test]
    fn hyperbolic_blends_parabolic_and_conic() {
        let l = 3.0;
        let hyperbolic = AttractiveShape::Hyperbolic {
            smoothing_length: l,
        };
        let near = Vec3::new(1e-3, 0.0, 0.0);
        let stiffness = hyperbolic.gradient(2.0, near).x / near.x;
        assert!((stiffness - 2.0 / l).abs() < 1e-5 * stiffness);
        let far = Vec3::new(0.0, 3e4, 0.0);
        assert!((hyperbolic.gradient(2.0, far).length() - 2.0).abs() < 1e-4);
    }
}
