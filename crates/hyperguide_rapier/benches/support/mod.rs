//! What the criterion benches and the `bench-report` example share: the scenes, lockstep
//! timing of guidance variants against a rapier step, the peer, and the microbenchmarks'
//! inputs.

#![allow(dead_code, reason = "the bench and the report each use a part")]

pub use hyperguide_testing::lattice::{
    FLOOR, LatticeShapes, floor_lattice, lattice, resting_lattice,
};

use std::borrow::Cow;
use std::collections::HashMap;
use std::hint::black_box;
use std::time::Instant;

use glam::{Quat, Vec3};
use hyperguide_field::{BodyState, Goal, MassProperties, ObstacleWrench, Tuning};
use hyperguide_rapier::scenario::{ScenarioWorld, truss};
use hyperguide_rapier::{
    CandidateSearch, Deflection, Escape, Guidance, GuidanceConfig, ObstacleModel, Safety,
};
use rapier3d::parry::query::QueryDispatcher;
use rapier3d::prelude::*;

/// The guidance variants timed side by side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// The default: neighbour list, serial.
    Serial,
    /// The default on rayon's pool.
    Parallel,
    /// Every pair measured exactly, serial: the naive baseline.
    AllPairs,
    /// Serial, with the deflection and the escape off: the paper's law alone.
    PlainLaw,
    /// Serial, every goal turned a little about the vertical before every step and given
    /// with `set_goal`, as a game that writes each goal each frame gives it: every step
    /// checks the goals (timed with the step).
    GoalsSet,
    /// The same goals moved on with `move_goal`: checked once per `check_interval`.
    GoalsMoved,
}

/// How far the goals turn per step in [`Variant::GoalsSet`] and [`Variant::GoalsMoved`], rad.
const GOAL_TURN: f32 = 1e-3;

/// Turns every goal by [`GOAL_TURN`] about the vertical, given anew or moved on.
pub fn turn_goals(world: &mut ScenarioWorld, given: bool) {
    let turn = Quat::from_rotation_y(GOAL_TURN);
    for &handle in &world.bodies {
        let Some(&goal) = world.guidance.goal(handle) else {
            continue;
        };
        let goal = Goal {
            position: turn * goal.position,
            ..goal
        };
        let done = if given {
            world.guidance.set_goal(handle, goal)
        } else {
            world.guidance.move_goal(handle, goal)
        };
        done.expect("a guided body and a valid goal");
    }
}

/// The lattice of `count` bodies, or the truss for `count == 7`. On a floor, the guidance
/// leaves the floor out: its contacts are the scene's, not obstacles to keep `d0` from.
pub fn scene(count: usize, shapes: LatticeShapes) -> ScenarioWorld {
    let scenario = match shapes {
        LatticeShapes::Mixed if count == 7 => truss(),
        LatticeShapes::MixedOnFloor => floor_lattice(count, 7),
        LatticeShapes::MixedAtRest => resting_lattice(count),
        _ => lattice(count, shapes, 7),
    };
    let mut world = scenario.build().expect("the benchmark scenes build");
    let floor = world
        .scenario
        .obstacles
        .iter()
        .position(|o| o.name == FLOOR);
    if let Some(&floor) = floor.map(|k| &world.obstacle_colliders[k]) {
        let placeholder = Guidance::new(GuidanceConfig::default()).expect("the default is valid");
        let guidance = std::mem::replace(&mut world.guidance, placeholder);
        world.guidance = guidance.with_filter(move |handle, _| handle != floor);
    }
    world
}

fn configure(world: &mut ScenarioWorld, variant: Variant) {
    let guidance = &mut world.guidance;
    match variant {
        Variant::Serial | Variant::GoalsSet | Variant::GoalsMoved => {}
        Variant::Parallel => guidance
            .set_parallel(true)
            .expect("built with the `parallel` feature"),
        Variant::AllPairs => guidance
            .set_candidate_search(CandidateSearch::AllPairs)
            .expect("a valid search"),
        Variant::PlainLaw => {
            guidance.set_deflection(Deflection::OFF).expect("valid");
            guidance.set_escape(Escape::OFF).expect("valid");
            guidance.set_safety(Safety::OFF).expect("valid");
        }
    }
}

