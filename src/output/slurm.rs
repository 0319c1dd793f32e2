//! The files of a Slurm run in `<out>/slurm/`: the batch scripts, the record of submitted
//! arrays (`submissions.json`) and, after a run that left tasks without a result,
//! `status.json`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::files::{remove_if_exists, write_file_atomic, write_json};
use crate::cluster::{Submission, TaskOutcome};
use crate::error::{Error, Result};

/// The `slurm/` folder of an output folder, created if missing, as an absolute path (the
/// compute nodes write into it).
pub fn slurm_dir(out: &Path) -> Result<PathBuf> {
    let dir = out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    std::path::absolute(&dir).map_err(|e| Error::io(&dir, e))
}

/// Writes batch script number `n` of `name` and returns its path.
pub fn write_script(dir: &Path, name: &str, n: usize, text: &str) -> Result<PathBuf> {
    let path = dir.join(format!("{name}_{n}.sbatch"));
    write_file_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// The arrays submitted so far for this output folder (empty if none).
pub fn read_submissions(dir: &Path) -> Result<Vec<Submission>> {
    let path = dir.join("submissions.json");
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| Error::Record {
            file: path.display().to_string(),
            message: format!("not a submission record of this version: {e}"),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(Error::io(&path, e)),
    }
}

/// Appends a submitted array to `submissions.json` (atomically replaced).
pub fn record_submission(dir: &Path, s: &Submission) -> Result<()> {
    let mut all = read_submissions(dir)?;
    all.push(s.clone());
    let text = serde_json::to_string_pretty(&all)?;
    write_file_atomic(&dir.join("submissions.json"), text.as_bytes())
}

/// Removes the exit-status files of `tasks` before they are submitted again, so that an
/// outcome read later belongs to the new attempt.
pub fn clear_statuses(dir: &Path, tasks: &[usize]) -> Result<()> {
    for t in tasks {
        remove_if_exists(&dir.join(format!("task_{t}.rc")))?;
    }
    Ok(())
}

/// One task that left no result.
#[derive(Debug, Clone, Serialize)]
pub struct MissingTask {
    /// Task index (the plan index of the run).
    pub task: usize,
    /// What the task's files say.
    pub outcome: TaskOutcome,
    /// Its Slurm log.
    pub log: String,
}

/// Writes `status.json`: the tasks that left no result.
pub fn write_status(dir: &Path, missing: &[MissingTask]) -> Result<()> {
    write_json(&dir.join("status.json"), &missing)
}

/// Removes a `status.json` of an earlier attempt (after a run that completed).
pub fn clear_status(dir: &Path) -> Result<()> {
    remove_if_exists(&dir.join("status.json"))
}

/// Writes the point jobs of one calibration batch as `batch_<fingerprint>.json` (the same
/// name when a resumed campaign asks for the same batch again) and returns its path.
pub fn write_batch(dir: &Path, jobs: &[crate::calibrate::PointJob]) -> Result<PathBuf> {
    let mut f = crate::fingerprint::Fingerprint::new();
    for j in jobs {
        f = f.text(&j.key);
    }
    let path = dir.join(format!("batch_{}.json", f.hex()));
    write_file_atomic(&path, serde_json::to_string(jobs)?.as_bytes())?;
    Ok(path)
}

/// The point jobs of a batch file.
pub fn read_batch(path: &Path) -> Result<Vec<crate::calibrate::PointJob>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::Record {
        file: path.display().to_string(),
        message: format!("not a batch of point jobs of this version: {e}"),
    })
}

fn point_path(dir: &Path, key: &str) -> PathBuf {
    dir.join("points").join(format!("{key}.json"))
}

/// Keeps the record an array task evaluated (`points/<key>.json`, atomically).
pub fn write_point_result(dir: &Path, e: &crate::calibrate::database::Evaluation) -> Result<()> {
    let p = point_path(dir, &e.key);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).map_err(|err| Error::io(parent, err))?;
    }
    write_file_atomic(&p, serde_json::to_string(e)?.as_bytes())
}

/// The record an array task left for `key`, if any.
pub fn read_point_result(dir: &Path, key: &str) -> Option<crate::calibrate::database::Evaluation> {
    let text = std::fs::read_to_string(point_path(dir, key)).ok()?;
    serde_json::from_str(&text).ok()
}
