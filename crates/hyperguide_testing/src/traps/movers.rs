//! Obstacles that move (the `moving` family): kinematic bodies crossing the way or
//! patrolling through the goal, and dynamic debris falling past a body that holds its goal.
//! The movers are not part of the scenario format: the runner adds them to the built world
//! and drives the kinematic ones every step.

use glam::{Quat, Vec3};
use rand::Rng;
use rand::rngs::StdRng;
use rapier3d::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle};

use super::Scene;
use super::build::{Kind, TUNING, body, finish, scenario, yaw};
use hyperguide_rapier::scenario::LimitsSpec;

/// A body the guidance does not guide, and how it moves.
#[derive(Clone, Copy, Debug)]
pub struct Mover {
    /// A ball of this radius, or a box of these half extents.
    pub shape: MoverShape,
    /// How it moves.
    pub motion: Motion,
}

/// A mover's shape.
#[derive(Clone, Copy, Debug)]
pub enum MoverShape {
    /// A ball, m.
    Ball(f32),
    /// A box's half extents, m.
    Cuboid(Vec3),
}

/// How a mover moves.
#[derive(Clone, Copy, Debug)]
pub enum Motion {
    /// Kinematic, moved by position, sinusoidally about a centre along an axis: a door, a
    /// platform, a guard.
    Patrol {
        /// The middle of its beat.
        centre: Vec3,
        /// The direction of its beat (a unit vector).
        axis: Vec3,
        /// How far it goes either way, m.
        amplitude: f32,
        /// The time of one beat there and back, s.
        period: f32,
        /// Where in its beat it starts, radians.
        phase: f32,
    },
    /// Dynamic, 1 kg, at rest until `release`, then pulled down (−y) by a force of its
    /// own (the scene has no gravity): debris.
    Falling {
        /// Where it starts.
        start: Vec3,
        /// When it starts to fall, s.
        release: f32,
        /// Its fall, m/s².
        accel: f32,
    },
}

impl Motion {
    fn position(&self, time: f32) -> Vec3 {
        match *self {
            Self::Patrol {
                centre,
                axis,
                amplitude,
                period,
                phase,
            } => centre + axis * amplitude * (std::f32::consts::TAU * time / period + phase).sin(),
            Self::Falling { start, .. } => start,
        }
    }
}

impl Mover {
    /// Adds the mover to `world`.
    pub fn insert(&self, world: &mut PhysicsWorld) -> RigidBodyHandle {
        let collider = match self.shape {
            MoverShape::Ball(radius) => ColliderBuilder::ball(radius),
            MoverShape::Cuboid(h) => ColliderBuilder::cuboid(h.x, h.y, h.z),
        };
        let at = self.motion.position(0.0);
        let body = match self.motion {
            Motion::Patrol { .. } => RigidBodyBuilder::kinematic_position_based().translation(at),
            Motion::Falling { .. } => RigidBodyBuilder::dynamic().translation(at),
        };
        world.insert(body, collider.mass(1.0)).0
    }

    /// Moves a kinematic mover to where it is at `time` s, at the end of the coming step
    /// of `dt` s; lets debris go at its release.
    pub fn drive(&self, world: &mut PhysicsWorld, handle: RigidBodyHandle, time: f32, dt: f32) {
        match self.motion {
            Motion::Patrol { .. } => {
                world.bodies[handle].set_next_kinematic_translation(self.motion.position(time));
            }
            Motion::Falling { release, accel, .. } => {
                if (time - dt..time).contains(&release) {
                    world.bodies[handle].add_force(Vec3::new(0.0, -accel, 0.0), true);
                }
            }
        }
    }
}

