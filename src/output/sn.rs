//! The files of `cemdem sn`: `sn.csv` (`stress_ratio,cycles_to_failure,runout`),
//! `summary.json` (the S–N behaviours: falling life, slope b, endurance limit), `sn.svg` and
//! the report bundle.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::bundle::write_index;
use super::files::write_file_atomic;
use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::scene::lab_data::SnPoint;

/// Failures count within this many cycles for the endurance limit (the seed's 10⁶).
pub const SN_HORIZON: f64 = 1e6;

/// One finished S–N test, as `points/sr<SR>.json` keeps it (so that an interrupted or
/// cluster-run `cemdem sn` resumes with only the missing stress ratios).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SnRecord {
    /// The point.
    pub stress_ratio: f64,
    /// Cycles to failure, or reached by a runout.
    pub cycles: f64,
    /// Whether the test ran out.
    pub runout: bool,
    /// How it ended (`Debug` of the failure mode).
    pub failure_mode: String,
    /// Solved cycles.
    pub explicit_cycles: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Fingerprint of the scene text and model revision it was run with.
    pub scene_key: u64,
}

/// The `points/` folder of an S–N output folder.
pub struct SnPointFiles {
    dir: PathBuf,
}

impl SnPointFiles {
    /// The point folder of `out`, created if missing (`out` is claimed as an output folder
    /// first: [`super::folder::claim`]).
    pub fn create(out: &Path) -> Result<Self> {
        super::folder::claim(out, false)?;
        let dir = out.join("points");
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(Self { dir })
    }

    fn path(&self, sr: f64) -> PathBuf {
        self.dir.join(format!("sr{sr:.4}.json"))
    }

    /// The stored test at `sr` run with scene `key`, if any.
    pub fn load(&self, sr: f64, key: u64) -> Option<SnRecord> {
        let text = std::fs::read_to_string(self.path(sr)).ok()?;
        serde_json::from_str::<SnRecord>(&text)
            .ok()
            .filter(|r| r.scene_key == key && r.stress_ratio == sr)
    }

    /// Keeps a finished test (whole or not at all).
    pub fn save(&self, r: &SnRecord) -> Result<()> {
        let text = serde_json::to_string_pretty(r)?;
        write_file_atomic(&self.path(r.stress_ratio), text.as_bytes())
    }

    /// Removes the stored test at `sr`, if any.
    pub fn remove(&self, sr: f64) -> Result<()> {
        super::files::remove_if_exists(&self.path(sr))
    }
}

/// Writes the S–N points of `scene` into `out`, each file replaced atomically; the stored
/// tests in `points/` (and a cluster run's `slurm/`) stay.
pub fn write_sn_outputs(points: &[SnPoint], scene: &Scene, out: &Path) -> Result<()> {
    super::folder::claim(out, false)?;
    let file = |name: &str| out.join(name);
    let mut csv = String::from("stress_ratio,cycles_to_failure,runout\n");
    for p in points {
        csv.push_str(&format!("{},{},{}\n", p.stress_ratio, p.cycles, p.runout));
    }
    write_file_atomic(&file("sn.csv"), csv.as_bytes())?;
    let triples: Vec<(f64, f64, bool)> = points
        .iter()
        .map(|p| (p.stress_ratio, p.cycles, p.runout))
        .collect();
    let summary = crate::design::fits::sn_behaviour(&triples, SN_HORIZON);
    write_file_atomic(
        &file("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let name = scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!("S–N curve — {name}, seed {}", scene.file.specimen.seed);
    let svg = crate::report::sn_svg(points, &title)?;
    write_file_atomic(&file("sn.svg"), svg.as_bytes())?;

    write_index(out, "cemdem sn — figures")?;
    Ok(())
}
