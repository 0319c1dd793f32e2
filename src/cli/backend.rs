//! `--backend local|slurm` and the Slurm options shared by `ensemble`, `sn` and `calibrate`,
//! and the driver of one job array: submit the missing runs, wait, report what is missing.

use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{bad, number};
use crate::cluster::{self, ArrayJob, SlurmOptions, Submission, TaskOutcome};
use crate::error::Error;
use crate::output::slurm::{
    MissingTask, clear_status, clear_statuses, read_submissions, record_submission, slurm_dir,
    write_script, write_status,
};

/// Where the independent DEM runs of a command execute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// On this machine's cores.
    Local,
    /// As one Slurm job array, one task per DEM run (needs a file system shared with the
    /// compute nodes).
    Slurm,
}

/// The backend options of a command.
#[derive(Debug, Clone, Args)]
pub struct BackendArgs {
    /// Where the DEM runs execute: `local` or `slurm` (one job-array task per run; the
    /// output folder, the scene and the binary must be on a file system the compute nodes
    /// share).
    #[arg(long, value_enum, default_value_t = Backend::Local)]
    pub backend: Backend,
    /// Slurm partition (default: the cluster's default partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm time limit of each task, such as 30 (minutes), 2:00:00 or 1-12:00:00.
    #[arg(long)]
    pub time_limit: Option<String>,
    /// CPUs of each Slurm task; the task runs with that many worker threads.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
    /// An extra `#SBATCH` line, such as `--account=civil` (repeatable).
    #[arg(long = "sbatch-line", allow_hyphen_values = true)]
    pub sbatch_lines: Vec<String>,
    /// Write the batch script into `<out>/slurm/` and stop, without submitting it.
    #[arg(long)]
    pub dry_run: bool,
    /// Seconds between two `squeue` polls while waiting for the array.
    #[arg(long, default_value_t = 10.0)]
    pub poll_s: f64,
    /// The `cemdem` binary the tasks run (default: this one); it must be reachable from the
    /// compute nodes.
    #[arg(long)]
    pub cemdem_binary: Option<PathBuf>,
    /// Run one task of a job array (what the batch script calls).
    #[arg(long, hide = true)]
    pub task: Option<usize>,
}

impl BackendArgs {
    /// Whether the runs go to Slurm.
    pub fn slurm(&self) -> bool {
        self.backend == Backend::Slurm && self.task.is_none()
    }

    /// The Slurm options, checked.
    pub fn options(&self) -> Result<SlurmOptions, Error> {
        number("--poll-s", self.poll_s, 0.0, 3600.0, true)?;
        let binary = match &self.cemdem_binary {
            Some(b) => b.clone(),
            None => std::env::current_exe()
                .map_err(|e| bad("--cemdem-binary", "(this program)", &e.to_string()))?,
        };
        let binary = std::path::absolute(&binary).unwrap_or(binary);
        let o = SlurmOptions {
            partition: self.partition.clone(),
            time_limit: self.time_limit.clone(),
            cpus_per_task: self.cpus_per_task,
            extra: self.sbatch_lines.clone(),
            binary,
            poll: Duration::from_secs_f64(self.poll_s),
        };
        cluster::check_options(&o)?;
        Ok(o)
    }

    /// In a task, fails if the fault hook names it (a simulated bad node).
    pub fn check_fault(&self, task: usize) -> Result<(), Error> {
        if cluster::fault_injected(task) {
            return Err(Error::Cluster(format!(
                "task {task}: simulated fault ({} = {task})",
                cluster::FAULT_TASK_ENV
            )));
        }
        Ok(())
    }
}

/// An absolute path for the batch script (tasks do not run in the driver's folder).
pub fn absolute(p: &Path) -> String {
    std::path::absolute(p)
        .unwrap_or_else(|_| p.to_path_buf())
        .display()
        .to_string()
}

/// What [`run_array`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum ArrayRun {
    /// Nothing was missing.
    NothingMissing,
    /// The script was written and not submitted (`--dry-run`).
    DryRun(PathBuf),
    /// An array ran (or an earlier one was waited for) and has finished.
    Finished,
}

