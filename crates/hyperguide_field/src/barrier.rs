//! Pair barrier functions `φ(d)` of the separation distance (SPEC §5).

use glam::Vec3;

use crate::error::{ParameterError, positive};

/// The smallest distance, as a fraction of `d0`, at which the FIRAS barrier is evaluated.
///
/// At `d ≤ 0` (touching or overlapping bodies) `1/d` has no meaning; the barrier is then
/// evaluated at `d0 · MIN_DISTANCE_FRACTION`, so its push is finite, as large as it ever
/// gets, and along the contact normal.
pub const MIN_DISTANCE_FRACTION: f32 = 1e-3;

/// A repulsive pair potential `φ(d)` with influence distance `d0`.
///
/// Every variant is decreasing on `[0, d0)`, zero beyond `d0`, and C¹ at `d0`
/// (`φ(d0) = φ'(d0) = 0`), so the field switches on without a jolt.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Barrier {
    /// `φ(d) = ½ k (1/d - 1/d0)²`, the FIRAS barrier of Khatib. The default.
    ///
    /// Unbounded as `d → 0⁺`, so a finite Lyapunov function `W` can never reach contact:
    /// this is what makes the contact-safety guarantee unconditional.
    Firas {
        /// `k`, in m⁴/s² when `λv = 1` (φ is an energy per unit `λv`).
        strength: f32,
        /// `d0`, in metres.
        influence: f32,
    },
    /// `φ(d) = k (e^(-d/σ) - e^(-d0/σ) (1 + (d0 - d)/σ))`: an exponential barrier, shifted
    /// and tilted so that it is C¹ at `d0`.
    ///
    /// Bounded: `φ(0) = k (1 - e^(-d0/σ) (1 + d0/σ))`, and the push `|φ'|` never exceeds
    /// `k/σ`. That is its appeal (no huge forces in close passes) and its cost: **contact
    /// is only excluded while the total `W` stays below `φ(0)`**. A body that arrives with
    /// more energy than the barrier height can touch. Prefer [`Barrier::Firas`] when
    /// contact must never happen.
    Exponential {
        /// `k`, the barrier's energy scale, in m²/s² when `λv = 1`.
        strength: f32,
        /// `d0`, in metres.
        influence: f32,
        /// `σ`, the decay length, in metres.
        decay_length: f32,
    },
}

impl Default for Barrier {
    /// FIRAS with `k = 0.002 m⁴/s²` and `d0 = 0.3 m` (the truss tuning of SPEC §7).
    fn default() -> Self {
        Self::Firas {
            strength: 0.002,
            influence: 0.3,
        }
    }
}

impl Barrier {
    /// Checks that every parameter is finite and positive.
    ///
    /// # Errors
    /// [`ParameterError`] naming the first bad field (`strength`, `influence`, `decay_length`).
    pub fn validate(&self) -> Result<(), ParameterError> {
        match *self {
            Self::Firas {
                strength,
                influence,
            } => {
                positive("strength", strength)?;
                positive("influence", influence)?;
            }
            Self::Exponential {
                strength,
                influence,
                decay_length,
            } => {
                positive("strength", strength)?;
                positive("influence", influence)?;
                positive("decay_length", decay_length)?;
            }
        }
        Ok(())
    }

    /// `d0`: pairs farther apart than this do not interact.
    #[must_use]
    pub fn influence(&self) -> f32 {
        match *self {
            Self::Firas { influence, .. } | Self::Exponential { influence, .. } => influence,
        }
    }

    /// The same barrier with influence distance `d0` (a body's own, SPEC §5). Check it with
    /// [`Barrier::validate`].
    #[must_use]
    pub fn with_influence(self, d0: f32) -> Self {
        match self {
            Self::Firas { strength, .. } => Self::Firas {
                strength,
                influence: d0,
            },
            Self::Exponential {
                strength,
                decay_length,
                ..
            } => Self::Exponential {
                strength,
                influence: d0,
                decay_length,
            },
        }
    }

    /// `φ(d)`. Zero for `d ≥ d0`; finite for every `d`, including `d ≤ 0`.
    #[must_use]
    pub fn value(&self, distance: f32) -> f32 {
        let d0 = self.influence();
        if distance >= d0 {
            return 0.0;
        }
        match *self {
            Self::Firas { strength, .. } => {
                let d = distance.max(d0 * MIN_DISTANCE_FRACTION);
                let u = 1.0 / d - 1.0 / d0;
                0.5 * strength * u * u
            }
            Self::Exponential {
                strength,
                decay_length: s,
                ..
            } => {
                // k e^(-d0/σ) (e^u - 1 - u) with u = (d0 - d)/σ: no cancellation near d0.
                let u = (d0 - distance.max(0.0)) / s;
                strength * (-d0 / s).exp() * (u.exp_m1() - u)
            }
        }
    }

