//! Independent DEM runs as Slurm job arrays: the batch script, its submission, the wait for
//! it, and what became of each task.
//!
//! A job array runs one `cemdem` task per DEM run (an ensemble member, an S–N point, a
//! calibration point). Each task writes its own result atomically into the output folder (a
//! shared file system), exactly where a local run writes it, and then its exit status into
//! `<slurm dir>/task_<k>.rc`. The results on disk stay the single source of truth: the
//! driver only submits, waits (polling `squeue`, so no accounting database is needed) and
//! then collects what is on disk. A task that left no result is reported with its exit status
//! (or none, when it was cancelled or killed) and its log, `task_<k>.out`.
//!
//! This module builds the script text and runs the Slurm commands; writing the script and the
//! job record is the output layer's.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::error::{Error, InputError, Result};

/// How array tasks are submitted.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// `--partition` (none: the cluster's default).
    pub partition: Option<String>,
    /// `--time`, as Slurm writes it (`[days-]hours:minutes:seconds`; none: the default).
    pub time_limit: Option<String>,
    /// `--cpus-per-task`; each task runs with that many worker threads.
    pub cpus_per_task: u32,
    /// Extra `#SBATCH` lines (with or without the `#SBATCH` prefix), for example
    /// `--account=civil` or `--mem-per-cpu=2G`.
    pub extra: Vec<String>,
    /// The `cemdem` binary the tasks run; it must be reachable from the compute nodes.
    pub binary: PathBuf,
    /// Interval between two `squeue` polls.
    pub poll: Duration,
}

/// One job array: the same command for every task index in `tasks`, with the task index
/// appended as the last argument.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayJob {
    /// `--job-name`.
    pub name: String,
    /// Task indices.
    pub tasks: Vec<usize>,
    /// The command (program first); the task index follows it.
    pub command: Vec<String>,
    /// The folder of the scripts, task logs and exit statuses (absolute).
    pub dir: PathBuf,
}

/// A submitted array, as the job record (`submissions.json`) keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// Slurm's job id of the array.
    pub job_id: String,
    /// The task indices it runs.
    pub tasks: Vec<usize>,
    /// The batch script (file name in the slurm folder).
    pub script: String,
}

/// What became of one task, from the files it left.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "state")]
pub enum TaskOutcome {
    /// It exited with status 0.
    Succeeded,
    /// It exited with this non-zero status.
    Failed {
        /// Exit status.
        code: i32,
    },
    /// It left no exit status: cancelled, killed, or never started.
    NoStatus,
}

/// `0-3,7,9-10`: the `--array` list of `tasks` (sorted, ranges merged).
pub fn array_list(tasks: &[usize]) -> String {
    let mut t = tasks.to_vec();
    t.sort_unstable();
    t.dedup();
    let mut parts = Vec::new();
    let mut k = 0;
    while k < t.len() {
        let mut j = k;
        while j + 1 < t.len() && t[j + 1] == t[j] + 1 {
            j += 1;
        }
        parts.push(if j == k {
            t[k].to_string()
        } else {
            format!("{}-{}", t[k], t[j])
        });
        k = j + 1;
    }
    parts.join(",")
}

