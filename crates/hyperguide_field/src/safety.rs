//! The braking-aware safety filter: a control barrier function per pair, so that every
//! pair can still stop before its separation falls below a margin, with the acceleration
//! the actuators can really give (SPEC §11).
//!
//! For a pair at separation `d`, closing at `v_c = -ḋ` (at the witness points, rotation
//! included), with braking `a_b` available to the pair and margin `d_s`,
//!
//! ```text
//! h = √(2 a_b (d - d_s - δ)) - v_c ≥ 0
//! ```
//!
//! says that braking at `a_b` from now stops the pair before `d_s`. The filter enforces
//! `ḣ ≥ -γ h`, which is linear in the pair's relative acceleration along the normal `n`:
//!
//! ```text
//! n · a_rel ≥ a_b v_c / √(2 a_b (d - d_s - δ)) - γ h
//! ```
//!
//! `δ = v_c dt + a_b dt²` is the discrete-time margin: the command is held for a step
//! `dt` that rapier integrates semi-implicitly. Each guided body of a pair takes a share
//! of the required acceleration in proportion to its braking; a static or unguided
//! obstacle takes none. A body's half-spaces and its actuator ball are met by alternating
//! projections; when they cannot all be met, the body brakes as hard as it can along the
//! normal of the worst one, and says so.

use glam::Vec3;

use crate::error::{ParameterError, positive};

/// The settings of the safety filter.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Safety {
    /// Turn the filter on.
    pub enabled: bool,
    /// The separation `d_s` every pair must keep, m.
    pub margin: f32,
    /// `γ`, 1/s: how fast `h` may fall toward 0.
    pub decay: f32,
    /// The fraction of each body's braking that `h` counts on, in `(0, 1]`. The rest is
    /// held back for the other pairs, turning and the goal, so that a body caught between
    /// several pairs can still meet them all.
    pub braking_share: f32,
}

impl Default for Safety {
    /// On, with a 5 cm margin, `γ = 2 /s`, and half of each body's braking counted on.
    fn default() -> Self {
        Self {
            enabled: true,
            margin: 0.05,
            decay: 2.0,
            braking_share: 0.5,
        }
    }
}

/// One pair's requirement on a body's linear acceleration: `normal · a ≥ bound` (m/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalfSpace {
    /// Unit normal, from the obstacle toward the body.
    pub normal: Vec3,
    /// The least acceleration along the normal, m/s².
    pub bound: f32,
    /// `h`, m/s: how far the pair is from its braking limit (negative: past it).
    pub slack: f32,
}

/// One pair as the filter sees it, from one of its bodies.
#[derive(Clone, Copy, Debug)]
pub struct PairState {
    /// The separation, m.
    pub distance: f32,
    /// Unit normal from the obstacle toward this body.
    pub normal: Vec3,
    /// `-ḋ` at the witness points, m/s (positive: closing).
    pub closing_speed: f32,
    /// The braking the pair has, m/s²: this body's, plus the other's if it is guided
    /// (before [`Safety::braking_share`]).
    pub braking: f32,
    /// This body's share of the required acceleration, in `[0, 1]`.
    pub share: f32,
    /// What this body's witness point accelerates by without any linear command
    /// (rotation, gravity), m/s².
    pub bias: Vec3,
}

impl Default for PairState {
    /// A pair at infinity: it asks nothing.
    fn default() -> Self {
        Self {
            distance: f32::INFINITY,
            normal: Vec3::ZERO,
            closing_speed: 0.0,
            braking: 0.0,
            share: 0.0,
            bias: Vec3::ZERO,
        }
    }
}

/// A body's linear command after the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Filtered {
    /// The linear acceleration to command, m/s² (within the actuator ball).
    pub accel: Vec3,
    /// Some constraint changed the command.
    pub active: bool,
    /// The constraints could not all be met: the body brakes along the worst normal.
    pub infeasible: bool,
}

impl Safety {
    /// No filter: the field alone.
    pub const OFF: Self = Self {
        enabled: false,
        margin: 0.05,
        decay: 2.0,
        braking_share: 0.5,
    };