/// Per-step times, ns, of each variant's guidance step and of the rapier step.
pub struct Timings {
    /// One series per variant, in the order given.
    pub guidance: Vec<Vec<f64>>,
    pub rapier: Vec<f64>,
    /// Candidate pairs and pairs within `d0` per body, averaged over the timed steps.
    pub candidates_per_body: f64,
    pub within_per_body: f64,
    /// Steps whose neighbour list was rebuilt, of the timed ones.
    pub rebuilds: usize,
    /// The share of the first variant's bodies that rapier has asleep at the end.
    pub asleep: f64,
}

/// Runs one world per variant in lockstep, from the same scene, so that every variant
/// sees the same (moving) state and pays for its own list rebuilds. (Their states drift
/// apart by rounding; `tests/integration/candidates.rs` checks that the variants agree.)
/// Times `steps` steps after `warmup` untimed ones. The first variant's world also times
/// rapier's step.
pub fn lockstep(
    count: usize,
    shapes: LatticeShapes,
    variants: &[Variant],
    warmup: usize,
    steps: usize,
) -> Timings {
    let mut worlds: Vec<ScenarioWorld> = variants
        .iter()
        .map(|&variant| {
            let mut world = scene(count, shapes);
            configure(&mut world, variant);
            world
        })
        .collect();
    let mut timings = Timings {
        guidance: vec![Vec::new(); variants.len()],
        rapier: Vec::new(),
        candidates_per_body: 0.0,
        within_per_body: 0.0,
        rebuilds: 0,
        asleep: 0.0,
    };
    let bodies = worlds[0].bodies.len() as f64;
    for step in 0..warmup + steps {
        let timed = step >= warmup;
        for (k, world) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            match variants[k] {
                Variant::GoalsSet => turn_goals(world, true),
                Variant::GoalsMoved => turn_goals(world, false),
                _ => {}
            }
            let report = world.guidance.step_world(&mut world.world);
            let elapsed = start.elapsed().as_secs_f64() * 1e9;
            if timed {
                timings.guidance[k].push(elapsed);
                if k == 0 {
                    timings.candidates_per_body += report.candidate_pairs as f64 / bodies;
                    timings.within_per_body += report.pairs_evaluated as f64 / bodies;
                    timings.rebuilds += usize::from(report.candidates_rebuilt);
                }
            }
        }
        for (k, world) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            world.world.step();
            if timed && k == 0 {
                timings.rapier.push(start.elapsed().as_secs_f64() * 1e9);
            }
        }
    }
    timings.candidates_per_body /= steps as f64;
    timings.within_per_body /= steps as f64;
    timings.asleep = asleep(&worlds[0]) as f64 / bodies;
    timings
}

/// How many of the world's bodies rapier has asleep.
pub fn asleep(world: &ScenarioWorld) -> usize {
    let bodies = world.world.bodies.iter();
    bodies.filter(|(_, body)| body.is_sleeping()).count()
}

/// The part of a physics step a benchmark times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Guidance,
    Rapier,
}

impl Part {
    pub fn name(self) -> &'static str {
        match self {
            Self::Guidance => "guidance",
            Self::Rapier => "rapier",
        }
    }
}

/// A scene kept in the window that `bench-report` times: 60 untimed steps from rest, then
/// 100 timed ones, then it starts again, so that criterion's thousands of iterations do
/// not carry it on to its packed end state.
pub struct Moving {
    count: usize,
    shapes: LatticeShapes,
    pub world: ScenarioWorld,
    timed: usize,
}

impl Moving {
    pub fn new(count: usize, shapes: LatticeShapes) -> Self {
        let mut world = scene(count, shapes);
        for _ in 0..60 {
            world.step();
        }
        Self {
            count,
            shapes,
            world,
            timed: 0,
        }
    }

    /// One physics step, timing `part` only.
    pub fn step(&mut self, part: Part) -> std::time::Duration {
        if self.timed == 100 {
            *self = Self::new(self.count, self.shapes);
        }
        self.timed += 1;
        let world = &mut self.world;
        let start = Instant::now();
        black_box(world.guidance.step_world(&mut world.world));
        let guidance = start.elapsed();
        let start = Instant::now();
        world.world.step();
        let rapier = start.elapsed();
        match part {
            Part::Guidance => guidance,
            Part::Rapier => rapier,
        }
    }
}

