//! The scenes that trap potential fields, as seeded families, and a runner that measures
//! what the guidance does in them: trapbench's scenes, and the tests' (SPEC §10).
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the runner, and the families by name |
//! | `build.rs` | the bodies, obstacles and gains the scenes are made of |
//! | `obstacles.rs` | static traps: a wall, a cup, clutter |
//! | `crowds.rs` | bodies that trap each other: swaps, tight crowds, crossing beams, the truss |
//! | `movers.rs` | obstacles that move: kinematic patrols, falling debris |
//! | `unreachable.rs` | goals that cannot be reached: inside a box, in a wall, overlapping, caged |

mod build;
mod crowds;
mod movers;
mod obstacles;
mod unreachable;

use hyperguide_field::{Deflection, Safety};
use hyperguide_rapier::scenario::{BodySpec, Scenario, ScenarioWorld};
use hyperguide_rapier::{Escape, StepReport};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rapier3d::parry::query;

use build::finish;
pub use build::{Kind, TUNING};
use crowds::{crossing, swap, tight, truss_order};
pub use crowds::{crossing_beams, crossing_pair, symmetric_swap};
use movers::moving;
pub use movers::{Motion, Mover, MoverShape};
use obstacles::{clutter, cup, wall};
use unreachable::blocked;

/// Closer than this counts as a contact, m.
pub const CONTACT: f32 = 0.01;

/// What one run of one scene did.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outcome {
    /// Every body arrived by the deadline.
    pub arrived: bool,
    /// Some pair came within 1 cm, or touched.
    pub contact: bool,
    /// The smallest separation seen over the pairs the guidance measured, m.
    pub min_separation: f32,
    /// Arrival time over the straight-line time at coast speed.
    pub time_ratio: Option<f64>,
    /// The largest position error at the end, m.
    pub final_error: f32,
    /// Stall events (a body flagged stalled, from when it was not).
    pub stalls: u32,
    /// Stalls of a body that then arrived without any escape switch of its own in between,
    /// and that did not end with a body that held it making way (see
    /// `BodyReport::waiting`).
    pub false_stalls: u32,
    /// In a scene whose goals cannot all be reached: every body that had not arrived at
    /// the end said why (its goal blocked; or, where the goal itself is free, stalled with
    /// a reason).
    pub reported: bool,
    /// The most escape switches of any body at the end.
    pub max_switches: u32,
    /// The closest measured pair came within the safety margin `d_s` (less 2 mm) at some
    /// step.
    pub within_margin: bool,
    /// … and at some such step no guided body of the pair had warned in the second before
    /// (`infeasible`, or pairs left unguarded).
    pub unannounced: bool,
    /// No contact, and every body arrived by the deadline; in a scene whose goals cannot
    /// all be reached, every body that did not arrive reported why, and no body made more
    /// than `2 · 16 + 2` switches (the default `Escape::max_attempts`, each attempt a start
    /// and an end).
    pub succeeded: bool,
}

/// Which guidance runs a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variant {
    /// The paper's law: deflection, escape and safety filter off.
    Plain,
    /// The defaults: deflection, escape and safety filter on.
    Full,
}

/// What [`run_guided`] calls after every guidance step, before rapier's.
pub type Observer<'a> = dyn FnMut(&ScenarioWorld, &StepReport) + 'a;

