//! The plugin's systems, by job, in the order [`HyperguideSystems`](crate::HyperguideSystems)
//! runs them.
//!
//! | set | file | what |
//! |---|---|---|
//! | `Follow` | `follow.rs`, `paths.rs` | followed goals from their targets; goals along paths |
//! | `Register` | `settings.rs`, `register.rs`, `dock.rs` | settings changed at run time and ignored colliders; new, changed and removed goals; dockings |
//! | `Guide` | `guide.rs` | the guidance's step |
//! | `Publish` | `publish.rs` | the telemetry and the messages |

mod dock;
mod follow;
mod guide;
mod paths;
mod publish;
mod register;
mod settings;

pub(crate) use dock::dock_entities;
pub(crate) use follow::follow_targets;
pub(crate) use guide::guide;
pub(crate) use paths::follow_paths;
pub(crate) use publish::publish;
pub(crate) use register::register_goals;
pub(crate) use settings::{apply_settings, ignore_colliders};
