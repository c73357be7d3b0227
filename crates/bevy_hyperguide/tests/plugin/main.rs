//! The bevy plugin's tests, in one binary: headless `MinimalPlugins` apps with a manual
//! time step, as bevy_rapier's and avian's own tests run.

mod bevy_plugin;
mod bevy_truss;
mod defects;
