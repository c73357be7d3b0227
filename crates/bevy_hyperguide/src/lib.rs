//! # bevy_hyperguide
//!
//! Collision-free potential-field guidance for bevy 0.19 and bevy_rapier3d 0.36: the
//! hyperbolic well, the attitude potential and the pair barriers of
//! [hyperguide](https://github.com/hyperguide/hyperguide), as a plugin.
//!
//! `use bevy_hyperguide::prelude::*;` brings the plugin, the components, the messages,
//! the telemetry and the core types a game needs (gains, tuning, limits, barrier, goals).
//!
//! | item | what |
//! |---|---|
//! | [`HyperguidePlugin`] | builder-style: schedule, default gains, limits, barrier |
//! | [`HyperguideSystems`] | `Follow → Register → Guide → Publish`, between rapier's sync and step |
//! | [`GuidanceGoal`] | marks an entity guided, with its goal pose and its motion |
//! | [`GoalFollows`] | ties the goal to a pose in another entity's frame: follow, formations |
//! | [`GuidancePath`] | flies a path of waypoints without stopping at the corners, then holds or loops |
//! | [`DockWith`] | docks with a port on another entity's body, along a corridor |
//! | [`GuidanceGains`], [`GuidanceLimits`], [`GravityCompensation`], [`GuidancePriority`] | optional per entity |
//! | [`GuidanceSettings`] | safety, escape, deflection and tolerances, changed while the game runs |
//! | [`IgnoredByGuidance`] | marks colliders the guidance leaves out |
//! | [`GuidanceStatus`] | on every guided entity: its phase, errors and flags after the last step |
//! | [`GuidanceTelemetry`] | the latest step report, with entities |
//! | [`BodyConverged`], [`BodyStalled`], [`GoalBlocked`], [`GuidanceDropped`], [`GuidanceRejected`], [`FollowTargetLost`], [`BodyDocked`] | messages, and entity events for observers (`On<BodyConverged>`) |
//! | [`HyperguideDebugPlugin`] | goal ghosts, commanded-acceleration arrows, the closest pair |
//! | `ScenarioPlugins` | a whole scenario: bevy_rapier, the guidance and the entities (the `scenario` feature) |
//!
//! The plugin calls the rapier adapter's `Guidance::step` on bevy_rapier's own rapier
//! sets, after `PhysicsSet::SyncBackend` (so after bevy_rapier has applied `ExternalForce`)
//! and before `PhysicsSet::StepSimulation`: one implementation of the physics for bevy and
//! pure-rapier users. It works with every `TimestepMode` and headless under
//! `MinimalPlugins`. With `TimestepMode::Interpolated`, bevy_rapier may run several
//! physics steps in one frame (or none); the guidance commands once per frame, holds that
//! command for all of them, and advances its clock by their total.
//!
//! ## Layout
//!
//! | file | what |
//! |---|---|
//! | `plugin.rs` | [`HyperguidePlugin`], its settings and system sets |
//! | `state.rs` | [`GuidanceState`], and the docking's bookkeeping |
//! | `systems/` | the systems by job: follow, register, dock, guide, publish |
//! | `components.rs`, `follow.rs`, `docking.rs` | what a user puts on an entity |
//! | `telemetry.rs` | the telemetry resource and the messages |
//! | `debug.rs` | the gizmos |
//! | `scenario.rs` | scenario files as bevy entities |

pub mod prelude;

mod components;
mod debug;
mod docking;
mod follow;
mod path;
mod plugin;
#[cfg(feature = "scenario")]
mod scenario;
mod state;
mod systems;
mod telemetry;

pub use components::{
    GravityCompensation, GuidanceGains, GuidanceGoal, GuidanceInfluence, GuidanceLimits,
    GuidancePhase, GuidancePriority, GuidanceStatus, IgnoredByGuidance,
};
pub use debug::{HyperguideDebugPlugin, HyperguideGizmos};
pub use docking::DockWith;
pub use follow::GoalFollows;
pub use hyperguide_rapier::PathHeading;
pub use path::GuidancePath;
pub use plugin::{HyperguidePlugin, HyperguideSystems};
#[cfg(feature = "scenario")]
pub use scenario::{
    ScenarioAsset, ScenarioAssetPlugin, ScenarioEntities, ScenarioLoader, ScenarioPlugin,
    ScenarioPlugins, ScenarioResource, ScenarioScene, ScenarioSceneEntities, spawn_scenario,
};
pub use state::{GuidanceSettings, GuidanceState, SharedObstacleFilter};
pub use telemetry::{
    BodyConverged, BodyDocked, BodyStalled, FollowTargetLost, GoalBlocked, GuidanceDropped,
    GuidanceRejected, GuidanceTelemetry, WaypointReached,
};
