//! An unguided body passing by: its predicted path, and the constraint that keeps the
//! guided body out of it (SPEC §11, "Passing movers").
//!
//! The safety filter's barrier sees only the pair's distance and how fast it closes now.
//! A piece of debris falling past a body closes on it until it is level with it, and the
//! barrier then has the body brake along the pair's normal, which points down the
//! debris's path: the body flees into what would have missed it. So for an unguided
//! partner passing by, the body stage predicts the pass instead: the two colliders' bounding spheres,
//! centred on their bodies' centres of mass (so that neither body's turn moves them), the
//! partner on its estimated acceleration and, since an estimate is not trusted to open a
//! gap, again on its velocity alone; the guided body on its velocity. At the pass's
//! closest approach, `t` from now, their centres are `m` apart. Holding an
//! acceleration `a` until then moves the guided body by `½ a t²`, so the pass keeps
//! `clearance` between the spheres if, to first order,
//!
//! ```text
//! m̂ · a ≥ 2 (R + clearance - |m|) / t²
//! ```
//!
//! (`R` the two radii). Those two half-spaces take the place of the barrier's: they ask
//! nothing of a pass that misses by enough, and of one that does not, a step aside,
//! square to the partner's path, not back along it. The prediction is made again every
//! step, and only for a partner faster than the guided body: one that the body
//! approaches itself, it can brake for, and the barrier's constraint guards that.

use glam::Vec3;

/// The least speed of an unguided partner that is passing a body, m/s: above the jitter
/// of a body at rest.
const PASSING: f32 = 0.01;

/// Whether an unguided partner moving at `partner_velocity` is passing a body moving at
/// `own_velocity`: it is faster (and faster than a body at rest jitters). A body that
/// approaches something slower can brake for it, and the barrier guards that.
pub(super) fn is_passing(own_velocity: Vec3, partner_velocity: Vec3) -> bool {
    partner_velocity.length() > own_velocity.length().max(PASSING)
}

/// How far ahead a pass is predicted, s: a partner whose closest approach is later than
/// this is guarded by the barrier, as a static obstacle is.
const HORIZON: f32 = 5.0;
/// Samples of the pass over the horizon, before its closest approach is refined.
const SAMPLES: usize = 64;

/// The relative motion of a guided body and an unguided partner.
#[derive(Clone, Copy, Debug)]
pub(super) struct Approach {
    /// The guided body's centre of mass, m.
    pub own_centre: Vec3,
    /// The partner's centre of mass, m.
    pub partner_centre: Vec3,
    /// The guided body's velocity less the partner's, m/s.
    pub relative_velocity: Vec3,
    /// The partner's estimated acceleration, m/s².
    pub partner_accel: Vec3,
}

/// A predicted pass: when its closest approach comes and what it misses by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Pass {
    /// From now to the closest approach, s.
    pub time: f32,
    /// The guided body's centre less the partner's, then, m.
    pub miss: Vec3,
    /// The guided body's velocity less the partner's, then, m/s.
    pub velocity: Vec3,
    /// The radii of the two spheres about the centres of mass, m.
    pub radii: f32,
}

impl Pass {
    /// The half-space `normal · a ≥ bound` on the guided body's acceleration (command and
    /// gravity) that keeps `clearance` between the spheres at the closest approach, and
    /// its slack there, m: how much more than `clearance` the pass misses by. The normal
    /// is the miss square to the pass's velocity (which it is at a true nearest point);
    /// a pass dead on the centre (within a millimetre) steps aside all the same, to a
    /// side of its own choosing. `None` if the pass has no finite velocity or no miss.
    pub fn constraint(&self, clearance: f32) -> Option<(Vec3, f32, f32)> {
        let along = self.velocity.normalize_or_zero();
        let square = self.miss - along * along.dot(self.miss);
        let normal = if square.length() > 1e-3 {
            square.normalize()
        } else if along != Vec3::ZERO {
            along.any_orthonormal_vector()
        } else {
            return None;
        };
        let slack = self.miss.length() - self.radii - clearance;
        Some((normal, -2.0 * slack / (self.time * self.time), slack))
    }
}

