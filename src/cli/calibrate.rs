//! `cemdem calibrate <campaign.toml> --out <dir> [--resume] [--fresh] [--direct-nelder-mead]
//! [--backend slurm …]`.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Mutex;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::backend::{ArrayRun, BackendArgs, absolute, check_complete, run_array};
use crate::calibrate::campaign::Campaign;
use crate::calibrate::database::Evaluation;
use crate::calibrate::direct::{self, direct_nelder_mead};
use crate::calibrate::misfit::MODEL_FORM_ERROR;
use crate::calibrate::{
    CalibrateOptions, CampaignObserver, PointExecutor, PointJob, evaluate_job, run_campaign_with,
};
use crate::error::{Error, InputError};
use crate::output::calibration::{write_direct_report, write_outputs};
use crate::output::run_database::RunDatabase;
use crate::output::slurm::{
    read_batch, read_point_result, slurm_dir, write_batch, write_point_result,
};

/// Arguments of `cemdem calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Campaign file (`calibrations/<name>.toml`).
    pub campaign: PathBuf,
    /// Output folder; the run database `evaluations.jsonl` lives there and is reused by a
    /// rerun.
    #[arg(long)]
    pub out: PathBuf,
    /// Let cemdem write into an existing folder it did not write: files of the names it
    /// writes are replaced, nothing else in the folder is touched. The working directory,
    /// its ancestors, the home directory and a filesystem root stay refused.
    #[arg(long)]
    pub overwrite: bool,
    /// Continue an interrupted calibration (the run database must exist).
    #[arg(long)]
    pub resume: bool,
    /// Start afresh: move an existing run database aside.
    #[arg(long, conflicts_with = "resume")]
    pub fresh: bool,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Stage-1 target misfit (relative RMS) for the DEM-runs-to-target count.
    #[arg(long, default_value_t = 0.05)]
    pub target: f64,
    /// Stage-2 target misfit.
    #[arg(long, default_value_t = 0.3)]
    pub fatigue_target: f64,
    /// Benchmark: also run Nelder–Mead directly on the DEM (stage 1, same budget) and write
    /// `direct_nelder_mead.json`.
    #[arg(long)]
    pub direct_nelder_mead: bool,
    /// Benchmark: Nelder–Mead starts (the centre of the bounds, then seeded random points).
    #[arg(long, default_value_t = 3)]
    pub direct_starts: usize,
    /// Benchmark: parameter points each Nelder–Mead start may evaluate (default: the
    /// surrogate search's own budget).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=10_000))]
    pub direct_budget: Option<u64>,
    /// Where the DEM runs of each batch go (this machine, or one Slurm job array per batch).
    #[command(flatten)]
    pub backend: BackendArgs,
    /// The batch file of an array task (what the batch script passes).
    #[arg(long, hide = true)]
    pub batch_file: Option<PathBuf>,
    /// When to run the sensitivity study of the curve shape at the calibrated point
    /// (`cemdem study sensitivity`, into `<out>/sensitivity/` and `summary.json`):
    /// `auto` when stage 1's verdict is a model-form error.
    #[arg(long, value_enum, default_value_t = SensitivityWhen::Auto)]
    pub sensitivity: SensitivityWhen,
    /// Packings per setting of that study.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub sensitivity_samples: u64,
}

/// When `cemdem calibrate` runs the sensitivity study at the calibrated point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SensitivityWhen {
    /// When stage 1's verdict is a model-form error.
    Auto,
    /// After every calibration.
    Always,
    /// Never.
    Never,
}