/// One of four, by seed:
///
/// 0. a box patrolling across the straight way, 0.1–0.3 m/s at its fastest;
/// 1. a ball patrolling through the goal, its period 60–120 s, which the body must have
///    sat out (arrival counts after one period);
/// 2. a body 1–2 m from its goal, arriving and holding it, and two to four pieces of debris
///    dropped from rest 4–8 m above, from 15 s on, 5 s apart, falling past the goal at
///    1–9.81 m/s², 0.1–0.8 m clear of the body's bounding sphere there;
/// 3. the same body, and one piece dropped from 4–8 m straight onto its goal (0–0.3 m off
///    its centre) at 0.1–1 m/s², from 15 s on: the body must get out of its way.
///
/// Every body must arrive (at rest at its goal, once the movers have passed or are away)
/// without any contact. Its force is limited to twice what the field asks for, or,
/// `unlimited` (the `unlimited` family: the same scenes), not at all, as
/// `ActuatorLimits::default()` has it.
pub(super) fn moving(rng: &mut StdRng, seed: u64, unlimited: bool) -> Scene {
    let kind = Kind::random(rng);
    let rotation = if kind == Kind::Ball {
        Quat::IDENTITY
    } else {
        yaw(rng)
    };
    let start = Vec3::new(0.0, 0.0, -rng.random_range(5.0..8.0));
    let goal = Vec3::new(0.0, 0.0, rng.random_range(4.0..7.0));
    let (start, movers, arrive_after) = match seed % 4 {
        0 => {
            let (amplitude, speed) = (rng.random_range(2.0..4.0f32), rng.random_range(0.1..0.3));
            let mover = Mover {
                shape: MoverShape::Cuboid(Vec3::new(0.5, 1.0, 0.2)),
                motion: Motion::Patrol {
                    centre: Vec3::new(0.0, 0.0, rng.random_range(-2.0..2.0)),
                    axis: Vec3::X,
                    amplitude,
                    period: std::f32::consts::TAU * amplitude / speed,
                    phase: rng.random_range(0.0..std::f32::consts::TAU),
                },
            };
            (start, vec![mover], 0.0)
        }
        1 => {
            let amplitude = rng.random_range(3.0..5.0f32);
            let period = rng.random_range(60.0..120.0);
            let mover = Mover {
                shape: MoverShape::Ball(rng.random_range(0.3..0.6)),
                motion: Motion::Patrol {
                    centre: goal,
                    axis: Vec3::X,
                    amplitude,
                    period,
                    phase: rng.random_range(0.0..std::f32::consts::TAU),
                },
            };
            // It must hold its goal through a whole beat: the guard passes it twice.
            (start, vec![mover], period)
        }
        2 => debris_past(rng, kind, goal),
        _ => debris_onto(rng, goal),
    };
    // Force limited to twice what the field asks for: debris falling faster than that
    // cannot be outrun, only stepped aside from (SPEC §11, passing movers).
    let mut guided = body("body".into(), kind, start, goal, rotation);
    if !unlimited {
        guided.limits = Some(LimitsSpec {
            max_force: Some(2.0 * TUNING.max_accel * kind.total_mass()),
            max_torque: None,
        });
    }
    let name = if unlimited { "unlimited" } else { "moving" };
    let mut scene = finish(scenario(format!("{name} {seed}"), vec![guided], Vec::new()));
    scene.movers = movers;
    scene.arrive_after = arrive_after;
    scene
}

/// Two to four pieces of debris falling past `goal` (the `moving` family's third kind):
/// the body's start, the debris, and when arrival counts.
fn debris_past(rng: &mut StdRng, kind: Kind, goal: Vec3) -> (Vec3, Vec<Mover>, f32) {
    let count = rng.random_range(2..=4);
    let mut last = 0.0f32;
    // Each piece on its own side, so that none falls onto another still waiting
    // (a collision between them throws one at the body within a step, which
    // nothing can foresee).
    let base = rng.random_range(0.0..std::f32::consts::TAU);
    let debris = (0..count)
        .map(|k| {
            let radius = rng.random_range(0.1..0.3f32);
            let gap = kind.radius() + radius + rng.random_range(0.1..0.8);
            let angle = base + std::f32::consts::TAU * k as f32 / count as f32;
            let accel = rng.random_range(1.0..9.81f32);
            // Dropped from rest 4–8 m above, one after another, once the body
            // holds its goal (it arrives in about 10 s).
            let height = rng.random_range(4.0..8.0f32);
            let release = 15.0 + 5.0 * k as f32;
            last = last.max(release + (2.0 * height / accel).sqrt());
            Mover {
                shape: MoverShape::Ball(radius),
                motion: Motion::Falling {
                    start: goal + Vec3::new(angle.cos() * gap, height, angle.sin() * gap),
                    release,
                    accel,
                },
            }
        })
        .collect();
    (
        goal - Vec3::Z * rng.random_range(1.0..2.0),
        debris,
        last + 2.0,
    )
}

/// One piece of debris falling onto `goal` (the fourth kind).
fn debris_onto(rng: &mut StdRng, goal: Vec3) -> (Vec3, Vec<Mover>, f32) {
    let height = rng.random_range(4.0..8.0f32);
    let accel = rng.random_range(0.1..1.0f32);
    let angle = rng.random_range(0.0..std::f32::consts::TAU);
    let off = rng.random_range(0.0..0.3) * Vec3::new(angle.cos(), 0.0, angle.sin());
    let release = 15.0;
    let mover = Mover {
        shape: MoverShape::Ball(rng.random_range(0.1..0.3)),
        motion: Motion::Falling {
            start: goal + off + Vec3::Y * height,
            release,
            accel,
        },
    };
    let fall = release + (2.0 * (height + 4.0) / accel).sqrt();
    (
        goal - Vec3::Z * rng.random_range(1.0..2.0),
        vec![mover],
        fall,
    )
}
