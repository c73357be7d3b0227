//! The scenes that trap potential fields, as seeded families, and a runner that measures
//! what the guidance does in them: trapbench's scenes, and the tests' (SPEC §10).

use std::f32::consts::{PI, TAU};

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, Deflection, Safety, Tuning};
use hyperguide_rapier::scenario::ScenarioWorld;
use hyperguide_rapier::scenario::{
    BodySpec, GainsSpec, LimitsSpec, MassSpec, ObstacleSpec, PoseSpec, Scenario, ShapeSpec, truss,
};
use hyperguide_rapier::{Escape, ObstacleModel, StepReport, Tolerances};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rapier3d::parry::query;
use rapier3d::pipeline::PhysicsWorld;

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
    let steps = (scene.deadline() / dt).ceil() as usize;
    let count = world.bodies.len();
    let mut outcome = Outcome {
        min_separation: f32::INFINITY,
        ..Outcome::default()
    };
    // Per body: the escape switches at each stall's start, and whether the stall ended
    // with a body that held it making way; and the switches at its arrival.
    let mut stall_starts: Vec<Vec<(u32, bool)>> = vec![Vec::new(); count];
    let mut arrived: Vec<Option<u32>> = vec![None; count];
    let mut was_stalled = vec![false; count];
    let mut resting = 0usize;
    for _ in 0..steps {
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
        for (i, body) in report.bodies.iter().enumerate() {
            if body.stalled && !was_stalled[i] {
                stall_starts[i].push((body.escape_switches, false));
            }
            if !body.stalled
                && was_stalled[i]
                && body.waiting
                && let Some(last) = stall_starts[i].last_mut()
            {
                last.1 = true;
            }
            was_stalled[i] = body.stalled;
            if body.converged && arrived[i].is_none() {
                arrived[i] = Some(body.escape_switches);
            }
        }
        if report.converged {
            outcome.arrived = true;
            outcome.time_ratio = Some(report.time / f64::from(scene.straight_time()));
            break;
        }
        // The plain law in a static scene at rest stays at rest: its run is decided.
        let at_rest = report
            .bodies
            .iter()
            .all(|b| b.speed < 1e-5 && b.angular_speed < 1e-5);
        resting = if at_rest { resting + 1 } else { 0 };
        if variant == Variant::Plain && resting > 60 {
            break;
        }
        world.world.step();
        outcome.contact |= touching(&world.world);
    }
    for (starts, arrival) in stall_starts.iter().zip(&arrived) {
        outcome.stalls += starts.len() as u32;
        if let Some(at) = arrival {
            outcome.false_stalls += starts
                .iter()
                .filter(|&&(switches, given_way)| switches == *at && !given_way)
                .count() as u32;
        }
    }
    outcome
}

