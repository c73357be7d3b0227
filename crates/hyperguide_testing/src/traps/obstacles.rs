//! Static traps: a wall across the way, a cup around the goal, clutter.

use std::f32::consts::{PI, TAU};

use glam::{Quat, Vec3};
use hyperguide_rapier::Escape;
use hyperguide_rapier::scenario::{ObstacleSpec, PoseSpec, ShapeSpec};
use rand::Rng;
use rand::rngs::StdRng;

use super::Scene;
use super::build::{BARRIER, Kind, body, finish, plate, scenario, yaw};

/// A flat plate 2–8 m across, square to the path, with the approach offset from 0 (exactly
/// symmetric in every fourth seed) to ± the half-width.
pub(super) fn wall(rng: &mut StdRng, seed: u64) -> Scene {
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
pub(super) fn cup(rng: &mut StdRng, seed: u64) -> Scene {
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
pub(super) fn clutter(rng: &mut StdRng, seed: u64) -> Scene {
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

/// One to four beams (3 m, flying end-on) crossing a 3 × 3 field of fixed pillars 1–1.5 m
/// square and 4 m tall, 0.8–1.2 m apart: each beam's lane runs through a row of gaps, or
/// past the field's side as close as a gap's half, so that the beam passes only end-on
/// (its bounding sphere, 1.5 m in radius, does not). Starts are up to 0.15 m off the
/// lane's centre and 0.3 m off in height.
pub(super) fn pillars(rng: &mut StdRng, seed: u64) -> Scene {
    let width = rng.random_range(1.0..1.5f32);
    let gap = rng.random_range(0.8..1.2f32);
    let pitch = width + gap;
    let mut obstacles = Vec::new();
    for i in -1..=1 {
        for j in -1..=1 {
            obstacles.push(plate(
                &format!("pillar {}", obstacles.len()),
                Vec3::new(i as f32 * pitch, 0.0, j as f32 * pitch),
                Quat::IDENTITY,
                Vec3::new(0.5 * width, 2.0, 0.5 * width),
            ));
        }
    }
    let mut lanes = [-1.5f32, -0.5, 0.5, 1.5];
    for i in (1..lanes.len()).rev() {
        lanes.swap(i, rng.random_range(0..=i));
    }
    let count = rng.random_range(1..=4usize);
    let bodies = lanes[..count]
        .iter()
        .enumerate()
        .map(|(k, &lane)| {
            let x = lane * pitch;
            let off = Vec3::new(
                rng.random_range(-0.15..0.15),
                rng.random_range(-0.3..0.3),
                0.0,
            );
            // A beam is long along its local z: end-on along the lane.
            body(
                format!("beam {k}"),
                Kind::Beam,
                Vec3::new(x, 0.0, -8.0) + off,
                Vec3::new(x, 0.0, 8.0),
                Quat::IDENTITY,
            )
        })
        .collect();
    let mut scenario = scenario(format!("pillars {seed}"), bodies, obstacles);
    scenario.description = format!("{count} beams, gaps {gap:.2} m");
    finish(scenario)
}
