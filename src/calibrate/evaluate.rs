//! True DEM evaluations of a parameter point: the packings run in parallel (rayon), the
//! misfit against the lab data, and the record for the run database. A run that fails
//! (instability, NaN, no quasi-static response) is recorded and left out; a point whose runs
//! all fail has no misfit and is left out of the surrogate, never fatal.
//!
//! With a [`PointExecutor`] (a cluster), the points of a batch that the run database does not
//! hold are handed over as [`PointJob`]s, each complete enough to be evaluated by another
//! process ([`evaluate_job`]); their records then enter the database exactly as local ones.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::database::{Evaluation, Purpose, RunStore, key};
use super::misfit::{ModelLife, MonotonicTarget, degradation_misfit, mean_curve, sn_misfit};
use super::params::{Parameter, apply};
use super::scale::StressScale;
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
    /// Where the points missing from the database are evaluated (none: here, in parallel).
    pub executor: Option<&'a dyn PointExecutor>,
    /// The stress-scale reduction of stage 1, if it applies ([`super::scale`]): `params` are
    /// then its reduced parameters, every run is at the scene's E0, and each point's λ is
    /// fitted to its curve (or fixed, for a confirmation).
    pub scale: Option<StressScale>,
    /// Stage 2 after a reduced stage 1: the stage-1 stress scale λ. The scene's material is
    /// then the reference one (stresses / λ), and every run's Paris C is the searched C
    /// times λ^m, which gives the same rate at the reference's λ-times smaller ΔK.
    pub paris_scale: Option<f64>,
}

/// Evaluates the points of a batch somewhere else (a Slurm job array), for
/// [`StageContext::evaluate`].
pub trait PointExecutor: Sync {
    /// Evaluates every job; returns each one's record by key, or fails if any is missing.
    fn run(&self, jobs: &[PointJob]) -> Result<HashMap<String, Evaluation>>;
}

/// One point to evaluate, with everything its evaluation needs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PointJob {
    /// The point's database key.
    pub key: String,
    /// `monotonic` or `fatigue`.
    pub stage: String,
    /// The scene's file (relative files are found beside it).
    pub scene_path: PathBuf,
    /// The scene.
    pub scene: crate::scene::SceneFile,
    /// Free parameters.
    pub params: Vec<Parameter>,
    /// Fidelity label.
    pub fidelity: String,
    /// Unit-cube coordinates.
    pub unit: Vec<f64>,
    /// Packing seeds.
    pub seeds: Vec<u64>,
    /// Why it is run.
    pub purpose: Purpose,
    /// Fingerprint of the data.
    pub data_fingerprint: String,
    /// The data.
    pub data: JobData,
    /// The stress-scale reduction (stage 1), if the stage uses it.
    #[serde(default)]
    pub scale: Option<StressScale>,
    /// Stage 2 at the reference stiffness: the stage-1 stress scale λ.
    #[serde(default)]
    pub paris_scale: Option<f64>,
}

/// The data of a [`PointJob`] (owned [`StageData`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum JobData {
    /// Stage 1.
    Monotonic(MonotonicTarget),
    /// Stage 2.
    Fatigue {
        /// S–N points.
        sn: Vec<SnPoint>,
        /// Degradation curves with their stress ratios.
        degradation: Vec<(f64, DegradationCurve)>,
        /// Weights (S–N, degradation).
        weights: (f64, f64),
        /// P_ult by packing seed.
        ultimate: Vec<(u64, f64)>,
        /// Cycle caps by stress ratio.
        caps: Option<Vec<(f64, f64)>>,
    },
}

/// A store that keeps nothing: an evaluation in another process reports its record back
/// instead.
struct NoStore;

impl RunStore for NoStore {
    fn get(&self, _: &str) -> Option<Evaluation> {
        None
    }
    fn contains(&self, _: &str) -> bool {
        false
    }
    fn append(&self, _: &Evaluation) -> Result<()> {
        Ok(())
    }
    fn name(&self) -> String {
        "(array task)".into()
    }
    fn reused_runs(&self) -> usize {
        0
    }
    fn used_wall_s(&self) -> f64 {
        0.0
    }
}

/// Evaluates one job (an array task's work) and returns its record. Fails if the job's key
/// is not the one this build computes for it (another model revision).
pub fn evaluate_job(job: &PointJob) -> Result<Evaluation> {
    let base = job.scene_path.parent().unwrap_or(std::path::Path::new("."));
    let grading = crate::specimen::Grading::read(&base.join(&job.scene.specimen.grading_file))?;
    let scene = Scene {
        file: job.scene.clone(),
        path: job.scene_path.clone(),
        grading,
    };
    let stage = match job.stage.as_str() {
        "monotonic" => "monotonic",
        "fatigue" => "fatigue",
        other => return Err(Error::internal(format!("a point job of stage {other:?}"))),
    };
    let data = match &job.data {
        JobData::Monotonic(t) => StageData::Monotonic(t),
        JobData::Fatigue {
            sn,
            degradation,
            weights,
            ultimate,
            caps,
        } => StageData::Fatigue {
            sn,
            degradation,
            weights: *weights,
            ultimate,
            caps: caps.as_deref(),
        },
    };
    let ctx = StageContext {
        stage,
        scene: &scene,
        params: &job.params,
        fidelity: job.fidelity.clone(),
        db: &NoStore,
        data,
        executor: None,
        scale: job.scale.clone(),
        paris_scale: job.paris_scale,
    };
    let k = ctx.point_key(&job.unit, &job.seeds);
    if k != job.key {
        return Err(Error::Record {
            file: "point job".into(),
            message: format!(
                "key {} is not this build's {k} for the point (another model revision?)",
                job.key
            ),
        });
    }
    ctx.evaluate_one(
        &job.unit,
        &job.seeds,
        job.purpose,
        &job.data_fingerprint,
        &HashMap::new(),
    )
}