/// Whether rapier's narrow phase has any pair in contact.
#[must_use]
pub fn touching(world: &PhysicsWorld) -> bool {
    world
        .narrow_phase
        .contact_pairs()
        .any(|pair| pair.has_any_active_contact())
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
pub const FAMILIES: [&str; 7] = [
    "wall", "cup", "clutter", "swap", "tight", "crossing", "truss",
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
    let mut rng = StdRng::seed_from_u64(seed ^ family_salt(family));
    match family {
        "wall" => wall(&mut rng, seed),
        "cup" => cup(&mut rng, seed),
        "clutter" => clutter(&mut rng, seed),
        "swap" => swap(&mut rng, seed),
        "tight" => tight(&mut rng, seed),
        "crossing" => crossing(&mut rng, seed),
        "truss" => truss_order(&mut rng, seed),
        other => panic!("unknown family `{other}`"),
    }
}

fn family_salt(family: &str) -> u64 {
    family.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

/// The gains of every family but the truss: 1 m/s² at most, coasting at 0.5 m/s,
/// critically damped within 1 m.
pub const TUNING: Tuning = Tuning {
    max_accel: 1.0,
    coast_speed: 0.5,
    smoothing_length: 1.0,
    max_angular_accel: 1.0,
    coast_angular_speed: 0.5,
    reference_specific_inertia: None,
};

const BARRIER: Barrier = Barrier::Firas {
    strength: 0.01,
    influence: 0.5,
};

/// The three body kinds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A 0.3 m ball, 1 kg.
    Ball,
    /// A 3 × 0.2 × 0.2 m beam, 10 kg.
    Beam,
    /// A capsule 1.5 m long, 0.25 m in radius, 2 kg.
    Capsule,
}

impl Kind {
    fn random(rng: &mut StdRng) -> Self {
        [Self::Ball, Self::Beam, Self::Capsule][rng.random_range(0..3)]
    }

    fn shape(self) -> ShapeSpec {
        match self {
            Self::Ball => ShapeSpec::Ball { radius: 0.3 },
            // 3 × 0.2 × 0.2 m, long along its local z.
            Self::Beam => ShapeSpec::Cuboid {
                half_extents: Vec3::new(0.1, 0.1, 1.5),
            },
            Self::Capsule => ShapeSpec::Capsule {
                half_height: 0.5,
                radius: 0.25,
            },
        }
    }

    fn mass(self) -> MassSpec {
        MassSpec::Total(match self {
            Self::Ball => 1.0,
            Self::Beam => 10.0,
            Self::Capsule => 2.0,
        })
    }

    /// The bounding radius about the centre, m.
    pub fn radius(self) -> f32 {
        match self {
            Self::Ball => 0.3,
            Self::Beam => Vec3::new(0.1, 0.1, 1.5).length(),
            Self::Capsule => 0.75,
        }
    }
}

fn body(name: String, kind: Kind, start: Vec3, goal: Vec3, goal_rotation: Quat) -> BodySpec {
    BodySpec {
        name,
        shape: kind.shape(),
        mass: kind.mass(),
        start: PoseSpec {
            position: start,
            rotation: Quat::IDENTITY,
        },
        velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
        goal: PoseSpec {
            position: goal,
            rotation: goal_rotation,
        },
        gains: None,
        limits: None,
        gravity_compensation: false,
    }
}

fn plate(name: &str, centre: Vec3, rotation: Quat, half_extents: Vec3) -> ObstacleSpec {
    ObstacleSpec {
        name: name.to_owned(),
        shape: ShapeSpec::Cuboid { half_extents },
        pose: PoseSpec {
            position: centre,
            rotation,
        },
    }
}

fn scenario(name: String, bodies: Vec<BodySpec>, obstacles: Vec<ObstacleSpec>) -> Scenario {
    Scenario {
        name,
        description: String::new(),
        dt: 1.0 / 60.0,
        duration: 1.0,
        gravity: Vec3::ZERO,
        gains: GainsSpec::Tuning(TUNING),
        limits: LimitsSpec::default(),
        barrier: BARRIER,
        obstacle_model: ObstacleModel::Exact,
        tolerances: Tolerances::default(),
        deflection: Deflection::default(),
        escape: Escape::default(),
        safety: Safety::default(),
        bodies,
        obstacles,
    }
}

fn finish(scenario: Scenario) -> Scene {
    let coast_speed = scenario
        .gains
        .gains()
        .expect("the built-in scenes' gains are valid")
        .coast_speed();
    let straight_distance = scenario
        .bodies
        .iter()
        .map(|b| b.start.position.distance(b.goal.position))
        .fold(0.0, f32::max);
    let balls_only = scenario
        .bodies
        .iter()
        .all(|b| matches!(b.shape, ShapeSpec::Ball { .. }));
    Scene {
        scenario,
        straight_distance,
        coast_speed,
        balls_only,
    }
}

fn yaw(rng: &mut StdRng) -> Quat {
    Quat::from_rotation_y(rng.random_range(-PI..PI))
}

/// A flat plate 2–8 m across, square to the path, with the approach offset from 0 (exactly
/// symmetric in every fourth seed) to ± the half-width.
fn wall(rng: &mut StdRng, seed: u64) -> Scene {
    let kind = Kind::random(rng);
    let width = rng.random_range(2.0..8.0f32);
    let height = rng.random_range(2.0..8.0f32);
    let offset = if seed.is_multiple_of(4) {
        Vec3::ZERO
    } else {
        Vec3::new(
            rng.random_range(-0.5..0.5) * width,
            rng.random_range(-0.5..0.5) * height,
            0.0,
        )
    };
    let start = offset + Vec3::new(0.0, 0.0, -rng.random_range(5.0..8.0));
    let goal = offset + Vec3::new(0.0, 0.0, rng.random_range(5.0..8.0));
    let rotation = if kind == Kind::Ball {
        Quat::IDENTITY
    } else {
        yaw(rng)
    };
    let wall = plate(
        "wall",
        Vec3::ZERO,
        Quat::IDENTITY,
        Vec3::new(0.5 * width, 0.5 * height, 0.05),
    );
    finish(scenario(
        format!("wall {seed}"),
        vec![body("body".into(), kind, start, goal, rotation)],
        vec![wall],
    ))
}

/// A cup of five plates, open toward the body, of random size, depth and orientation; the
/// goal is behind it and the approach is straight or oblique.
fn cup(rng: &mut StdRng, seed: u64) -> Scene {
    let kind = Kind::random(rng);
    let half_width = rng.random_range(1.0..2.5f32).max(kind.radius() + 0.6);
    let depth = rng.random_range(1.0..3.0f32);
    let t = 0.05;
    // The cup's frame: its opening faces -z; tilted by up to 30° about a random axis.
    let tilt = Quat::from_axis_angle(
        Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            0.0,
        )
        .try_normalize()
        .unwrap_or(Vec3::X),
        rng.random_range(0.0..PI / 6.0),
    );
    let local = [
        (
            Vec3::new(0.0, 0.0, depth),
            Vec3::new(half_width, half_width, t),
        ),
        (
            Vec3::new(half_width, 0.0, 0.5 * depth),
            Vec3::new(t, half_width, 0.5 * depth),
        ),
        (
            Vec3::new(-half_width, 0.0, 0.5 * depth),
            Vec3::new(t, half_width, 0.5 * depth),
        ),
        (
            Vec3::new(0.0, half_width, 0.5 * depth),
            Vec3::new(half_width, t, 0.5 * depth),
        ),
        (
            Vec3::new(0.0, -half_width, 0.5 * depth),
            Vec3::new(half_width, t, 0.5 * depth),
        ),
    ];
    let obstacles = local
        .iter()
        .enumerate()
        .map(|(i, &(centre, half))| plate(&format!("cup {i}"), tilt * centre, tilt, half))
        .collect();
    // Straight into the mouth, or oblique by up to 40°.
    let angle = if seed.is_multiple_of(3) {
        0.0
    } else {
        rng.random_range(-0.7..0.7)
    };
    let approach = Quat::from_rotation_y(angle) * tilt * -Vec3::Z;
    let start = approach * rng.random_range(5.0..8.0);
    let goal = tilt * Vec3::new(0.0, 0.0, depth + rng.random_range(3.0..6.0));
    let rotation = if kind == Kind::Ball {
        Quat::IDENTITY
    } else {
        yaw(rng)
    };
    finish(scenario(
        format!("cup {seed}"),
        vec![body("body".into(), kind, start, goal, rotation)],
        obstacles,
    ))
}

