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
//! `δ = v_c dt + (a_b + spin) dt²` is the discrete-time margin: the command is held for a
//! step `dt` that rapier integrates semi-implicitly. Each guided body of a pair takes a
//! share of the required acceleration in proportion to its braking; a static or unguided
//! obstacle takes none. The half-spaces are on the whole wrench, the force and the torque
//! each within its own limit, and are met exactly by the small problem of [`solver`];
//! when they cannot all be met, the body misses them all by as little as it can, and
//! says so.

pub mod solver;

use glam::{DVec3, Vec3};

use crate::error::{ParameterError, positive};
use solver::{MAX_ROWS, Outcome, Problem};

/// The settings of the safety filter.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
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

/// One pair's requirement on a body's command: `normal · a + lever · τ ≥ bound` (m/s²),
/// for its linear acceleration `a = F / m` and its torque `τ`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalfSpace {
    /// Unit normal, from the obstacle toward the body.
    pub normal: Vec3,
    /// `I⁻¹ (r × n)`, 1/(kg m): the witness point's acceleration along the normal per
    /// N·m of torque (`r` from the body's centre of mass to its witness point).
    pub lever: Vec3,
    /// The least acceleration of the witness point along the normal, m/s².
    pub bound: f32,
    /// `h`, m/s: how far the pair is from its braking limit (negative: past it).
    pub slack: f32,
    /// The most the torque may carry the witness point outward, m/s² (`lever · τ`):
    /// `γ` times the speed at which its turn carries it in (the turn slowed as `h` may
    /// fall), or what the nominal torque already does. A turn moves a witness point only as far as the body's size allows, so it is
    /// not braking to count on; without this cap the filter would meet one corner's
    /// constraint by turning the body and bring the other corner in.
    pub turn_cap: f32,
    /// Inside the margin, closing faster than the body's whole braking can stop within
    /// the step: the bound asks for all the braking there is, and the pair still closes.
    /// The filter reports such a command `infeasible`, met or not.
    pub short: bool,
}

/// One pair as the filter sees it, from one of its bodies.
#[derive(Clone, Copy, Debug)]
pub struct PairState {
    /// The separation, m.
    pub distance: f32,
    /// Unit normal from the obstacle toward this body.
    pub normal: Vec3,
    /// `-ḋ` at the witness points, m/s (positive: closing); the rapier adapter counts the
    /// witness points' turning speeds as closing whatever their direction (SPEC §11).
    pub closing_speed: f32,
    /// The braking the pair has along its normal, m/s² (before
    /// [`Safety::braking_share`]): what this body's force and torque can give its witness
    /// point, plus the other's if it is guided, less what an unguided other body
    /// accelerates toward this one by. Zero or less: the pair cannot brake.
    pub braking: f32,
    /// This body's share of the required acceleration, in `[0, 1]`.
    pub share: f32,
    /// What this body's witness point accelerates by with no command at all (its spin,
    /// the gyroscopic term, gravity), less an unguided other body's, m/s².
    pub bias: Vec3,
    /// `I⁻¹ (r × n)` for this body's witness point, 1/(kg m) (see [`HalfSpace::lever`]).
    pub lever: Vec3,
    /// How fast this body's own turn carries its witness point in, `max(0, -n · (ω × r))`,
    /// m/s: what its torque may brake (see [`HalfSpace::turn_cap`]).
    pub turn_in: f32,
    /// How fast the witness points' spin turns their velocities, `|ω₁|² r₁ + |ω₂|² r₂`,
    /// m/s²: within a step the pair can close by this much more than its braking model.
    pub spin: f32,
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
            lever: Vec3::ZERO,
            turn_in: 0.0,
            spin: 0.0,
        }
    }
}

