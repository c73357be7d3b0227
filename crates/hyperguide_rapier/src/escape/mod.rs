//! Escape from traps: when a static collider blocks a body's straight line to its goal,
//! the well is led along a route around it; when other bodies hold a body, it sidesteps
//! (SPEC §10).
//!
//! A body whose line of sight to its goal is blocked (checked every
//! [`Escape::check_interval`]) gets a route from [`planner::plan`]; one that stalls on its
//! route, or loses sight of every point of it, replans. While it follows the route, the
//! well's goal is a sub-goal on the route, [`Escape::lookahead`] ahead of the body and in
//! its sight (pure pursuit); the attitude goal stays the body's own. As soon as the goal
//! itself is in sight the route is dropped and the paper's law runs as written. Where
//! nothing static blocks the way, nothing changes.
//!
//! What the route cannot see, other bodies, can still hold a body: two beams that meet on
//! the wrong sides of each other, or a crowd. A body that stalls with no route to follow,
//! while what pushes it pushes it back from its goal, *sidesteps* (the randomized escape
//! of Barraquand and Latombe's planner, made deterministic): square to its goal
//! direction, the freest way by shape casts of its own colliders, starting from the
//! direction square to the push as well, so that it slides past what holds it
//! ([`sidestep`]). The paper's law resumes once it is clear. Of bodies that hold each
//! other, one sidesteps at a time, the first in registration order, and the others wait.
//!
//! A body does not try forever. Each plan and each sidestep started is an *attempt*; after
//! [`Escape::max_attempts`] of them without the body getting nearer its goal than it has
//! been (by a twentieth of the distance, and at least 5 cm), it gives up: no more routes
//! or sidesteps until it gets nearer again or its goal changes, and a stall is reported
//! with [`StallReason::EscapeExhausted`](crate::StallReason::EscapeExhausted). A body
//! whose goal is blocked ([`GoalBlock`](crate::GoalBlock)) makes no attempt at all.
//!
//! Each start, replan and end of a route or sidestep is a *switch*, counted in the report:
//! `W` (with the real goals) is non-increasing between switches when no route or sidestep
//! is active; while one is, the well pulls toward the sub-goal and `W` may rise.

mod planner;
mod sidestep;
mod sight;

use glam::Vec3;
use hyperguide_field::{AttractiveShape, Gains, ParameterError};

pub(crate) use sidestep::{Sidestep, SidestepStep, pushes_back};
pub(crate) use sight::{Sight, first_touch};

/// The settings of the escape from static traps.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "scenario", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "scenario", serde(deny_unknown_fields, default))]
pub struct Escape {
    /// Turn the escape on.
    pub enabled: bool,
    /// How much farther than the barrier's `d0` a route keeps the body's bounding sphere
    /// from static colliders, m.
    pub clearance: f32,
    /// How far ahead along the route the sub-goal leads the body, m; `0` means twice the
    /// well's smoothing length (2 m for a well without one), where the hyperbolic well
    /// pulls with 89 % of its largest acceleration.
    pub lookahead: f32,
    /// How often a body that is not escaping checks its line of sight to its goal, s.
    pub check_interval: f32,
    /// Let a stalled body with no route, held back from its goal by what pushes it
    /// (other bodies, as a rule), sidestep.
    pub sidestep: bool,
    /// How many plans and sidesteps a body may start without getting nearer its goal
    /// before it gives up; `0` means no limit.
    pub max_attempts: u32,
}

impl Default for Escape {
    /// On, 0.25 m beyond `d0`, the automatic lookahead, checking twice a second, with
    /// sidesteps, giving up after 16 attempts that bring the body no nearer.
    fn default() -> Self {
        Self {
            enabled: true,
            clearance: 0.25,
            lookahead: 0.0,
            check_interval: 0.5,
            sidestep: true,
            max_attempts: 16,
        }
    }
}

impl Escape {
    /// No escape: the paper's law alone.
    pub const OFF: Self = Self {
        enabled: false,
        clearance: 0.25,
        lookahead: 0.0,
        check_interval: 0.5,
        sidestep: false,
        max_attempts: 16,
    };

