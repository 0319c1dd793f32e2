//! The benchmark baseline: argmin's Nelder–Mead run directly on the DEM misfit of stage 1,
//! with the same data, packings, fidelity and budget of parameter points as the surrogate
//! search.

use std::sync::Mutex;

use serde::Serialize;

use super::campaign::Campaign;
use super::database::{Purpose, RunStore};
use super::evaluate::{StageContext, StageData};
use super::misfit::MonotonicTarget;
use super::nm::minimise;
use super::{calibration_seeds, fidelity_label};
use crate::error::Result;

/// What the direct search reached.
#[derive(Debug, Clone, Serialize)]
pub struct DirectOutcome {
    /// Starting point (unit cube).
    pub start: Vec<f64>,
    /// Parameter points evaluated (the budget).
    pub points: usize,
    /// DEM runs made.
    pub dem_runs: usize,
    /// DEM runs until the misfit first reached the target (None: not within the budget).
    pub dem_runs_to_target: Option<usize>,
    /// Every point the search evaluated was infeasible (no DEM run could be made there, for
    /// example C0 ≤ σt0·tanφ): the simplex had nothing to follow and stopped. Such a start
    /// says nothing about how many runs Nelder–Mead needs and is left out of the medians.
    pub infeasible: bool,
    /// The target misfit.
    pub target_misfit: f64,
    /// Best misfit found.
    pub best_misfit: f64,
    /// Misfit of every evaluated point, in order.
    pub misfits: Vec<Option<f64>>,
    /// Best parameter values (scene-file units).
    pub best_params: Vec<(String, f64)>,
}

/// Starting points of the baseline: the centre of the bounds, then `n − 1` uniform points
/// (seeded by the campaign seed), so the result does not hang on one start.
pub fn starts(c: &Campaign, n: usize) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let d = c.file.monotonic.parameters.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(c.file.seed ^ 0xD1_EC7);
    let mut v = vec![vec![0.5; d]];
    for _ in 1..n.max(1) {
        v.push((0..d).map(|_| rng.random::<f64>()).collect());
    }
    v
}

/// Runs Nelder–Mead from `start` (initial simplex edge 0.25 of each range, the start moved
/// to at most 0.75 so the simplex begins inside the box) until `budget` points have been
/// evaluated.
pub fn direct_nelder_mead(
    c: &Campaign,
    db: &dyn RunStore,
    budget: usize,
    target: f64,
    start: &[f64],
) -> Result<DirectOutcome> {
    let m = &c.file.monotonic;
    let tgt = MonotonicTarget::new(&c.curves);
    let seeds = calibration_seeds(c.file.seed, 1, m.specimens);
    let ctx = StageContext {
        stage: "monotonic",
        scene: &c.monotonic_scene,
        params: &m.parameters,
        fidelity: fidelity_label(c),
        db,
        data: StageData::Monotonic(&tgt),
        executor: None,
        // The baseline searches every parameter with the DEM.
        scale: None,
        paris_scale: None,
    };
    let x0: Vec<f64> = start.iter().map(|v| v.clamp(0.0, 0.75)).collect();
    // The outcome is filled in as the search runs.
    let log = Mutex::new(DirectOutcome {
        start: x0.clone(),
        points: 0,
        dem_runs: 0,
        dem_runs_to_target: None,
        infeasible: false,
        target_misfit: target,
        best_misfit: f64::INFINITY,
        misfits: vec![],
        best_params: vec![],
    });
    let failure: Mutex<Option<crate::error::Error>> = Mutex::new(None);
    let f = |u: &[f64]| -> f64 {
        let inside: Vec<f64> = u.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let penalty: f64 = u.iter().map(|v| (-v).max(0.0) + (v - 1.0).max(0.0)).sum();
        let Ok(mut l) = log.lock() else {
            return f64::MAX;
        };
        if l.misfits.len() >= budget {
            return f64::MAX;
        }
        match ctx.evaluate(&[inside], &seeds, Purpose::Direct) {
            Ok(mut v) => {
                let e = v.remove(0);
                l.dem_runs += e.dem_runs;
                if let Some(mis) = e.misfit {
                    if mis <= target && l.dem_runs_to_target.is_none() {
                        l.dem_runs_to_target = Some(l.dem_runs);
                    }
                    if mis < l.best_misfit {
                        l.best_misfit = mis;
                        l.best_params = e.params.clone();
                    }
                }
                l.misfits.push(e.misfit);
                e.misfit.map_or(1e3, |m| m + penalty)
            }
            Err(e) => {
                if let Ok(mut s) = failure.lock() {
                    *s = Some(e);
                }
                l.misfits.push(None);
                f64::MAX
            }
        }
    };
    minimise(&f, &x0, 0.25, 10 * budget as u64, 1e-12);
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut out = log
        .into_inner()
        .map_err(|_| crate::error::Error::internal("direct search lock poisoned"))?;
    out.points = out.misfits.len();
    out.infeasible = out.dem_runs == 0;
    Ok(out)
}
