//! Never touch, widened (issue 21): crowds of 2 to 12 bodies of every shape, crossing at
//! every angle, with spin at the start, force and torque limits, compensated gravity in
//! half the cases, fixed boxes among them, and kinematic and dynamic unguided movers.
//!
//! The contract (SPEC §11): from a start where every pair can still stop, no pair comes
//! within the margin `d_s` (less 2 mm for parry's f32 distances) unless the guidance said
//! beforehand that it could not keep it: a guided body of the pair was reported
//! `infeasible`, or had pairs its filter had to leave out (`unguarded_pairs`), in the
//! second before it entered the margin and before each step it closed in further inside
//! it. A miss that nothing announced fails the test.

use std::f32::consts::TAU;

use glam::{Quat, Vec3};
use hyperguide_field::{ActuatorLimits, Goal, Safety, Tuning};
use hyperguide_rapier::{BodySettings, Guidance, GuidanceConfig};
use hyperguide_testing::small_scene_config;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::query;
use rapier3d::prelude::*;
use rayon::prelude::*;

/// A kinematic mover's beat: about `centre`, `amplitude` along `axis`, once per `period`.
struct Patrol {
    body: RigidBodyHandle,
    centre: Vec3,
    axis: Vec3,
    amplitude: f32,
    period: f32,
}

struct Crowd {
    world: PhysicsWorld,
    guidance: Guidance,
    guided: Vec<RigidBodyHandle>,
    patrols: Vec<Patrol>,
}

fn random_shape(rng: &mut StdRng) -> SharedShape {
    match rng.random_range(0..3) {
        0 => SharedShape::ball(rng.random_range(0.15..0.4)),
        1 => SharedShape::cuboid(
            rng.random_range(0.05..0.15),
            rng.random_range(0.05..0.15),
            rng.random_range(0.3..0.9),
        ),
        _ => SharedShape::capsule_z(rng.random_range(0.2..0.6), rng.random_range(0.1..0.25)),
    }
}

fn random_rotation(rng: &mut StdRng) -> Quat {
    let axis = hyperguide_testing::random_axis(rng);
    Quat::from_axis_angle(axis, rng.random_range(-3.1..3.1))
}

/// The crowd of `seed`: bodies on a jittered grid (cells 2.6 m apart, every shape at most
/// 1.1 m from its centre), goals mirrored through the centre or at random cells, boxes in
/// some free cells, and up to two movers.
fn crowd(seed: u64) -> Crowd {
    let mut rng = StdRng::seed_from_u64(seed);
    let count = rng.random_range(2..=12usize);
    let gravity = rng.random_bool(0.5);
    let mut world = PhysicsWorld::new();
    world.gravity = if gravity {
        Vec3::new(0.0, -9.81, 0.0)
    } else {
        Vec3::ZERO
    };
    let cell = 2.6f32;
    let side = 3usize;
    let centre = Vec3::splat(cell * (side as f32 - 1.0) / 2.0);
    let mut cells: Vec<Vec3> = (0..side * side * side)
        .map(|k| {
            let (x, y, z) = (k % side, (k / side) % side, k / (side * side));
            Vec3::new(x as f32, y as f32, z as f32) * cell - centre
        })
        .collect();
    // Shuffle the cells: the first `count` hold bodies, the next ones boxes.
    for k in (1..cells.len()).rev() {
        cells.swap(k, rng.random_range(0..=k));
    }
    let tuning = Tuning {
        max_accel: rng.random_range(0.3..2.0),
        coast_speed: rng.random_range(0.3..1.0),
        smoothing_length: 1.0,
        max_angular_accel: rng.random_range(0.3..2.0),
        coast_angular_speed: rng.random_range(0.3..1.0),
        reference_specific_inertia: None,
    };
    let gains = tuning.gains().expect("positive tuning");
    let mirrored = rng.random_bool(0.5);
    let config = GuidanceConfig {
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..small_scene_config()
    };
    let mut guidance = Guidance::new(config).unwrap();
    let setup = Setup {
        tuning,
        gains,
        gravity,
        mirrored,
        count,
    };
    let guided = cells
        .iter()
        .take(count)
        .map(|&at| add_body(&mut world, &mut guidance, &mut rng, &setup, at, &cells))
        .collect();
    // Fixed boxes in some of the free cells.
    for &at in cells.iter().skip(count).take(rng.random_range(0..=3)) {
        world.insert(
            RigidBodyBuilder::fixed().translation(at),
            ColliderBuilder::cuboid(
                rng.random_range(0.2..0.6),
                rng.random_range(0.2..0.6),
                rng.random_range(0.2..0.6),
            ),
        );
    }
    let patrols = add_movers(&mut world, &mut rng, cell);
    Crowd {
        world,
        guidance,
        guided,
        patrols,
    }
}

