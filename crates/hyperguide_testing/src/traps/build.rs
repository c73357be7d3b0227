//! What the trap scenes are made of: the gains, the barrier, the body kinds, plates, and
//! the scene's finishing (its deadline).

use std::f32::consts::PI;

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, Tuning};
use hyperguide_rapier::scenario::{
    BodySpec, GainsSpec, MassSpec, ObstacleSpec, PoseSpec, Scenario, ShapeSpec,
};
use rand::Rng;
use rand::rngs::StdRng;

use super::Scene;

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

pub(super) const BARRIER: Barrier = Barrier::Firas {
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
    pub(super) fn random(rng: &mut StdRng) -> Self {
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

    pub(super) fn mass(self) -> MassSpec {
        MassSpec::Total(self.total_mass())
    }

    /// Its mass, kg.
    pub fn total_mass(self) -> f32 {
        match self {
            Self::Ball => 1.0,
            Self::Beam => 10.0,
            Self::Capsule => 2.0,
        }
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

pub(super) fn body(
    name: String,
    kind: Kind,
    start: Vec3,
    goal: Vec3,
    goal_rotation: Quat,
) -> BodySpec {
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

pub(super) fn plate(name: &str, centre: Vec3, rotation: Quat, half_extents: Vec3) -> ObstacleSpec {
    ObstacleSpec {
        name: name.to_owned(),
        shape: ShapeSpec::Cuboid { half_extents },
        pose: PoseSpec {
            position: centre,
            rotation,
        },
    }
}

pub(super) fn scenario(
    name: String,
    bodies: Vec<BodySpec>,
    obstacles: Vec<ObstacleSpec>,
) -> Scenario {
    Scenario {
        duration: 1.0,
        obstacles,
        ..Scenario::new(name, GainsSpec::Tuning(TUNING), BARRIER, bodies)
    }
}

pub(super) fn finish(scenario: Scenario) -> Scene {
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
        unreachable: false,
        goals_blocked: false,
        movers: Vec::new(),
        arrive_after: 0.0,
        alone: false,
    }
}

pub(super) fn yaw(rng: &mut StdRng) -> Quat {
    Quat::from_rotation_y(rng.random_range(-PI..PI))
}
