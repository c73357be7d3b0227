//! What a guidance is told: guidance-wide and per-body settings, and their validation.

use hyperguide_field::error::positive;
use hyperguide_field::{ActuatorLimits, Barrier, Deflection, Gains, Goal, ParameterError, Safety};
use rapier3d::dynamics::RigidBodyHandle;

use crate::error::{GuidanceError, ParameterScope};
use crate::escape::Escape;
use crate::neighbours::CandidateSearch;
use crate::separation::ObstacleModel;

/// When a body counts as arrived, at rest, or stalled.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "scenario", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "scenario", serde(deny_unknown_fields, default))]
pub struct Tolerances {
    /// Position error below which a body is at its goal, m.
    pub position: f32,
    /// Attitude error below which a body is at its goal, degrees.
    pub attitude_deg: f32,
    /// Speed relative to the goal below which a body is at rest, m/s.
    pub speed: f32,
    /// Angular speed below which a body is at rest, rad/s.
    pub angular_speed: f32,
    /// The window over which a body's progress is judged, s: a body an obstacle holds is
    /// stalled once its error has fallen by less than `stall_progress` (or a tenth of what
    /// is left to arrive, if less) since the checkpoint before last, one to two windows
    /// ago, and it has been stuck for 0.4 windows (SPEC §10). A body stuck for good is
    /// flagged within 2.4 windows of slowing below `stall_speed`.
    pub stall_time: f32,
    /// Only a body slower than this can be stalled, unless it is pushed back and losing
    /// ground, m/s: a body detouring around an obstacle makes no progress for a while but
    /// keeps moving. A body whose holder's witness point moves faster is not stuck either.
    pub stall_speed: f32,
    /// The least fall of a body's error over the window that counts as progress, in
    /// tolerances: the error is the larger of position error / `position` and attitude
    /// error / `attitude_deg`, so the judgement scales with the scene. With the defaults
    /// (a tenth of 1 cm over 5–10 s), a body closing at 0.2 mm/s or more is never
    /// stalled, however slowly it moves.
    pub stall_progress: f32,
}

impl Default for Tolerances {
    /// 1 cm and 0.5° (the truss criterion), at rest below 1 mm/s and 1 mrad/s; stalled
    /// below 1 cm/s when its error fell by less than a tenth of a tolerance over 5–10 s.
    fn default() -> Self {
        Self {
            position: 0.01,
            attitude_deg: 0.5,
            speed: 1e-3,
            angular_speed: 1e-3,
            stall_time: 5.0,
            stall_speed: 0.01,
            stall_progress: 0.1,
        }
    }
}

/// Per-body settings. [`Guidance::register`](super::Guidance::register) uses the
/// guidance's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySettings {
    /// The field's gains for this body.
    pub gains: Gains,
    /// Its actuator limits.
    pub limits: ActuatorLimits,
    /// Cancel gravity with `-m g · gravity_scale`, so the body does not fall (counted
    /// against `max_force`). Off by default.
    pub gravity_compensation: bool,
    /// Who gives way, between two guided bodies: each takes a share of their pair's safety
    /// requirement in proportion to its braking over its priority, and turns round the
    /// other (the deflection) in proportion to the other's priority. Equal priorities (the
    /// default, 1) share as the paper's law does; a body of priority 10 facing one of 1
    /// leaves most of the giving way to it. Finite and `> 0`.
    pub priority: f32,
    /// This body's influence distance `d0`, m: how far from an obstacle or another body
    /// the barrier starts to push it (`None`: the guidance's barrier's). A pair of guided
    /// bodies takes the larger of their two, so the pair still has one potential and `W`
    /// its proof (SPEC §5). Finite and `> 0`.
    pub influence: Option<f32>,
}

impl Default for BodySettings {
    /// The default gains and no actuator limits, without gravity compensation, at
    /// priority 1, with the guidance's influence distance.
    fn default() -> Self {
        Self {
            gains: Gains::default(),
            limits: ActuatorLimits::default(),
            gravity_compensation: false,
            priority: 1.0,
            influence: None,
        }
    }
}

impl BodySettings {
    /// The linear acceleration the actuators can give a body of `mass` beyond holding it
    /// up (`max_force / m`, less gravity when it is compensated), m/s²; infinite without
    /// a force limit.
    #[must_use]
    pub fn braking(&self, mass: f32, gravity: f32) -> f32 {
        let held = if self.gravity_compensation {
            gravity
        } else {
            0.0
        };
        (self.limits.max_force / mass - held).max(0.0)
    }

    /// Its influence distance under the guidance's `barrier`, m.
    #[must_use]
    pub fn influence_under(&self, barrier: &Barrier) -> f32 {
        self.influence.unwrap_or_else(|| barrier.influence())
    }
}