    /// Checks that the margin and the decay are finite and positive.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("margin", self.margin)?;
        positive("decay", self.decay)?;
        let share = positive("braking_share", self.braking_share)?;
        if share > 1.0 {
            return Err(ParameterError::OutOfRange {
                field: "braking_share",
                value: share,
                range: "(0, 1]",
            });
        }
        Ok(())
    }

    /// How far apart a pair closing at `closing_speed` with `braking` (the bodies' whole
    /// braking, before the share) must be watched, m: the margin, the stopping distance
    /// and a step's travel, with room to spare.
    #[must_use]
    pub fn reach(&self, closing_speed: f32, braking: f32, dt: f32) -> f32 {
        let braking = self.braking_share * braking;
        if !(self.enabled && braking.is_finite() && braking > 0.0) {
            return 0.0;
        }
        let v = closing_speed.max(0.0);
        self.margin + 1.5 * (v * v / (2.0 * braking) + v * dt + braking * dt * dt)
    }

    /// The half-space one pair puts on this body's linear acceleration, or `None` when
    /// the pair needs nothing (the filter is off, or the pair has unlimited braking).
    #[must_use]
    pub fn constraint(&self, pair: &PairState, dt: f32) -> Option<HalfSpace> {
        let braking = self.braking_share * pair.braking;
        if !self.enabled || !braking.is_finite() || !pair.distance.is_finite() {
            return None;
        }
        // Finite here, so not NaN.
        if braking <= 0.0 {
            // Nothing to brake with: the pair can only be reported, by a bound no
            // command meets when it is closing.
            let bound = if pair.closing_speed > 0.0 {
                f32::INFINITY
            } else {
                0.0
            };
            return Some(HalfSpace {
                normal: pair.normal,
                bound,
                slack: -pair.closing_speed.max(0.0),
            });
        }
        let v_c = pair.closing_speed;
        let margin = v_c.max(0.0) * dt + braking * dt * dt;
        let room = pair.distance - self.margin - margin;
        let root = (2.0 * braking * room.max(0.0)).sqrt();
        let slack = root - v_c;
        let required = if root > 0.0 {
            braking * v_c / root - self.decay * slack
        } else {
            // At or inside the margin: push apart as hard as the pair can.
            braking
        };
        Some(HalfSpace {
            normal: pair.normal,
            bound: pair.share * required - pair.normal.dot(pair.bias),
            slack,
        })
    }

    /// The linear acceleration nearest `nominal` (in practice) that meets every
    /// half-space and stays within `cap` (m/s²), by alternating projections; or, when
    /// there is none, full braking along the normal of the most violated half-space.
    #[must_use]
    pub fn filter(nominal: Vec3, constraints: &[HalfSpace], cap: f32) -> Filtered {
        const SWEEPS: usize = 64;
        let tolerance = |c: &HalfSpace| 1e-5 * (1.0 + c.bound.abs());
        let violated = |a: Vec3, c: &HalfSpace| c.normal.dot(a) < c.bound - tolerance(c);
        let mut accel = nominal.clamp_length_max(cap);
        if !constraints.iter().any(|c| violated(accel, c)) {
            return Filtered {
                accel,
                active: false,
                infeasible: false,
            };
        }
        for _ in 0..SWEEPS {
            for c in constraints {
                let shortfall = c.bound - c.normal.dot(accel);
                if shortfall > 0.0 && shortfall.is_finite() {
                    accel += shortfall * c.normal;
                }
            }
            accel = accel.clamp_length_max(cap);
            if !constraints.iter().any(|c| violated(accel, c)) {
                return Filtered {
                    accel,
                    active: true,
                    infeasible: false,
                };
            }
        }
        let worst = constraints
            .iter()
            .max_by(|a, b| {
                let gap = |c: &HalfSpace| c.bound - c.normal.dot(accel);
                gap(a).total_cmp(&gap(b))
            })
            .map_or(Vec3::ZERO, |c| c.normal);
        let full = if cap.is_finite() { cap } else { 0.0 };
        Filtered {
            accel: if full > 0.0 { worst * full } else { accel },
            active: true,
            infeasible: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closing(distance: f32, speed: f32, braking: f32) -> PairState {
        PairState {
            distance,
            normal: Vec3::X,
            closing_speed: speed,
            braking,
            share: 1.0,
            bias: Vec3::ZERO,
        }
    }

    #[test]
    fn far_and_slow_pairs_leave_the_command_alone() {
        let safety = Safety::default();
        let c = safety
            .constraint(&closing(5.0, 0.1, 1.0), 1.0 / 60.0)
            .unwrap();
        assert!(c.slack > 0.0);
        let nominal = Vec3::new(-0.4, 0.1, 0.0);
        let out = Safety::filter(nominal, &[c], 0.5);
        assert!(!out.active);
        assert_eq!(out.accel, nominal);
    }

    #[test]
    fn a_pair_at_its_braking_limit_is_made_to_brake() {
        let safety = Safety::default();
        // Stopping from 1 m/s at half of 1 m/s² takes 1 m: at 1.05 m it must brake now.
        let c = safety
            .constraint(&closing(1.08, 1.0, 1.0), 1.0 / 60.0)
            .unwrap();
        let out = Safety::filter(-0.5 * Vec3::X, &[c], 0.5);
        assert!(out.active && !out.infeasible);
        assert!(out.accel.x > 0.4, "brakes: {}", out.accel);
    }

    #[test]
    fn unmeetable_constraints_brake_along_the_worst_normal() {
        let safety = Safety::default();
        let c = safety
            .constraint(&closing(0.2, 2.0, 1.0), 1.0 / 60.0)
            .unwrap();
        let out = Safety::filter(Vec3::ZERO, &[c], 0.5);
        assert!(out.infeasible);
        assert_eq!(out.accel, 0.5 * Vec3::X);
    }

    #[test]
    fn unlimited_braking_needs_no_filter() {
        let safety = Safety::default();
        assert!(
            safety
                .constraint(&closing(0.2, 2.0, f32::INFINITY), 0.01)
                .is_none()
        );
        assert!(
            Safety::OFF
                .constraint(&closing(0.2, 2.0, 0.5), 0.01)
                .is_none()
        );
    }
}
