//! True DEM evaluations of a parameter point: the packings run in parallel (rayon), the
//! misfit against the lab data, and the record for the run database. A run that fails
//! (instability, NaN, no quasi-static response) is recorded and left out; a point whose runs
//! all fail has no misfit and is left out of the surrogate, never fatal.

use std::time::Instant;

use rayon::prelude::*;

use super::database::{Evaluation, Purpose, RunStore, key};
use super::misfit::{ModelLife, MonotonicTarget, degradation_misfit, mean_curve, sn_misfit};
use super::params::{Parameter, apply};
use crate::error::{Error, InputError, Result};
use crate::lab::run_monotonic_scene;
use crate::scene::Scene;
use crate::scene::lab_data::{DegradationCurve, SnPoint};

/// What every evaluation of a stage shares.
pub struct StageContext<'a> {
    /// `monotonic` or `fatigue`.
    pub stage: &'static str,
    /// The scene whose fields the parameters set.
    pub scene: &'a Scene,
    /// Free parameters.
    pub params: &'a [Parameter],
    /// Fidelity label for the records.
    pub fidelity: String,
    /// Run database.
    pub db: &'a dyn RunStore,
    /// Stage-specific data.
    pub data: StageData<'a>,
}

/// The data a stage fits.
pub enum StageData<'a> {
    /// Stage 1.
    Monotonic(&'a MonotonicTarget),
    /// Stage 2, with the P_ult of each packing seed measured once (stage-1 parameters are
    /// fixed, so P_ult of a packing does not change from point to point).
    Fatigue {
        /// S–N points.
        sn: &'a [SnPoint],
        /// Degradation curves with their stress ratios.
        degradation: &'a [(f64, DegradationCurve)],
        /// Weights (S–N, degradation).
        weights: (f64, f64),
        /// P_ult by packing seed.
        ultimate: &'a [(u64, f64)],
        /// Cycle caps by stress ratio (`misfit::life_caps`), if the campaign sets a life cap.
        caps: Option<&'a [(f64, f64)]>,
    },
}

impl StageData<'_> {
    /// Fingerprint of the data the misfit is computed against (every value, the weights and,
    /// in stage 2, the stress ratios run): a record made against other data must not be
    /// reused, since its stored misfit is of those data.
    pub fn fingerprint(&self) -> String {
        let text = match self {
            StageData::Monotonic(t) => format!("{t:?}"),
            StageData::Fatigue {
                sn,
                degradation,
                weights,
                ..
            } => format!("{sn:?} {degradation:?} {weights:?}"),
        };
        key("data", &[], &[], "", &text)
    }

    /// Stress ratios the fatigue stage must run at.
    pub fn stress_ratios(&self) -> Vec<f64> {
        let StageData::Fatigue {
            sn, degradation, ..
        } = self
        else {
            return vec![];
        };
        super::misfit::tested_stress_ratios(sn, degradation)
    }
}

