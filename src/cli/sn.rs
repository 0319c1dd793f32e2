//! `cemdem sn <scene.toml> --stress-ratios 0.70,0.77,0.85,0.90 --out <dir> [--resume]
//! [--backend slurm …]`: one cyclic test per stress ratio on the same packing, `sn.csv` and
//! `sn.svg`.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::backend::{ArrayRun, BackendArgs, absolute, check_complete, run_array};
use crate::ensemble::scene_key;
use crate::error::Error;
use crate::lab::run_sn;
use crate::output::sn::{SnPointFiles, SnRecord, write_sn_outputs};
use crate::scene::Scene;
use crate::scene::lab_data::SnPoint;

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
    /// Let cemdem write into an existing folder it did not write: files of the names it
    /// writes are replaced, nothing else in the folder is touched. The working directory,
    /// its ancestors, the home directory and a filesystem root stay refused.
    #[arg(long)]
    pub overwrite: bool,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Reuse the tests of an interrupted run of the same scene (`points/`); run only the
    /// missing stress ratios.
    #[arg(long)]
    pub resume: bool,
    /// Where the tests run (this machine, or a Slurm job array).
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// Executes `cemdem sn`.
pub fn execute(a: &SnArgs) -> Result<(), Error> {
    super::args::stress_ratios("--stress-ratios", &a.stress_ratios)?;
    super::args::threads("--threads", a.threads)?;
    let scene = super::load_cyclic(&a.scene, "`cemdem sn`")?;
    let text = std::fs::read_to_string(&a.scene).unwrap_or_default();
    let key = scene_key(&text);
    if a.backend.task.is_none() {
        a.backend.options()?;
        crate::lab::preflight(&scene)?;
    }
    crate::output::folder::claim(&a.out, a.overwrite)?;
    let store = SnPointFiles::create(&a.out)?;
    if let Some(task) = a.backend.task {
        a.backend.check_fault(task)?;
        let sr = *a.stress_ratios.get(task).ok_or_else(|| {
            super::args::bad(
                "--task",
                task,
                &format!("0 to {}", a.stress_ratios.len().saturating_sub(1)),
            )
        })?;
        let r = super::with_threads(a.threads, || one(&scene, sr, key))??;
        return store.save(&r);
    }
    if a.backend.slurm() {
        return slurm(a, &scene, key, &store);
    }
    let mut points = Vec::with_capacity(a.stress_ratios.len());
    for &sr in &a.stress_ratios {
        let r = match store.load(sr, key).filter(|_| a.resume) {
            Some(r) => r,
            None => {
                let r = super::with_threads(a.threads, || one(&scene, sr, key))??;
                store.save(&r)?;
                r
            }
        };
        eprintln!(
            "SR {sr:.2}: N_f = {:.0} ({}), {} solved cycles, {:.1} s",
            r.cycles, r.failure_mode, r.explicit_cycles, r.wall_s
        );
        points.push(point(&r));
    }
    write_sn_outputs(&points, &scene, &a.out)
}

/// The test at one stress ratio.
fn one(scene: &Scene, sr: f64, key: u64) -> Result<SnRecord, Error> {
    let start = Instant::now();
    let mut rec = None;
    run_sn(scene, &[sr], &mut |sr, s| {
        rec = Some(SnRecord {
            stress_ratio: sr,
            cycles: s.cycles_to_failure,
            runout: s.runout,
            failure_mode: format!("{:?}", s.failure_mode),
            explicit_cycles: s.explicit_cycles,
            wall_s: 0.0,
            scene_key: key,
        })
    })?;
    let mut r = rec.ok_or_else(|| Error::internal("an S–N test reported no result"))?;
    r.wall_s = start.elapsed().as_secs_f64();
    Ok(r)
}

fn point(r: &SnRecord) -> SnPoint {
    SnPoint {
        stress_ratio: r.stress_ratio,
        cycles: r.cycles,
        runout: r.runout,
    }
}

/// One Slurm array task per stress ratio; then the same outputs as a local run.
fn slurm(a: &SnArgs, scene: &Scene, key: u64, store: &SnPointFiles) -> Result<(), Error> {
    let srs: Vec<String> = a.stress_ratios.iter().map(|v| v.to_string()).collect();
    let command = vec![
        "sn".to_string(),
        absolute(&a.scene),
        "--stress-ratios".into(),
        srs.join(","),
        "--out".into(),
        absolute(&a.out),
        "--threads".into(),
        a.backend.cpus_per_task.to_string(),
        "--task".into(),
    ];
    if !a.resume && !a.backend.dry_run {
        for &sr in &a.stress_ratios {
            store.remove(sr)?;
        }
    }
    let missing = || -> Vec<usize> {
        (0..a.stress_ratios.len())
            .filter(|&k| store.load(a.stress_ratios[k], key).is_none())
            .collect()
    };
    if let ArrayRun::DryRun(p) = run_array(&a.out, "sn", a.resume, &a.backend, &missing, command)? {
        println!("batch script written (not submitted): {}", p.display());
        return Ok(());
    }
    let left = missing();
    check_complete(&a.out, &left, &|k| {
        a.stress_ratios
            .get(k)
            .map_or(String::new(), |sr| format!("SR {sr}"))
    })?;
    let mut points = Vec::new();
    for &sr in &a.stress_ratios {
        if let Some(r) = store.load(sr, key) {
            eprintln!(
                "SR {sr:.2}: N_f = {:.0} ({}), {} solved cycles, {:.1} s",
                r.cycles, r.failure_mode, r.explicit_cycles, r.wall_s
            );
            points.push(point(&r));
        }
    }
    write_sn_outputs(&points, scene, &a.out)
}
