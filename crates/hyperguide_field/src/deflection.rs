//! The gyroscopic deflection: a force that turns a body's velocity around an obstacle it
//! is closing on, and does no work (SPEC §10).
//!
//! Each pair closing on the body fast enough to meet it within the deflection's time
//! horizon adds a turn rate `Ω_k` along a *handed* axis, and the body's command gains
//! `a_defl = Ω × ė` with `Ω = Σ Ω_k`: the skew-symmetric
//! `G v` of Chang & Marsden's gyroscopic avoidance. `a_defl · ė = 0` for every `Ω`, so `W`
//! keeps exactly the rate the paper's law gives it; and since scaling `a_defl` keeps it
//! normal to `ė`, it is saturated apart from the rest of the command without losing that.
//!
//! The axis is the `up` direction with its part along the pair's normal removed. Every
//! body turns the same way about it (counter-clockwise seen from `up`), whichever side it
//! is on: two bodies head-on pass each other, and a symmetric swap turns into a
//! roundabout, as ORCA's right-hand convention does it.

use glam::Vec3;

use crate::error::{ParameterError, positive};

/// The settings of the gyroscopic deflection.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deflection {
    /// Turn the deflection on.
    pub enabled: bool,
    /// The separation within which a closing pair can deflect, m. The guidance searches
    /// pairs out to the larger of this and the barrier's `d0`.
    pub range: f32,
    /// A pair deflects only if, at its closing speed, it would meet within this time, s:
    /// slow approaches (bodies settling side by side at their goals) are left to the
    /// paper's law, and the range that matters grows with the closing speed.
    pub horizon: f32,
    /// The largest turn rate one pair asks for, rad/s.
    pub max_turn_rate: f32,
    /// The direction bodies turn about (counter-clockwise seen from it); normalised.
    pub up: Vec3,
}

impl Default for Deflection {
    /// On, within 2 m and 3 s of contact, at most 1 rad/s per pair, turning about `+y`.
    fn default() -> Self {
        Self {
            enabled: true,
            range: 2.0,
            horizon: 3.0,
            max_turn_rate: 1.0,
            up: Vec3::Y,
        }
    }
}

impl Deflection {
    /// No deflection: the paper's law alone.
    pub const OFF: Self = Self {
        enabled: false,
        range: 2.0,
        horizon: 3.0,
        max_turn_rate: 1.0,
        up: Vec3::Y,
    };

