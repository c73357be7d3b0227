//! The facade's integration tests, in one binary.
//!
//! Each file under `tests/` would otherwise be its own binary linking its own copy of bevy
//! and rapier; one binary keeps the link time and the disk use of a CI run down.

mod common;

mod bevy_plugin;
mod bevy_truss;
mod candidates;
mod faults;
mod guidance;
mod properties;
mod random_scenes;
mod scenario_files;
mod truss;
mod window;
