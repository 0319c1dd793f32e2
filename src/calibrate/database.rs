//! The run database of a campaign: one record per parameter point evaluated with the DEM
//! (parameters, seeds, fidelity, outputs, wall time, status), kept by a [`RunStore`] as each
//! point finishes (the output layer's `evaluations.jsonl`).
//!
//! Every point has a key: a fingerprint of the stage, the unit coordinates (exact bits), the
//! packing seeds, the fidelity and the model revision (`solver::MODEL_REVISION`, so results
//! of an older model are not reused). The calibration is deterministic given its results, so a
//! rerun (or `--resume` after a kill) asks for the same points in the same order and finds
//! them in the store: nothing finished is lost or recomputed.

use serde::{Deserialize, Serialize};

use crate::error::Result;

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

/// The feature holding a stage-1 point's fitted stress scale λ ([`super::scale`]).
pub const STRESS_SCALE: &str = "stress_scale";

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
    /// The model's mean curve on the misfit grid, or its lives: what the report draws. In a
    /// stage with the stress-scale reduction, the curve of the run at the reference stiffness;
    /// the fitted material's is this times the `stress_scale` feature.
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

impl Evaluation {
    /// The fitted stress scale λ of a stage-1 point that has one.
    pub fn stress_scale(&self) -> Option<f64> {
        self.features
            .iter()
            .find(|(k, _)| k == STRESS_SCALE)
            .map(|(_, v)| *v)
    }

    /// The model's curve for the point's material: `curve`, times λ if it has one.
    pub fn scaled_curve(&self) -> Vec<(f64, f64)> {
        let l = self.stress_scale().unwrap_or(1.0);
        self.curve.iter().map(|&(x, y)| (x, l * y)).collect()
    }
}

/// The key of a point: the fingerprint of its stage, unit coordinates, packing seeds,
/// fidelity and context (scene text and model revision).
pub fn key(stage: &str, unit: &[f64], seeds: &[u64], fidelity: &str, context: &str) -> String {
    crate::fingerprint::Fingerprint::new()
        .text(stage)
        .f64s(unit)
        .u64s(seeds)
        .text(fidelity)
        .text(context)
        .hex()
}

/// Where a campaign's evaluations are kept.
pub trait RunStore: Sync {
    /// A stored evaluation; counts it as reused and as used by this run.
    fn get(&self, key: &str) -> Option<Evaluation>;
    /// Whether the store holds `key` (counts nothing).
    fn contains(&self, key: &str) -> bool;
    /// Keeps a new evaluation (whole or not at all) and counts it as used by this run.
    fn append(&self, e: &Evaluation) -> Result<()>;
    /// The store's name in messages (the database file).
    fn name(&self) -> String;
    /// DEM runs found in the store instead of being run again.
    fn reused_runs(&self) -> usize;
    /// The DEM compute time of the evaluations this run used (s): each one's wall time as
    /// recorded when it ran, whether it was run now or found in the store.
    fn used_wall_s(&self) -> f64;
}