    /// Checks that the range and the turn rate are positive and `up` is a direction.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("range", self.range)?;
        if self.range.is_infinite() {
            return Err(ParameterError::NotFinite {
                field: "range",
                value: self.range,
            });
        }
        positive("horizon", self.horizon)?;
        positive("max_turn_rate", self.max_turn_rate)?;
        let length = self.up.length();
        if !length.is_finite() || length < 1e-6 {
            return Err(ParameterError::NotFinite {
                field: "up",
                value: length,
            });
        }
        Ok(())
    }

    /// How far the guidance must look for pairs: the range when on, else 0.
    #[must_use]
    pub fn watch_distance(&self) -> f32 {
        if self.enabled { self.range } else { 0.0 }
    }

    /// One pair's turn rate vector, rad/s.
    ///
    /// # Arguments
    /// * `distance`: the pair's separation, m.
    /// * `normal`: the unit normal pointing from the obstacle toward this body.
    /// * `relative_velocity`: `v_this - v_other`, m/s; closing at `c = -v · n`.
    ///
    /// # Returns
    /// With the time to contact `t = d / c`: `min(max_turn_rate, 1 / t) · (1 - t / horizon)`
    /// along the handed axis, the rate that turns the velocity by about a radian before
    /// contact, fading to 0 at the horizon; weighed by how head-on the approach is,
    /// `max(0, 1 - 2 sin θ)` with `θ` the angle between the relative velocity and `-n`.
    /// A pair met head-on (`θ = 0`, the symmetric trap) turns in full; one passed at 30°
    /// or more (a beam sliding past a pillar's corner into a gap) not at all, since the
    /// barrier already steers it past and a handed turn would steer it into the gap's far
    /// side. Zero when off, beyond the range or the horizon, or not closing, and for
    /// non-finite inputs.
    #[must_use]
    pub fn turn_rate(&self, distance: f32, normal: Vec3, relative_velocity: Vec3) -> Vec3 {
        let closing_speed = -relative_velocity.dot(normal);
        if !(self.turns(distance, closing_speed) && normal.is_finite()) {
            return Vec3::ZERO;
        }
        let time_to_contact = distance.max(0.0) / closing_speed;
        let urgency = 1.0 / time_to_contact.max(1e-3);
        let fade = 1.0 - time_to_contact / self.horizon;
        let cos = (closing_speed / relative_velocity.length()).min(1.0);
        let head_on = (1.0 - 2.0 * (1.0 - cos * cos).sqrt()).max(0.0);
        self.max_turn_rate.min(urgency) * fade * head_on * self.axis(normal)
    }

    /// Whether a pair this far apart and closing this fast turns at all: on, within the
    /// range, closing, and meeting within the horizon. [`Deflection::turn_rate`] is zero
    /// otherwise, which lets a caller skip a pair before it has its normal.
    #[must_use]
    pub fn turns(&self, distance: f32, closing_speed: f32) -> bool {
        // Written so that NaN fails every test: a body read as NaN turns nothing.
        self.enabled
            && distance < self.range
            && closing_speed > 0.0
            && closing_speed.is_finite()
            && distance.max(0.0) / closing_speed < self.horizon
    }

    /// The handed axis for a pair with this normal: `up` without its part along the
    /// normal, or (for a normal along `up`) the same construction from the first world
    /// axis not parallel to it.
    #[must_use]
    pub fn axis(&self, normal: Vec3) -> Vec3 {
        let up = self.up.normalize_or_zero();
        [up, Vec3::X, Vec3::Z]
            .into_iter()
            .map(|a| a - a.dot(normal) * normal)
            .find(|a| a.length_squared() > 1e-4)
            .map_or(Vec3::ZERO, Vec3::normalize)
    }

    /// The deflecting acceleration `Ω × ė` for the summed turn rate `turn`, scaled down
    /// to at most `max_accel` (m/s²). It is normal to `ė` whatever the scaling.
    #[must_use]
    pub fn acceleration(turn: Vec3, e_dot: Vec3, max_accel: f32) -> Vec3 {
        let a = turn.cross(e_dot);
        let length = a.length();
        if length > max_accel && length > 0.0 {
            a * (max_accel.max(0.0) / length)
        } else {
            a
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_bodies_turn_to_opposite_sides() {
        let deflection = Deflection::default();
        // A at -x moving +x, B at +x moving -x; normals point from the other to self.
        let (va, vb) = (Vec3::X, -Vec3::X);
        let ta = deflection.turn_rate(1.0, -Vec3::X, va - vb);
        let tb = deflection.turn_rate(1.0, Vec3::X, vb - va);
        let (aa, ab) = (
            Deflection::acceleration(ta, va, 10.0),
            Deflection::acceleration(tb, vb, 10.0),
        );
        assert!(aa.length() > 0.1 && ab.length() > 0.1);
        assert!(aa.dot(ab) < 0.0, "they pass on opposite sides: {aa} {ab}");
        assert!(aa.dot(va).abs() < 1e-6 && ab.dot(vb).abs() < 1e-6);
    }

    #[test]
    fn nothing_when_opening_out_of_range_off_or_not_finite() {
        let d = Deflection::default();
        let closing = -0.5 * Vec3::X;
        assert_eq!(d.turn_rate(1.0, Vec3::X, Vec3::NAN), Vec3::ZERO);
        assert_eq!(d.turn_rate(f32::NAN, Vec3::X, closing), Vec3::ZERO);
        assert_eq!(d.turn_rate(1.0, Vec3::NAN, closing), Vec3::ZERO);
        assert_eq!(d.turn_rate(1.0, Vec3::X, -closing), Vec3::ZERO);
        assert_eq!(d.turn_rate(d.range, Vec3::X, closing), Vec3::ZERO);
        assert_eq!(Deflection::OFF.turn_rate(0.5, Vec3::X, closing), Vec3::ZERO);
    }

    /// Head-on, the full turn; at an angle `θ` off head-on, `1 - 2 sin θ` of it (closing
    /// just as fast); from 30° on, none.
    #[test]
    fn a_glancing_approach_turns_less_and_from_30_degrees_not_at_all() {
        let d = Deflection::default();
        let head_on = d.turn_rate(1.0, Vec3::X, -Vec3::X).length();
        assert!(head_on > 0.1);
        for degrees in [10.0f32, 20.0, 29.0, 30.0, 60.0] {
            let theta = degrees.to_radians();
            // Closing at 1 m/s along the normal, sliding at tan θ across it.
            let relative = Vec3::new(-1.0, theta.tan(), 0.0);
            let turn = d.turn_rate(1.0, Vec3::X, relative).length();
            let expected = head_on * (1.0 - 2.0 * theta.sin()).max(0.0);
            assert!(
                (turn - expected).abs() < 1e-5,
                "{degrees}°: {turn} against {expected}"
            );
        }
    }

    #[test]
    fn a_normal_along_up_still_has_an_axis() {
        let axis = Deflection::default().axis(Vec3::Y);
        assert!((axis.length() - 1.0).abs() < 1e-6);
        assert!(axis.dot(Vec3::Y).abs() < 1e-6);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let bad = Deflection {
            range: -1.0,
            ..Deflection::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(ParameterError::NotPositive { field: "range", .. })
        ));
        let bad = Deflection {
            up: Vec3::ZERO,
            ..Deflection::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(ParameterError::NotFinite { field: "up", .. })
        ));
    }
}
