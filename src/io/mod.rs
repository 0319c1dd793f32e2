//! Everything that reads or writes files: scenes, gradings (in `specimen::grading`), outputs.

pub mod fidelity;
pub mod lab_data;
pub mod output;
pub mod scene;
pub mod vtk;