/// The data a stage fits.
#[derive(Clone, Copy)]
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
        let done = match self.executor {
            Some(ex) => {
                let mut jobs: Vec<PointJob> = Vec::new();
                for u in points {
                    let key = self.point_key(u, seeds);
                    if !self.db.contains(&key) && !jobs.iter().any(|j| j.key == key) {
                        jobs.push(self.job(key, u, seeds, purpose, &data));
                    }
                }
                if jobs.is_empty() {
                    HashMap::new()
                } else {
                    ex.run(&jobs)?
                }
            }
            None => HashMap::new(),
        };
        points
            .par_iter()
            .map(|u| self.evaluate_one(u, seeds, purpose, &data, &done))
            .collect()
    }

    /// The job of a point for an executor.
    fn job(&self, key: String, u: &[f64], seeds: &[u64], purpose: Purpose, data: &str) -> PointJob {
        PointJob {
            key,
            stage: self.stage.to_string(),
            scene_path: std::path::absolute(&self.scene.path)
                .unwrap_or_else(|_| self.scene.path.clone()),
            scene: self.scene.file.clone(),
            params: self.params.to_vec(),
            fidelity: self.fidelity.clone(),
            unit: u.to_vec(),
            seeds: seeds.to_vec(),
            purpose,
            data_fingerprint: data.to_string(),
            data: match &self.data {
                StageData::Monotonic(t) => JobData::Monotonic((*t).clone()),
                StageData::Fatigue {
                    sn,
                    degradation,
                    weights,
                    ultimate,
                    caps,
                } => JobData::Fatigue {
                    sn: sn.to_vec(),
                    degradation: degradation.to_vec(),
                    weights: *weights,
                    ultimate: ultimate.to_vec(),
                    caps: caps.map(|c| c.to_vec()),
                },
            },
            scale: self.scale.clone(),
            paris_scale: self.paris_scale,
        }
    }

    /// The database key of a point.
    fn point_key(&self, u: &[f64], seeds: &[u64]) -> String {
        let revision = crate::solver::model_revision_tag();
        let context = match &self.data {
            // A reduced point means other values than a plain one (and a fixed λ another run).
            StageData::Monotonic(_) => match &self.scale {
                Some(s) => format!("{revision} stress scale {s:?}"),
                None => revision,
            },
            // Stage-2 results depend on the stage-1 material of the scene, and on the caps.
            StageData::Fatigue { caps, .. } => format!(
                "{revision} {:?}{}{}",
                self.scene.file.material,
                caps.map_or(String::new(), |c| format!(" caps {c:?}")),
                self.paris_scale
                    .map_or(String::new(), |l| format!(" paris scale {l:?}"))
            ),
        };
        key(self.stage, u, seeds, &self.fidelity, &context)
    }

    /// Whether the parameters at `u` make a valid material (e.g. C0 > σt0·tan φ); the reason
    /// if not.
    pub fn feasible(&self, u: &[f64]) -> std::result::Result<(), String> {
        if let Some(s) = &self.scale {
            let (lo, hi) = s.lambda_range(u);
            let admissible = lo <= hi;
            if !admissible {
                return Err(
                    "no E0 within its bounds keeps both strengths within theirs at this ratio"
                        .into(),
                );
            }
        }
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

    /// The record of a point: stored, evaluated by the executor (`done`), or run here.
    fn evaluate_one(
        &self,
        u: &[f64],
        seeds: &[u64],
        purpose: Purpose,
        data: &str,
        done: &HashMap<String, Evaluation>,
    ) -> Result<Evaluation> {
        let k = self.point_key(u, seeds);
        if let Some(e) = self.stored(&k, data)? {
            return Ok(e);
        }
        if let Some(e) = done.get(&k) {
            self.db.append(e)?;
            return Ok(e.clone());
        }
        let start = Instant::now();
        let mut file = self.scene.file.clone();
        let params = apply(&mut file, self.params, u);
        if let (Some(l), Some(f)) = (self.paris_scale, file.fatigue.as_mut()) {
            f.paris_c *= l.powf(f.paris_m);
        }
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
        if let Err(why) = self.feasible(u) {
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
            StageData::Monotonic(target) => {
                let range = self.scale.as_ref().map(|s| s.lambda_range(u));
                run_monotonic_point(&scene, seeds, target, range, &mut e);
                if let (Some(s), Some(l)) = (&self.scale, e.stress_scale()) {
                    e.params = s.physical(u, l);
                }
            }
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
/// the mean strength and modulus, and each packing's curve, into `e`. With a range of the
/// stress scale λ, the misfit is that of the mean curve times the best λ in it; the curves
/// and features stay those of the run (at the reference stiffness), and λ is the feature
/// `stress_scale`.
fn run_monotonic_point(
    scene: &Scene,
    seeds: &[u64],
    target: &MonotonicTarget,
    range: Option<(f64, f64)>,
    e: &mut Evaluation,
) {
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
    let (m, mean, lambda) = match range {
        Some(r) => target.scaled_misfit(&curves, r),
        None => {
            let (m, mean) = target.misfit(&curves);
            (m, mean, f64::NAN)
        }
    };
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
    if lambda.is_finite() {
        e.features
            .push((super::database::STRESS_SCALE.to_string(), lambda));
    }
    e.misfit = m.is_finite().then_some(m);
}
