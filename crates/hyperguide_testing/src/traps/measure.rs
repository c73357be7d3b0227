//! What a run measures beyond arrival: contacts by kind, passes within the margin and
//! whether they were announced, stalls, and per body the path flown, the effort, the
//! stops on the way and how long a body that has not arrived has stood still.

use glam::Vec3;
use hyperguide_rapier::StepReport;
use hyperguide_rapier::scenario::{Scenario, ScenarioWorld};
use rapier3d::parry::query;

use super::{CONTACT, Outcome};

/// A body that has not arrived and stays slower than the stall speed this long is
/// deadlocked, s (two stall windows at the defaults).
pub const DEADLOCK_TIME: f32 = 10.0;

/// Which contacts a step saw: between two guided bodies, or between a guided body and
/// anything else (a fixed obstacle, a mover).
#[derive(Clone, Copy, Debug, Default)]
pub struct Contacts {
    /// Two guided bodies.
    pub agents: bool,
    /// A guided body and an obstacle or a mover.
    pub obstacles: bool,
}

impl Contacts {
    /// Records them in the outcome.
    pub fn record(self, outcome: &mut Outcome) {
        outcome.contact_agents |= self.agents;
        outcome.contact_obstacles |= self.obstacles;
        outcome.contact |= self.agents || self.obstacles;
    }

    /// The report's contacts: its closest pair within [`CONTACT`], or any pair at or
    /// below zero (counted by the kind of the closest pair, which is then one of them).
    pub fn reported(report: &StepReport, world: &ScenarioWorld) -> Self {
        let touched = report.min_separation < CONTACT || report.overlapping_pairs > 0;
        let Some(pair) = report.min_separation_pair.filter(|_| touched) else {
            return Self::default();
        };
        let agents = pair.body2.is_some_and(|b| world.bodies.contains(&b));
        Self {
            agents,
            obstacles: !agents,
        }
    }
}

/// Which pairs in rapier's narrow phase are in contact and involve one of the scene's
/// bodies: movers and obstacles touching each other are not the guidance's contacts.
#[must_use]
pub fn contacts(world: &ScenarioWorld) -> Contacts {
    let guided = |handle| world.body_colliders.contains(&handle);
    let mut seen = Contacts::default();
    for pair in world.world.narrow_phase.contact_pairs() {
        if !pair.has_any_active_contact() {
            continue;
        }
        match (guided(pair.collider1), guided(pair.collider2)) {
            (true, true) => seen.agents = true,
            (true, false) | (false, true) => seen.obstacles = true,
            (false, false) => {}
        }
    }
    seen
}

/// The smallest exact distance between a body's collider and any other collider, m.
pub(super) fn min_separation_of_all(world: &ScenarioWorld) -> f32 {
    let colliders = &world.world.colliders;
    let mut closest = f32::INFINITY;
    for (i, &a) in world.body_colliders.iter().enumerate() {
        let others = world.body_colliders[i + 1..]
            .iter()
            .chain(&world.obstacle_colliders);
        for &b in others {
            let (a, b) = (&colliders[a], &colliders[b]);
            if let Ok(d) = query::distance(a.position(), a.shape(), b.position(), b.shape()) {
                closest = closest.min(d);
            }
        }
    }
    closest
}

/// The per-body tallies of a run: the path flown (of the bodies with 0.5 m or more to
/// go), `∫|a| dt`, the stops on the way (a
/// body that was moving falls below a tenth of the coast speed while still farther from
/// its goal than a tenth of its way and 0.5 m), and how long a body that has not arrived
/// has been slower than the stall speed.
pub struct Track {
    last: Vec<Vec3>,
    goals: Vec<Vec3>,
    straight: Vec<f32>,
    path: Vec<f64>,
    moving: Vec<bool>,
    still_for: Vec<f32>,
    effort: f64,
    stops: u32,
    deadlocked: bool,
    stop_speed: f32,
    stall_speed: f32,
    dt: f32,
}

impl Track {
    /// Tallies for bodies starting at `starts`, going to `goals`.
    #[must_use]
    pub fn new(
        starts: &[Vec3],
        goals: &[Vec3],
        coast_speed: f32,
        stall_speed: f32,
        dt: f32,
    ) -> Self {
        let count = starts.len();
        Self {
            last: starts.to_vec(),
            goals: goals.to_vec(),
            straight: starts
                .iter()
                .zip(goals)
                .map(|(s, g)| s.distance(*g))
                .collect(),
            path: vec![0.0; count],
            moving: vec![false; count],
            still_for: vec![0.0; count],
            effort: 0.0,
            stops: 0,
            deadlocked: false,
            stop_speed: 0.1 * coast_speed,
            stall_speed,
            dt,
        }
    }

    /// One step of body `i`: where it is, how fast, the acceleration it was given, and
    /// whether it has arrived.
    pub fn see(&mut self, i: usize, position: Vec3, speed: f32, accel: Vec3, arrived: bool) {
        self.path[i] += f64::from(position.distance(self.last[i]));
        self.last[i] = position;
        self.effort += f64::from(accel.length() * self.dt);
        let error = position.distance(self.goals[i]);
        let mid_route = !arrived && error > (0.1 * self.straight[i]).max(0.5);
        if speed >= self.stop_speed {
            self.moving[i] = true;
        } else if self.moving[i] && mid_route {
            self.moving[i] = false;
            self.stops += 1;
        }
        if !arrived && speed < self.stall_speed {
            self.still_for[i] += self.dt;
            self.deadlocked |= self.still_for[i] >= DEADLOCK_TIME;
        } else {
            self.still_for[i] = 0.0;
        }
    }

