//! Goals that cannot be reached (the `blocked` family): success there is not arriving but
//! saying so, without touching anything and without escaping for ever.

use glam::{Quat, Vec3};
use rand::Rng;
use rand::rngs::StdRng;

use super::Scene;
use super::build::{Kind, body, finish, plate, scenario, yaw};
use hyperguide_rapier::scenario::{BodySpec, ObstacleSpec};

/// One of four, by seed:
///
/// 0. the goal inside a fixed box 0.8–2 m across;
/// 1. the goal against a wall, the body's shape there cutting into it;
/// 2. two bodies whose goals overlap (centres 0–0.3 m apart), coming from opposite sides;
/// 3. a ball shut in a closed cage of six plates, its goal outside: nothing blocks the goal
///    itself, and no route leads there.
pub(super) fn blocked(rng: &mut StdRng, seed: u64) -> Scene {
    let kind = Kind::random(rng);
    let start_at = |rng: &mut StdRng| {
        let direction = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-0.5..0.5),
            rng.random_range(-1.0..1.0),
        )
        .try_normalize()
        .unwrap_or(Vec3::X);
        direction * rng.random_range(5.0..8.0)
    };
    let rotation = |rng: &mut StdRng| {
        if kind == Kind::Ball {
            Quat::IDENTITY
        } else {
            yaw(rng)
        }
    };
    let (bodies, obstacles) = match seed % 4 {
        0 => {
            let half = Vec3::new(
                rng.random_range(0.4..1.0),
                rng.random_range(0.4..1.0),
                rng.random_range(0.4..1.0),
            );
            let inside = half
                * Vec3::new(
                    rng.random_range(-0.8..0.8),
                    rng.random_range(-0.8..0.8),
                    rng.random_range(-0.8..0.8),
                );
            let start = start_at(rng);
            let goal_rotation = rotation(rng);
            (
                vec![body("body".into(), kind, start, inside, goal_rotation)],
                vec![plate("box", Vec3::ZERO, Quat::IDENTITY, half)],
            )
        }
        1 => {
            // A wall in the plane z = 0; the goal's centre 0–0.2 m in front of it, so a
            // 0.3 m ball, a beam or a capsule there cuts into it.
            let goal = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.0..0.2),
            );
            let start = Vec3::new(0.0, 0.0, rng.random_range(5.0..8.0));
            let goal_rotation = rotation(rng);
            (
                vec![body("body".into(), kind, start, goal, goal_rotation)],
                vec![plate(
                    "wall",
                    Vec3::new(0.0, 0.0, -0.05),
                    Quat::IDENTITY,
                    Vec3::new(3.0, 3.0, 0.05),
                )],
            )
        }
        2 => {
            let other = Kind::random(rng);
            let offset = Vec3::new(rng.random_range(0.0..0.3), 0.0, 0.0);
            let start = start_at(rng);
            let (first, second) = (rotation(rng), rotation(rng));
            (
                vec![
                    body("a".into(), kind, start, -0.5 * offset, first),
                    body("b".into(), other, -start, 0.5 * offset, second),
                ],
                Vec::new(),
            )
        }
        _ => caged(rng, start_at),
    };
    let mut scene = finish(scenario(format!("blocked {seed}"), bodies, obstacles));
    scene.unreachable = true;
    scene.goals_blocked = seed % 4 != 3;
    scene
}

/// A ball shut in a closed cage of six plates (0.9–1.5 m inside), its goal outside.
fn caged(
    rng: &mut StdRng,
    start_at: impl Fn(&mut StdRng) -> Vec3,
) -> (Vec<BodySpec>, Vec<ObstacleSpec>) {
    let (half, thickness) = (rng.random_range(0.9..1.5f32), 0.05);
    let cage = [Vec3::X, Vec3::Y, Vec3::Z]
        .into_iter()
        .flat_map(|axis| [axis, -axis])
        .enumerate()
        .map(|(i, side)| {
            let extents = Vec3::splat(half + 2.0 * thickness) - side.abs() * half;
            plate(
                &format!("cage {i}"),
                side * (half + thickness),
                Quat::IDENTITY,
                extents,
            )
        })
        .collect();
    let goal = start_at(rng);
    let ball = body("ball".into(), Kind::Ball, Vec3::ZERO, goal, Quat::IDENTITY);
    (vec![ball], cage)
}