    /// `φ'(d) ≤ 0`. Zero for `d ≥ d0`; finite for every `d`.
    #[must_use]
    pub fn derivative(&self, distance: f32) -> f32 {
        let d0 = self.influence();
        if distance >= d0 {
            return 0.0;
        }
        match *self {
            Self::Firas { strength, .. } => {
                let d = distance.max(d0 * MIN_DISTANCE_FRACTION);
                -strength * (1.0 / d - 1.0 / d0) / (d * d)
            }
            Self::Exponential {
                strength,
                decay_length: s,
                ..
            } => {
                let u = (d0 - distance.max(0.0)) / s;
                -strength * (-d0 / s).exp() * u.exp_m1() / s
            }
        }
    }

    /// The force on body `i` of a pair at distance `d` with unit normal `n` from `j` toward
    /// `i`: `-φ'(d) n`, which pushes `i` away from `j`. Body `j` gets the opposite.
    ///
    /// This is a generalised force of the potential (divide by `λv` for an acceleration).
    #[must_use]
    pub fn pair_force(&self, distance: f32, normal: Vec3) -> Vec3 {
        -self.derivative(distance) * normal
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    fn barriers() -> [Barrier; 2] {
        [
            Barrier::Firas {
                strength: 0.002,
                influence: 0.3,
            },
            Barrier::Exponential {
                strength: 0.05,
                influence: 0.3,
                decay_length: 0.08,
            },
        ]
    }

    /// `φ'` against central differences of `φ` on 1,000 random distances in
    /// `[0.05 d0, 0.98 d0]` (in f64 arithmetic of the f32 values, step 1e-4 d0).
    /// Tolerance: 1e-3 relative to `|φ'|`, plus 1e-6 absolute.
    #[test]
    fn derivative_matches_central_differences() {
        let mut rng = StdRng::seed_from_u64(13);
        for barrier in barriers() {
            let d0 = barrier.influence();
            for _ in 0..1000 {
                let d = rng.random_range(0.05 * d0..0.98 * d0);
                let h = 1e-4 * d0;
                let numeric = (f64::from(barrier.value(d + h)) - f64::from(barrier.value(d - h)))
                    / (2.0 * f64::from(h));
                let analytic = f64::from(barrier.derivative(d));
                assert!(
                    (analytic - numeric).abs() <= 1e-3 * analytic.abs() + 1e-6,
                    "{barrier:?} at d = {d}: analytic {analytic}, numeric {numeric}"
                );
            }
        }
    }

    #[test]
    fn c1_at_the_influence_distance_and_decreasing_inside() {
        for barrier in barriers() {
            let d0 = barrier.influence();
            assert_eq!(barrier.value(d0), 0.0);
            assert_eq!(barrier.derivative(d0), 0.0);
            // Just inside, both are tiny: the switch-on is continuous in value and slope.
            let inside = d0 * (1.0 - 1e-4);
            assert!(barrier.value(inside) < 1e-6 * barrier.value(0.5 * d0));
            assert!(barrier.derivative(inside).abs() < 1e-3 * barrier.derivative(0.5 * d0).abs());
            let mut previous = f32::INFINITY;
            for i in 1..100 {
                let d = d0 * i as f32 / 100.0;
                let v = barrier.value(d);
                assert!(v < previous, "{barrier:?} not decreasing at {d}");
                assert!(barrier.derivative(d) < 0.0);
                previous = v;
            }
        }
    }

    #[test]
    fn firas_grows_without_bound_and_exponential_stays_bounded() {
        let [firas, exponential] = barriers();
        assert!(firas.value(1e-3) > 1e3 * firas.value(0.1));
        let Barrier::Exponential {
            strength,
            influence,
            decay_length,
        } = exponential
        else {
            unreachable!()
        };
        let height =
            strength * (1.0 - (-influence / decay_length).exp() * (1.0 + influence / decay_length));
        assert!((exponential.value(0.0) - height).abs() < 1e-7);
        assert!(exponential.derivative(0.0).abs() <= strength / decay_length);
    }

    #[test]
    fn contact_and_overlap_give_a_finite_push_along_the_normal() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        for barrier in barriers() {
            for d in [0.0, -0.1, -10.0, f32::MIN_POSITIVE] {
                let f = barrier.pair_force(d, n);
                assert!(f.is_finite(), "{barrier:?} at d = {d}");
                assert!(f.dot(n) > 0.0 && f.cross(n).length() <= 1e-6 * f.length());
                assert!(barrier.value(d).is_finite());
            }
        }
    }

    #[test]
    fn invalid_parameters_are_named() {
        let bad = Barrier::Firas {
            strength: 1.0,
            influence: -0.2,
        };
        assert_eq!(
            bad.validate(),
            Err(ParameterError::NotPositive {
                field: "influence",
                value: -0.2
            })
        );
        let nan = Barrier::Exponential {
            strength: 1.0,
            influence: 0.2,
            decay_length: f32::NAN,
        };
        assert!(matches!(
            nan.validate(),
            Err(ParameterError::NotFinite {
                field: "decay_length",
                ..
            })
        ));
    }
}