    /// Writes the tallies into the outcome; `at_rest_for_good` when the run ended early
    /// because nothing could move again (a static scene at rest under the plain law).
    pub fn finish(&self, outcome: &mut Outcome, at_rest_for_good: bool) {
        // A body holding its goal (less than 0.5 m to go) has no straight line to compare.
        let (path, straight) = self
            .path
            .iter()
            .zip(&self.straight)
            .filter(|&(_, &s)| s >= 0.5)
            .fold((0.0, 0.0), |(p, s), (&path, &straight)| {
                (p + path, s + f64::from(straight))
            });
        outcome.path_ratio = (straight > 0.0).then(|| path / straight);
        outcome.effort = self.effort;
        outcome.stops = self.stops;
        outcome.deadlocked = !outcome.arrived && (self.deadlocked || at_rest_for_good);
    }
}

/// What a run keeps per body from step to step: for its stalls, the escape switches at
/// each stall's start and whether the stall ended with a body that held it making way;
/// the switches at its arrival; and the last step it warned that it could not keep its
/// margin (infeasible, or pairs left unguarded).
pub(super) struct Watch {
    stall_starts: Vec<Vec<(u32, bool)>>,
    arrived: Vec<Option<u32>>,
    was_stalled: Vec<bool>,
    warned: Vec<Option<usize>>,
    /// Since when each body has been slower than the stall speed, s.
    slow_since: Vec<Option<f64>>,
    /// Every stall, in the order reported.
    stalls: Vec<Stall>,
    margin: f32,
    stall_speed: f32,
    stall_time: f32,
    /// A warning this many steps before a pass within the margin announces it (1 s).
    recent: usize,
}

/// A reported stall: the step and the body, and how long after the body slowed below the
/// stall speed it was reported, in stall windows (none for a body pushed back while
/// still moving).
#[derive(Clone, Copy, Debug)]
pub(super) struct Stall {
    pub step: usize,
    pub body: usize,
    pub delay: Option<f32>,
}

/// Stalls replayed per run: the first ones reported.
pub const REPLAYED_PER_RUN: usize = 3;

impl Watch {
    pub(super) fn new(count: usize, scenario: &Scenario) -> Self {
        Self {
            stall_starts: vec![Vec::new(); count],
            arrived: vec![None; count],
            was_stalled: vec![false; count],
            warned: vec![None; count],
            slow_since: vec![None; count],
            stalls: Vec::new(),
            margin: scenario.safety.margin,
            stall_speed: scenario.tolerances.stall_speed,
            stall_time: scenario.tolerances.stall_time,
            recent: (1.0 / scenario.dt) as usize,
        }
    }

    /// The stalls to replay: the first [`REPLAYED_PER_RUN`] reported.
    pub(super) fn replayed(&self) -> &[Stall] {
        &self.stalls[..self.stalls.len().min(REPLAYED_PER_RUN)]
    }

    /// Reads one step's report: stalls, arrivals, warnings, and whether the closest pair
    /// is within the margin (less 2 mm), announced or not.
    pub(super) fn see(
        &mut self,
        report: &StepReport,
        step: usize,
        world: &ScenarioWorld,
        outcome: &mut Outcome,
    ) {
        for (i, body) in report.bodies.iter().enumerate() {
            if body.speed > self.stall_speed {
                self.slow_since[i] = None;
            } else if self.slow_since[i].is_none() {
                self.slow_since[i] = Some(report.time);
            }
            if body.stalled && !self.was_stalled[i] {
                self.stall_starts[i].push((body.escape_switches, false));
                self.stalls.push(Stall {
                    step,
                    body: i,
                    delay: self.slow_since[i]
                        .map(|since| ((report.time - since) / f64::from(self.stall_time)) as f32),
                });
            }
            if !body.stalled
                && self.was_stalled[i]
                && body.waiting
                && let Some(last) = self.stall_starts[i].last_mut()
            {
                last.1 = true;
            }
            self.was_stalled[i] = body.stalled;
            if body.converged && self.arrived[i].is_none() {
                self.arrived[i] = Some(body.escape_switches);
            }
            if body.infeasible || body.unguarded_pairs > 0 {
                self.warned[i] = Some(step);
            }
        }
        let Some(pair) = report.min_separation_pair else {
            return;
        };
        if report.min_separation >= self.margin - 2e-3 {
            return;
        }
        outcome.within_margin = true;
        let index = |body| world.bodies.iter().position(|&b| b == body);
        let announced = [Some(pair.body1), pair.body2]
            .into_iter()
            .flatten()
            .filter_map(index)
            .any(|i| self.warned[i].is_some_and(|at| step - at <= self.recent));
        outcome.unannounced |= !announced;
    }

    pub(super) fn count_stalls(&self, outcome: &mut Outcome) {
        for (starts, arrival) in self.stall_starts.iter().zip(&self.arrived) {
            outcome.stalls += starts.len() as u32;
            if let Some(at) = arrival {
                outcome.false_stalls += starts
                    .iter()
                    .filter(|&&(switches, given_way)| switches == *at && !given_way)
                    .count() as u32;
            }
        }
    }
}