/// The median of `samples`.
pub fn median(samples: &[f64]) -> f64 {
    let mut sorted = samples.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// The median time of one call of `f`, ns, over `batches` batches of `per_batch` calls.
pub fn time_per_call(batches: usize, per_batch: usize, mut f: impl FnMut()) -> f64 {
    let samples: Vec<f64> = (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..per_batch {
                f();
            }
            start.elapsed().as_secs_f64() * 1e9 / per_batch as f64
        })
        .collect();
    median(&samples)
}

/// The sphere-agent scene as dodgy_3d agents, with each agent's neighbours: the guidance's
/// own candidate pairs, both ways round. Built after `warmup` guided steps, so that the
/// agents move.
pub struct Peer {
    pub agents: Vec<dodgy_3d::Agent>,
    pub neighbours: Vec<Vec<usize>>,
    pub preferred: Vec<dodgy_3d::Vec3>,
}

impl Peer {
    pub fn from_world(world: &ScenarioWorld) -> Self {
        let to_peer = |v: Vec3| dodgy_3d::Vec3::new(v.x, v.y, v.z);
        let agent_of: HashMap<ColliderHandle, usize> = world
            .body_colliders
            .iter()
            .enumerate()
            .map(|(i, &c)| (c, i))
            .collect();
        let mut neighbours = vec![Vec::new(); world.bodies.len()];
        for (c1, c2) in world.guidance.candidate_pairs() {
            let (i, j) = (agent_of[&c1], agent_of[&c2]);
            neighbours[i].push(j);
            neighbours[j].push(i);
        }
        let agents = world
            .bodies
            .iter()
            .map(|&h| {
                let body = &world.world.bodies[h];
                dodgy_3d::Agent {
                    position: to_peer(body.center_of_mass()),
                    velocity: to_peer(body.linvel()),
                    radius: 0.15,
                    avoidance_responsibility: 0.5,
                }
            })
            .collect();
        let preferred = world
            .bodies
            .iter()
            .map(|&h| {
                let goal = world.guidance.goal(h).expect("guided").position;
                let to_goal = goal - world.world.bodies[h].center_of_mass();
                to_peer(to_goal.clamp_length_max(0.5))
            })
            .collect();
        Self {
            agents,
            neighbours,
            preferred,
        }
    }

    /// Mean neighbours per agent.
    pub fn neighbours_per_agent(&self) -> f64 {
        self.neighbours.iter().map(Vec::len).sum::<usize>() as f64 / self.agents.len() as f64
    }

    /// One avoidance step for every agent, as a dodgy_3d user would run it: each agent's
    /// neighbour slice, then ORCA's new velocity. Returns the sum of the velocities.
    pub fn step(&self, dt: f32) -> dodgy_3d::Vec3 {
        let options = dodgy_3d::AvoidanceOptions { time_horizon: 2.0 };
        let mut slice: Vec<Cow<'_, dodgy_3d::Agent>> = Vec::new();
        let mut total = dodgy_3d::Vec3::ZERO;
        for (i, agent) in self.agents.iter().enumerate() {
            slice.clear();
            slice.extend(
                self.neighbours[i]
                    .iter()
                    .map(|&j| Cow::Borrowed(&self.agents[j])),
            );
            total += agent.compute_avoiding_velocity(&slice, self.preferred[i], 0.5, dt, &options);
        }
        total
    }
}

/// A body state, goal and obstacle push for the field microbenchmark.
pub fn field_inputs() -> (BodyState, MassProperties, Goal, ObstacleWrench) {
    let state = BodyState {
        position: Vec3::new(1.0, -2.0, 0.5),
        velocity: Vec3::new(0.1, 0.2, -0.1),
        rotation: Quat::from_rotation_y(0.7),
        angular_velocity: Vec3::new(0.05, -0.02, 0.1),
    };
    let mass = MassProperties::from_principal(2.0, Vec3::new(0.1, 0.2, 0.3), state.rotation)
        .expect("valid mass");
    let goal = Goal::at(Vec3::new(4.0, 1.0, -1.0), Quat::from_rotation_x(0.3));
    let push = ObstacleWrench {
        force: Vec3::new(0.01, 0.0, 0.0),
        torque: Vec3::new(0.0, 0.001, 0.0),
    };
    (state, mass, goal, push)
}

