//! # hyperguide
//!
//! Collision-free guidance of rigid bodies to goal poses with artificial potential fields:
//! a hyperbolic attractive well (bounded control far away, smooth at the goal), an
//! error-quaternion attitude potential, and pair barriers that couple translation and
//! rotation (Badawy & McInnes, *Robot Motion Planning using Hyperboloid Potential
//! Functions*, WCE 2007, with the errata of the project's `SPEC.md`).
//!
//! This facade re-exports the member crates:
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`field`] | `hyperguide_field` | the potential-field math, on plain glam |
//! | [`rapier`] | `hyperguide_rapier` | guidance of rapier bodies, scenarios (feature `rapier`, default) |
//! | [`bevy`] | `bevy_hyperguide` | the bevy plugin (feature `bevy`, default) |
//!
//! `use hyperguide::prelude::*;` brings what a program needs: the core types, the rapier
//! adapter's `Guidance` and its settings, and with the `bevy` feature the plugin's prelude.
//!
//! The `parallel` feature (off by default) lets the guidance measure pairs and evaluate
//! bodies on rayon's thread pool when `GuidanceConfig::parallel` is set, with the serial
//! results bit for bit.

pub mod prelude;

#[cfg(feature = "bevy")]
pub use bevy_hyperguide as bevy;
pub use hyperguide_field as field;
#[cfg(feature = "rapier")]
pub use hyperguide_rapier as rapier;

/// The README's examples, compiled and run as doctests so that they cannot drift.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
