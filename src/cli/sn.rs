//! `cemdem sn <scene.toml> --stress-ratios 0.70,0.77,0.85,0.90 --out <dir>`: one cyclic test per
//! stress ratio on the same packing, `sn.csv` and `sn.svg`.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::lab::run_sn;
use crate::output::sn::write_sn_outputs;

/// Arguments of `cemdem sn`.
#[derive(Debug, Args)]
pub struct SnArgs {
    /// Cyclic scene file.
    pub scene: PathBuf,
    /// Stress ratios, comma separated, each in (0, 1.2].
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "0.70,0.77,0.85,0.90"
    )]
    pub stress_ratios: Vec<f64>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Executes `cemdem sn`.
pub fn execute(a: &SnArgs) -> Result<(), Error> {
    super::args::stress_ratios("--stress-ratios", &a.stress_ratios)?;
    super::args::threads("--threads", a.threads)?;
    let scene = super::load_cyclic(&a.scene, "`cemdem sn`")?;
    let points = super::with_threads(a.threads, || {
        run_sn(&scene, &a.stress_ratios, &mut |sr, s| {
            eprintln!(
                "SR {sr:.2}: N_f = {:.0} ({:?}), {} solved cycles, {:.1} s",
                s.cycles_to_failure, s.failure_mode, s.explicit_cycles, s.wall_s
            )
        })
    })??;
    write_sn_outputs(&points, &scene, &a.out)
}
