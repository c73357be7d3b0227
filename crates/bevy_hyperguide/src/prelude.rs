//! What a bevy game needs, in one import: `use bevy_hyperguide::prelude::*;`.
//!
//! The plugin and its system sets, every component a user puts on an entity, the messages
//! and the telemetry, the debug gizmos, and the core types they take: goals, gains from
//! physical targets, actuator limits, the barrier, and the guidance's settings.

pub use hyperguide_field::{ActuatorLimits, Barrier, Gains, Goal, Tuning};
pub use hyperguide_rapier::{
    BodyReport, BodySettings, Deflection, DockingPhase, Escape, GoalBlock, GuidanceConfig, Safety,
    StallReason, StepReport, Tolerances,
};

pub use crate::{
    BodyConverged, BodyDocked, BodyStalled, DockWith, FollowTargetLost, GoalBlocked, GoalFollows,
    GravityCompensation, GuidanceDropped, GuidanceGains, GuidanceGoal, GuidanceInfluence,
    GuidanceLimits, GuidancePath, GuidancePhase, GuidancePriority, GuidanceRejected,
    GuidanceSettings, GuidanceState, GuidanceStatus, GuidanceTelemetry, HyperguideDebugPlugin,
    HyperguideGizmos, HyperguidePlugin, HyperguideSystems, IgnoredByGuidance, PathHeading,
    WaypointReached,
};
#[cfg(feature = "scenario")]
pub use crate::{
    ScenarioAsset, ScenarioAssetPlugin, ScenarioEntities, ScenarioPlugins, ScenarioResource,
    ScenarioScene, ScenarioSceneEntities,
};