/// The sensitivity study of the curve shape at the calibrated point (`calibrated.toml`),
/// written to `<out>/sensitivity/` and into `summary.json` (`monotonic.sensitivity`).
fn sensitivity_at_optimum(
    run: &mut crate::calibrate::CalibrationRun,
    out: &std::path::Path,
    samples: usize,
    model_form_error: bool,
) -> Result<(), Error> {
    let scene = crate::scene::Scene::load(&out.join("calibrated.toml"))?;
    eprintln!(
        "{}sensitivity of the curve shape at the calibrated point ({samples} packings per setting): \
         which [material] freedoms move the peak, the strain at peak, the pre-peak \
         non-linearity and the post-peak slope",
        if model_form_error {
            "model-form error: "
        } else {
            ""
        }
    );
    let study = super::study::sensitivity_told(&scene, samples)?;
    crate::output::study::write_sensitivity(&study, "calibrated.toml", &out.join("sensitivity"))?;
    crate::output::calibration::attach_sensitivity(run, out, &study)
}

/// What a `--dry-run` calibration stops with after writing its first batch script.
const DRY_RUN: &str = "dry run: batch script written (not submitted): ";

/// The DEM evaluations of each batch as one Slurm array: one task per point.
struct SlurmPoints<'a> {
    a: &'a CalibrateArgs,
}

impl PointExecutor for SlurmPoints<'_> {
    fn run(&self, jobs: &[PointJob]) -> crate::error::Result<HashMap<String, Evaluation>> {
        let a = self.a;
        let dir = slurm_dir(&a.out)?;
        let batch = write_batch(&dir, jobs)?;
        // Records a task left (also those of an array a killed driver waited for) count, if
        // they were made against these data.
        let result = |j: &PointJob| {
            read_point_result(&dir, &j.key)
                .filter(|e| e.data.as_deref() == Some(j.data_fingerprint.as_str()))
        };
        let missing = || -> Vec<usize> {
            (0..jobs.len())
                .filter(|&k| result(&jobs[k]).is_none())
                .collect()
        };
        let command = vec![
            "calibrate".to_string(),
            absolute(&a.campaign),
            "--out".into(),
            absolute(&a.out),
            "--threads".into(),
            a.backend.cpus_per_task.to_string(),
            "--batch-file".into(),
            batch.display().to_string(),
            "--task".into(),
        ];
        if let ArrayRun::DryRun(p) =
            run_array(&a.out, "calibrate", true, &a.backend, &missing, command)?
        {
            return Err(Error::Cluster(format!("{DRY_RUN}{}", p.display())));
        }
        check_complete(&a.out, &missing(), &|k| {
            jobs.get(k).map_or(String::new(), |j| {
                format!("{} point, {:?}", j.stage, j.purpose)
            })
        })?;
        Ok(jobs
            .iter()
            .filter_map(|j| result(j).map(|e| (j.key.clone(), e)))
            .collect())
    }
}

/// One array task: evaluates point `task` of the batch file into `slurm/points/`.
fn task(a: &CalibrateArgs, task: usize) -> Result<(), Error> {
    a.backend.check_fault(task)?;
    let Some(file) = &a.batch_file else {
        return Err(super::args::bad("--task", task, "only with --batch-file"));
    };
    let jobs = read_batch(file)?;
    let job = jobs.get(task).ok_or_else(|| {
        super::args::bad(
            "--task",
            task,
            &format!("0 to {}", jobs.len().saturating_sub(1)),
        )
    })?;
    let e = crate::cli::with_threads(a.threads, || evaluate_job(job))??;
    write_point_result(&slurm_dir(&a.out)?, &e)
}

/// One progress bar per stage, and notes printed above them.
#[derive(Default)]
struct Bars(Mutex<Option<(String, ProgressBar)>>);

impl Bars {
    fn finish(&self) {
        if let Ok(mut b) = self.0.lock()
            && let Some((_, pb)) = b.take()
        {
            pb.finish();
        }
    }
}

