//! The run database of a campaign on disk: `evaluations.jsonl` in the output folder, one JSON
//! line per evaluated point, appended and synced as each point finishes. A torn last line (a
//! kill during the write) is ignored and that point is run again.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::calibrate::database::{Evaluation, RunStore};
use crate::error::{Error, Result};

/// The run database file: records on disk and an index by key.
pub struct RunDatabase {
    path: PathBuf,
    by_key: HashMap<String, Evaluation>,
    file: Mutex<std::fs::File>,
    /// DEM runs reused from disk in this run.
    reused: std::sync::atomic::AtomicUsize,
    /// Wall time of each evaluation this run used, stored or new, by key (s).
    used: Mutex<HashMap<String, f64>>,
}

impl RunDatabase {
    /// Opens (or creates) `dir/evaluations.jsonl`. With `fresh`, an existing file is moved
    /// aside to `evaluations.jsonl.old` first.
    pub fn open(dir: &Path, fresh: bool) -> Result<Self> {
        super::folder::claim(dir, false)?;
        let path = dir.join("evaluations.jsonl");
        if fresh && path.exists() {
            let old = dir.join("evaluations.jsonl.old");
            std::fs::rename(&path, &old).map_err(|e| Error::io(&path, e))?;
        }
        let mut by_key = HashMap::new();
        if let Ok(text) = std::fs::read_to_string(&path) {
            for line in text.lines() {
                // A torn last line from a kill does not parse and is dropped.
                if let Ok(e) = serde_json::from_str::<Evaluation>(line) {
                    by_key.insert(e.key.clone(), e);
                }
            }
        }
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        // End a torn last line so the next record starts on its own line.
        if std::fs::read(&path).is_ok_and(|b| b.last().is_some_and(|&c| c != b'\n')) {
            file.write_all(b"\n").map_err(|e| Error::io(&path, e))?;
        }
        Ok(Self {
            path,
            by_key,
            file: Mutex::new(file),
            reused: Default::default(),
            used: Default::default(),
        })
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mark_used(&self, e: &Evaluation) {
        if let Ok(mut u) = self.used.lock() {
            u.insert(e.key.clone(), e.wall_s);
        }
    }
}

impl RunStore for RunDatabase {
    fn get(&self, key: &str) -> Option<Evaluation> {
        let e = self.by_key.get(key).cloned();
        if let Some(e) = &e {
            self.reused
                .fetch_add(e.dem_runs, std::sync::atomic::Ordering::Relaxed);
            self.mark_used(e);
        }
        e
    }

    fn contains(&self, key: &str) -> bool {
        self.by_key.contains_key(key)
    }

    fn append(&self, e: &Evaluation) -> Result<()> {
        self.mark_used(e);
        let mut line = serde_json::to_string(e)?;
        line.push('\n');
        let mut f = self
            .file
            .lock()
            .map_err(|_| Error::internal("run database lock poisoned"))?;
        f.write_all(line.as_bytes())
            .and_then(|_| f.sync_data())
            .map_err(|e| Error::io(&self.path, e))
    }

    fn name(&self) -> String {
        self.path.display().to_string()
    }

    fn reused_runs(&self) -> usize {
        self.reused.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn used_wall_s(&self) -> f64 {
        self.used.lock().map_or(0.0, |u| {
            let mut w: Vec<(&String, &f64)> = u.iter().collect();
            w.sort_by(|a, b| a.0.cmp(b.0));
            w.iter().map(|(_, s)| **s).sum()
        })
    }
}
