//! The rapier adapter's tests, in one binary: `cargo test -p hyperguide_rapier` exercises
//! `Guidance` and the scenarios without building bevy.

mod arrive;
mod blocked_goals;
mod candidates;
mod defects;
mod docking;
mod faults;
mod game_scenes;
mod guidance;
mod influence;
mod metrics;
mod moving_goals;
mod never_touch;
mod never_touch_crowds;
mod passing;
mod paths;
mod priorities;
mod properties;
mod quiet;
mod random_scenes;
mod scenario_files;
mod unlimited;
