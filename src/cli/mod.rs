//! Command-line interface: one file per subcommand.

pub mod args;
pub mod backend;
pub mod bench;
pub mod calibrate;
pub mod design;
pub mod ensemble;
pub mod run;
pub mod sn;
pub mod study;
pub mod twin;

use clap::{Parser, Subcommand};

/// cemdem — virtual four-point-bending tests of cemented materials with bonded 2D DEM.
#[derive(Debug, Parser)]
#[command(name = "cemdem", version, about)]
pub struct Cli {
    /// Subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the test a scene file describes and write its outputs.
    Run(run::RunArgs),
    /// Measure nanoseconds per bonded contact-step and per particle-step.
    Bench(bench::BenchArgs),
    /// S–N points of a cyclic scene at several stress ratios.
    Sn(sn::SnArgs),
    /// Error against run time of a fidelity setting.
    Study(study::StudyArgs),
    /// Fit contact and Paris-law parameters to lab data (a campaign file).
    Calibrate(calibrate::CalibrateArgs),
    /// Austroads-style design-parameter table from ensemble or calibration outputs.
    Design(design::DesignArgs),
    /// Write index.html linking every figure of an output folder.
    Report(design::ReportArgs),
    /// Generate twin lab data (labelled as generated) at stated parameters.
    Twin(twin::TwinArgs),
    /// Run many independently packed specimens and the statistics of their scatter.
    Ensemble(ensemble::EnsembleArgs),
}

/// Runs `f` on a rayon pool of `threads` workers (0 = all cores).
pub fn with_threads<T: Send>(
    threads: usize,
    f: impl FnOnce() -> T + Send,
) -> Result<T, crate::error::Error> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::error::Error::Threads {
            threads,
            message: e.to_string(),
        })?;
    Ok(pool.install(f))
}

/// Loads a scene and checks that it describes a cyclic test (`what` names the command).
pub fn load_cyclic(
    path: &std::path::Path,
    what: &str,
) -> Result<crate::scene::Scene, crate::error::Error> {
    let scene = crate::scene::Scene::load(path)?;
    if !matches!(scene.file.test, crate::scene::TestSection::Cyclic(_)) {
        return Err(crate::error::InputError {
            file: path.display().to_string(),
            line: None,
            field: "test.kind".into(),
            value: "monotonic".into(),
            allowed: format!("{what} needs a cyclic scene"),
        }
        .into());
    }
    Ok(scene)
}
