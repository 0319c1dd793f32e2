//! `cemdem run <scene.toml> --out <dir>`.

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::Error;
use crate::lab::{run_cyclic_scene, run_monotonic_scene};
use crate::output::{write_cyclic_outputs, write_monotonic_outputs};
use crate::scene::Scene;
use crate::scene::TestSection;

/// Arguments of `cemdem run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Output directory: written whole when the run completes; in a folder an earlier run
    /// wrote, the files of that run are replaced.
    #[arg(long)]
    pub out: PathBuf,
    /// Let cemdem write into an existing folder it did not write: files of the names it
    /// writes are replaced, nothing else in the folder is touched. The working directory,
    /// its ancestors, the home directory and a filesystem root stay refused.
    #[arg(long)]
    pub overwrite: bool,
    /// Override the packing seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (overrides numerics.threads; 0 = all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Fidelity preset (overrides the scene's `[fidelity] preset` and the settings it fixes).
    #[arg(long, value_parser = crate::scene::Preset::parse)]
    pub fidelity: Option<crate::scene::Preset>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Executes `cemdem run`.
pub fn execute(a: &RunArgs) -> Result<(), Error> {
    if let Some(t) = a.threads {
        super::args::threads("--threads", t)?;
    }
    let mut scene = Scene::load(&a.scene)?;
    if let Some(seed) = a.seed {
        scene = scene.with_seed(seed);
    }
    if let Some(p) = a.fidelity {
        scene = scene.with_preset(p);
    }
    let threads = a.threads.unwrap_or(scene.file.numerics.threads);
    crate::output::folder::check_staged(&a.out, a.overwrite)?;
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent:>3}% of max deflection, {elapsed} elapsed, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{}", a.scene.display()));
    if matches!(scene.file.test, TestSection::Cyclic(_)) {
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent:>3}% of log(max cycles), {elapsed} elapsed",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let run = super::with_threads(threads, || {
            run_cyclic_scene(&scene, &mut |f| bar.set_position((f * 1000.0) as u64))
        })??;
        bar.finish_and_clear();
        crate::output::folder::adopt(&a.out, a.overwrite)?;
        write_cyclic_outputs(&run, &scene, &a.out)?;
        let s = &run.summary;
        println!(
            "{}: N_f = {:.0} ({:?}) at SR {:.2}, P_max {:.1} N; initial modulus {:.0} MPa; {} solved cycles, \
             {} steps; {:.1} s wall on {} threads → {}",
            a.scene.display(),
            s.cycles_to_failure,
            s.failure_mode,
            s.stress_ratio,
            s.peak_load_n,
            s.initial_modulus_mpa,
            s.explicit_cycles,
            s.steps,
            s.wall_s,
            s.threads,
            a.out.display()
        );
        if let Some(h) = s.quasi_static.as_ref().and_then(|q| q.handover) {
            println!(
                "  explicit cycles from cycle {:.0}: the static solver found no equilibrium at \
                 {:.2} N ({:?}; deflection {:.2}× the first cycle's)",
                h.cycle, h.load_n, h.reason, h.deflection_ratio
            );
        }
        return Ok(());
    }
    let run = super::with_threads(threads, || {
        run_monotonic_scene(&scene, &mut |f| bar.set_position((f * 1000.0) as u64))
    })??;
    bar.finish_and_clear();
    crate::output::folder::adopt(&a.out, a.overwrite)?;
    write_monotonic_outputs(&run, &scene, &a.out)?;
    let s = &run.summary;
    println!(
        "{}: flexural strength {:.4} MPa, modulus {:.0} MPa, strain at peak {:.1} µε; \
         {} discs, {} bonds ({} broken); {} steps of {:.3e} s; {:.1} s wall on {} threads → {}",
        a.scene.display(),
        s.flexural_strength_mpa,
        s.flexural_modulus_mpa,
        s.strain_at_peak * 1e6,
        s.particles,
        s.bonds,
        s.broken_bonds,
        s.steps,
        s.time_step_s,
        s.wall_s,
        s.threads,
        a.out.display()
    );
    Ok(())
}