/// A body's command after the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Filtered {
    /// The linear acceleration to command, m/s² (within its limit).
    pub accel: Vec3,
    /// The torque to command, N·m (within its limit).
    pub torque: Vec3,
    /// Some constraint changed the command.
    pub active: bool,
    /// The constraints could not all be met: the body misses them all by as little as it
    /// can (the least common shortfall; see [`solver`]).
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
    /// and a step's travel, with room to spare. A pair with no braking at all is watched
    /// as if it had [`WATCH_FLOOR`]: it cannot stop, but its filter still brakes with what
    /// it has and reports it.
    #[must_use]
    pub fn watch_distance(&self, closing_speed: f32, braking: f32, dt: f32) -> f32 {
        if !self.enabled {
            return 0.0;
        }
        let v = closing_speed.max(0.0);
        let braking = self.braking_share * braking;
        if !braking.is_finite() {
            // Unlimited braking: the pair may close at `γ` times its room (see
            // `constraint`), so it matters from `v / γ` out.
            return self.margin + 1.5 * (v / self.decay + v * dt);
        }
        let braking = braking.max(WATCH_FLOOR);
        self.margin + 1.5 * (v * v / (2.0 * braking) + v * dt + braking * dt * dt)
    }

    /// The half-space one pair puts on this body's command, or `None` when the pair needs
    /// nothing (the filter is off, or the pair is not measured).
    ///
    /// Outside the margin and a step's travel it is the barrier condition `ḣ ≥ -γ h`.
    /// Inside, a closing pair must stop closing within the step (at most at its whole
    /// braking), and a separating one may separate more slowly, by `γ v`, but not turn
    /// back: nothing kicks a pair that is already getting apart. A pair with no braking
    /// asks to stop closing within the step, which its body cannot do: the filter then
    /// reports it infeasible and brakes with what it has.
    ///
    /// With unlimited braking `h` has no meaning (any speed can be stopped), but a step
    /// still cannot be undone: the pair may close after the step at no more than `γ`
    /// times its room beyond the margin, `v_c' ≤ γ (d - d_s - spin dt²)`, the first-order
    /// barrier `ḋ ≥ -γ (d - d_s)` held in discrete time. Its slack is that speed less
    /// `v_c`.
    #[must_use]
    pub fn constraint(&self, pair: &PairState, dt: f32) -> Option<HalfSpace> {
        let whole = pair.braking.max(0.0);
        let braking = self.braking_share * whole;
        if !self.enabled || !pair.distance.is_finite() {
            return None;
        }
        let v_c = pair.closing_speed;
        if !braking.is_finite() {
            let room = pair.distance - self.margin - pair.spin * dt * dt;
            let allowed = self.decay * room.max(0.0);
            return Some(HalfSpace {
                normal: pair.normal,
                lever: pair.lever,
                bound: pair.share * (v_c - allowed) / dt - pair.normal.dot(pair.bias),
                slack: allowed - v_c,
                turn_cap: self.decay * pair.turn_in.max(0.0),
                short: false,
            });
        }
        let step_margin = v_c.max(0.0) * dt + (braking + pair.spin) * dt * dt;
        let room = pair.distance - self.margin - step_margin;
        let root = (2.0 * braking * room.max(0.0)).sqrt();
        let slack = root - v_c;
        let mut short = false;
        let required = if root > 0.0 {
            braking * v_c / root - self.decay * slack
        } else if v_c > 0.0 {
            let stop = v_c / dt;
            short = whole > 0.0 && stop > whole;
            if whole > 0.0 { stop.min(whole) } else { stop }
        } else {
            self.decay * v_c
        };
        Some(HalfSpace {
            normal: pair.normal,
            lever: pair.lever,
            bound: pair.share * required - pair.normal.dot(pair.bias),
            slack,
            turn_cap: self.decay * pair.turn_in.max(0.0),
            short,
        })
    }

    /// The command nearest `(accel, torque)` that meets every half-space (and its cap on
    /// the turn, [`HalfSpace::turn_cap`]) with its linear
    /// acceleration within `max_accel` (m/s²) and its torque within `max_torque` (N·m),
    /// each in units of its limit (see [`solver`]); or, when there is none, the most the
    /// worst combination of them asks for. A part without a finite, positive limit is not
    /// changed. It meets at most [`MAX_CONSTRAINTS`] half-spaces; beyond them the command
    /// is reported `infeasible`, as it is not known to meet the rest.
    #[must_use]
    pub fn filter(
        accel: Vec3,
        torque: Vec3,
        constraints: &[HalfSpace],
        max_accel: f32,
        max_torque: f32,
    ) -> Filtered {
        let adjustable = |cap: f32| cap.is_finite() && cap > 0.0;
        // Without a force limit the force is still the filter's to change (a step cannot
        // be undone, whatever the force): within a ball wide enough never to bind where
        // the half-spaces alone can be met, since the nearest point of one is within
        // `|a| + |b|` of the command.
        let max_accel = if max_accel == f32::INFINITY {
            let asked: f32 = constraints.iter().map(|c| c.bound.abs()).sum();
            4.0 * (accel.length() + asked) + 1.0
        } else {
            max_accel
        };
        let (free_accel, free_torque) = (adjustable(max_accel), adjustable(max_torque));
        let scale = |free: bool, cap: f32| if free { f64::from(cap) } else { 0.0 };
        let (a_max, t_max) = (scale(free_accel, max_accel), scale(free_torque, max_torque));
        let part = |v: Vec3, cap: f64| {
            if cap > 0.0 {
                v.as_dvec3() / cap
            } else {
                DVec3::ZERO
            }
        };
        let mut problem = Problem::new(part(accel, a_max), part(torque, t_max));
        let overflow = constraints.len() > MAX_CONSTRAINTS;
        for c in constraints.iter().take(MAX_CONSTRAINTS) {
            let (n, l) = (c.normal.as_dvec3(), c.lever.as_dvec3());
            // The fixed parts' contribution moves to the bound.
            let mut bound = f64::from(c.bound);
            if !free_accel {
                bound -= n.dot(accel.as_dvec3());
            }
            if !free_torque {
                bound -= l.dot(torque.as_dvec3());
            }
            // Two rows per constraint fit: `MAX_CONSTRAINTS` is half the solver's rows.
            problem.push(n * a_max, l * t_max, bound);
            // The torque's turn is capped outward (see `HalfSpace::turn_cap`).
            if free_torque && l != DVec3::ZERO {
                let cap = f64::from(c.turn_cap).max(l.dot(torque.as_dvec3()));
                problem.push_hard(DVec3::ZERO, -l * t_max, -cap);
            }
        }
        let (u, w, outcome) = problem.solve();
        // A pair inside its margin that cannot stop closing within the step is not safe,
        // whatever the solver makes of its bound.
        let short = constraints.iter().take(MAX_CONSTRAINTS).any(|c| c.short);
        let pick = |x: DVec3, v: Vec3, free: bool, cap: f64| {
            if free { (x * cap).as_vec3() } else { v }
        };
        match outcome {
            Outcome::Untouched => Filtered {
                accel: accel.clamp_length_max(max_accel),
                torque: torque.clamp_length_max(max_torque),
                active: false,
                infeasible: overflow || short,
            },
            Outcome::Optimal | Outcome::Infeasible => Filtered {
                accel: pick(u, accel, free_accel, a_max),
                torque: pick(w, torque, free_torque, t_max),
                active: true,
                infeasible: overflow || short || outcome == Outcome::Infeasible,
            },
        }
    }
}