/// What every body of a crowd shares.
struct Setup {
    tuning: Tuning,
    gains: hyperguide_field::Gains,
    gravity: bool,
    mirrored: bool,
    count: usize,
}

/// A guided body of random shape and attitude in the cell at `at`, with its limits, its
/// start (a fraction of its safe speed, a little spin) and its goal.
fn add_body(
    world: &mut PhysicsWorld,
    guidance: &mut Guidance,
    rng: &mut StdRng,
    setup: &Setup,
    at: Vec3,
    cells: &[Vec3],
) -> RigidBodyHandle {
    let safety = Safety::default();
    let jitter = 0.15
        * Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
    let shape = random_shape(rng);
    let rotation = random_rotation(rng);
    let (handle, _) = world.insert(
        RigidBodyBuilder::dynamic().pose(Pose::from_parts(at + jitter, rotation)),
        ColliderBuilder::new(shape).density(200.0),
    );
    let body = &world.bodies[handle];
    let (mass, inertia) = (
        body.mass(),
        body.mass_properties().local_mprops.principal_inertia(),
    );
    // Limits a tenth of the gains' asks up to all of them, beyond holding the body up.
    let weight = if setup.gravity { 9.81 * mass } else { 0.0 };
    let limits = ActuatorLimits {
        max_force: weight + mass * setup.tuning.max_accel * rng.random_range(0.1..1.0),
        max_torque: inertia.max_element()
            * setup.tuning.max_angular_accel
            * rng.random_range(0.1..1.0),
    };
    // A start it can stop from: a fraction of the speed at which the body would stop
    // just at the margin from a neighbour 0.4 m away, and a little spin.
    let braking = (limits.max_force - weight) / mass;
    let safe_speed = (2.0 * safety.braking_share * braking * (0.4 - safety.margin)).sqrt();
    let speed = rng.random_range(0.0..0.3) * safe_speed;
    let direction = random_rotation(rng) * Vec3::X;
    let spin = random_rotation(rng) * Vec3::X * rng.random_range(0.0..0.2);
    let body = &mut world.bodies[handle];
    body.set_linvel(direction * speed, true);
    body.set_angvel(spin, true);
    let goal_at = if setup.mirrored {
        -(at + jitter)
    } else {
        cells[rng.random_range(0..setup.count)] + jitter
    };
    let settings = BodySettings {
        gains: setup.gains,
        limits,
        gravity_compensation: setup.gravity,
        ..BodySettings::default()
    };
    guidance
        .register_with(
            &world.bodies,
            handle,
            Goal::at(goal_at, random_rotation(rng)),
            settings,
        )
        .unwrap();
    handle
}

/// Up to two movers, outside the grid of `cell`-wide cells: a kinematic patrol through
/// the crowd's centre, at most 0.2 m/s, or debris falling from above at up to 2 m/s².
fn add_movers(world: &mut PhysicsWorld, rng: &mut StdRng, cell: f32) -> Vec<Patrol> {
    let mut patrols = Vec::new();
    for _ in 0..rng.random_range(0..=2) {
        let radius = rng.random_range(0.15..0.4);
        if rng.random_bool(0.5) {
            let axis = random_rotation(rng) * Vec3::X;
            let amplitude = 2.0 * cell;
            let period = TAU * amplitude / rng.random_range(0.05..0.2);
            let (body, _) = world.insert(
                RigidBodyBuilder::kinematic_position_based().translation(axis * amplitude),
                ColliderBuilder::ball(radius),
            );
            patrols.push(Patrol {
                body,
                centre: Vec3::ZERO,
                axis,
                amplitude,
                period,
            });
        } else {
            let at = Vec3::new(
                rng.random_range(-2.0..2.0),
                2.0 * cell,
                rng.random_range(-2.0..2.0),
            );
            let (body, _) = world.insert(
                RigidBodyBuilder::dynamic()
                    .translation(at)
                    .gravity_scale(0.0),
                ColliderBuilder::ball(radius).mass(1.0),
            );
            world.bodies[body].add_force(Vec3::new(0.0, -rng.random_range(0.2..2.0), 0.0), true);
        }
    }
    patrols
}

/// What one crowd did.
#[derive(Default)]
struct Verdict {
    closest: f32,
    /// Steps with a pair within the margin that the guidance announced.
    announced: usize,
    /// The first pair within the margin that nothing announced: (step, distance).
    unannounced: Option<(usize, f32)>,
    /// The start was not safe (some pair already within the margin): not judged.
    unsafe_start: bool,
    /// Body-steps reported infeasible, and with pairs left unguarded.
    infeasible: usize,
    unguarded: usize,
}

