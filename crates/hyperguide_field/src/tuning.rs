//! Gains from physical targets: the friendly way to set the law (SPEC §2, §3).

use crate::attractive::AttractiveShape;
use crate::error::{ParameterError, positive};
use crate::gains::{AngularDamping, AngularWeight, Gains};

/// Gains from physical targets, the friendly form (SPEC §2 mapping, with `λv = 1`).
///
/// | field | unit | maps to |
/// |---|---|---|
/// | `max_accel` | m/s² | `λp = a_max` |
/// | `coast_speed` | m/s | `λ = a_max / v_coast` |
/// | `smoothing_length` | m | `ℓ`; no overshoot when `ℓ ≥ 4 v_coast² / a_max` |
/// | `max_angular_accel` | rad/s² | `λq = 2 Λref α_max` (restoring peak at θ = 90°) |
/// | `coast_angular_speed` | rad/s | `ζ = (α_max / ω_coast) / (2 √α_max)` about every principal axis |
/// | `reference_specific_inertia` | m² | `None`: scalar `λω = 1`; `Some(Λref)`: `λω = I/m` |
///
/// With `λω = I/m`, `α_max` and `ω_coast` hold about an axis whose specific inertia is
/// `Λref`; axes with less specific inertia turn faster, with the same damping ratio
/// ([`AngularDamping::Ratio`]). Pass the body's largest principal `I/m`.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    /// `a_max`, m/s².
    pub max_accel: f32,
    /// `v_coast`, m/s.
    pub coast_speed: f32,
    /// `ℓ`, m.
    pub smoothing_length: f32,
    /// `α_max`, rad/s².
    pub max_angular_accel: f32,
    /// `ω_coast`, rad/s.
    pub coast_angular_speed: f32,
    /// `Λref`, m², or `None` for a scalar `λω = 1`.
    pub reference_specific_inertia: Option<f32>,
}

impl Default for Tuning {
    /// Critically damped in both motions: 1 m/s², 1 m/s, `ℓ = 4 m`; 1 rad/s², 0.5 rad/s.
    fn default() -> Self {
        Self {
            max_accel: 1.0,
            coast_speed: 1.0,
            smoothing_length: 4.0,
            max_angular_accel: 1.0,
            coast_angular_speed: 0.5,
            reference_specific_inertia: None,
        }
    }
}

impl Tuning {
    /// Game speed in one line: a body that cruises at `speed` m/s, pulls at up to four
    /// times that per second (it reaches 98 % of its cruise in one second), and turns at up
    /// to 4 rad/s² and 1 rad/s, both motions critically damped (`ℓ = speed`, in metres).
    ///
    /// What it gives a body alone, to a goal 10 m away (a test checks these against the
    /// closed loop): at `game(5.0)`, within 10 cm in 4.45 s and settled (1 cm, 1 cm/s) in
    /// 6.15 s; at `game(2.0)`, 7.0 s and 8.73 s. The default tuning (1 m/s²,
    /// 1 m/s) settles in 24.8 s. From its cruise, braking at `a_max` stops a body in `speed / 8`
    /// m (0.63 m at 5 m/s). The actuators must give `m · 4 · speed` newtons for it (the
    /// safety filter brakes with what they give).
    ///
    /// ```
    /// let gains = hyperguide_field::Tuning::game(5.0).gains_without_overshoot().unwrap();
    /// assert_eq!(gains.coast_speed(), 5.0);
    /// ```
    #[must_use]
    pub fn game(speed: f32) -> Self {
        let max_accel = 4.0 * speed;
        Self {
            max_accel,
            coast_speed: speed,
            smoothing_length: 4.0 * speed * speed / max_accel,
            max_angular_accel: 4.0,
            coast_angular_speed: 1.0,
            reference_specific_inertia: None,
        }
    }