/// Random static boxes, balls and capsules at 5–30 % volume fill of a 24 × 8 × 8 m
/// corridor, kept off a random bent free path from start to goal; the first ones aim at
/// the straight line, to block it.
fn clutter(rng: &mut StdRng, seed: u64) -> Scene {
    let kind = Kind::random(rng);
    let (length, half) = (24.0f32, 4.0f32);
    let fill = rng.random_range(0.05..0.30f32);
    let volume = length * 4.0 * half * half;
    // The free path: start, three bends, goal.
    let mut path = vec![Vec3::new(0.0, 0.0, -0.5 * length)];
    for k in 1..4 {
        path.push(Vec3::new(
            rng.random_range(-0.7..0.7) * half,
            rng.random_range(-0.7..0.7) * half,
            -0.5 * length + length * k as f32 / 4.0,
        ));
    }
    path.push(Vec3::new(0.0, 0.0, 0.5 * length));
    // The path's clearance: the body's inflated radius as the escape sees it, and a little.
    let keep = kind.radius() + BARRIER.influence() + Escape::default().clearance + 0.3;
    let mut obstacles = Vec::new();
    let mut filled = 0.0;
    let mut attempts = 0;
    while filled < fill * volume && attempts < 4000 {
        attempts += 1;
        // The first attempts aim at the straight line from start to goal, so that the
        // clutter blocks it wherever the free path leaves it.
        let centre = if attempts <= 400 {
            Vec3::new(0.0, 0.0, rng.random_range(-0.5 * length..0.5 * length))
        } else {
            Vec3::new(
                rng.random_range(-half..half),
                rng.random_range(-half..half),
                rng.random_range(-0.5 * length..0.5 * length),
            )
        };
        let size = rng.random_range(0.2..1.0f32);
        let (shape, reach, v) = match rng.random_range(0..3) {
            0 => {
                let h = Vec3::new(size, rng.random_range(0.2..1.0), rng.random_range(0.2..1.0));
                (
                    ShapeSpec::Cuboid { half_extents: h },
                    h.length(),
                    8.0 * h.x * h.y * h.z,
                )
            }
            1 => (
                ShapeSpec::Ball { radius: size },
                size,
                4.0 / 3.0 * PI * size.powi(3),
            ),
            _ => {
                let hh = rng.random_range(0.2..1.0f32);
                (
                    ShapeSpec::Capsule {
                        half_height: hh,
                        radius: 0.5 * size,
                    },
                    hh + 0.5 * size,
                    PI * (0.5 * size).powi(2) * (2.0 * hh + 4.0 / 3.0 * 0.5 * size),
                )
            }
        };
        let clear = path
            .windows(2)
            .all(|s| segment_distance(centre, s[0], s[1]) > reach + keep);
        if !clear {
            continue;
        }
        obstacles.push(ObstacleSpec {
            name: format!("clutter {}", obstacles.len()),
            shape,
            pose: PoseSpec {
                position: centre,
                rotation: Quat::from_axis_angle(
                    Vec3::new(rng.random(), rng.random(), rng.random())
                        .try_normalize()
                        .unwrap_or(Vec3::Y),
                    rng.random_range(0.0..TAU),
                ),
            },
        });
        filled += v;
    }
    let rotation = if kind == Kind::Ball {
        Quat::IDENTITY
    } else {
        yaw(rng)
    };
    let mut scenario = scenario(
        format!("clutter {seed}"),
        vec![body(
            "body".into(),
            kind,
            path[0],
            path[path.len() - 1],
            rotation,
        )],
        obstacles,
    );
    scenario.description = format!("fill {:.1} %", 100.0 * filled / volume);
    finish(scenario)
}

fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    p.distance(a + t * ab)
}

/// 4 to 16 bodies going to antipodal points of a circle (or, in every third jittered
/// seed, a sphere). Even seeds are balls only, odd seeds other shapes. Half the seeds are
/// exactly symmetric (one shape, even spacing, no jitter); the others are jittered by up
/// to 20 cm, and the odd ones among them mix shapes.
fn swap(rng: &mut StdRng, seed: u64) -> Scene {
    let count = rng.random_range(4..=16usize);
    let symmetric = seed % 4 < 2;
    let balls = seed.is_multiple_of(2);
    let sphere = seed.is_multiple_of(3) && !symmetric;
    let one = Kind::random(rng);
    let kinds: Vec<Kind> = (0..count)
        .map(|_| match (balls, symmetric) {
            (true, _) => Kind::Ball,
            (false, true) => one,
            (false, false) => Kind::random(rng),
        })
        .collect();
    let largest = kinds.iter().map(|k| k.radius()).fold(0.0, f32::max);
    // Room on the circle: neighbours start clear of each other's deflection range.
    let radius = (count as f32 * (2.0 * largest + 1.5) / TAU).max(6.0);
    let bodies = (0..count)
        .map(|i| {
            let direction = if sphere {
                fibonacci(i, count)
            } else {
                let angle = TAU * i as f32 / count as f32;
                Vec3::new(angle.cos(), 0.0, angle.sin())
            };
            let jitter = if symmetric {
                Vec3::ZERO
            } else {
                0.2 * Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            };
            let start = radius * direction + jitter;
            let rotation = if kinds[i] == Kind::Ball || symmetric {
                Quat::IDENTITY
            } else {
                yaw(rng)
            };
            body(format!("b{i}"), kinds[i], start, -start, rotation)
        })
        .collect();
    finish(scenario(format!("swap {seed}"), bodies, Vec::new()))
}

