//! 50 seeded random scenes of 5–20 bodies of mixed shapes that trade places across a ring,
//! through each other's paths and past static obstacles: no contact at any step, and every
//! scene either converges or reports a stall.

use hyperguide_testing as common;

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, Tuning};
use hyperguide_rapier::scenario::{
    BodySpec, GainsSpec, MassSpec, ObstacleSpec, PoseSpec, Scenario, ShapeSpec,
};
use rand::{Rng, SeedableRng, rngs::StdRng};

const RING_RADIUS: f32 = 6.0;

fn random_rotation(rng: &mut StdRng) -> Quat {
    let axis = hyperguide_testing::random_axis(rng);
    Quat::from_axis_angle(axis, rng.random_range(0.0..std::f32::consts::PI))
}

/// A shape at most 0.8 m across, so that ring neighbours (≥ 1.8 m apart) and their goals
/// stay farther apart than `d0`.
fn random_shape(rng: &mut StdRng, kind: usize) -> ShapeSpec {
    match kind % 4 {
        0 => ShapeSpec::Cuboid {
            half_extents: Vec3::new(
                rng.random_range(0.1..0.4),
                rng.random_range(0.1..0.25),
                rng.random_range(0.1..0.25),
            ),
        },
        1 => ShapeSpec::Ball {
            radius: rng.random_range(0.15..0.35),
        },
        2 => ShapeSpec::Capsule {
            half_height: rng.random_range(0.1..0.25),
            radius: rng.random_range(0.1..0.15),
        },
        _ => {
            let s = rng.random_range(0.2..0.35);
            ShapeSpec::ConvexHull {
                points: vec![
                    Vec3::new(s, 0.0, 0.0),
                    Vec3::new(-s, 0.0, 0.0),
                    Vec3::new(0.0, s, 0.0),
                    Vec3::new(0.0, -0.6 * s, 0.0),
                    Vec3::new(0.0, 0.0, s),
                    Vec3::new(0.2 * s, 0.1 * s, -s),
                ],
            }
        }
    }
}

/// Bodies evenly spaced on a ring, each sent across it to a shuffled far slot, with one to
/// three static obstacles near the middle, where the paths cross.
pub fn random_scene(seed: u64) -> Scenario {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = rng.random_range(5..=20);
    let slot = |i: usize| {
        let angle = std::f32::consts::TAU * i as f32 / n as f32;
        Vec3::new(RING_RADIUS * angle.cos(), RING_RADIUS * angle.sin(), 0.0)
    };
    // Each body goes to the slot opposite, shifted by a random offset of up to n/4.
    let shift = n / 2 + rng.random_range(0..=n / 4);
    let bodies = (0..n)
        .map(|i| BodySpec {
            name: format!("body{i}"),
            shape: random_shape(&mut rng, i),
            mass: MassSpec::Total(rng.random_range(1.0..10.0)),
            start: PoseSpec {
                position: slot(i) + Vec3::Z * rng.random_range(-0.3..0.3),
                rotation: random_rotation(&mut rng),
            },
            velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            goal: PoseSpec {
                position: slot((i + shift) % n),
                rotation: random_rotation(&mut rng),
            },
            gains: None,
            limits: None,
            gravity_compensation: false,
        })
        .collect();
    // Obstacles 120° apart at 1.5–2.5 m from the centre, so that they never overlap.
    let base = rng.random_range(0.0..std::f32::consts::TAU);
    let obstacles = (0..rng.random_range(1..=3))
        .map(|k| {
            let angle = base + std::f32::consts::TAU * k as f32 / 3.0;
            ObstacleSpec {
                name: format!("obstacle{k}"),
                shape: if k % 2 == 0 {
                    ShapeSpec::Ball { radius: 0.4 }
                } else {
                    ShapeSpec::Cuboid {
                        half_extents: Vec3::new(0.3, 0.3, 1.0),
                    }
                },
                pose: PoseSpec {
                    position: Vec3::new(angle.cos(), angle.sin(), 0.0) * rng.random_range(1.5..2.5),
                    rotation: Quat::IDENTITY,
                },
            }
        })
        .collect();
    let gains = GainsSpec::Tuning(Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        max_angular_accel: 0.5,
        coast_angular_speed: 0.5,
        reference_specific_inertia: None,
    });
    let barrier = Barrier::Firas {
        strength: 0.01,
        influence: 0.5,
    };
    Scenario {
        duration: 150.0,
        obstacles,
        ..Scenario::new(format!("random-{seed}"), gains, barrier, bodies)
    }
}

#[test]
fn random_scenes_never_touch_and_converge_or_report_a_stall() {
    let (mut converged, mut stalled) = (0, 0);
    let mut closest = f32::INFINITY;
    for seed in 0..50 {
        let scenario = random_scene(seed);
        let mut world = scenario.build().unwrap();
        let (mut min_distance, mut contacts, mut any_stall) = (f32::INFINITY, 0, false);
        let mut last = None;
        world.run_with(|this, report| {
            min_distance = min_distance.min(common::min_distance_near_pairs(&this.world, 0.5));
            contacts = contacts.max(common::active_contacts(&this.world));
            any_stall |= report.stalled;
            last = Some(report.converged);
        });
        assert!(
            min_distance > 0.0,
            "{}: contact ({min_distance} m)",
            scenario.name
        );
        assert_eq!(contacts, 0, "{}: rapier reported contacts", scenario.name);
        let done = last == Some(true);
        assert!(
            done || any_stall,
            "{}: {} bodies neither converged nor reported a stall",
            scenario.name,
            scenario.bodies.len()
        );
        converged += usize::from(done);
        stalled += usize::from(!done);
        closest = closest.min(min_distance);
    }
    eprintln!(
        "random scenes: {converged} converged, {stalled} stalled (reported), closest pass {closest} m"
    );
    // Stalls are allowed when reported, but the field must usually find its way.
    assert!(converged >= 40, "only {converged} of 50 scenes converged");
}