    /// The raw gains for this tuning. Overshoot is allowed; see
    /// [`Tuning::gains_without_overshoot`] for the checked variant.
    ///
    /// # Errors
    /// [`ParameterError`] naming the first field that is not finite and positive.
    pub fn gains(&self) -> Result<Gains, ParameterError> {
        let a_max = positive("max_accel", self.max_accel)?;
        let v_coast = positive("coast_speed", self.coast_speed)?;
        let smoothing_length = positive("smoothing_length", self.smoothing_length)?;
        let alpha_max = positive("max_angular_accel", self.max_angular_accel)?;
        positive("coast_angular_speed", self.coast_angular_speed)?;
        let (reference, angular_weight) = match self.reference_specific_inertia {
            None => (1.0, AngularWeight::Scalar(1.0)),
            Some(value) => (
                positive("reference_specific_inertia", value)?,
                AngularWeight::SpecificInertia,
            ),
        };
        Ok(Gains {
            position_gain: a_max,
            velocity_weight: 1.0,
            damping: a_max / v_coast,
            shape: AttractiveShape::Hyperbolic { smoothing_length },
            attitude_gain: 2.0 * reference * alpha_max,
            angular_weight,
            angular_damping: AngularDamping::Ratio(self.rotational_damping_ratio()),
        })
    }

    /// As [`Tuning::gains`], but rejects a tuning whose approach would overshoot.
    ///
    /// # Errors
    /// As [`Tuning::gains`], and [`ParameterError::Overshoot`] when either damping ratio
    /// is below 1.
    pub fn gains_without_overshoot(&self) -> Result<Gains, ParameterError> {
        let gains = self.gains()?;
        let zeta = self.translational_damping_ratio();
        if zeta < 1.0 {
            return Err(ParameterError::Overshoot {
                motion: "translational",
                zeta,
                hint: "raise smoothing_length to at least 4 coast_speed² / max_accel",
            });
        }
        let zeta = self.rotational_damping_ratio();
        if zeta < 1.0 {
            return Err(ParameterError::Overshoot {
                motion: "rotational",
                zeta,
                hint: "lower coast_angular_speed to at most √max_angular_accel / 2",
            });
        }
        Ok(gains)
    }

    /// `ζ = λ / (2 ωn)` with `ωn = √(a_max / ℓ)`: the near-goal translational loop.
    #[must_use]
    pub fn translational_damping_ratio(&self) -> f32 {
        let natural = (self.max_accel / self.smoothing_length).sqrt();
        (self.max_accel / self.coast_speed) / (2.0 * natural)
    }