impl Approach {
    /// The pass of the spheres `own` and `partner` (centre, radius), predicted twice: on
    /// the partner's estimated acceleration, and on its velocity alone. Both are guarded,
    /// since an estimate is not trusted to open a gap (a box sliding on a floor is not
    /// falling through it). `None` when either finds the centres nearest now, within
    /// `soon` s, or beyond the horizon, or the motion is not finite.
    pub fn pass(&self, own: (Vec3, f32), partner: (Vec3, f32), soon: f32) -> Option<[Pass; 2]> {
        // Spheres about the centres of mass that hold the colliders' spheres.
        let radii = own.0.distance(self.own_centre)
            + own.1
            + partner.0.distance(self.partner_centre)
            + partner.1;
        let accelerating = self.pass_on(-self.partner_accel, radii, soon)?;
        let coasting = self.pass_on(Vec3::ZERO, radii, soon)?;
        Some([accelerating, coasting])
    }

    /// The pass with the guided body's acceleration relative to the partner's `a`.
    fn pass_on(&self, a: Vec3, radii: f32, soon: f32) -> Option<Pass> {
        let (x, v) = (
            self.own_centre - self.partner_centre,
            self.relative_velocity,
        );
        if !(x.is_finite() && v.is_finite() && a.is_finite()) {
            return None;
        }
        let at = |t: f32| x + v * t + 0.5 * a * t * t;
        let gap = |t: f32| at(t).length();
        let step = HORIZON / SAMPLES as f32;
        // Each sample's gap once (a comparison of two samples measured both again).
        let nearest = (0..=SAMPLES)
            .map(|i| (i, gap(i as f32 * step)))
            .min_by(|(_, a), (_, b)| a.total_cmp(b))
            .map_or(0, |(i, _)| i);
        if nearest == SAMPLES {
            return None;
        }
        let time = refine(
            &gap,
            nearest.saturating_sub(1) as f32 * step,
            (nearest + 1) as f32 * step,
        );
        (time > soon).then(|| Pass {
            time,
            miss: at(time),
            velocity: v + a * time,
            radii,
        })
    }
}

