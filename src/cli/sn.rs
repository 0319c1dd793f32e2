//! `cemdem sn <scene.toml> --stress-ratios 0.70,0.77,0.85,0.90 --out <dir>`: one cyclic test per
//! stress ratio on the same packing, `sn.csv` and `sn.svg`.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::lab::run_cyclic_scene;
use crate::output::{OutputDir, write_file};
use crate::scene::TestSection;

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

/// One S–N point.
#[derive(Debug, Clone, Copy)]
pub struct SnPoint {
    /// Stress ratio.
    pub stress_ratio: f64,
    /// Cycles to failure (or at runout).
    pub cycles_to_failure: f64,
    /// True for a runout.
    pub runout: bool,
}

/// Executes `cemdem sn`.
pub fn execute(a: &SnArgs) -> Result<(), Error> {
    super::args::stress_ratios("--stress-ratios", &a.stress_ratios)?;
    super::args::threads("--threads", a.threads)?;
    let scene = super::load_cyclic(&a.scene, "`cemdem sn`")?;
    let dir = OutputDir::create(&a.out)?;
    let mut points = Vec::new();
    for &sr in &a.stress_ratios {
        let mut sc = scene.clone();
        if let TestSection::Cyclic(t) = &mut sc.file.test {
            t.stress_ratio = sr;
        }
        let run = super::with_threads(a.threads, || run_cyclic_scene(&sc, &mut |_| {}))
            .map_err(Error::Other)??;
        let s = &run.summary;
        eprintln!(
            "SR {sr:.2}: N_f = {:.0} ({:?}), {} explicit cycles, {:.1} s",
            s.cycles_to_failure, s.failure_mode, s.explicit_cycles, s.wall_s
        );
        points.push(SnPoint {
            stress_ratio: sr,
            cycles_to_failure: s.cycles_to_failure,
            runout: s.runout,
        });
    }
    let mut csv = String::from("stress_ratio,cycles_to_failure,runout\n");
    for p in &points {
        csv.push_str(&format!(
            "{},{},{}\n",
            p.stress_ratio, p.cycles_to_failure, p.runout
        ));
    }
    write_file(&dir.file("sn.csv"), csv.as_bytes())?;
    let name = a
        .scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    crate::output::write_svg(
        &dir.file("sn.svg"),
        &crate::report::sn_svg(
            &points,
            &format!("S–N curve — {name}, seed {}", scene.file.specimen.seed),
        )?,
    )?;
    dir.commit()?;
    crate::report::bundle::write_index(&a.out, "cemdem sn — figures")?;
    Ok(())
}