    /// `ζ = κ / (2 √α_max)`: the near-goal rotational loop, linearised
    /// (`λω ω̇ ≈ -½ λq θ`, so `ωn² = α_max`), about an axis of specific inertia `Λref`.
    #[must_use]
    pub fn rotational_damping_ratio(&self) -> f32 {
        (self.max_angular_accel / self.coast_angular_speed) / (2.0 * self.max_angular_accel.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_gains_are_the_default_tuning_and_critically_damped() {
        let tuning = Tuning::default();
        assert_eq!(tuning.gains(), Ok(Gains::default()));
        assert!((tuning.translational_damping_ratio() - 1.0).abs() < 1e-6);
        assert!((tuning.rotational_damping_ratio() - 1.0).abs() < 1e-6);
        assert_eq!(tuning.gains_without_overshoot(), Ok(Gains::default()));
    }

    /// The times a lone body with `tuning` takes to a goal 10 m away: within 10 cm, and
    /// settled (within 1 cm, under 1 cm/s), s.
    fn times_to_10_m(tuning: Tuning) -> (f32, f32) {
        use crate::{BodyState, FreeBody, Goal, ObstacleWrench};
        use glam::{Quat, Vec3};
        let gains = tuning.gains_without_overshoot().unwrap();
        let goal = Goal::at(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY);
        let start = BodyState::at_rest(Vec3::ZERO, Quat::IDENTITY);
        let mut body = FreeBody::new(start, 1.0, Vec3::splat(0.1)).unwrap();
        let dt = 1.0 / 120.0;
        let mut near = None;
        for k in 1..120 * 60 {
            let mass = body.mass_properties();
            let command = gains.command(&body.state, &mass, &goal, &ObstacleWrench::default());
            body.step(command.wrench(&body.state, &mass, true), dt);
            let t = k as f32 * dt;
            let error = body.state.position.distance(goal.position);
            if error < 0.1 {
                near.get_or_insert(t);
            }
            if error < 0.01 && body.state.velocity.length() < 0.01 {
                return (near.unwrap_or(t), t);
            }
        }
        panic!("{tuning:?} did not settle in 60 s");
    }

    /// `Tuning::game` is critically damped in both motions at every speed, and does in the
    /// closed loop what its docs say.
    #[test]
    fn game_speed_tuning_does_what_its_docs_say() {
        for (speed, documented) in [
            (5.0, (GAME_5_NEAR, GAME_5_SETTLED)),
            (2.0, (GAME_2_NEAR, GAME_2_SETTLED)),
        ] {
            let tuning = Tuning::game(speed);
            assert!((tuning.translational_damping_ratio() - 1.0).abs() < 1e-5);
            assert!((tuning.rotational_damping_ratio() - 1.0).abs() < 1e-5);
            let (near, settled) = times_to_10_m(tuning);
            eprintln!("game({speed}): within 10 cm at {near} s, settled at {settled} s");
            assert!(
                (near - documented.0).abs() <= 0.1 && (settled - documented.1).abs() <= 0.1,
                "game({speed}): {near} s and {settled} s, the docs say {documented:?}"
            );
        }
        let (_, settled) = times_to_10_m(Tuning::default());
        eprintln!("default: settled at {settled} s");
        assert!(
            (settled - DEFAULT_SETTLED).abs() <= 0.1,
            "default: {settled} s"
        );
    }

    const DEFAULT_SETTLED: f32 = 24.78;

    const GAME_5_NEAR: f32 = 4.45;
    const GAME_5_SETTLED: f32 = 6.15;
    const GAME_2_NEAR: f32 = 7.0;
    const GAME_2_SETTLED: f32 = 8.73;

    #[test]
    fn tuning_maps_to_max_accel_and_coast_speed() {
        let tuning = Tuning {
            max_accel: 0.02,
            coast_speed: 0.15,
            smoothing_length: 4.5,
            ..Tuning::default()
        };
        let gains = tuning.gains().unwrap();
        assert!((gains.max_accel() - 0.02).abs() < 1e-9);
        assert!((gains.coast_speed() - 0.15).abs() < 1e-7);
        // ℓ = 4 v² / a is the critical boundary.
        assert!((tuning.translational_damping_ratio() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn overshooting_tuning_is_rejected_by_the_checked_variant_only() {
        let tuning = Tuning {
            smoothing_length: 1.0,
            ..Tuning::default()
        };
        assert!(tuning.gains().is_ok());
        assert!(matches!(
            tuning.gains_without_overshoot(),
            Err(ParameterError::Overshoot {
                motion: "translational",
                zeta,
                ..
            }) if (zeta - 0.5).abs() < 1e-6
        ));
        let spinning = Tuning {
            coast_angular_speed: 2.0,
            ..Tuning::default()
        };
        assert!(matches!(
            spinning.gains_without_overshoot(),
            Err(ParameterError::Overshoot {
                motion: "rotational",
                ..
            })
        ));
    }

    #[test]
    fn invalid_gains_name_the_field_and_value() {
        let gains = Gains {
            damping: -1.0,
            ..Gains::default()
        };
        assert_eq!(
            gains.validate(),
            Err(ParameterError::NotPositive {
                field: "damping",
                value: -1.0
            })
        );
        let gains = Gains {
            angular_weight: AngularWeight::Scalar(f32::INFINITY),
            ..Gains::default()
        };
        assert!(matches!(
            gains.validate(),
            Err(ParameterError::NotFinite {
                field: "angular_weight",
                ..
            })
        ));
        let tuning = Tuning {
            coast_speed: 0.0,
            ..Tuning::default()
        };
        assert_eq!(
            tuning.gains(),
            Err(ParameterError::NotPositive {
                field: "coast_speed",
                value: 0.0
            })
        );
        assert_eq!(
            ParameterError::NotPositive {
                field: "coast_speed",
                value: 0.0
            }
            .to_string(),
            "`coast_speed` must be > 0, got 0"
        );
    }
}