/// The most half-spaces [`Safety::filter`] meets at once (each takes two of the
/// solver's rows: the pair, and its cap on the turn).
pub const MAX_CONSTRAINTS: usize = MAX_ROWS / 2;

/// The braking [`Safety::watch_distance`] assumes for a pair that has none, m/s².
pub const WATCH_FLOOR: f32 = 1e-3;

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 1.0 / 60.0;

    fn closing(distance: f32, speed: f32, braking: f32) -> PairState {
        PairState {
            distance,
            normal: Vec3::X,
            closing_speed: speed,
            braking,
            share: 1.0,
            ..PairState::default()
        }
    }

    /// The linear part alone, with the torque left as it is.
    fn linear(accel: Vec3, constraints: &[HalfSpace], cap: f32) -> Filtered {
        Safety::filter(accel, Vec3::ZERO, constraints, cap, f32::INFINITY)
    }

    #[test]
    fn far_and_slow_pairs_leave_the_command_alone() {
        let safety = Safety::default();
        let c = safety.constraint(&closing(5.0, 0.1, 1.0), DT).unwrap();
        assert!(c.slack > 0.0);
        let nominal = Vec3::new(-0.4, 0.1, 0.0);
        let out = linear(nominal, &[c], 0.5);
        assert!(!out.active);
        assert_eq!(out.accel, nominal);
    }

    #[test]
    fn a_pair_at_its_braking_limit_is_made_to_brake() {
        let safety = Safety::default();
        // Stopping from 1 m/s at half of 1 m/s² takes 1 m: at 1.08 m it must brake now.
        let c = safety.constraint(&closing(1.08, 1.0, 1.0), DT).unwrap();
        let out = linear(-0.5 * Vec3::X, &[c], 0.5);
        assert!(out.active && !out.infeasible);
        assert!(out.accel.x > 0.4, "brakes: {}", out.accel);
        assert!(out.accel.x >= c.bound - 1e-5, "meets its bound");
    }

    #[test]
    fn unmeetable_constraints_brake_along_the_worst_normal() {
        let safety = Safety::default();
        let c = safety.constraint(&closing(0.2, 2.0, 1.0), DT).unwrap();
        let out = linear(Vec3::ZERO, &[c], 0.5);
        assert!(out.infeasible);
        assert!(out.accel.distance(0.5 * Vec3::X) < 1e-6, "{}", out.accel);
    }

    /// Unlimited braking can stop any speed, but not undo a step: a pair closing fast
    /// near the margin is made to close after the step at no more than `γ` times its
    /// room, and far apart it asks nothing. The filter changes a force without a limit.
    #[test]
    fn unlimited_braking_holds_the_step() {
        let safety = Safety::default();
        let (distance, speed) = (0.2, 2.0);
        let c = safety
            .constraint(&closing(distance, speed, f32::INFINITY), DT)
            .unwrap();
        let allowed = safety.decay * (distance - safety.margin);
        assert!((c.slack - (allowed - speed)).abs() < 1e-6, "{c:?}");
        let out = Safety::filter(-Vec3::X, Vec3::ZERO, &[c], f32::INFINITY, f32::INFINITY);
        assert!(out.active && !out.infeasible, "{out:?}");
        // Semi-implicit: the velocity after the step is what closes the pair.
        let after = speed - out.accel.x * DT;
        assert!((after - allowed).abs() < 1e-3, "closes at {after} m/s");
        let far = safety
            .constraint(&closing(5.0, 0.1, f32::INFINITY), DT)
            .unwrap();
        let out = Safety::filter(-Vec3::X, Vec3::ZERO, &[far], f32::INFINITY, f32::INFINITY);
        assert!(!out.active && out.accel == -Vec3::X, "{out:?}");
        assert!(
            Safety::OFF
                .constraint(&closing(0.2, 2.0, 0.5), 0.01)
                .is_none()
        );
    }

    /// A pair inside the margin that is already separating is not kicked apart: the
    /// field may keep it as it is (it used to ask for full braking, bang-bang).
    #[test]
    fn a_separating_pair_inside_the_margin_is_not_kicked() {
        let safety = Safety::default();
        let c = safety.constraint(&closing(0.04, -0.1, 1.0), DT).unwrap();
        assert!(c.bound <= 0.0, "asks for {} m/s²", c.bound);
        let out = linear(Vec3::ZERO, &[c], 1.0);
        assert!(!out.active);
        // At rest inside the margin it may stay at rest, but not be pulled closer.
        let c = safety.constraint(&closing(0.04, 0.0, 1.0), DT).unwrap();
        assert_eq!(c.bound, 0.0);
        let out = linear(-0.3 * Vec3::X, &[c], 1.0);
        assert!(out.active && out.accel.x.abs() < 1e-6, "{}", out.accel);
    }

    /// More half-spaces than the filter meets at once are not dropped silently: the
    /// command is reported infeasible.
    #[test]
    fn too_many_constraints_are_reported() {
        let slack = HalfSpace {
            normal: Vec3::X,
            bound: -1.0,
            ..HalfSpace::default()
        };
        let few = [slack; MAX_CONSTRAINTS];
        assert!(!linear(Vec3::ZERO, &few, 1.0).infeasible);
        let many = [slack; MAX_CONSTRAINTS + 1];
        assert!(linear(Vec3::ZERO, &many, 1.0).infeasible);
    }

    /// A pair with no braking at all (the actuators only hold the body up) is not left
    /// out: it asks to stop closing, cannot, says so, and brakes with what there is.
    #[test]
    fn a_pair_without_braking_is_reported_and_braked() {
        let safety = Safety::default();
        let c = safety.constraint(&closing(1.0, 0.2, 0.0), DT).unwrap();
        assert!(
            c.slack < 0.0 && c.bound.is_finite() && c.bound > 0.0,
            "{c:?}"
        );
        let out = linear(-0.1 * Vec3::X, &[c], 0.05);
        assert!(out.active && out.infeasible);
        assert!(out.accel.distance(0.05 * Vec3::X) < 1e-6, "{}", out.accel);
    }

    /// Issue 21: a pair inside the margin closing faster than the body's whole braking can
    /// stop within the step. Its bound is capped at that braking, which the command can
    /// meet; the filter used to call that feasible, and a weak body crossed its margin at
    /// 0.75 m/s with no flag. It is infeasible now, met or not.
    #[test]
    fn a_pair_that_cannot_stop_inside_the_margin_is_infeasible() {
        let safety = Safety::default();
        // 4 cm apart (inside the 5 cm margin), closing at 0.5 m/s, 0.1 m/s² of braking.
        let c = safety.constraint(&closing(0.04, 0.5, 0.1), DT).unwrap();
        assert!(c.short && (c.bound - 0.1).abs() < 1e-6, "{c:?}");
        // Already braking at all it has: nothing to change, and still not safe.
        let out = linear(0.1 * Vec3::X, &[c], 0.1);
        assert!(out.infeasible, "{out:?}");
        // Slow enough to stop within the step: safe.
        let slow = safety.constraint(&closing(0.04, 0.001, 0.1), DT).unwrap();
        assert!(!slow.short && !linear(0.1 * Vec3::X, &[slow], 0.1).infeasible);
    }

    /// The end of a beam turning into an obstacle: its force alone cannot meet the bound,
    /// its torque can help brake the turn. The filter uses both, each within its limit;
    /// with no turn to brake it may not turn the body outward to meet the bound.
    #[test]
    fn the_torque_brakes_a_turning_witness_point() {
        let c = HalfSpace {
            normal: Vec3::X,
            // A point 1.5 m out along z on a body with I = 7.5 kg m² about y, turning
            // in at 0.01 m/s.
            lever: Vec3::new(0.0, 1.5 / 7.5, 0.0),
            bound: 0.012,
            slack: 0.0,
            turn_cap: Safety::default().decay * 0.01,
            short: false,
        };
        let (max_accel, max_torque) = (0.005, 0.05);
        assert!(max_accel < c.bound, "the force alone cannot");
        let out = Safety::filter(Vec3::ZERO, Vec3::ZERO, &[c], max_accel, max_torque);
        assert!(out.active && !out.infeasible, "{out:?}");
        let given = c.normal.dot(out.accel) + c.lever.dot(out.torque);
        assert!(given >= c.bound - 1e-6, "{given}");
        assert!(out.accel.length() <= max_accel * (1.0 + 1e-6));
        assert!(out.torque.length() <= max_torque * (1.0 + 1e-6));
        // With the torque left as it is, it cannot; nor with no turn inward to brake.
        assert!(linear(Vec3::ZERO, &[c], max_accel).infeasible);
        let still = HalfSpace { turn_cap: 0.0, ..c };
        let out = Safety::filter(Vec3::ZERO, Vec3::ZERO, &[still], max_accel, max_torque);
        assert!(out.infeasible, "{out:?}");
        assert!(
            still.lever.dot(out.torque) <= 1e-7,
            "turned outward: {out:?}"
        );
    }
}