/// The time of the least `gap` on `[low, high]`, by golden-section search (the pass is
/// unimodal within a sample of its nearest).
fn refine(gap: &impl Fn(f32) -> f32, mut low: f32, mut high: f32) -> f32 {
    const RATIO: f32 = 0.618_034;
    for _ in 0..24 {
        let (a, b) = (high - RATIO * (high - low), low + RATIO * (high - low));
        if gap(a) <= gap(b) {
            high = b;
        } else {
            low = a;
        }
    }
    0.5 * (low + high)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ball of 0.3 m at the origin, at rest, and a piece of debris of 0.2 m 4 m above
    /// it and `offset` to the side, falling at 5 m/s and 9.81 m/s².
    fn debris(offset: f32) -> (Approach, (Vec3, f32), (Vec3, f32)) {
        let partner_centre = Vec3::new(offset, 4.0, 0.0);
        let approach = Approach {
            own_centre: Vec3::ZERO,
            partner_centre,
            relative_velocity: Vec3::new(0.0, 5.0, 0.0),
            partner_accel: Vec3::new(0.0, -9.81, 0.0),
        };
        (approach, (Vec3::ZERO, 0.3), (partner_centre, 0.2))
    }

    /// When the debris is level with the ball: `4 = 5 t + 4.905 t²`.
    fn level() -> f32 {
        (-5.0 + (25.0f32 + 4.0 * 4.905 * 4.0).sqrt()) / (2.0 * 4.905)
    }

    /// Debris that misses by 0.15 m asks nothing of a 0.1 m clearance; debris falling
    /// 0.3 m beside the centre asks for a step aside, square to its path, of the 0.3 m it
    /// lacks by the time it passes.
    #[test]
    fn a_pass_is_predicted_at_its_closest_approach() {
        let (past, own, partner) = debris(0.65);
        let [pass, coasting] = past.pass(own, partner, 0.0).unwrap();
        assert!((pass.time - level()).abs() < 1e-3, "{pass:?}");
        // On its velocity alone it is level 0.8 s from now, as far off.
        assert!((coasting.time - 0.8).abs() < 1e-3, "{coasting:?}");
        assert!((coasting.miss - pass.miss).length() < 1e-3, "{coasting:?}");
        assert!(
            (pass.miss - Vec3::new(-0.65, 0.0, 0.0)).length() < 1e-3,
            "{pass:?}"
        );
        let (normal, bound, slack) = pass.constraint(0.1).unwrap();
        assert!(
            (slack - 0.05).abs() < 1e-3 && bound < 0.0,
            "{slack} {bound}"
        );
        assert!((normal - Vec3::NEG_X).length() < 1e-3);

        let (onto, own, partner) = debris(0.3);
        let [pass, _] = onto.pass(own, partner, 0.0).unwrap();
        let (normal, bound, slack) = pass.constraint(0.1).unwrap();
        assert!((slack + 0.3).abs() < 1e-3, "{slack}");
        // 0.3 m in 0.53 s: 2.2 m/s², away from the debris's line.
        let asked = 0.6 / (level() * level());
        assert!((bound - asked).abs() < 1e-2 * asked, "{bound} {asked}");
        assert!(normal.y.abs() < 1e-3 && normal.x < 0.0, "{normal}");
    }

    /// A box sliding at the ball along a floor, its acceleration estimated as a fall: on
    /// the estimate it would drop out of the way, on its velocity it hits: both passes
    /// are guarded, and the second asks for a step aside.
    #[test]
    fn an_estimate_does_not_open_a_gap() {
        let partner_centre = Vec3::new(-2.0, 0.1, 0.0);
        let sliding = Approach {
            own_centre: Vec3::ZERO,
            partner_centre,
            relative_velocity: Vec3::new(-0.5, 0.0, 0.0),
            partner_accel: Vec3::new(0.0, -9.81, 0.0),
        };
        let [falling, pass] = sliding
            .pass((Vec3::ZERO, 0.3), (partner_centre, 0.2), 0.0)
            .unwrap();
        assert!(falling.miss.length() > 1.0, "{falling:?}");
        assert!((pass.miss.length() - 0.1).abs() < 1e-3, "{pass:?}");
        assert!((pass.time - 4.0).abs() < 1e-2, "{pass:?}");
    }

    /// A collider off its body's centre of mass counts its whole reach about it; a pass
    /// beyond the horizon, one that is nearest now, or one not finite, is not predicted;
    /// one dead on the centre steps aside to some side, square to its path.
    #[test]
    fn offsets_late_and_bad_passes() {
        let (past, _, partner) = debris(0.65);
        let [off, _] = past
            .pass((Vec3::new(0.1, 0.0, 0.0), 0.3), partner, 0.0)
            .unwrap();
        assert!((off.radii - 0.6).abs() < 1e-6);
        let (slow, own, partner) = debris(2.0);
        let slow = Approach {
            relative_velocity: Vec3::new(0.0, 0.5, 0.0),
            partner_accel: Vec3::new(0.0, -0.1, 0.0),
            ..slow
        };
        assert_eq!(slow.pass(own, partner, 0.0), None);
        let leaving = Approach {
            partner_accel: Vec3::ZERO,
            relative_velocity: Vec3::new(0.0, -1.0, 0.0),
            ..past
        };
        assert_eq!(leaving.pass(own, partner, 1.0 / 60.0), None);
        let bad = Approach {
            partner_accel: Vec3::NAN,
            ..past
        };
        assert_eq!(bad.pass(own, partner, 0.0), None);
        let (onto, own, partner) = debris(0.0);
        let [pass, _] = onto.pass(own, partner, 0.0).unwrap();
        let (normal, bound, _) = pass.constraint(0.1).unwrap();
        assert!(normal.y.abs() < 1e-6 && bound > 0.0, "{normal} {bound}");
    }
}
