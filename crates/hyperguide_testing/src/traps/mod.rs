//! The scenes that trap potential fields, as seeded families, and a runner that measures
//! what the guidance does in them: trapbench's scenes, and the tests' (SPEC §10).
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the outcome, the variants, the scene and the families by name |
//! | `build.rs` | the bodies, obstacles and gains the scenes are made of |
//! | `obstacles.rs` | static traps: a wall, a cup, clutter, pillars that beams pass end-on |
//! | `crowds.rs` | bodies that trap each other: swaps, tight crowds, crossing beams, the truss |
//! | `movers.rs` | obstacles that move: kinematic patrols, falling debris |
//! | `unreachable.rs` | goals that cannot be reached: inside a box, in a wall, overlapping, caged |
//! | `run.rs` | the runner, and the replay of a stall |
//! | `measure.rs` | what a run measures: contacts by kind, the margin, stalls, paths, effort |

mod build;
mod crowds;
mod measure;
mod movers;
mod obstacles;
mod run;
mod unreachable;

use glam::Vec3;
use hyperguide_field::{AngularDamping, Deflection, Safety};
use hyperguide_rapier::scenario::{GainsSpec, Scenario};
use hyperguide_rapier::{Escape, ObstacleModel};
use rand::SeedableRng;
use rand::rngs::StdRng;

use build::finish;
pub use build::{Kind, TUNING};
use crowds::{antipodal, crossing, door, reform, swap, tight, truss_order};
pub use crowds::{crossing_beams, crossing_pair, symmetric_swap};
pub use measure::{Contacts, DEADLOCK_TIME, REPLAYED_PER_RUN, Track, contacts};
use movers::moving;
pub use movers::{Motion, Mover, MoverShape};
use obstacles::{clutter, cup, pillars, wall};
pub use run::{Observer, run_guided};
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
    /// … two guided bodies.
    pub contact_agents: bool,
    /// … a guided body and an obstacle or a mover.
    pub contact_obstacles: bool,
    /// The smallest separation seen over the pairs the guidance measured, m.
    pub min_separation: f32,
    /// Arrival time over the straight-line time at coast speed.
    pub time_ratio: Option<f64>,
    /// The time ratio with a run that did not succeed counted at the deadline (none in a
    /// scene whose goals cannot all be reached).
    pub counted_time_ratio: Option<f64>,
    /// Did not arrive, and some body that had not arrived stood slower than the stall
    /// speed for [`DEADLOCK_TIME`] (or the run ended at rest for good).
    pub deadlocked: bool,
    /// The paths flown over the straight lines, summed over the bodies.
    pub path_ratio: Option<f64>,
    /// Stops on the way (see [`Track`]), summed over the bodies.
    pub stops: u32,
    /// `∫|a| dt` of the linear acceleration given, summed over the bodies, m/s.
    pub effort: f64,
    /// Wall time in the guidance's steps, s.
    pub guidance_seconds: f64,
    /// Wall time in rapier's steps, s.
    pub rapier_seconds: f64,
    /// Bodies times steps run.
    pub body_steps: u64,
    /// The largest position error at the end, m.
    pub final_error: f32,
    /// Stall events (a body flagged stalled, from when it was not).
    pub stalls: u32,
    /// Stalls replayed (the first [`REPLAYED_PER_RUN`]): from the step each was
    /// reported, with the escape, the sidestep and the deflection off.
    pub replayed: u32,
    /// … of them, those whose body did not arrive within two stall windows: true stalls.
    pub true_stalls: u32,
    /// How long after its body slowed below the stall speed each true stall was
    /// reported, in stall windows (none for a body pushed back while still moving).
    pub true_stall_delays: [Option<f32>; REPLAYED_PER_RUN],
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
    /// The paper's law as printed: superquadric obstacles (SPEC §6, roundness
    /// [`PAPER_ROUNDNESS`]), one `κ` per body for all three axes (critical about its
    /// axis of largest inertia), and no deflection, escape or safety filter.
    Paper,
    /// The paper's law with exact parry distances and the attitude damped per principal
    /// axis (`ζ = 1`, SPEC §3): the scene's gains, deflection, escape and filter off.
    Exact,
    /// The defaults: deflection, escape and safety filter on.
    Full,
}

/// The superquadric roundness `ε` of the [`Variant::Paper`] row (box-like).
pub const PAPER_ROUNDNESS: f32 = 0.1;

impl Variant {
    /// The scene's scenario as this variant runs it.
    fn scenario(self, scene: &Scene) -> Scenario {
        let mut scenario = scene.scenario.clone();
        if self == Self::Full {
            return scenario;
        }
        scenario.deflection = Deflection::OFF;
        scenario.escape = Escape::OFF;
        scenario.safety = Safety::OFF;
        if self == Self::Paper {
            scenario.obstacle_model = ObstacleModel::Superquadric {
                roundness: PAPER_ROUNDNESS,
            };
            one_kappa(&mut scenario);
        }
        scenario
    }
}