    /// Checks that the distances are finite and not negative and the interval positive.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field.
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (field, value) in [("clearance", self.clearance), ("lookahead", self.lookahead)] {
            if !value.is_finite() {
                return Err(ParameterError::NotFinite { field, value });
            }
            if value < 0.0 {
                return Err(ParameterError::OutOfRange {
                    field,
                    value,
                    range: "[0, ∞)",
                });
            }
        }
        let interval = self.check_interval;
        if !interval.is_finite() {
            return Err(ParameterError::NotFinite {
                field: "check_interval",
                value: interval,
            });
        }
        if interval <= 0.0 {
            return Err(ParameterError::NotPositive {
                field: "check_interval",
                value: interval,
            });
        }
        Ok(())
    }

    /// The lookahead for a body with these gains, m.
    pub(crate) fn lookahead_for(&self, gains: &Gains) -> f32 {
        if self.lookahead > 0.0 {
            return self.lookahead;
        }
        match gains.shape {
            AttractiveShape::Hyperbolic { smoothing_length } => 2.0 * smoothing_length,
            _ => 2.0,
        }
    }
}

/// One body's escape: its route, and where it is on it.
#[derive(Clone, Debug)]
pub(crate) struct EscapeState {
    /// The route, from where it was planned to the goal; empty when not escaping.
    route: Vec<Vec3>,
    /// The segment `route[segment]..route[segment + 1]` the body is along.
    segment: usize,
    sub_goal: Option<Vec3>,
    /// The sidestep under way, if the body is making way among other bodies.
    sidestep: Option<Sidestep>,
    /// When to check the line of sight next, s.
    next_check: f64,
    /// When a body on a route next checks whether its goal is in sight (the sweep of its
    /// colliders costs too much for every step), s.
    next_sight: f64,
    /// Starts, replans and ends of routes so far.
    pub switches: u32,
    /// The last plan found no route: the goal cannot be reached around the static
    /// colliders with the body's bounding sphere.
    pub no_route: bool,
    /// Plans and sidesteps started since the body was last nearer its goal than ever.
    attempts: u32,
    /// The nearest the body has been to its goal since the goal was set, m.
    nearest: f32,
    /// It made [`Escape::max_attempts`] attempts that brought it no nearer: it tries no
    /// more until it gets nearer or its goal changes.
    pub gave_up: bool,
}

/// What one step of the escape needs besides the body.
pub(crate) struct EscapeStep {
    pub time: f64,
    pub check_interval: f32,
    pub lookahead: f32,
    /// The body was stalled last step.
    pub stalled: bool,
    /// Seeds the planner's random points: the body's number.
    pub seed: u64,
}

impl EscapeState {
    pub const START: Self = Self {
        route: Vec::new(),
        segment: 0,
        sub_goal: None,
        sidestep: None,
        next_check: 0.0,
        next_sight: 0.0,
        switches: 0,
        no_route: false,
        attempts: 0,
        nearest: f32::INFINITY,
        gave_up: false,
    };

    /// Where the well leads the body instead of its goal, while it escapes.
    pub fn sub_goal(&self) -> Option<Vec3> {
        self.sub_goal
    }

    /// Whether this step has anything to do: a route to follow, or a check that is due.
    pub fn due(&self, time: f64) -> bool {
        !self.route.is_empty() || time >= self.next_check
    }

    /// Whether the body is sidestepping.
    pub fn sidestepping(&self) -> bool {
        self.sidestep.is_some()
    }

    /// Drops the route or sidestep (the goal changed); the next step checks the line of
    /// sight.
    pub fn reset(&mut self) {
        self.abandon();
        self.next_check = 0.0;
        self.next_sight = 0.0;
        self.no_route = false;
        self.attempts = 0;
        self.nearest = f32::INFINITY;
        self.gave_up = false;
    }

    /// Records how far the body is from its goal, m: nearer than ever (by a twentieth, and
    /// at least 5 cm), its attempts start over; after `max_attempts` (`0`: no limit)
    /// without that, it gives up, dropping any route or sidestep under way. Returns whether
    /// it may try.
    pub fn note_distance(&mut self, distance: f32, max_attempts: u32) -> bool {
        if !self.nearest.is_finite() || distance < self.nearest - (0.05 * self.nearest).max(0.05) {
            self.nearest = distance;
            self.attempts = 0;
            self.gave_up = false;
        }
        if max_attempts > 0 && self.attempts >= max_attempts && !self.gave_up {
            self.gave_up = true;
            self.abandon();
        }
        !self.gave_up
    }

    /// Drops the route or sidestep under way, if any (a switch), keeping the attempts.
    pub fn abandon(&mut self) {
        if !self.route.is_empty() || self.sidestep.is_some() {
            self.switches += 1;
        }
        self.route.clear();
        self.sidestep = None;
        self.sub_goal = None;
    }