/// Runs a scene under the guidance, with or without the deflection and the escape, until
/// every body has arrived or the deadline; `observe` sees every step's report.
pub fn run_guided(
    scene: &Scene,
    variant: Variant,
    mut observe: Option<&mut Observer<'_>>,
) -> Outcome {
    let mut scenario = scene.scenario.clone();
    if variant == Variant::Plain {
        scenario.deflection = Deflection::OFF;
        scenario.escape = Escape::OFF;
        scenario.safety = Safety::OFF;
    }
    let dt = scenario.dt;
    let mut world: ScenarioWorld = scenario.build().expect("a generated scene builds");
    let movers: Vec<_> = scene
        .movers
        .iter()
        .map(|mover| (mover, mover.insert(&mut world.world)))
        .collect();
    let steps = (scene.deadline() / dt).ceil() as usize;
    let count = world.bodies.len();
    let mut outcome = Outcome {
        min_separation: f32::INFINITY,
        ..Outcome::default()
    };
    let mut watch = Watch::new(count, scene.scenario.safety.margin, dt);
    let mut resting = 0usize;
    for step in 0..steps {
        for &(mover, handle) in &movers {
            mover.drive(&mut world.world, handle, (step + 1) as f32 * dt, dt);
        }
        world.guidance.step_world(&mut world.world);
        if let Some(observe) = observe.as_mut() {
            observe(&world, world.guidance.report());
        }
        let report = world.guidance.report();
        outcome.final_error = report.max_position_error();
        // The report covers the pairs within d0; until one has come that close, measure
        // every pair, so that the minimum is over all of them.
        let closest = if report.min_separation.is_finite()
            || outcome.min_separation <= scene.scenario.barrier.influence()
        {
            report.min_separation
        } else {
            min_separation_of_all(&world)
        };
        outcome.min_separation = outcome.min_separation.min(closest);
        outcome.contact |= report.min_separation < CONTACT || report.overlapping_pairs > 0;
        watch.see(report, step, &world, &mut outcome);
        if report.converged && !scene.unreachable && report.time >= f64::from(scene.arrive_after) {
            outcome.arrived = true;
            outcome.time_ratio = Some(report.time / f64::from(scene.straight_time()));
            break;
        }
        // The plain law in a static scene at rest stays at rest: its run is decided (not so
        // with movers, and a body that cannot arrive has its stall yet to report).
        let at_rest = report
            .bodies
            .iter()
            .all(|b| b.speed < 1e-5 && b.angular_speed < 1e-5);
        resting = if at_rest { resting + 1 } else { 0 };
        if variant == Variant::Plain
            && resting > 60
            && scene.movers.is_empty()
            && !scene.unreachable
        {
            break;
        }
        world.world.step();
        outcome.contact |= touching(&world);
    }
    conclude(&mut outcome, scene, world.guidance.report());
    watch.count_stalls(&mut outcome);
    outcome
}

/// What a run keeps per body from step to step: for its stalls, the escape switches at
/// each stall's start and whether the stall ended with a body that held it making way;
/// the switches at its arrival; and the last step it warned that it could not keep its
/// margin (infeasible, or pairs left unguarded).
struct Watch {
    stall_starts: Vec<Vec<(u32, bool)>>,
    arrived: Vec<Option<u32>>,
    was_stalled: Vec<bool>,
    warned: Vec<Option<usize>>,
    margin: f32,
    /// A warning this many steps before a pass within the margin announces it (1 s).
    recent: usize,
}

impl Watch {
    fn new(count: usize, margin: f32, dt: f32) -> Self {
        Self {
            stall_starts: vec![Vec::new(); count],
            arrived: vec![None; count],
            was_stalled: vec![false; count],
            warned: vec![None; count],
            margin,
            recent: (1.0 / dt) as usize,
        }
    }