/// Gives every body of `scenario` one `κ` for all axes: `2 √(½ λq m / I_max)`, the
/// critical damping about its axis of largest inertia (its slowest turn).
fn one_kappa(scenario: &mut Scenario) {
    let built = scenario.build().expect("a generated scene builds");
    for (spec, &handle) in scenario.bodies.iter_mut().zip(&built.bodies) {
        let body = &built.world.bodies[handle];
        let largest = body
            .mass_properties()
            .local_mprops
            .principal_inertia()
            .max_element();
        let mut gains = spec
            .gains
            .unwrap_or(scenario.gains)
            .gains()
            .expect("the generated scenes' gains are valid");
        gains.angular_damping = AngularDamping::Uniform(
            2.0 * (0.5 * gains.attitude_gain * body.mass() / largest).sqrt(),
        );
        spec.gains = Some(GainsSpec::Raw(gains));
    }
}

/// The families, in the order of the table: the antipodal crowds (`circle-N`,
/// `sphere-N`) at N = 8, 32, 128 and 512 balls, a crowd through a door and a formation
/// change.
pub const FAMILIES: [&str; 21] = [
    "wall",
    "cup",
    "clutter",
    "pillars",
    "swap",
    "tight",
    "crossing",
    "truss",
    "moving",
    "unlimited",
    "blocked",
    "circle-8",
    "circle-32",
    "circle-128",
    "circle-512",
    "sphere-8",
    "sphere-32",
    "sphere-128",
    "sphere-512",
    "door",
    "reform",
];

/// The seeds a family runs when `requested` are asked for: all of them, but a quarter
/// for a crowd of 128 and one in 200 for one of 512 (at least one), which cost that
/// much more per seed (a seed of 512 takes minutes).
#[must_use]
pub fn seed_count(family: &str, requested: usize) -> usize {
    match crowd(family).map(|(count, _)| count) {
        Some(512) => (requested / 200).max(1),
        Some(128) => (requested / 4).max(1),
        _ => requested,
    }
}

/// A crowd family's size, and whether it is on a sphere.
fn crowd(family: &str) -> Option<(usize, bool)> {
    let (shape, count) = family.split_once('-')?;
    let sphere = match shape {
        "circle" => false,
        "sphere" => true,
        _ => return None,
    };
    Some((count.parse().ok()?, sphere))
}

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
    /// No body meets another (see [`Scene::solo`]).
    pub alone: bool,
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

    /// The tallies of a run of this scene, its bodies from their starts.
    #[must_use]
    pub fn track(&self) -> Track {
        let (starts, goals): (Vec<Vec3>, Vec<Vec3>) = self
            .scenario
            .bodies
            .iter()
            .map(|b| (b.start.position, b.goal.position))
            .unzip();
        let tolerances = &self.scenario.tolerances;
        Track::new(
            &starts,
            &goals,
            self.coast_speed,
            tolerances.stall_speed,
            self.scenario.dt,
        )
    }

    /// Sets the outcome's time ratio counted over every run: a run that did not succeed
    /// counts at the deadline.
    pub fn count_time(&self, outcome: &mut Outcome) {
        let deadline = f64::from(self.deadline() / self.straight_time());
        outcome.counted_time_ratio = (!self.unreachable).then(|| {
            outcome
                .time_ratio
                .filter(|_| outcome.succeeded)
                .unwrap_or(deadline)
        });
    }

    /// Every body of the scene alone in empty space, all in one world: each starts at the
    /// origin (its goal moved with it, where f32 is finest) in collision groups that meet
    /// nothing, so no body sees another. Its time ratio (the slowest body) and its effort
    /// are the floor the law itself sets (the acceleration and the final approach), which
    /// no avoidance can beat.
    #[must_use]
    pub fn solo(&self) -> Scene {
        let mut scenario = self.scenario.clone();
        scenario.obstacles.clear();
        for body in &mut scenario.bodies {
            body.goal.position -= body.start.position;
            body.start.position = Vec3::ZERO;
        }
        let mut solo = finish(scenario);
        solo.straight_distance = self.straight_distance;
        solo.alone = true;
        solo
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
        "pillars" => pillars(&mut rng, seed),
        "swap" => swap(&mut rng, seed),
        "tight" => tight(&mut rng, seed),
        "crossing" => crossing(&mut rng, seed),
        "truss" => truss_order(&mut rng, seed),
        "moving" => moving(&mut rng, seed, false),
        "unlimited" => moving(&mut rng, seed, true),
        "blocked" => blocked(&mut rng, seed),
        "door" => door(&mut rng, seed),
        "reform" => reform(&mut rng, seed),
        other => match crowd(other) {
            Some((count, sphere)) => antipodal(&mut rng, seed, count, sphere),
            None => panic!("unknown family `{other}`"),
        },
    }
}

fn family_salt(family: &str) -> u64 {
    family.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}