/// Quotes one word for a POSIX shell.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Checks the options a user gave: single-line values without control characters, at least
/// one CPU per task.
pub fn check_options(o: &SlurmOptions) -> Result<()> {
    let bad = |field: &str, value: &str, allowed: &str| -> Error {
        InputError {
            file: "command line".into(),
            line: None,
            field: field.into(),
            value: value.into(),
            allowed: allowed.into(),
        }
        .into()
    };
    let line_ok = |s: &str| !s.is_empty() && !s.chars().any(|c| c.is_control());
    if let Some(p) = &o.partition
        && !line_ok(p)
    {
        return Err(bad("--partition", p, "a partition name on one line"));
    }
    if let Some(t) = &o.time_limit
        && (!line_ok(t)
            || !t
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-'))
    {
        return Err(bad(
            "--time-limit",
            t,
            "a Slurm time such as 30, 2:00:00 or 1-12:00:00",
        ));
    }
    if o.cpus_per_task == 0 || o.cpus_per_task > 1024 {
        return Err(bad(
            "--cpus-per-task",
            &o.cpus_per_task.to_string(),
            "1 to 1024",
        ));
    }
    for e in &o.extra {
        if !line_ok(e) {
            return Err(bad("--sbatch-line", e, "one line of sbatch options"));
        }
    }
    Ok(())
}

/// The batch script of an array job.
pub fn array_script(job: &ArrayJob, o: &SlurmOptions) -> String {
    let dir = job.dir.display().to_string();
    let mut s = String::from("#!/bin/bash\n");
    let mut opt = |line: String| {
        s.push_str("#SBATCH ");
        s.push_str(&line);
        s.push('\n');
    };
    opt(format!("--job-name={}", job.name));
    opt(format!("--array={}", array_list(&job.tasks)));
    opt(format!("--output={dir}/task_%a.out"));
    opt(format!("--cpus-per-task={}", o.cpus_per_task));
    if let Some(p) = &o.partition {
        opt(format!("--partition={p}"));
    }
    if let Some(t) = &o.time_limit {
        opt(format!("--time={t}"));
    }
    for e in &o.extra {
        let e = e.trim();
        opt(e.strip_prefix("#SBATCH").unwrap_or(e).trim().to_string());
    }
    s.push_str("# Written by cemdem: one task per DEM run. Each task writes its result into the\n");
    s.push_str("# output folder, then its exit status into task_<k>.rc.\n");
    s.push_str("task=$SLURM_ARRAY_TASK_ID\n");
    let cmd: Vec<String> = job.command.iter().map(|w| shell_quote(w)).collect();
    s.push_str(&cmd.join(" "));
    s.push_str(" \"$task\"\n");
    s.push_str("rc=$?\n");
    let rc = shell_quote(&format!("{dir}/task_"));
    s.push_str(&format!(
        "printf '%s\\n' \"$rc\" > {rc}\"$task\".rc.tmp && mv {rc}\"$task\".rc.tmp {rc}\"$task\".rc\n"
    ));
    s.push_str("exit $rc\n");
    s
}

/// Runs a Slurm command and returns its standard output.
fn slurm(program: &str, args: &[&str]) -> Result<String> {
    let out = Command::new(program).args(args).output().map_err(|e| {
        Error::Cluster(format!(
            "cannot run `{program}` ({e}); is Slurm installed and on PATH (and SLURM_CONF set \
             for a local Slurm)?"
        ))
    })?;
    if !out.status.success() {
        return Err(Error::Cluster(format!(
            "`{program} {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Submits a batch script with `sbatch --parsable` and returns the job id.
pub fn submit(script: &Path) -> Result<String> {
    let path = script.display().to_string();
    let out = slurm("sbatch", &["--parsable", &path])?;
    // `--parsable` prints `jobid[;cluster]`.
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Error::Cluster(format!(
            "sbatch printed no job id for {path}: {out:?}"
        )));
    }
    Ok(id)
}

/// The tasks of array `job_id` that Slurm still holds (pending or running); empty once the
/// array has finished, or when Slurm no longer knows the job.
pub fn active_tasks(job_id: &str) -> Result<Vec<String>> {
    let out = Command::new("squeue")
        .args(["-h", "-r", "-j", job_id, "-o", "%i %T"])
        .output()
        .map_err(|e| Error::Cluster(format!("cannot run `squeue` ({e})")))?;
    let err = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        // A job that has left the controller's memory is finished.
        if err.contains("Invalid job id") {
            return Ok(Vec::new());
        }
        return Err(Error::Cluster(format!(
            "`squeue -j {job_id}` failed: {}",
            err.trim()
        )));
    }
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.trim().to_string())
        .filter(|l| !l.is_empty())
        .collect())
}

/// Waits until array `job_id` has no task left in Slurm, polling every `poll`; `progress` gets
/// the number of tasks still held after each poll.
pub fn wait(job_id: &str, poll: Duration, progress: &mut dyn FnMut(usize)) -> Result<()> {
    loop {
        let left = active_tasks(job_id)?.len();
        progress(left);
        if left == 0 {
            return Ok(());
        }
        std::thread::sleep(poll);
    }
}

/// Cancels array `job_id` (all its tasks).
pub fn cancel(job_id: &str) -> Result<()> {
    slurm("scancel", &[job_id]).map(|_| ())
}

/// What became of task `task`, from its `task_<k>.rc` in `dir`.
pub fn outcome(dir: &Path, task: usize) -> TaskOutcome {
    match std::fs::read_to_string(dir.join(format!("task_{task}.rc"))) {
        Ok(t) => match t.trim().parse::<i32>() {
            Ok(0) => TaskOutcome::Succeeded,
            Ok(code) => TaskOutcome::Failed { code },
            Err(_) => TaskOutcome::NoStatus,
        },
        Err(_) => TaskOutcome::NoStatus,
    }
}

/// The environment variable that makes the array task of that index fail (exit status 1)
/// before it runs: a simulated bad node, for the fault tests.
pub const FAULT_TASK_ENV: &str = "CEMDEM_FAULT_TASK";

/// Whether the fault hook names task `task`.
pub fn fault_injected(task: usize) -> bool {
    std::env::var(FAULT_TASK_ENV)
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        == Some(task)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> SlurmOptions {
        SlurmOptions {
            partition: Some("short".into()),
            time_limit: Some("2:00:00".into()),
            cpus_per_task: 2,
            extra: vec!["--account=civil".into(), "#SBATCH --mem-per-cpu=2G".into()],
            binary: "/opt/cemdem".into(),
            poll: Duration::from_secs(1),
        }
    }

    #[test]
    fn array_lists_merge_runs_of_indices() {
        assert_eq!(array_list(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_list(&[9, 7, 0, 1, 10, 3]), "0-1,3,7,9-10");
        assert_eq!(array_list(&[5]), "5");
        assert_eq!(array_list(&[]), "");
    }

    #[test]
    fn words_are_quoted_for_the_shell() {
        assert_eq!(shell_quote("/a/b.toml"), "/a/b.toml");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
        assert_eq!(shell_quote("$HOME"), "'$HOME'");
    }

    #[test]
    fn the_script_carries_every_option_and_records_the_exit_status() {
        let job = ArrayJob {
            name: "cemdem-ensemble".into(),
            tasks: vec![0, 1, 3],
            command: vec![
                "/opt/cemdem".into(),
                "ensemble".into(),
                "/s/a b.toml".into(),
            ],
            dir: "/scratch/out/slurm".into(),
        };
        let s = array_script(&job, &opts());
        for line in [
            "#SBATCH --job-name=cemdem-ensemble\n",
            "#SBATCH --array=0-1,3\n",
            "#SBATCH --output=/scratch/out/slurm/task_%a.out\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --partition=short\n",
            "#SBATCH --time=2:00:00\n",
            "#SBATCH --account=civil\n",
            "#SBATCH --mem-per-cpu=2G\n",
            "/opt/cemdem ensemble '/s/a b.toml' \"$task\"\n",
            "mv /scratch/out/slurm/task_\"$task\".rc.tmp /scratch/out/slurm/task_\"$task\".rc\n",
        ] {
            assert!(s.contains(line), "missing {line:?} in\n{s}");
        }
        assert!(s.starts_with("#!/bin/bash\n"));
    }

    #[test]
    fn bad_options_are_refused_with_the_field() {
        let mut o = opts();
        o.time_limit = Some("2h".into());
        let e = check_options(&o).unwrap_err().to_string();
        assert!(e.contains("--time-limit"), "{e}");
        let mut o = opts();
        o.extra = vec!["--mem=1G\n#SBATCH --x".into()];
        assert!(
            check_options(&o)
                .unwrap_err()
                .to_string()
                .contains("--sbatch-line")
        );
        let mut o = opts();
        o.cpus_per_task = 0;
        assert!(check_options(&o).is_err());
        assert!(check_options(&opts()).is_ok());
    }

    #[test]
    fn outcomes_come_from_the_exit_status_files() {
        let dir = std::env::temp_dir().join(format!("cemdem-cluster-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("task_0.rc"), "0\n").unwrap();
        std::fs::write(dir.join("task_1.rc"), "3\n").unwrap();
        std::fs::write(dir.join("task_2.rc"), "").unwrap();
        assert_eq!(outcome(&dir, 0), TaskOutcome::Succeeded);
        assert_eq!(outcome(&dir, 1), TaskOutcome::Failed { code: 3 });
        assert_eq!(outcome(&dir, 2), TaskOutcome::NoStatus);
        assert_eq!(outcome(&dir, 9), TaskOutcome::NoStatus);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
