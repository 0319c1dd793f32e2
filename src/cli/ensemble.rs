//! `cemdem ensemble <scene.toml> --samples N --out <dir> [--stress-ratios …] [--resume]
//! [--backend slurm …]`.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{self, bad};
use super::backend::{ArrayRun, BackendArgs, absolute, check_complete, run_array};
use crate::ensemble::summary::summarise;
use crate::ensemble::{
    self, EnsembleSpec, Member, plan, run_members, run_task, scene_key, stored_members,
};
use crate::error::Error;
use crate::output::ensemble::{MemberFiles, write_ensemble_outputs};
use crate::scene::{Scene, TestSection};

/// Arguments of `cemdem ensemble`.
#[derive(Debug, Args)]
pub struct EnsembleArgs {
    /// Scene file; its `specimen.seed` is the base seed of the members' packing seeds.
    pub scene: PathBuf,
    /// Number of members (independently packed specimens) per stress ratio.
    #[arg(long)]
    pub samples: usize,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Let cemdem write into an existing folder it did not write: files of the names it
    /// writes are replaced, nothing else in the folder is touched. The working directory,
    /// its ancestors, the home directory and a filesystem root stay refused.
    #[arg(long)]
    pub overwrite: bool,
    /// Worker threads (0 = all cores); members run one per task.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Reuse the member files of an interrupted run of the same scene; run only the missing.
    #[arg(long)]
    pub resume: bool,
    /// Stress ratios of a cyclic ensemble, comma separated, each in (0, 1.2].
    #[arg(long, value_delimiter = ',')]
    pub stress_ratios: Vec<f64>,
    /// Where the members run (this machine, or a Slurm job array).
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// Most members an ensemble accepts.
pub const MAX_SAMPLES: u64 = 10_000;

/// Executes `cemdem ensemble`.
///
/// Long because it validates the arguments, drives the progress bar and prints the statistics.
pub fn execute(a: &EnsembleArgs) -> Result<(), Error> {
    let start = Instant::now();
    args::count("--samples", a.samples as u64, 1, MAX_SAMPLES)?;
    args::stress_ratios("--stress-ratios", &a.stress_ratios)?;
    args::threads("--threads", a.threads)?;
    let scene = Scene::load(&a.scene)?;
    if !a.stress_ratios.is_empty() && !matches!(scene.file.test, TestSection::Cyclic(_)) {
        return Err(bad(
            "--stress-ratios",
            format!("{:?}", a.stress_ratios),
            "only with a cyclic scene",
        ));
    }
    let text = std::fs::read_to_string(&a.scene).unwrap_or_default();
    let key = scene_key(&text);
    let spec = EnsembleSpec {
        scene,
        samples: a.samples,
        stress_ratios: a.stress_ratios.clone(),
    };
    if a.backend.task.is_none() {
        a.backend.options()?;
        // The scene's limits that depend on its beam, on the base packing.
        crate::lab::preflight(&spec.scene)?;
    }
    crate::output::folder::claim(&a.out, a.overwrite)?;
    let store = MemberFiles::create(&a.out)?;
    if let Some(task) = a.backend.task {
        a.backend.check_fault(task)?;
        return super::with_threads(a.threads, || run_task(&spec, key, task, &store))?.map(|_| ());
    }
    if a.backend.slurm() {
        return slurm(a, &spec, key, &store, start);
    }
    let total = ensemble::plan(&spec).len() as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} members, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let failures = Mutex::new(Vec::new());
    let done = |m: &Member| {
        if let Some(e) = &m.error
            && let Ok(mut f) = failures.lock()
        {
            f.push(format!("member {} (seed {}): {e}", m.index, m.seed));
        }
        bar.inc(1);
    };
    let members = super::with_threads(a.threads, || {
        run_members(&spec, key, a.resume, &store, &done)
    })??;
    bar.finish_and_clear();
    for f in failures.lock().map(|f| f.clone()).unwrap_or_default() {
        eprintln!("warning: {f} (excluded from the statistics)");
    }
    finish(a, &spec, &members, start)
}