    /// One step of a body's sidestep: ends the one under way when it is done, or starts
    /// one when the body is stalled with no route to follow, `may_start`, and held back
    /// from its goal; `free(motion)` is the fraction of a motion the body can make
    /// before it touches anything. Returns whether a sidestep started or ended, after which the
    /// body's progress is judged afresh.
    pub fn update_sidestep(
        &mut self,
        step: &SidestepStep,
        may_start: bool,
        free: impl Fn(Vec3) -> f32,
    ) -> bool {
        if let Some(sidestep) = &self.sidestep {
            if !sidestep.done(step) {
                return false;
            }
            self.sidestep = None;
            self.sub_goal = None;
            self.switches += 1;
            return true;
        }
        if !self.route.is_empty() || !step.stalled || !may_start || !step.held_back() {
            return false;
        }
        let Some(sidestep) = Sidestep::choose(step, u64::from(self.switches), free) else {
            return false;
        };
        self.switches += 1;
        self.attempts += 1;
        self.sub_goal = Some(sidestep.to);
        self.sidestep = Some(sidestep);
        true
    }

    /// Nothing static is left to block the way (none the user's filter accepts): a check
    /// of the line of sight would find the goal in sight, and so this ends a route under
    /// way at once; a sidestep goes on.
    pub fn goal_in_sight(&mut self) {
        if self.sidestep.is_some() {
            return;
        }
        self.no_route = false;
        if !self.route.is_empty() {
            self.route.clear();
            self.sub_goal = None;
            self.switches += 1;
        }
    }

    /// One step: checks the line of sight when due, plans, follows or ends the route.
    pub fn update(&mut self, sight: &Sight<'_>, step: &EscapeStep, position: Vec3, goal: Vec3) {
        if self.sidestep.is_some() {
            return;
        }
        if self.route.is_empty() {
            if step.time < self.next_check {
                return;
            }
            self.next_check = step.time + f64::from(step.check_interval);
            self.no_route = false;
            if !sight.clear_to_goal(position, goal) {
                self.replan(sight, step, position, goal);
            }
            return;
        }
        if step.time >= self.next_sight {
            self.next_sight = step.time + f64::from(step.check_interval);
            if sight.clear_to_goal(position, goal) {
                self.route.clear();
                self.sub_goal = None;
                self.switches += 1;
                return;
            }
        }
        let stuck = step.stalled && step.time >= self.next_check;
        match self.follow(sight, position, step.lookahead) {
            Some(sub_goal) if !stuck => self.sub_goal = Some(sub_goal),
            _ => {
                self.next_check = step.time + f64::from(step.check_interval);
                self.replan(sight, step, position, goal);
            }
        }
    }

    fn replan(&mut self, sight: &Sight<'_>, step: &EscapeStep, position: Vec3, goal: Vec3) {
        self.switches += 1;
        self.attempts += 1;
        let seed = step.seed.wrapping_mul(0x1_0000_0001) ^ u64::from(self.switches);
        match planner::plan(sight, position, goal, seed) {
            Some(route) => {
                self.route = route;
                self.segment = 0;
                self.sub_goal = self.follow(sight, position, step.lookahead);
                if self.sub_goal.is_none() {
                    self.route.clear();
                    self.no_route = true;
                }
            }
            None => {
                self.route.clear();
                self.sub_goal = None;
                self.no_route = true;
            }
        }
    }

    /// The pursuit point: `lookahead` along the route beyond the body's projection on it,
    /// or the farthest route vertex before that in the body's sight.
    fn follow(&mut self, sight: &Sight<'_>, position: Vec3, lookahead: f32) -> Option<Vec3> {
        let route = &self.route;
        let last = route.len().checked_sub(1)?;
        // Move on to the next segment once the body has passed the end of this one.
        let mut t = 0.0;
        while self.segment < last {
            let (a, b) = (route[self.segment], route[self.segment + 1]);
            let ab = b - a;
            t = ((position - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
            if t >= 1.0 && self.segment + 1 < last {
                self.segment += 1;
            } else {
                break;
            }
        }
        if self.segment >= last {
            return None;
        }
        let (a, b) = (route[self.segment], route[self.segment + 1]);
        let projection = a.lerp(b, t);
        // Walk `lookahead` along the route from the projection.
        let (mut point, mut next, mut remaining) = (projection, self.segment + 1, lookahead);
        let carrot = loop {
            let to_vertex = point.distance(route[next]);
            if remaining <= to_vertex {
                break point + (route[next] - point).normalize_or_zero() * remaining;
            }
            remaining -= to_vertex;
            point = route[next];
            if next == last {
                break point;
            }
            next += 1;
        };
        if sight.clear(position, carrot) {
            return Some(carrot);
        }
        // Back off to the farthest vertex in sight, then to the projection.
        (self.segment + 1..next)
            .rev()
            .map(|k| route[k])
            .chain([projection])
            .find(|&p| sight.clear(position, p))
    }
}