/// `count` bodies of one kind, evenly spaced on a horizontal circle, each going to the
/// opposite point: the exactly symmetric swap, where every body meets every other at the
/// centre at once.
#[must_use]
pub fn symmetric_swap(count: usize, kind: Kind) -> Scene {
    let radius = (count as f32 * (2.0 * kind.radius() + 1.5) / TAU).max(6.0);
    let bodies = (0..count)
        .map(|i| {
            let angle = TAU * i as f32 / count as f32;
            let start = radius * Vec3::new(angle.cos(), 0.0, angle.sin());
            body(format!("b{i}"), kind, start, -start, Quat::IDENTITY)
        })
        .collect();
    finish(scenario(
        format!("symmetric swap of {count}"),
        bodies,
        Vec::new(),
    ))
}

fn fibonacci(i: usize, count: usize) -> Vec3 {
    let golden = PI * (3.0 - 5.0f32.sqrt());
    let y = 1.0 - 2.0 * (i as f32 + 0.5) / count as f32;
    let r = (1.0 - y * y).sqrt();
    let theta = golden * i as f32;
    Vec3::new(r * theta.cos(), y, r * theta.sin())
}

/// Beams head-on, crossing at right angles, or four ways, whose actuators give only ¼ to ½
/// of the gains' `a_max`.
fn tight(rng: &mut StdRng, seed: u64) -> Scene {
    let share = rng.random_range(0.25..0.5f32);
    let half = rng.random_range(8.0..12.0f32);
    let directions: &[Vec3] = match seed % 3 {
        0 => &[Vec3::X, Vec3::NEG_X],
        1 => &[Vec3::X, Vec3::Z],
        _ => &[Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z],
    };
    // 10 kg at `share` of 1 m/s²; torque for the same angular share.
    let limits = LimitsSpec {
        max_force: Some(10.0 * TUNING.max_accel * share),
        max_torque: Some(7.5 * TUNING.max_angular_accel * share),
    };
    let bodies = beams_through_the_centre(directions, half, limits);
    let mut scenario = scenario(format!("tight {seed}"), bodies, Vec::new());
    scenario.description = format!("actuators at {:.0} % of a_max", 100.0 * share);
    finish(scenario)
}

/// Beams from `-half · d` to `half · d` for each direction `d`, all through the centre,
/// with these limits.
fn beams_through_the_centre(directions: &[Vec3], half: f32, limits: LimitsSpec) -> Vec<BodySpec> {
    directions
        .iter()
        .enumerate()
        .map(|(i, &d)| BodySpec {
            limits: Some(limits),
            ..body(
                format!("beam {i}"),
                Kind::Beam,
                -half * d,
                half * d,
                Quat::IDENTITY,
            )
        })
        .collect()
}

/// The scene for the safety filter: 10 kg beams with the truss's gains, barrier
/// and time step, from `-half · d` to `half · d` for each direction `d` (head-on, crossing,
/// four ways), each with `max_force` N (0.05 N is a quarter of the truss's `a_max`).
#[must_use]
pub fn crossing_beams(directions: &[Vec3], half: f32, max_force: f32) -> Scene {
    let truss = truss();
    let limits = LimitsSpec {
        max_force: Some(max_force),
        max_torque: Some(max_force),
    };
    let bodies = beams_through_the_centre(directions, half, limits);
    let scenario = Scenario {
        name: format!("{} beams at {max_force} N", directions.len()),
        bodies,
        ..truss
    };
    finish(scenario)
}