/// The gains of the lattice scene.
pub fn field_gains() -> hyperguide_field::Gains {
    Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        ..Tuning::default()
    }
    .gains()
    .expect("valid gains")
}

/// One evaluation of the field for a body: the command, its force and torque, and the
/// body's energy, as the guidance does each step.
pub fn evaluate_field(
    gains: &hyperguide_field::Gains,
    inputs: &(BodyState, MassProperties, Goal, ObstacleWrench),
) -> f32 {
    let (state, mass, goal, push) = inputs;
    let command = gains.command(state, mass, goal, push);
    let wrench = command.wrench(state, mass, true);
    wrench.force.x + wrench.torque.y + gains.energy(state, mass, goal)
}

/// Two colliders 0.2 m apart, for the separation microbenchmark.
pub struct ShapePair {
    pub name: &'static str,
    pub first: Collider,
    pub second: Collider,
}

pub fn shape_pairs() -> Vec<ShapePair> {
    let at = |x: f32, angle: f32| {
        Pose::from_parts(Vec3::new(x, 0.05, 0.0), Quat::from_rotation_z(angle))
    };
    let make = |shape: SharedShape, pose: Pose| ColliderBuilder::new(shape).position(pose).build();
    vec![
        ShapePair {
            name: "cuboid–cuboid",
            first: make(SharedShape::cuboid(0.3, 0.1, 0.1), at(0.0, 0.0)),
            second: make(SharedShape::cuboid(0.3, 0.1, 0.1), at(0.8, 0.3)),
        },
        ShapePair {
            name: "ball–ball",
            first: make(SharedShape::ball(0.15), at(0.0, 0.0)),
            second: make(SharedShape::ball(0.15), at(0.5, 0.0)),
        },
        ShapePair {
            name: "capsule–cuboid",
            first: make(SharedShape::capsule_y(0.2, 0.1), at(0.0, 0.0)),
            second: make(SharedShape::cuboid(0.3, 0.1, 0.1), at(0.6, 0.3)),
        },
        ShapePair {
            name: "capsule–capsule",
            first: make(SharedShape::capsule_y(0.2, 0.1), at(0.0, 0.0)),
            second: make(SharedShape::capsule_y(0.2, 0.1), at(0.5, 0.3)),
        },
        ShapePair {
            name: "ball–cuboid",
            first: make(SharedShape::ball(0.15), at(0.0, 0.0)),
            second: make(SharedShape::cuboid(0.3, 0.1, 0.1), at(0.6, 0.3)),
        },
        ShapePair {
            name: "cuboid–cuboid, parallel faces (a tie: GJK)",
            first: make(SharedShape::cuboid(0.3, 0.1, 0.1), at(0.0, 0.0)),
            second: make(SharedShape::cuboid(0.3, 0.1, 0.1), at(0.8, 0.0)),
        },
    ]
}

/// One exact separation query as the guidance makes it for a pair within `d0` (capsules
/// as segment cores, no cached axis).
pub fn separation(dispatcher: &dyn QueryDispatcher, pair: &ShapePair) -> f32 {
    let mut axis = Vec3::ZERO;
    ObstacleModel::Exact
        .separation_from(
            dispatcher,
            black_box(&pair.first),
            black_box(&pair.second),
            0.5,
            &mut axis,
            false,
        )
        .expect("supported shapes")
        .map_or(f32::INFINITY, |s| s.distance)
}

/// The same query through parry's dispatcher (`contact`), for reference.
pub fn parry_contact(dispatcher: &dyn QueryDispatcher, pair: &ShapePair) -> f32 {
    ObstacleModel::Exact
        .separation(
            dispatcher,
            black_box(&pair.first),
            black_box(&pair.second),
            0.5,
        )
        .expect("supported shapes")
        .map_or(f32::INFINITY, |s| s.distance)
}