/// The members as one Slurm array task each; then the same outputs as a local run, from the
/// member files.
fn slurm(
    a: &EnsembleArgs,
    spec: &EnsembleSpec,
    key: u64,
    store: &MemberFiles,
    start: Instant,
) -> Result<(), Error> {
    let mut command = vec![
        "ensemble".to_string(),
        absolute(&a.scene),
        "--samples".into(),
        a.samples.to_string(),
        "--out".into(),
        absolute(&a.out),
        "--threads".into(),
        a.backend.cpus_per_task.to_string(),
    ];
    if !a.stress_ratios.is_empty() {
        let srs: Vec<String> = a.stress_ratios.iter().map(|v| v.to_string()).collect();
        command.extend(["--stress-ratios".into(), srs.join(",")]);
    }
    command.push("--task".into());
    let all: Vec<usize> = (0..plan(spec).len()).collect();
    if !a.resume && !a.backend.dry_run {
        // A fresh run: results of an earlier run must not stand in for tasks that fail.
        for (k, sr) in plan(spec) {
            store.remove(k, sr)?;
        }
    }
    let missing = || {
        if a.resume {
            stored_members(spec, key, store).1
        } else {
            all.clone()
        }
    };
    match run_array(&a.out, "ensemble", a.resume, &a.backend, &missing, command)? {
        ArrayRun::DryRun(p) => {
            println!("batch script written (not submitted): {}", p.display());
            return Ok(());
        }
        ArrayRun::NothingMissing | ArrayRun::Finished => {}
    }
    let (members, missing) = stored_members(spec, key, store);
    let runs = plan(spec);
    check_complete(&a.out, &missing, &|t| match runs.get(t) {
        Some((k, Some(sr))) => format!("member {k}, SR {sr}"),
        Some((k, None)) => format!("member {k}"),
        None => String::new(),
    })?;
    for m in &members {
        if let Some(e) = &m.error {
            eprintln!(
                "warning: member {} (seed {}): {e} (excluded from the statistics)",
                m.index, m.seed
            );
        }
    }
    finish(a, spec, &members, start)
}

/// The statistics, the output files and the printed summary of a finished ensemble.
fn finish(
    a: &EnsembleArgs,
    spec: &EnsembleSpec,
    members: &[Member],
    start: Instant,
) -> Result<(), Error> {
    ensemble::require_results(members, &a.out.join("members"))?;
    let mut summary = summarise(
        members,
        &a.scene.display().to_string(),
        spec.scene.file.specimen.seed,
        a.samples,
    );
    summary.wall_s = start.elapsed().as_secs_f64();
    write_ensemble_outputs(
        &a.out,
        &spec.scene.file.test,
        members,
        &summary,
        &format!("cemdem ensemble — {}", a.scene.display()),
    )?;
    for g in &summary.groups {
        let label = g
            .stress_ratio
            .map_or(String::new(), |sr| format!("SR {sr}: "));
        let show = |name: &str| {
            g.outputs.get(name).map(|d| {
                format!(
                    "{name} mean {:.4} sd {:.4} CoV {:.3}",
                    d.mean, d.std_dev, d.cov
                )
            })
        };
        for name in [
            "flexural_strength_mpa",
            "flexural_modulus_mpa",
            "log10_cycles_to_failure",
        ] {
            if let Some(s) = show(name) {
                println!("{label}{s}");
            }
        }
    }
    for f in &summary.static_failures {
        println!(
            "SR {}: member {} failed in cycle {} (a static failure, left out of the life fits \
             and the E739 line)",
            f.stress_ratio, f.member, f.cycles_to_failure
        );
    }
    if let Some(f) = &summary.e739 {
        println!(
            "E739: log10 N_f = {:.3} {:+.3} SR, s = {:.3} ({} failures)",
            f.a, f.b, f.s, f.n
        );
    }
    println!(
        "{} member runs in {:.1} s → {}",
        members.len(),
        summary.wall_s,
        a.out.display()
    );
    Ok(())
}
