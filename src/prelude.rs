//! What a program needs, in one import: `use hyperguide::prelude::*;`.
//!
//! The core types (goals, states, gains from physical targets, limits, the barrier), the
//! rapier adapter's `Guidance` with its settings and report (feature `rapier`), and the
//! bevy plugin's prelude (feature `bevy`).

#[cfg(feature = "bevy")]
pub use bevy_hyperguide::prelude::*;
pub use hyperguide_field::{
    ActuatorLimits, Barrier, BodyState, Deflection, Gains, Goal, ParameterError, Safety, Tuning,
};
#[cfg(feature = "rapier")]
pub use hyperguide_rapier::{
    BodyReport, BodySettings, Escape, GoalBlock, Guidance, GuidanceConfig, GuidanceError,
    StallReason, StepReport, Tolerances,
};
