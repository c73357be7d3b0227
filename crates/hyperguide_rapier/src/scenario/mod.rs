//! Scenarios: one description of a scene for tests, benchmarks and demos.
//!
//! A [`Scenario`] lists bodies (shape, mass, start, goal, optional gains and limits),
//! static obstacles, and the guidance settings. It reads from and writes to JSON and RON
//! ([`Scenario::from_path`], [`Scenario::to_json`], [`Scenario::to_ron`]), rejects unknown
//! fields, and reports errors with the file, line, column and field. [`Scenario::build`]
//! turns it into a rapier world with its guidance, which runs headless.
//!
//! A minimal scenario file, in JSON:
//!
//! ```json
//! {
//!   "name": "two balls",
//!   "dt": 0.016666668,
//!   "duration": 60.0,
//!   "gains": { "tuning": { "max_accel": 0.5, "coast_speed": 0.5, "smoothing_length": 2.0,
//!              "max_angular_accel": 1.0, "coast_angular_speed": 0.5,
//!              "reference_specific_inertia": null } },
//!   "barrier": { "firas": { "strength": 0.01, "influence": 0.5 } },
//!   "bodies": [
//!     { "name": "a", "shape": { "ball": { "radius": 0.3 } }, "mass": { "total": 1.0 },
//!       "start": { "position": [-3, 0, 0] }, "goal": { "position": [3, 0, 0] } },
//!     { "name": "b", "shape": { "ball": { "radius": 0.3 } }, "mass": { "density": 1000.0 },
//!       "start": { "position": [3, 0.1, 0] }, "goal": { "position": [-3, 0, 0] } }
//!   ]
//! }
//! ```

mod build;
mod load;
mod truss;
mod validate;

use glam::{Quat, Vec3};
use hyperguide_field::{
    ActuatorLimits, Barrier, Deflection, Gains, ParameterError, Safety, Tuning,
};
use serde::{Deserialize, Serialize};

use crate::escape::Escape;
use crate::guidance::Tolerances;
use crate::separation::ObstacleModel;

pub use build::{
    ResolvedBody, ResolvedObstacle, ResolvedScenario, Run, ScenarioWorld, TrajectoryPoint,
};
pub use load::{BuildError, ScenarioError};
pub use truss::{TRUSS_CLOSEST_GOAL_SEPARATION, truss};

/// The version of the scenario format this build writes. Version 1 is the last
/// release's (and a file without `version`): its forms still load, with a warning where
/// one changed (`angular_damping` as a bare number).
pub const FORMAT_VERSION: u32 = 2;

/// A whole scene: bodies with goals, static obstacles, and the guidance settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The format version of the file it was read from ([`FORMAT_VERSION`]; 1, the last
    /// release's, when absent). Written, a scenario is always in this build's format.
    #[serde(
        default = "validate::last_release",
        deserialize_with = "validate::version",
        serialize_with = "validate::current_version"
    )]
    pub version: u32,
    /// A short name, used in reports.
    pub name: String,
    /// What the scenario shows.
    #[serde(default)]
    pub description: String,
    /// The physics step, s.
    #[serde(deserialize_with = "validate::positive")]
    pub dt: f32,
    /// How long to simulate, s.
    #[serde(deserialize_with = "validate::positive")]
    pub duration: f32,
    /// World gravity, m/s² (default zero: free space, as in the paper).
    #[serde(default, deserialize_with = "validate::finite_vec3")]
    pub gravity: Vec3,
    /// The default gains of every body.
    #[serde(deserialize_with = "validate::gains")]
    pub gains: GainsSpec,
    /// The default actuator limits of every body.
    #[serde(default, deserialize_with = "validate::limits")]
    pub limits: LimitsSpec,
    /// The pair barrier.
    #[serde(deserialize_with = "validate::barrier")]
    pub barrier: Barrier,
    /// How separations are measured (default exact).
    #[serde(default)]
    pub obstacle_model: ObstacleModel,
    /// Arrival, rest and stall criteria.
    #[serde(default, deserialize_with = "validate::tolerances")]
    pub tolerances: Tolerances,
    /// The gyroscopic deflection (default on).
    #[serde(default, deserialize_with = "validate::deflection")]
    pub deflection: Deflection,
    /// The escape from static traps (default on).
    #[serde(default, deserialize_with = "validate::escape")]
    pub escape: Escape,
    /// The braking-aware safety filter (default on).
    #[serde(default, deserialize_with = "validate::safety")]
    pub safety: Safety,
    /// The guided bodies; names must be unique.
    #[serde(deserialize_with = "validate::unique_bodies")]
    pub bodies: Vec<BodySpec>,
    /// Static obstacles (fixed bodies).
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}

impl Scenario {
    /// A scenario of `bodies` with these gains and barrier, and the defaults for the rest:
    /// 60 Hz for 60 s, no gravity, no actuator limits, exact separations, the default
    /// tolerances, deflection, escape and safety filter, no obstacles.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        gains: GainsSpec,
        barrier: Barrier,
        bodies: Vec<BodySpec>,
    ) -> Self {
        Self {
            version: FORMAT_VERSION,
            name: name.into(),
            description: String::new(),
            dt: 1.0 / 60.0,
            duration: 60.0,
            gravity: Vec3::ZERO,
            gains,
            limits: LimitsSpec::default(),
            barrier,
            obstacle_model: ObstacleModel::Exact,
            tolerances: Tolerances::default(),
            deflection: Deflection::default(),
            escape: Escape::default(),
            safety: Safety::default(),
            bodies,
            obstacles: Vec::new(),
        }
    }
}