/// Runs the missing tasks of an output folder as one Slurm array and waits for it.
///
/// With `resume`, an array submitted earlier for this folder that Slurm still holds is waited
/// for first, so that a driver killed while waiting resumes without submitting anything
/// twice. `missing` lists the task indices without a result (it is asked after that wait).
/// Each task runs `command` with its index appended.
pub fn run_array(
    out: &Path,
    name: &str,
    resume: bool,
    b: &BackendArgs,
    missing: &dyn Fn() -> Vec<usize>,
    command: Vec<String>,
) -> Result<ArrayRun, Error> {
    let opts = b.options()?;
    let dir = slurm_dir(out)?;
    let subs = read_submissions(&dir)?;
    if resume
        && !b.dry_run
        && let Some(last) = subs.last()
        && !cluster::active_tasks(&last.job_id)?.is_empty()
    {
        eprintln!(
            "waiting for array {} submitted earlier ({} tasks)",
            last.job_id,
            last.tasks.len()
        );
        wait(&last.job_id, last.tasks.len(), opts.poll)?;
    }
    let tasks = missing();
    if tasks.is_empty() {
        return Ok(ArrayRun::NothingMissing);
    }
    let job = ArrayJob {
        name: format!("cemdem-{name}"),
        tasks: tasks.clone(),
        command: std::iter::once(opts.binary.display().to_string())
            .chain(command)
            .collect(),
        dir: dir.clone(),
    };
    let script = write_script(&dir, name, subs.len(), &cluster::array_script(&job, &opts))?;
    if b.dry_run {
        return Ok(ArrayRun::DryRun(script));
    }
    clear_statuses(&dir, &tasks)?;
    let job_id = cluster::submit(&script)?;
    record_submission(
        &dir,
        &Submission {
            job_id: job_id.clone(),
            tasks: tasks.clone(),
            script: script
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        },
    )?;
    eprintln!(
        "submitted array {job_id}: {} tasks ({})",
        tasks.len(),
        cluster::array_list(&tasks)
    );
    wait(&job_id, tasks.len(), opts.poll)?;
    Ok(ArrayRun::Finished)
}

/// Waits for an array with a progress bar of finished tasks.
fn wait(job_id: &str, total: usize, poll: Duration) -> Result<(), Error> {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} Slurm tasks done")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    cluster::wait(job_id, poll, &mut |left| {
        bar.set_position(total.saturating_sub(left) as u64)
    })?;
    bar.finish_and_clear();
    Ok(())
}

/// After an array: `Ok` if no task is missing (and a stale `status.json` is removed),
/// otherwise writes `status.json` and returns the error that names each missing task, its
/// outcome and its log. `label` describes task k (for example "member 3, SR 0.77").
pub fn check_complete(
    out: &Path,
    missing: &[usize],
    label: &dyn Fn(usize) -> String,
) -> Result<(), Error> {
    let dir = slurm_dir(out)?;
    if missing.is_empty() {
        return clear_status(&dir);
    }
    let tasks: Vec<MissingTask> = missing
        .iter()
        .map(|&t| MissingTask {
            task: t,
            outcome: cluster::outcome(&dir, t),
            log: dir.join(format!("task_{t}.out")).display().to_string(),
        })
        .collect();
    write_status(&dir, &tasks)?;
    let lines: Vec<String> = tasks
        .iter()
        .map(|m| {
            let what = match m.outcome {
                TaskOutcome::Failed { code } => format!("failed with exit status {code}"),
                TaskOutcome::NoStatus => {
                    "ended without an exit status (cancelled or killed)".into()
                }
                TaskOutcome::Succeeded => "exited 0 but left no result".into(),
            };
            format!("task {} ({}) {what}; log {}", m.task, label(m.task), m.log)
        })
        .collect();
    Err(Error::Cluster(format!(
        "{} task(s) left no result; finished results are kept, and `--resume` submits only \
         the missing ones:\n  {}",
        tasks.len(),
        lines.join("\n  ")
    )))
}
