//! The built-in seven-beam Warren truss (SPEC §7), the paper's numerical result.

use glam::{Mat3, Quat, Vec3};
use hyperguide_field::{AngularDamping, AngularWeight, AttractiveShape, Barrier, Gains};

use super::{BodySpec, GainsSpec, LimitsSpec, MassSpec, PoseSpec, Scenario, ShapeSpec};

/// The closest pair of beams in the assembled truss is this far apart, m (SPEC §7, from an
/// independent distance library). It exceeds the barrier's `d0 = 0.3 m`, so the goals do
/// not repel each other and the minimum of `W` is exactly the assembled truss.
pub const TRUSS_CLOSEST_GOAL_SEPARATION: f32 = 0.327;

/// The damping ratio of the beams' attitude loop about each principal axis (SPEC §3).
const TRUSS_ATTITUDE_DAMPING_RATIO: f32 = 1.0;

const HEIGHT: f32 = 3.464;

/// The truss members, as node pairs, in the order the beams start from left to right.
const MEMBERS: [(&str, [f32; 2], [f32; 2]); 7] = [
    ("B0B1", [0.0, 0.0], [4.0, 0.0]),
    ("B1B2", [4.0, 0.0], [8.0, 0.0]),
    ("T0T1", [2.0, HEIGHT], [6.0, HEIGHT]),
    ("B0T0", [0.0, 0.0], [2.0, HEIGHT]),
    ("T0B1", [2.0, HEIGHT], [4.0, 0.0]),
    ("B1T1", [4.0, 0.0], [6.0, HEIGHT]),
    ("T1B2", [6.0, HEIGHT], [8.0, 0.0]),
];

/// The seven-beam truss: 3 × 0.2 × 0.2 m, 10 kg beams starting parallel to the z-axis at
/// `(-2 + 2k, -10, 0)` and assembling into a planar Warren truss of three equilateral
/// triangles with 4 m node spacing, each beam centred on its member and 0.5 m short of
/// the nodes.
///
/// # Gains, and why
///
/// The specific form of SPEC §7 (`λv = 1`, `λω = I/m`), known to assemble the truss:
///
/// | gain | value | why |
/// |---|---|---|
/// | `a_max = λp` | 0.02 m/s² | gentle, like the paper's thruster-scale accelerations |
/// | `v_coast = λp/λ` | 0.15 m/s | 10 m in about a minute, then a long braking phase |
/// | `ℓ` | 4.5 m | `4 v_coast²/a_max`: critically damped, so no beam overshoots into another |
/// | `λq` | 0.02 m²/s² | turns a beam 90° within the translation's time scale |
/// | `K` | `ζ = 1` per principal axis | critically damps the turn about every axis: `κ ≈ 0.23` 1/s about the transverse axes, `≈ 2.4` 1/s about the long one (one `κ = 0.12` left the roll at `ζ ≈ 0.05`, ringing for minutes) |
/// | FIRAS `d0`, `k` | 0.3 m, 0.002 m⁴/s² | `d0` below the assembled 0.327 m gap, so goals do not interact |
/// | `max_force` | 1 N (0.1 m/s²) | twice the peak the prototype needed; a hard bound the tests check |
/// | `max_torque` | 1 N·m | well above the attitude law's needs |
#[must_use]
pub fn truss() -> Scenario {
    let beam_half_extents = Vec3::new(0.1, 0.1, 1.5);
    let bodies = MEMBERS
        .iter()
        .enumerate()
        .map(|(k, &(name, a, b))| {
            let (a, b) = (Vec3::new(a[0], a[1], 0.0), Vec3::new(b[0], b[1], 0.0));
            // The beam's long axis is its local z: identity at the start, along the member
            // at the goal, with its local y normal to the truss plane so that every cross
            // section sits square to the plane (which gives the 0.327 m closest gap).
            let along = (b - a).normalize();
            let goal_rotation =
                Quat::from_mat3(&Mat3::from_cols(Vec3::Z.cross(along), Vec3::Z, along));
            BodySpec {
                name: name.to_owned(),
                shape: ShapeSpec::Cuboid {
                    half_extents: beam_half_extents,
                },
                mass: MassSpec::Total(10.0),
                start: PoseSpec {
                    position: Vec3::new(-2.0 + 2.0 * k as f32, -10.0, 0.0),
                    rotation: Quat::IDENTITY,
                },
                velocity: Vec3::ZERO,
                angular_velocity: Vec3::ZERO,
                goal: PoseSpec {
                    position: 0.5 * (a + b),
                    rotation: goal_rotation,
                },
                gains: None,
                limits: None,
                gravity_compensation: false,
            }
        })
        .collect();
    let gains = GainsSpec::Raw(Gains {
        position_gain: 0.02,
        velocity_weight: 1.0,
        damping: 0.02 / 0.15,
        shape: AttractiveShape::Hyperbolic {
            smoothing_length: 4.5,
        },
        attitude_gain: 0.02,
        angular_weight: AngularWeight::SpecificInertia,
        angular_damping: AngularDamping::Ratio(TRUSS_ATTITUDE_DAMPING_RATIO),
    });
    let barrier = Barrier::Firas {
        strength: 0.002,
        influence: 0.3,
    };
    Scenario {
        description: "Seven 3 m beams assemble into a Warren truss (Badawy & McInnes, SPEC §7)."
            .to_owned(),
        duration: 300.0,
        limits: LimitsSpec {
            max_force: Some(1.0),
            max_torque: Some(1.0),
        },
        ..Scenario::new("truss", gains, barrier, bodies)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::Pose;
    use rapier3d::parry::query;
    use rapier3d::parry::shape::Cuboid;

    /// The assembled truss's closest gap, measured with parry, is SPEC §7's 0.327 m, and it
    /// exceeds `d0`, so the goals do not repel each other.
    #[test]
    fn assembled_truss_has_the_specified_closest_gap() {
        let scenario = truss();
        let poses: Vec<_> = scenario
            .bodies
            .iter()
            .map(|b| {
                let ShapeSpec::Cuboid { half_extents } = b.shape else {
                    unreachable!()
                };
                (
                    Pose::from_parts(b.goal.position, b.goal.rotation),
                    Cuboid::new(half_extents),
                )
            })
            .collect();
        let mut closest = f32::INFINITY;
        for (i, (p1, s1)) in poses.iter().enumerate() {
            for (p2, s2) in &poses[i + 1..] {
                closest = closest.min(query::distance(p1, s1, p2, s2).unwrap());
            }
        }
        assert!(
            (closest - TRUSS_CLOSEST_GOAL_SEPARATION).abs() < 1e-3,
            "closest gap {closest} m"
        );
        assert!(closest > scenario.barrier.influence());
    }

    #[test]
    fn truss_starts_parallel_to_z_apart_and_far_from_goals() {
        let scenario = truss();
        for (i, b) in scenario.bodies.iter().enumerate() {
            assert_eq!(b.start.rotation * Vec3::Z, Vec3::Z);
            assert!(
                b.start.position.distance(b.goal.position) >= 10.0,
                "{}",
                b.name
            );
            for other in &scenario.bodies[i + 1..] {
                assert!(b.start.position.distance(other.start.position) - 0.2 >= 1.0);
            }
        }
    }
}