/// Gains, as physical targets or in the paper's raw form.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum GainsSpec {
    /// `max_accel`, `coast_speed`, `smoothing_length` and their attitude analogues.
    Tuning(Tuning),
    /// `λp, λv, λ, λq, λω, κ` and the well's shape.
    Raw(Gains),
}

impl GainsSpec {
    /// The raw gains.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field.
    pub fn gains(&self) -> Result<Gains, ParameterError> {
        match self {
            Self::Tuning(tuning) => tuning.gains(),
            Self::Raw(gains) => gains.validate().map(|()| *gains),
        }
    }
}

/// Actuator limits; a missing limit means none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// The largest force, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force: Option<f32>,
    /// The largest torque, N·m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_torque: Option<f32>,
}

impl LimitsSpec {
    /// The limits, with `None` as no limit.
    #[must_use]
    pub fn limits(&self) -> ActuatorLimits {
        ActuatorLimits {
            max_force: self.max_force.unwrap_or(f32::INFINITY),
            max_torque: self.max_torque.unwrap_or(f32::INFINITY),
        }
    }
}

/// A collision shape, in the body's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A box with the given half-extents, m.
    Cuboid {
        /// Half-extents, m; each > 0.
        #[serde(deserialize_with = "validate::positive_vec3")]
        half_extents: Vec3,
    },
    /// A sphere.
    Ball {
        /// Radius, m.
        #[serde(deserialize_with = "validate::positive")]
        radius: f32,
    },
    /// A capsule along the body's y axis.
    Capsule {
        /// Half the length of the segment between the caps' centres, m.
        #[serde(deserialize_with = "validate::positive")]
        half_height: f32,
        /// Radius, m.
        #[serde(deserialize_with = "validate::positive")]
        radius: f32,
    },
    /// The convex hull of points (at least four, not all in one plane).
    ConvexHull {
        /// The points, m.
        #[serde(deserialize_with = "validate::hull_points")]
        points: Vec<Vec3>,
    },
}

impl ShapeSpec {
    /// The parry shape, or `None` for a convex hull that is not solid: fewer than four
    /// finite points, all in one plane (parry would build such a flat hull), or points
    /// parry cannot hull.
    #[must_use]
    pub fn shared_shape(&self) -> Option<rapier3d::geometry::SharedShape> {
        use rapier3d::geometry::SharedShape;
        if let Self::ConvexHull { points } = self
            && !validate::is_solid_hull(points)
        {
            return None;
        }
        Some(match self {
            Self::Cuboid { half_extents: h } => SharedShape::cuboid(h.x, h.y, h.z),
            Self::Ball { radius } => SharedShape::ball(*radius),
            Self::Capsule {
                half_height,
                radius,
            } => SharedShape::capsule_y(*half_height, *radius),
            Self::ConvexHull { points } => SharedShape::convex_hull(points)?,
        })
    }
}

/// The body's mass: total, or from the shape's volume and a density.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MassSpec {
    /// Total mass, kg.
    Total(#[serde(deserialize_with = "validate::positive")] f32),
    /// Density, kg/m³.
    Density(#[serde(deserialize_with = "validate::positive")] f32),
}

/// A pose: the body frame's origin and attitude (body to world).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position, m.
    #[serde(deserialize_with = "validate::finite_vec3")]
    pub position: Vec3,
    /// Attitude as `[x, y, z, w]` (default identity); normalised on reading, rejected if
    /// its norm is off by more than 1e-3.
    #[serde(default, deserialize_with = "validate::unit_quat")]
    pub rotation: Quat,
}

/// A guided body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// A unique name.
    pub name: String,
    /// Its collision shape.
    pub shape: ShapeSpec,
    /// Its mass.
    pub mass: MassSpec,
    /// Where it starts.
    pub start: PoseSpec,
    /// Its initial velocity, m/s.
    #[serde(default, deserialize_with = "validate::finite_vec3")]
    pub velocity: Vec3,
    /// Its initial angular velocity (world frame), rad/s.
    #[serde(default, deserialize_with = "validate::finite_vec3")]
    pub angular_velocity: Vec3,
    /// Its goal pose.
    pub goal: PoseSpec,
    /// Its own gains, replacing the scenario's.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "validate::optional_gains"
    )]
    pub gains: Option<GainsSpec>,
    /// Its own actuator limits, replacing the scenario's.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "validate::optional_limits"
    )]
    pub limits: Option<LimitsSpec>,
    /// Cancel gravity on this body.
    #[serde(default)]
    pub gravity_compensation: bool,
}

/// A static obstacle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// A name, for reports.
    pub name: String,
    /// Its shape.
    pub shape: ShapeSpec,
    /// Its pose.
    pub pose: PoseSpec,
}