/// Two 10 kg beams with the truss's gains crossing each other's path broadside, their
/// long axes `angle` apart (radians, about the vertical) and their planes `height` apart,
/// each with `max_force` N and `max_torque` N·m: the scene for the filter on the
/// whole wrench (at a right angle, 5 cm apart, 0.05 N and 0.05 N·m, the beams roll and
/// the end of one came into the side of the other).
#[must_use]
pub fn crossing_pair(angle: f32, height: f32, max_force: f32, max_torque: f32) -> Scene {
    let limits = LimitsSpec {
        max_force: Some(max_force),
        max_torque: Some(max_torque),
    };
    finish(crossing_scenario(angle, height, Kind::Beam, |_| limits))
}

/// The truss's `a_max` (its gains' largest acceleration), m/s².
const TRUSS_MAX_ACCEL: f32 = 0.02;

/// A beam and a beam or a capsule crossing at a random angle from 30° to 180° (below, the
/// two share most of a path and start overlapping), 0–0.2 m apart in height,
/// each with force and torque limits at a tenth to a quarter of the truss's `a_max` for
/// its mass (the same figure in N·m as in N, as in the scene).
fn crossing(rng: &mut StdRng, seed: u64) -> Scene {
    let angle = rng.random_range(PI / 6.0..PI);
    let height = rng.random_range(0.0..0.2f32);
    let share = rng.random_range(0.1..0.25f32);
    let second = if seed.is_multiple_of(2) {
        Kind::Beam
    } else {
        Kind::Capsule
    };
    let mut scenario = crossing_scenario(angle, height, second, |kind| {
        let MassSpec::Total(mass) = kind.mass() else {
            unreachable!("every kind has a total mass")
        };
        let limit = mass * TRUSS_MAX_ACCEL * share;
        LimitsSpec {
            max_force: Some(limit),
            max_torque: Some(limit),
        }
    });
    scenario.name = format!("crossing {seed}");
    scenario.description = format!(
        "a beam and a {second:?} at {:.0}°, {height:.2} m apart, actuators at {:.0} % of a_max",
        angle.to_degrees(),
        100.0 * share
    );
    finish(scenario)
}

/// The truss's scenario with a beam flying along x (long along z) and a `second` body,
/// turned by `angle` about the vertical and lifted by `height`, flying along its own
/// broadside through the same point; `limits` for each kind.
fn crossing_scenario(
    angle: f32,
    height: f32,
    second: Kind,
    limits: impl Fn(Kind) -> LimitsSpec,
) -> Scenario {
    let half = 10.0;
    let turned = Quat::from_rotation_y(angle);
    // A capsule is long along its local y: lay it down along the turned z, as the beam.
    let lying = if second == Kind::Capsule {
        turned * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)
    } else {
        turned
    };
    let across = turned * Vec3::X;
    let lift = height * Vec3::Y;
    let mut other = body(
        "body 1".to_owned(),
        second,
        lift - half * across,
        lift + half * across,
        lying,
    );
    other.start.rotation = lying;
    let bodies = vec![
        BodySpec {
            limits: Some(limits(Kind::Beam)),
            ..body(
                "beam 0".to_owned(),
                Kind::Beam,
                -half * Vec3::X,
                half * Vec3::X,
                Quat::IDENTITY,
            )
        },
        BodySpec {
            limits: Some(limits(second)),
            ..other
        },
    ];
    Scenario {
        name: format!(
            "beam and {second:?} crossing at {:.0}°, {height} m apart",
            angle.to_degrees()
        ),
        bodies,
        ..truss()
    }
}

/// The truss (SPEC §7), its beams starting in a random order along the start line.
fn truss_order(rng: &mut StdRng, seed: u64) -> Scene {
    let mut scenario = truss();
    scenario.name = format!("truss {seed}");
    let mut starts: Vec<PoseSpec> = scenario.bodies.iter().map(|b| b.start).collect();
    for i in (1..starts.len()).rev() {
        starts.swap(i, rng.random_range(0..=i));
    }
    for (body, start) in scenario.bodies.iter_mut().zip(starts) {
        body.start = start;
    }
    finish(scenario)
}
