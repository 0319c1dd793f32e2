//! Everything that reads or writes files: scenes, gradings (in `specimen::grading`), outputs.

pub mod output;
pub mod scene;
