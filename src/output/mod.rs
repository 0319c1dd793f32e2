//! Every file the program writes: run outputs, tables, figures, caches and databases, through
//! one atomic writer and one output-folder type.

pub mod bundle;
pub mod calibration;
pub mod design;
pub mod ensemble;
pub mod files;
pub mod folder;
pub mod run;
pub mod run_database;
pub mod slurm;
pub mod sn;
pub mod study;
pub mod twin;
pub mod vtk;

pub use files::{write_file, write_file_atomic, write_json, write_svg};
pub use folder::OutputDir;
pub use run::{write_cyclic_outputs, write_monotonic_outputs};