    /// Reads one step's report: stalls, arrivals, warnings, and whether the closest pair
    /// is within the margin (less 2 mm), announced or not.
    fn see(
        &mut self,
        report: &StepReport,
        step: usize,
        world: &ScenarioWorld,
        outcome: &mut Outcome,
    ) {
        for (i, body) in report.bodies.iter().enumerate() {
            if body.stalled && !self.was_stalled[i] {
                self.stall_starts[i].push((body.escape_switches, false));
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

    fn count_stalls(&self, outcome: &mut Outcome) {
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

/// The run's verdict from its last report: whether the bodies that did not arrive said
/// why, the most escape switches, and success.
fn conclude(outcome: &mut Outcome, scene: &Scene, last: &StepReport) {
    outcome.reported = last.bodies.iter().all(|b| {
        b.converged
            || b.goal_blocked.is_some()
            || (!scene.goals_blocked && b.stall_reason.is_some())
    });
    outcome.max_switches = last
        .bodies
        .iter()
        .map(|b| b.escape_switches)
        .max()
        .unwrap_or(0);
    // The default's bound, whatever the scene sets: a start and an end per attempt.
    let bounded = outcome.max_switches <= 2 * Escape::default().max_attempts + 2;
    outcome.succeeded = !outcome.contact
        && if scene.unreachable {
            outcome.reported && bounded
        } else {
            outcome.arrived
        };
}

/// Whether rapier's narrow phase has a pair in contact that involves one of the scene's
/// bodies: movers and obstacles touching each other are not the guidance's contacts.
#[must_use]
pub fn touching(world: &ScenarioWorld) -> bool {
    let guided = |handle| world.body_colliders.contains(&handle);
    world.world.narrow_phase.contact_pairs().any(|pair| {
        pair.has_any_active_contact() && (guided(pair.collider1) || guided(pair.collider2))
    })
}

/// The smallest exact distance between a body's collider and any other collider, m.
fn min_separation_of_all(world: &ScenarioWorld) -> f32 {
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

/// The families, in the order of the table.
pub const FAMILIES: [&str; 10] = [
    "wall",
    "cup",
    "clutter",
    "swap",
    "tight",
    "crossing",
    "truss",
    "moving",
    "unlimited",
    "blocked",
];

/// One generated scene, and what the time ratio is measured against.
pub struct Scene {
    /// The scene.
    pub scenario: Scenario,
    /// The longest straight-line distance from a start to its goal, m.
    pub straight_distance: f32,
    /// The coast speed of the gains, m/s.
    pub coast_speed: f32,
    /// Every body is a ball (the scenes the ORCA peer can run).
    pub balls_only: bool,
    /// Some goal cannot be reached: success is saying so (see [`Outcome::succeeded`]).
    pub unreachable: bool,
    /// The goals are blocked where they are (inside an obstacle, or overlapping): a body
    /// that does not arrive must say so with `goal_blocked`, not only with a stall.
    pub goals_blocked: bool,
    /// Bodies the guidance does not guide, added to the built world and moved each step.
    pub movers: Vec<Mover>,
    /// Arrival counts from this time on, s (after the last debris has passed).
    pub arrive_after: f32,
}

impl Scene {
    /// The straight-line time at coast speed, s.
    pub fn straight_time(&self) -> f32 {
        self.straight_distance / self.coast_speed
    }

    /// The deadline: 3 × the straight-line time + 60 s.
    pub fn deadline(&self) -> f32 {
        3.0 * self.straight_time() + 60.0
    }

    /// The body with the longest way to go, alone in empty space: its time ratio is the
    /// floor the law itself sets (the acceleration and the final approach), which no
    /// avoidance can beat.
    #[must_use]
    pub fn free_flight(&self) -> Scene {
        let mut scenario = self.scenario.clone();
        let longest = scenario
            .bodies
            .iter()
            .enumerate()
            .max_by(|a, b| {
                let length = |b: &BodySpec| b.start.position.distance(b.goal.position);
                length(a.1).total_cmp(&length(b.1))
            })
            .map_or(0, |(i, _)| i);
        scenario.bodies = vec![scenario.bodies.swap_remove(longest)];
        scenario.obstacles.clear();
        finish(scenario)
    }
}

/// The scene of `family` for `seed`.
pub fn scene(family: &str, seed: u64) -> Scene {
    // `unlimited` is `moving` without force limits: the same scenes, seed for seed.
    let salt = family_salt(if family == "unlimited" {
        "moving"
    } else {
        family
    });
    let mut rng = StdRng::seed_from_u64(seed ^ salt);
    match family {
        "wall" => wall(&mut rng, seed),
        "cup" => cup(&mut rng, seed),
        "clutter" => clutter(&mut rng, seed),
        "swap" => swap(&mut rng, seed),
        "tight" => tight(&mut rng, seed),
        "crossing" => crossing(&mut rng, seed),
        "truss" => truss_order(&mut rng, seed),
        "moving" => moving(&mut rng, seed, false),
        "unlimited" => moving(&mut rng, seed, true),
        "blocked" => blocked(&mut rng, seed),
        other => panic!("unknown family `{other}`"),
    }
}

fn family_salt(family: &str) -> u64 {
    family.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}