impl StageContext<'_> {
    /// Evaluates the points (in parallel), reusing the database; returns them in order.
    pub fn evaluate(
        &self,
        points: &[Vec<f64>],
        seeds: &[u64],
        purpose: Purpose,
    ) -> Result<Vec<Evaluation>> {
        // Once per batch: the data do not change from point to point.
        let data = self.data.fingerprint();
        points
            .par_iter()
            .map(|u| self.evaluate_one(u, seeds, purpose, &data))
            .collect()
    }

    /// Whether the parameters at `u` make a valid material (e.g. C0 > σt0·tan φ); the reason
    /// if not.
    pub fn feasible(&self, u: &[f64]) -> std::result::Result<(), String> {
        let mut file = self.scene.file.clone();
        apply(&mut file, self.params, u);
        crate::scene::material_params(&file.material).map(|_| ())
    }

    /// The stored record of the point, or `None` if it must be run. A record made against
    /// other lab data is refused (its misfit is of those data).
    fn stored(&self, k: &str, data: &str) -> Result<Option<Evaluation>> {
        let Some(e) = self.db.get(k) else {
            return Ok(None);
        };
        // Records written before fingerprints existed (`data` empty) are taken as made
        // against these data.
        match &e.data {
            Some(d) if d != data => Err(Error::Input(InputError {
                file: self.db.name(),
                line: None,
                field: format!("stage {} point {}", self.stage, e.key),
                value: format!("run against other lab data (data fingerprint {d}, now {data})"),
                allowed: "a record whose stored misfit is of these data: rerun with --fresh \
                          (the old database is kept as evaluations.jsonl.old) or write to \
                          another --out"
                    .into(),
            })),
            _ => Ok(Some(e)),
        }
    }

    fn evaluate_one(
        &self,
        u: &[f64],
        seeds: &[u64],
        purpose: Purpose,
        data: &str,
    ) -> Result<Evaluation> {
        let revision = crate::solver::model_revision_tag();
        let context = match &self.data {
            StageData::Monotonic(_) => revision,
            // Stage-2 results depend on the stage-1 material of the scene, and on the caps.
            StageData::Fatigue { caps, .. } => format!(
                "{revision} {:?}{}",
                self.scene.file.material,
                caps.map_or(String::new(), |c| format!(" caps {c:?}"))
            ),
        };
        let k = key(self.stage, u, seeds, &self.fidelity, &context);
        if let Some(e) = self.stored(&k, data)? {
            return Ok(e);
        }
        let start = Instant::now();
        let mut file = self.scene.file.clone();
        let params = apply(&mut file, self.params, u);
        let mut e = Evaluation {
            key: k,
            stage: self.stage.to_string(),
            purpose,
            unit: u.to_vec(),
            params,
            seeds: seeds.to_vec(),
            fidelity: self.fidelity.clone(),
            data: Some(data.to_string()),
            ..Default::default()
        };
        if let Err(why) = crate::scene::material_params(&file.material) {
            // Not a DEM failure: the point is outside the material's valid region.
            e.failures = vec![format!("infeasible: {why}")];
            self.db.append(&e)?;
            return Ok(e);
        }
        let mut scene = self.scene.clone();
        scene.file = file;
        // Leave out what the misfit does not need.
        scene.file.outputs.cracks_svg = false;
        scene.file.outputs.report_svg = false;
        scene.file.numerics.energy_balance = false;
        match &self.data {
            StageData::Monotonic(target) => run_monotonic_point(&scene, seeds, target, &mut e),
            StageData::Fatigue { .. } => self.run_fatigue_point(&scene, seeds, &mut e),
        }
        e.wall_s = start.elapsed().as_secs_f64();
        self.db.append(&e)?;
        Ok(e)
    }

    /// Stage 2: the cyclic runs of a point at every tested stress ratio, their lives and
    /// degradation, and the weighted S–N and degradation misfit, into `e`.
    fn run_fatigue_point(&self, scene: &Scene, seeds: &[u64], e: &mut Evaluation) {
        let StageData::Fatigue {
            sn,
            degradation,
            weights,
            ultimate,
            caps,
        } = &self.data
        else {
            return;
        };
        let ratios = self.data.stress_ratios();
        let runs = crate::lab::run_grid(scene, &ratios, seeds, Some(ultimate), *caps);
        e.dem_runs = runs.len();
        for (sr, s, r) in runs {
            match r {
                Ok(run) => {
                    let e0 = run.result.initial_modulus;
                    e.lives.push(ModelLife {
                        life: SnPoint {
                            stress_ratio: sr,
                            cycles: run.summary.cycles_to_failure,
                            runout: run.summary.runout,
                        },
                        degradation: run
                            .result
                            .cycles
                            .iter()
                            .map(|c| (c.cycle, if e0 > 0.0 { c.modulus / e0 } else { 0.0 }))
                            .collect(),
                    });
                }
                Err(err) => e.failures.push(format!("seed {s} at SR {sr}: {err}")),
            }
        }
        let r_sn = sn_misfit(sn, &e.lives);
        let r_deg = degradation_misfit(degradation, &e.lives);
        let misfit = match (r_sn, r_deg) {
            (None, None) => None,
            (a, b) => Some(
                (weights.0 * a.unwrap_or(0.0).powi(2) + weights.1 * b.unwrap_or(0.0).powi(2))
                    .sqrt(),
            ),
        };
        if let Some(a) = r_sn {
            e.features.push(("sn_misfit_decades".to_string(), a));
        }
        if let Some(b) = r_deg {
            e.features.push(("degradation_misfit".to_string(), b));
        }
        e.curve = e
            .lives
            .iter()
            .map(|l| (l.life.stress_ratio, l.life.cycles))
            .collect();
        // A point with a failed run at some ratio is not comparable with the others.
        e.misfit = if e.failures.is_empty() { misfit } else { None };
    }
}

/// Stage 1: the monotonic runs of a point on every packing, the misfit of their mean curve,
/// the mean strength and modulus, and each packing's curve, into `e`.
fn run_monotonic_point(scene: &Scene, seeds: &[u64], target: &MonotonicTarget, e: &mut Evaluation) {
    e.dem_runs = seeds.len();
    let runs: Vec<_> = seeds
        .par_iter()
        .map(|&s| run_monotonic_scene(&scene.clone().with_seed(s), &mut |_| {}))
        .collect();
    let mut curves = Vec::new();
    let (mut fs, mut fe, mut n) = (0.0, 0.0, 0.0);
    for (r, s) in runs.into_iter().zip(seeds) {
        match r {
            Ok(run) => {
                let dims = run.rig.dims();
                let c = &run.result.curve;
                curves.push((
                    c.iter()
                        .map(|p| dims.flexural_strain(p.deflection))
                        .collect(),
                    c.iter().map(|p| dims.flexural_stress(p.load)).collect(),
                ));
                fs += run.summary.flexural_strength_mpa;
                fe += run.summary.flexural_modulus_mpa;
                n += 1.0;
            }
            Err(err) => e.failures.push(format!("seed {s}: {err}")),
        }
    }
    if curves.is_empty() {
        return;
    }
    let (m, mean) = target.misfit(&curves);
    e.curve = target.grid.iter().copied().zip(mean).collect();
    if e.failures.is_empty() {
        e.packing_curves = curves
            .iter()
            .map(|c| mean_curve(std::slice::from_ref(c), &target.grid))
            .collect();
    }
    e.features = vec![
        ("flexural_strength_mpa".to_string(), fs / n),
        ("flexural_modulus_mpa".to_string(), fe / n),
    ];
    e.misfit = m.is_finite().then_some(m);
}
