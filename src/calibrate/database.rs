//! The run database of a campaign: `evaluations.jsonl` in the output folder, one JSON line
//! per parameter point evaluated with the DEM (parameters, seeds, fidelity, outputs, wall
//! time, status), appended and synced as each point finishes.
//!
//! Every point has a key: a hash of the stage, the unit coordinates (exact bits), the
//! packing seeds, the fidelity and the model revision (`solver::MODEL_REVISION`, so results
//! of an older model are not reused). The calibration is deterministic given its results, so a
//! rerun (or `--resume` after a kill) asks for the same points in the same order and finds
//! them here: nothing finished is lost or recomputed. A torn last line (a kill during the
//! write) is ignored and that point is run again.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Why a point was evaluated.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Purpose {
    /// Initial space-filling design.
    #[default]
    Design,
    /// Expected-improvement infill.
    Infill,
    /// The surrogate's optimum on the calibration packings.
    Optimum,
    /// The optimum on fresh packings.
    Confirm,
    /// A step of Nelder–Mead run directly on the DEM (benchmark baseline).
    Direct,
}

/// One evaluated parameter point.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Evaluation {
    /// Database key (see the module docs).
    pub key: String,
    /// `monotonic` or `fatigue`.
    pub stage: String,
    /// Why it was run.
    pub purpose: Purpose,
    /// Unit-cube coordinates.
    pub unit: Vec<f64>,
    /// Physical parameter values by name (scene-file units).
    pub params: Vec<(String, f64)>,
    /// Packing seeds.
    pub seeds: Vec<u64>,
    /// Fidelity preset (or `scene` for the scene's own settings).
    pub fidelity: String,
    /// Misfit (`None` if every DEM run of the point failed).
    pub misfit: Option<f64>,
    /// DEM runs made for this point.
    pub dem_runs: usize,
    /// DEM runs that failed (instability, NaN, no quasi-static response, …), with why.
    pub failures: Vec<String>,
    /// Response features (e.g. `flexural_strength_mpa` mean over the packings).
    pub features: Vec<(String, f64)>,
    /// The model's mean curve on the misfit grid, or its lives: what the report draws.
    pub curve: Vec<(f64, f64)>,
    /// Fatigue stage: every cyclic run's life and degradation record.
    #[serde(default)]
    pub lives: Vec<super::misfit::ModelLife>,
    /// Monotonic stage: each packing's stress on the misfit grid (Pa), in seed order; empty
    /// if a packing's run failed (records written before this field existed have none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub packing_curves: Vec<Vec<f64>>,
    /// Wall time of the point (s).
    pub wall_s: f64,
    /// Fingerprint of the lab data the misfit was computed against
    /// (`StageData::fingerprint`); `None` in records written before 2026-12-16 and in P_ult
    /// records, which do not depend on the data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<String>,
}

/// FNV-1a over a description of the point.
pub fn key(stage: &str, unit: &[f64], seeds: &[u64], fidelity: &str, context: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: &[u8]| {
        for &x in b {
            h ^= u64::from(x);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(stage.as_bytes());
    for u in unit {
        eat(&u.to_bits().to_le_bytes());
    }
    for s in seeds {
        eat(&s.to_le_bytes());
    }
    eat(fidelity.as_bytes());
    eat(context.as_bytes());
    format!("{h:016x}")
}

/// The database: records on disk and an index by key.
pub struct Database {
    path: PathBuf,
    by_key: HashMap<String, Evaluation>,
    file: Mutex<std::fs::File>,
    /// DEM runs reused from disk in this run.
    pub reused: std::sync::atomic::AtomicUsize,
    /// Wall time of each evaluation this run used, stored or new, by key (s).
    used: Mutex<HashMap<String, f64>>,
}

impl Database {
    /// Opens (or creates) `dir/evaluations.jsonl`. With `fresh`, an existing file is moved
    /// aside to `evaluations.jsonl.old` first.
    pub fn open(dir: &Path, fresh: bool) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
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

    /// A stored evaluation.
    pub fn get(&self, key: &str) -> Option<Evaluation> {
        let e = self.by_key.get(key).cloned();
        if let Some(e) = &e {
            self.reused
                .fetch_add(e.dem_runs, std::sync::atomic::Ordering::Relaxed);
            self.mark_used(e);
        }
        e
    }

    fn mark_used(&self, e: &Evaluation) {
        if let Ok(mut u) = self.used.lock() {
            u.insert(e.key.clone(), e.wall_s);
        }
    }

    /// The DEM compute time of the evaluations this run used (s): each one's wall time as
    /// recorded when it ran, whether it was run now or found in the database. A rerun from
    /// the database reports the original campaign's cost here.
    pub fn used_wall_s(&self) -> f64 {
        self.used.lock().map_or(0.0, |u| {
            let mut w: Vec<(&String, &f64)> = u.iter().collect();
            w.sort_by(|a, b| a.0.cmp(b.0));
            w.iter().map(|(_, s)| **s).sum()
        })
    }

    /// Appends an evaluation and syncs the file.
    pub fn append(&self, e: &Evaluation) -> Result<()> {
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
}
