//! The cycle-jump study of a cyclic scene: the test with every cycle explicit (ΔN = 1, the
//! reference) against the same test with each jump tolerance (damage increment per jump), on
//! the same packing. Errors are the relative error of N_f and the RMS error of the
//! modulus-ratio curve against the reference.

use serde::{Deserialize, Serialize};

use super::pareto;
use crate::error::Result;
use crate::lab::{CycleRecord, CyclicRun, run_cyclic_scene};
use crate::scene::{Scene, TestSection};

/// The ΔN = 1 reference run (what the study's cache keeps).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct JumpReference {
    /// Cycles to failure (or at runout).
    pub cycles_to_failure: f64,
    /// Wall time (s).
    pub wall_s: f64,
    /// Explicit cycles (every cycle).
    pub explicit_cycles: usize,
    /// Modulus of the first explicit cycle after warm-up (Pa).
    pub initial_modulus: f64,
    /// Every cycle.
    pub cycles: Vec<CycleRecord>,
}

/// One jump tolerance of the study.
#[derive(Debug, Clone)]
pub struct JumpRow {
    /// `jump_damage`.
    pub tolerance: f64,
    /// Wall time (s).
    pub wall_s: f64,
    /// Cycles to failure.
    pub cycles_to_failure: f64,
    /// Explicit cycles.
    pub explicit_cycles: usize,
    /// |N_f / N_f,ref − 1|.
    pub error_cycles_to_failure: f64,
    /// RMS of the modulus-ratio difference at the run's explicit cycles.
    pub error_curve: f64,
    /// `limit:count;…` of the run's explicit cycles (what set each jump).
    pub jump_limits: String,
}

impl JumpRow {
    /// The larger of the two errors.
    pub fn worst(&self) -> f64 {
        self.error_cycles_to_failure.max(self.error_curve)
    }
}

/// The study's result.
#[derive(Debug, Clone)]
pub struct CycleJumpStudy {
    /// The reference.
    pub reference: JumpReference,
    /// Each tolerance, in the order given.
    pub rows: Vec<JumpRow>,
    /// Whether each row is on the Pareto front of (wall time, worst error).
    pub front: Vec<bool>,
}

/// The scene with `jump_damage` set (0: every cycle explicit).
fn with_tolerance(scene: &Scene, tol: f64) -> Scene {
    let mut sc = scene.clone();
    if let TestSection::Cyclic(t) = &mut sc.file.test {
        t.jump_damage = tol;
    }
    sc
}

/// Runs the ΔN = 1 reference.
pub fn reference_run(scene: &Scene) -> Result<JumpReference> {
    let run = run_cyclic_scene(&with_tolerance(scene, 0.0), &mut |_| {})?;
    Ok(JumpReference {
        cycles_to_failure: run.summary.cycles_to_failure,
        wall_s: run.summary.wall_s,
        explicit_cycles: run.summary.explicit_cycles,
        initial_modulus: run.result.initial_modulus,
        cycles: run.result.cycles.clone(),
    })
}

/// Modulus ratio of the reference at cycle `n` (linear interpolation).
pub fn ratio_at(reference: &[CycleRecord], e0: f64, n: f64) -> f64 {
    let (Some(first), Some(last)) = (reference.first(), reference.last()) else {
        return f64::NAN;
    };
    let k = reference.partition_point(|c| c.cycle < n);
    if k == 0 {
        return first.modulus / e0;
    }
    if k >= reference.len() {
        return last.modulus / e0;
    }
    let (a, b) = (&reference[k - 1], &reference[k]);
    let t = (n - a.cycle) / (b.cycle - a.cycle);
    (a.modulus + t * (b.modulus - a.modulus)) / e0
}

fn row(tol: f64, run: &CyclicRun, reference: &JumpReference) -> JumpRow {
    let (r, s) = (&run.result, &run.summary);
    let e0 = r.initial_modulus;
    let sq: f64 = r
        .cycles
        .iter()
        .map(|c| {
            (c.modulus / e0 - ratio_at(&reference.cycles, reference.initial_modulus, c.cycle))
                .powi(2)
        })
        .sum();
    JumpRow {
        tolerance: tol,
        wall_s: s.wall_s,
        cycles_to_failure: s.cycles_to_failure,
        explicit_cycles: s.explicit_cycles,
        error_cycles_to_failure: (s.cycles_to_failure / reference.cycles_to_failure - 1.0).abs(),
        error_curve: (sq / r.cycles.len().max(1) as f64).sqrt(),
        jump_limits: s
            .jump_limits
            .iter()
            .map(|(l, n)| format!("{}:{n}", l.name()))
            .collect::<Vec<_>>()
            .join(";"),
    }
}

/// Runs each tolerance against `reference`; `each` is told of every finished row.
pub fn cycle_jump_study(
    scene: &Scene,
    tolerances: &[f64],
    reference: JumpReference,
    each: &mut dyn FnMut(&JumpRow),
) -> Result<CycleJumpStudy> {
    let mut rows = Vec::with_capacity(tolerances.len());
    for &tol in tolerances {
        let run = run_cyclic_scene(&with_tolerance(scene, tol), &mut |_| {})?;
        let r = row(tol, &run, &reference);
        each(&r);
        rows.push(r);
    }
    let front = pareto(
        &rows
            .iter()
            .map(|r| (r.wall_s, r.worst()))
            .collect::<Vec<_>>(),
    );
    Ok(CycleJumpStudy {
        reference,
        rows,
        front,
    })
}