impl CampaignObserver for Bars {
    fn progress(&self, stage: &str, done: usize, total: usize) {
        let Ok(mut b) = self.0.lock() else { return };
        if b.as_ref().is_none_or(|(s, _)| s != stage) {
            if let Some((_, old)) = b.take() {
                old.finish();
            }
            let pb = ProgressBar::new(total as u64);
            pb.set_style(
                ProgressStyle::with_template("{msg:22} [{bar:30}] {pos}/{len} points, ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            pb.set_message(stage.to_string());
            *b = Some((stage.to_string(), pb));
        }
        if let Some((_, pb)) = b.as_ref() {
            pb.set_length(total as u64);
            pb.set_position(done as u64);
        }
    }

    fn note(&self, text: &str) {
        match self
            .0
            .lock()
            .ok()
            .and_then(|b| b.as_ref().map(|(_, pb)| pb.clone()))
        {
            Some(pb) => pb.println(format!("note: {text}")),
            None => eprintln!("note: {text}"),
        }
    }
}

/// Executes `cemdem calibrate`.
///
/// Long because it prints every fitted parameter and the Nelder–Mead baseline's starts.
pub fn execute(a: &CalibrateArgs) -> Result<(), Error> {
    super::args::threads("--threads", a.threads)?;
    super::args::number("--target", a.target, 0.0, 10.0, true)?;
    super::args::number("--fatigue-target", a.fatigue_target, 0.0, 10.0, true)?;
    super::args::count("--direct-starts", a.direct_starts as u64, 1, 100)?;
    if let Some(t) = a.backend.task {
        return task(a, t);
    }
    let mut campaign = Campaign::load(&a.campaign)?;
    if a.resume && !a.out.join("evaluations.jsonl").exists() {
        return Err(InputError {
            file: "command line".into(),
            line: None,
            field: "--resume".into(),
            value: a.out.display().to_string(),
            allowed: "an output folder holding evaluations.jsonl from an earlier run".into(),
        }
        .into());
    }
    let bar = Bars::default();
    let opts = CalibrateOptions {
        targets: (a.target, a.fatigue_target),
    };
    let out = a.out.clone();
    // Every argument is checked before the output folder is made.
    a.backend.options()?;
    crate::lab::preflight(&campaign.monotonic_scene)?;
    if let Some(f) = &campaign.fatigue {
        crate::lab::preflight(&f.scene)?;
    }
    crate::output::folder::claim(&out, a.overwrite)?;
    let db = RunDatabase::open(&out, a.fresh)?;
    let slurm = SlurmPoints { a };
    let executor: Option<&dyn PointExecutor> = if a.backend.slurm() {
        Some(&slurm)
    } else {
        None
    };
    crate::cli::with_threads(a.threads, || -> Result<(), Error> {
        if let Some(d) = crate::calibrate::bounds::resolve(&mut campaign, &db)? {
            for (name, start, lo, hi) in &d.parameters {
                bar.note(&format!(
                    "{}: {name} has no bounds: from the data's modulus {:.4} GPa and strength {:.4} MPa against the scene's {:.4} GPa and {:.4} MPa, it starts at {start:.4e} and is searched over {lo:.4e}–{hi:.4e} (log)",
                    a.campaign.display(),
                    d.data.modulus * 1e-9,
                    d.data.strength * 1e-6,
                    d.reference_run.modulus * 1e-9,
                    d.reference_run.strength * 1e-6,
                ));
            }
        }
        let mut run = match run_campaign_with(&campaign, &db, &opts, &bar, executor) {
            Err(Error::Cluster(m)) if m.starts_with(DRY_RUN) => {
                bar.finish();
                println!("{}", &m["dry run: ".len()..]);
                return Ok(());
            }
            r => r?,
        };
        bar.finish();
        let files = write_outputs(&run, &campaign, &out)?;
        let model_form_error = run
            .summary
            .monotonic
            .model_form
            .as_ref()
            .is_some_and(|m| m.verdict == MODEL_FORM_ERROR);
        let wanted = match a.sensitivity {
            SensitivityWhen::Auto => model_form_error,
            SensitivityWhen::Always => true,
            SensitivityWhen::Never => false,
        };
        if wanted {
            sensitivity_at_optimum(
                &mut run,
                &out,
                a.sensitivity_samples as usize,
                model_form_error,
            )?;
        }
        crate::output::bundle::write_index(
            &out,
            &format!("cemdem calibrate — {}", campaign.file.name),
        )?;
        let s = &run.summary;
        println!(
            "calibrated {}: {} DEM runs ({} reused from the run database), {:.1} s",
            s.campaign, s.dem_evaluations, s.dem_evaluations_reused, s.wall_s
        );
        if s.sensitivity_runs > 0 {
            println!(
                "  of which the sensitivity study: {} DEM runs, {:.1} s",
                s.sensitivity_runs, s.sensitivity_wall_s
            );
        }
        for st in std::iter::once(&s.monotonic).chain(s.fatigue.as_ref()) {
            for p in &st.parameters {
                println!(
                    "  {:<22} {:>12.5e}  95 % {:.4e}–{:.4e}{}{}",
                    p.name,
                    p.value,
                    p.range95.0,
                    p.range95.1,
                    match (p.on_bound, p.identifiable) {
                        (Some(_), _) => "  ON A BOUND",
                        (None, true) => "",
                        (None, false) => "  NOT IDENTIFIABLE from these data",
                    },
                    p.true_value
                        .map(|t| format!(
                            "  (true {t:.4e}, error {:+.1} %)",
                            100.0 * (p.value - t) / t
                        ))
                        .unwrap_or_default()
                );
                if let Some(advice) = &p.advice {
                    println!("    {advice}");
                }
            }
            if let Some(v) = &st.paris_pivot {
                println!(
                    "  Paris rate at ΔK* = {:.0} Pa·√m {:>10.4e}  95 % {:.4e}–{:.4e} (the combination of C and m the data fix; R² {:.2}){}",
                    v.reference_dk_pa_sqrt_m,
                    v.rate,
                    v.range95.0,
                    v.range95.1,
                    v.misfit_r2,
                    v.relative_error
                        .map(|e| format!("  (error {:+.1} %)", 100.0 * e))
                        .unwrap_or_default()
                );
            }
            println!(
                "  misfit {:.4} (calibration packings), {:.4} (fresh packings); surrogate Q² {:.3}",
                st.misfit_calibration_packings.unwrap_or(f64::NAN),
                st.misfit_fresh_packings.unwrap_or(f64::NAN),
                st.surrogate_q2
            );
        }
        if a.direct_nelder_mead {
            let budget = a.direct_budget.map_or(s.monotonic.points, |b| b as usize);
            let show = |v: Option<usize>| {
                v.map_or(format!("not within {budget} points"), |n| {
                    format!("{n} DEM runs")
                })
            };
            let describe = |d: &direct::DirectOutcome| {
                if d.infeasible {
                    format!(
                        "infeasible start: all {} points infeasible, no DEM run (left out of \
                         the median)",
                        d.points
                    )
                } else {
                    show(d.dem_runs_to_target)
                }
            };
            let mut runs = Vec::new();
            for start in direct::starts(&campaign, a.direct_starts) {
                let d = direct_nelder_mead(&campaign, &db, budget, a.target, &start)?;
                println!(
                    "direct Nelder–Mead from {:?}: best misfit {:.4} in {} DEM runs; target {} after {}",
                    d.start
                        .iter()
                        .map(|v| (v * 100.0).round() / 100.0)
                        .collect::<Vec<_>>(),
                    d.best_misfit,
                    d.dem_runs,
                    a.target,
                    describe(&d)
                );
                runs.push(d);
            }
            println!(
                "surrogate search: {} (benches/calibration_vs_nm.sh takes the medians)",
                show(s.monotonic.dem_runs_to_target)
            );
            write_direct_report(
                &out,
                budget,
                a.target,
                s.monotonic.dem_runs_to_target,
                &runs,
            )?;
        }
        for f in files {
            println!("wrote {}", f.display());
        }
        Ok(())
    })?
}
