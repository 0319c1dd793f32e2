//! The test pipelines as single library calls: scene → specimen → rig → test → result, and
//! the files the scene's `[outputs]` ask for.

pub mod cyclic;
pub mod monotonic;

pub use cyclic::{CyclicRun, run_cyclic_scene, run_grid, ultimate_load, write_cyclic_outputs};
pub use monotonic::{MonotonicRun, run_monotonic_scene, write_monotonic_outputs};
