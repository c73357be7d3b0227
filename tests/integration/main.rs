//! The facade's end-to-end tests, in one binary: the truss through the `hyperguide`
//! facade, and the truss demo in a real window. The adapter's and the plugin's own tests
//! live beside their crates.

mod truss;
mod window;