/// Guidance-wide settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuidanceConfig {
    /// The pair barrier; its influence distance `d0` decides which colliders are obstacles.
    pub barrier: Barrier,
    /// How separations are measured.
    pub obstacle_model: ObstacleModel,
    /// Arrival, rest and stall criteria.
    pub tolerances: Tolerances,
    /// The settings [`Guidance::register`](super::Guidance::register) gives a body.
    pub default_settings: BodySettings,
    /// How the pairs within `d0` are found.
    pub candidate_search: CandidateSearch,
    /// Read the bodies, rebuild the neighbour list, measure pairs, evaluate bodies and
    /// judge their progress on rayon's thread pool. Needs the `parallel` feature; the
    /// results are the serial ones, bit for bit.
    pub parallel: bool,
    /// The zero-work gyroscopic deflection that turns closing bodies around each other
    /// and around obstacles (on by default; [`Deflection::OFF`] for the paper's law).
    pub deflection: Deflection,
    /// The escape from traps: a route around static colliders that block the way, and a
    /// sidestep for a body other bodies hold (on by default; [`Escape::OFF`] for the
    /// paper's law).
    pub escape: Escape,
    /// The braking-aware safety filter that keeps every pair able to stop before its
    /// margin with the actuators it has (on by default; [`Safety::OFF`] for the barrier
    /// alone).
    pub safety: Safety,
}

impl GuidanceConfig {
    /// Checks the barrier, the candidate search, the default settings, the tolerances,
    /// the deflection, the escape, the safety filter and the parallel switch.
    ///
    /// # Errors
    /// [`GuidanceError::Parameter`] naming the bad field and value, or
    /// [`GuidanceError::ParallelUnavailable`].
    pub fn validate(&self) -> Result<(), GuidanceError> {
        self.barrier.validate().map_err(guidance_wide("barrier"))?;
        validate_settings(ParameterScope::Guidance, &self.default_settings)?;
        validate_search(self.candidate_search)?;
        self.tolerances
            .validate()
            .map_err(guidance_wide("tolerances"))?;
        self.deflection
            .validate()
            .map_err(guidance_wide("deflection"))?;
        self.escape.validate().map_err(guidance_wide("escape"))?;
        self.safety.validate().map_err(guidance_wide("safety"))?;
        validate_parallel(self.parallel)
    }
}

/// The error for a bad guidance-wide setting: `context` is the part it is in.
pub(super) fn guidance_wide(context: &'static str) -> impl Fn(ParameterError) -> GuidanceError {
    move |source| GuidanceError::Parameter {
        scope: ParameterScope::Guidance,
        context,
        source,
    }
}

impl Tolerances {
    /// Checks that every tolerance is finite and positive.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field.
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (field, value) in [
            ("position", self.position),
            ("attitude_deg", self.attitude_deg),
            ("speed", self.speed),
            ("angular_speed", self.angular_speed),
            ("stall_time", self.stall_time),
            ("stall_speed", self.stall_speed),
            ("stall_progress", self.stall_progress),
        ] {
            positive(field, value)?;
        }
        Ok(())
    }
}

pub(super) fn validate_parallel(parallel: bool) -> Result<(), GuidanceError> {
    if parallel && !cfg!(feature = "parallel") {
        return Err(GuidanceError::ParallelUnavailable);
    }
    Ok(())
}

pub(super) fn validate_goal(handle: RigidBodyHandle, goal: &Goal) -> Result<Goal, GuidanceError> {
    goal.validate().map_err(|source| GuidanceError::Parameter {
        scope: ParameterScope::Body(handle),
        context: "goal",
        source,
    })
}

pub(super) fn validate_search(search: CandidateSearch) -> Result<(), GuidanceError> {
    let CandidateSearch::NeighbourList { skin } = search else {
        return Ok(());
    };
    let source = if !skin.is_finite() {
        ParameterError::NotFinite {
            field: "skin",
            value: skin,
        }
    } else if skin < 0.0 {
        ParameterError::OutOfRange {
            field: "skin",
            value: skin,
            range: "[0, ∞)",
        }
    } else {
        return Ok(());
    };
    Err(guidance_wide("candidate_search")(source))
}

pub(super) fn validate_settings(
    scope: ParameterScope,
    settings: &BodySettings,
) -> Result<(), GuidanceError> {
    settings
        .gains
        .validate()
        .map_err(|source| GuidanceError::Parameter {
            scope,
            context: "gains",
            source,
        })?;
    settings
        .limits
        .validate()
        .map_err(|source| GuidanceError::Parameter {
            scope,
            context: "limits",
            source,
        })?;
    if let Some(influence) = settings.influence {
        positive("influence", influence).map_err(|source| GuidanceError::Parameter {
            scope,
            context: "settings",
            source,
        })?;
    }
    let priority = settings.priority;
    let source = if !priority.is_finite() {
        ParameterError::NotFinite {
            field: "priority",
            value: priority,
        }
    } else if priority <= 0.0 {
        ParameterError::NotPositive {
            field: "priority",
            value: priority,
        }
    } else {
        return Ok(());
    };
    Err(GuidanceError::Parameter {
        scope,
        context: "settings",
        source,
    })
}