fn run(seed: u64, seconds: f32) -> Verdict {
    let Crowd {
        mut world,
        mut guidance,
        guided,
        patrols,
    } = crowd(seed);
    let margin = Safety::default().margin;
    let dt = world.integration_parameters.dt;
    // The last step each guided body warned at (infeasible, or pairs left unguarded).
    let mut warned: Vec<Option<usize>> = vec![None; guided.len()];
    type BodyPair = (Option<RigidBodyHandle>, Option<RigidBodyHandle>);
    // The pairs (by body) within the margin, and their distance at the last step.
    let mut inside: Vec<(BodyPair, f32)> = Vec::new();
    let mut verdict = Verdict {
        closest: f32::INFINITY,
        ..Verdict::default()
    };
    for step in 0..(seconds / dt) as usize {
        let time = (step + 1) as f32 * dt;
        for patrol in &patrols {
            let at =
                patrol.centre + patrol.axis * patrol.amplitude * (TAU * time / patrol.period).cos();
            world.bodies[patrol.body].set_next_kinematic_translation(at);
        }
        let report = guidance.step_world(&mut world);
        for (warned, body) in warned.iter_mut().zip(&report.bodies) {
            if body.infeasible || body.unguarded_pairs > 0 {
                *warned = Some(step);
            }
            verdict.infeasible += usize::from(body.infeasible);
            verdict.unguarded += usize::from(body.unguarded_pairs > 0);
        }
        // Every pair of colliders on different bodies with a guided one, exactly.
        let colliders: Vec<_> = world
            .colliders
            .iter()
            .map(|(_, c)| (c, c.compute_aabb()))
            .collect();
        for (a, (c1, box1)) in colliders.iter().enumerate() {
            for (c2, box2) in &colliders[a + 1..] {
                let (b1, b2) = (c1.parent(), c2.parent());
                let index = |b: Option<RigidBodyHandle>| {
                    b.and_then(|b| guided.iter().position(|&g| g == b))
                };
                let (g1, g2) = (index(b1), index(b2));
                if b1 == b2
                    || (g1.is_none() && g2.is_none())
                    || !box1.loosened(margin).intersects(box2)
                {
                    continue;
                }
                let d =
                    query::distance(c1.position(), c1.shape(), c2.position(), c2.shape()).unwrap();
                verdict.closest = verdict.closest.min(d);
                let key = (c1.parent(), c2.parent());
                if d >= margin - 2e-3 {
                    inside.retain(|&(k, _)| k != key);
                    continue;
                }
                // A pair is judged when it enters the margin, and at every step it closes
                // in further; one that stays inside separating is not kicked apart, and
                // not judged.
                match inside.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, last)) => {
                        let closing = d < *last - 1e-4;
                        *last = d;
                        if !closing {
                            continue;
                        }
                    }
                    None => inside.push((key, d)),
                }
                if step == 0 {
                    verdict.unsafe_start = true;
                    return verdict;
                }
                // Announced: a body of the pair warned within the second before.
                let recent = (1.0 / dt) as usize;
                let announced = [g1, g2]
                    .into_iter()
                    .flatten()
                    .any(|g| warned[g].is_some_and(|at| step - at <= recent));
                if announced {
                    verdict.announced += 1;
                } else if verdict.unannounced.is_none() {
                    verdict.unannounced = Some((step, d));
                }
            }
        }
        world.step();
    }
    verdict
}

/// 10,000 crowds of 15 s each; every pass within the margin was announced.
#[test]
fn crowds_never_touch_unannounced() {
    let cases: u64 = std::env::var("CROWDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let verdicts: Vec<(u64, Verdict)> = (0..cases)
        .into_par_iter()
        .map(|seed| (seed, run(seed, 15.0)))
        .collect();
    let judged = verdicts.iter().filter(|(_, v)| !v.unsafe_start).count();
    let within = verdicts
        .iter()
        .filter(|(_, v)| v.announced > 0 || v.unannounced.is_some())
        .count();
    let closest = verdicts
        .iter()
        .filter(|(_, v)| !v.unsafe_start)
        .map(|(_, v)| v.closest)
        .fold(f32::INFINITY, f32::min);
    let failures: Vec<_> = verdicts
        .iter()
        .filter_map(|(seed, v)| v.unannounced.map(|(step, d)| (*seed, step, d)))
        .collect();
    let sum = |f: fn(&Verdict) -> usize| verdicts.iter().map(|(_, v)| f(v)).sum::<usize>();
    eprintln!(
        "{judged} of {cases} crowds judged (safe starts); {within} came within the margin, \
         {} of them unannounced; closest pass {closest:.4} m; body-steps infeasible {}, \
         with pairs unguarded {}",
        failures.len(),
        sum(|v| v.infeasible),
        sum(|v| v.unguarded),
    );
    assert!(judged as u64 >= cases * 9 / 10, "only {judged} safe starts");
    assert!(
        failures.is_empty(),
        "unannounced passes within the margin (seed, step, m): {:?}",
        &failures[..failures.len().min(20)]
    );
}
