//! # hyperguide_rapier
//!
//! Collision-free potential-field guidance for rapier 0.35 rigid bodies.
//!
//! A [`Guidance`] holds the guided bodies (handle → goal, gains, limits). Once per
//! physics step, before `PhysicsPipeline::step`, [`Guidance::step`] finds every collider
//! within the barrier's influence distance `d0` of a guided body (through a neighbour list
//! built from rapier's broad-phase BVH), measures each pair exactly with parry, and applies the corrected
//! Eq. 15 of the paper as a force and a torque. The repulsion acts at the witness points,
//! so obstacles turn bodies as well as push them. Three additions, all on by default and
//! off with [`Deflection::OFF`], [`Escape::OFF`] and [`Safety::OFF`], make bodies arrive
//! and never touch: a zero-work gyroscopic [`Deflection`] that turns closing bodies around
//! each other with one handedness, an [`Escape`] that leads a body around static colliders
//! that block its way and sidesteps a jam of bodies, and a braking-aware [`Safety`] filter that keeps every pair able to
//! stop before its margin with the actuators it has.
//!
//! ```
//! use glam::{Quat, Vec3};
//! use hyperguide_field::Goal;
//! use hyperguide_rapier::{Guidance, GuidanceConfig};
//! use rapier3d::prelude::*;
//!
//! let mut world = PhysicsWorld::new();
//! world.gravity = Vec3::ZERO;
//! let (beam, _) = world.insert(RigidBodyBuilder::dynamic(), ColliderBuilder::cuboid(1.5, 0.1, 0.1));
//! let mut guidance = Guidance::new(GuidanceConfig::default())?;
//! guidance.register(&world.bodies, beam, Goal::at(Vec3::new(3.0, 0.0, 0.0), Quat::IDENTITY))?;
//! for _ in 0..60 * 60 {
//!     guidance.step_world(&mut world);
//!     world.step();
//! }
//! assert!(guidance.report().max_position_error() < 0.01);
//! # Ok::<(), hyperguide_rapier::GuidanceError>(())
//! ```
//!
//! The [`scenario`] module (the default `scenario` feature) describes whole scenes
//! (bodies, goals, obstacles, gains) in JSON or RON, builds them into a rapier world and
//! runs them headless; the seven-beam truss of the paper is built in.
//!
//! "SPEC §n" in these docs is a section of the project's spec,
//! [`docs/SPEC.md`](https://github.com/hyperguide/hyperguide/blob/main/docs/SPEC.md).
//!
//! ## Layout
//!
//! | module | what |
//! |---|---|
//! | `guidance/` | [`Guidance`] and its step, one file per stage: snapshot, docking, candidates, escape, pairs, bodies, totals |
//! | `docking` | docking at a port on another body: the corridor and the faces that may touch |
//! | `escape/` | the escape from static traps: line of sight, the route planner, sidesteps |
//! | `neighbours/` | the candidate search: the neighbour list over rapier's BVH, its ranges, rebuilds and tracking |
//! | `separation/` | exact (and superquadric) pair distances: the dispatcher, closed forms, cuboids, GJK, bounds |
//! | `parallel` | the one code path for serial and parallel evaluation |
//! | `path` | [`PathFollower`]: a goal that leads a body through waypoints |
//! | `report` | the step report |
//! | [`scenario`] | scene descriptions, files, and the one builder for rapier and bevy |

mod docking;
mod error;
mod escape;
mod guidance;
mod neighbours;
mod parallel;
mod path;
mod report;
#[cfg(feature = "scenario")]
pub mod scenario;
mod separation;

pub use docking::{Corridor, Docking, DockingPhase, DockingReport};
pub use error::{GuidanceError, ParameterScope};
pub use escape::Escape;
pub use guidance::{BodySettings, Guidance, GuidanceConfig, Tolerances, centre_of_mass_goal};
pub use hyperguide_field::{Deflection, Safety};
pub use neighbours::{CandidateSearch, ObstacleFilter};
pub use path::{PathFollower, PathHeading, PathStep};
pub use report::{
    BodyReport, ColliderPair, DropReason, DroppedBody, GoalBlock, Refusal, StallEvent, StallReason,
    StepReport,
};
pub use separation::ObstacleModel;
// For the benchmarks and the tests that check the models against each other.
#[doc(hidden)]
pub use separation::Separation;
