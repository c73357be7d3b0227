//! The facade's end-to-end tests, in one binary: the truss through the `hyperguide`
//! facade, the examples headless, and the demos in a real window. The adapter's and the plugin's own tests
//! live beside their crates.

mod examples;
mod layout;
mod quick_start;
mod truss;
mod window;
