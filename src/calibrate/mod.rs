//! Calibration: fit contact parameters to monotonic four-point-bending curves (stage 1) and
//! Paris-law parameters to modulus-degradation curves and S–N points (stage 2), over
//! Gaussian-process surrogates of the DEM.
//!
//! Method per stage ([`stage::search`]): a maximin Latin hypercube (default 10 points per
//! free parameter, Loeppky, Sacks & Welch 2009), a GP of ln(misfit) ([`gp`]), expected
//! improvement infill with true DEM runs ([`infill`]), Nelder–Mead on the GP mean, the
//! optimum run on the calibration packings, and a confirmation on fresh packings. Every DEM
//! evaluation is kept in the run database ([`database`]). Uncertainty: an importance-sampled
//! posterior over the surrogate ([`posterior`]), its noise scale from the data's own scatter
//! ([`scatter`]).
//!
//! Packing noise: every point of a stage runs on the same calibration packings (common
//! random numbers), so the misfit surface is a smooth function of the parameters and the
//! surrogate sees no packing noise between points; the packing bias that remains is checked
//! by the confirmation on fresh packings, and the GP keeps a nugget for what is left.

pub mod bounds;
pub mod campaign;
pub mod database;
pub mod design;
pub mod direct;
pub mod emulator;
pub mod evaluate;
pub mod gp;
pub mod infill;
pub mod misfit;
pub mod multifidelity;
pub mod nm;
pub mod params;
pub mod pivot;
pub mod posterior;
pub mod scale;
pub mod scatter;
pub mod stage;
pub mod summary;

use std::time::Instant;

use rayon::prelude::*;

use campaign::Campaign;
use database::{Evaluation, Purpose, RunStore, key};
pub use evaluate::{JobData, PointExecutor, PointJob, evaluate_job};
use evaluate::{StageContext, StageData};
use misfit::MonotonicTarget;
use params::Parameter;
use posterior::noise_scale;
use scale::{StressScale, StressScaleMode};
use stage::{SearchOutcome, SearchPlan, SurrogateKind};
pub use summary::{CalibrationSummary, FittedParameter, StageSummary};
use summary::{calibrated_scale, summarise};

use crate::ensemble::member_seed;
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Seeds of the calibration packings of a stage (never the data's seeds: those are stated
/// with the data and are small integers; these are SplitMix64 outputs).
pub fn calibration_seeds(seed: u64, stage: u64, n: usize) -> Vec<u64> {
    (0..n)
        .map(|k| member_seed(seed ^ (stage << 32), k))
        .collect()
}

/// Seeds of the confirmation packings (disjoint from the calibration ones).
pub fn confirmation_seeds(seed: u64, stage: u64, n: usize) -> Vec<u64> {
    (0..n)
        .map(|k| member_seed(seed ^ (stage << 32) ^ 0x5EED_C0F1, 1000 + k))
        .collect()
}

/// Everything a calibration produced (for the outputs and the report).
pub struct CalibrationRun {
    /// The summary.
    pub summary: CalibrationSummary,
    /// Stage 1 as it ran.
    pub monotonic: StageRun,
    /// Stage-1 data target.
    pub target: MonotonicTarget,
    /// Stage 2 as it ran, if the campaign has one.
    pub fatigue: Option<StageRun>,
    /// Calibrated monotonic scene.
    pub calibrated_scene: Scene,
    /// Calibrated cyclic scene (stage 2).
    pub calibrated_cyclic: Option<Scene>,
}

/// Options of [`run_campaign`].
#[derive(Debug, Clone, Default)]
pub struct CalibrateOptions {
    /// Target misfits (stage 1, stage 2) for the evaluations-to-target count.
    pub targets: (f64, f64),
}

pub(crate) fn fidelity_label(c: &Campaign) -> String {
    c.file
        .fidelity
        .map_or("scene".into(), |p| format!("{p:?}").to_lowercase())
}

/// What a campaign reports while it runs (the command line shows it; the library prints
/// nothing).
pub trait CampaignObserver: Sync {
    /// `done` of `total` points of `stage` are evaluated.
    fn progress(&self, stage: &str, done: usize, total: usize);
    /// A note on the campaign: data left out, or a setting whose results need care.
    fn note(&self, text: &str);
}

/// One stage as it ran: its search, the optimum on fresh packings, and the summary.
pub struct StageRun {
    /// The search (design, infill, surrogate, optimum).
    pub search: SearchOutcome,
    /// The parameters searched (the campaign's, or their stress-scale reduction,
    /// [`scale`]): what `search`'s unit coordinates are of.
    pub searched: Vec<Parameter>,
    /// The calibrated point in the unit cube of the campaign's parameters.
    pub calibrated_unit: Vec<f64>,
    /// The calibrated values of the campaign's parameters, by name.
    pub calibrated_values: Vec<(String, f64)>,
    /// The calibrated point on fresh (confirmation) packings.
    pub confirm: Evaluation,
    /// What `summary.json` reports of the stage.
    pub summary: StageSummary,
}

/// What one stage needs besides its data: the problem (scene, free parameters, data and the
/// store of DEM evaluations), and how to search it.
struct StageSpec<'a> {
    /// Stage name in progress reports.
    label: &'static str,
    /// The problem: DEM evaluations of points against the stage's data.
    context: StageContext<'a>,
    /// The search settings.
    plan: SearchPlan,
    /// The surrogate.
    surrogate: SurrogateKind,
    /// Calibration packings, and how many of them the initial design runs on.
    seeds: (Vec<u64>, usize),
    /// Confirmation packings.
    fresh: Vec<u64>,
    /// Misfit expected at the truth from the data's scatter, and the posterior's floor.
    expected: (Option<f64>, f64),
    /// Target misfit for the runs-to-target count.
    target: f64,
    /// Seed of the posterior sample.
    seed: u64,
}

/// Runs one stage: search, confirmation on fresh packings, posterior and summary (the
/// executor of the problem a [`StageSpec`] describes).
fn run_stage(spec: &StageSpec, observer: &dyn CampaignObserver) -> Result<StageRun> {
    let (seeds, design) = (&spec.seeds.0, spec.seeds.1);
    let ctx = &spec.context;
    let search = stage::search(
        spec.plan,
        &spec.surrogate,
        &|pts, purpose| {
            let s = if purpose == Purpose::Design {
                &seeds[..design]
            } else {
                &seeds[..]
            };
            ctx.evaluate(pts, s, purpose)
        },
        &|u| ctx.feasible(u).is_ok(),
        &|done, total| observer.progress(spec.label, done, total),
    )?;
    // With the stress-scale reduction, the confirmation keeps the calibrated λ: the fresh
    // packings test the calibrated material, not a refit of it.
    let lambda = ctx.scale.as_ref().and_then(|_| calibrated_scale(&search));
    let fixed = match (&ctx.scale, lambda) {
        (Some(sc), Some(l)) => Some(StageContext {
            stage: ctx.stage,
            scene: ctx.scene,
            params: ctx.params,
            fidelity: ctx.fidelity.clone(),
            db: ctx.db,
            data: ctx.data,
            executor: ctx.executor,
            scale: Some(sc.with_fixed(l)),
            paris_scale: ctx.paris_scale,
        }),
        _ => None,
    };
    let confirm = fixed
        .as_ref()
        .unwrap_or(ctx)
        .evaluate(
            std::slice::from_ref(&search.optimum),
            &spec.fresh,
            Purpose::Confirm,
        )?
        .remove(0);
    let noise = noise_scale(spec.expected.0, search.optimum_misfit, spec.expected.1);
    let (summary, calibrated_unit) = summarise(
        &search,
        &confirm,
        ctx.params,
        ctx.scale.as_ref().zip(lambda),
        (spec.expected.0, noise),
        spec.target,
        spec.seed,
    );
    let calibrated_values = summary
        .parameters
        .iter()
        .map(|p| (p.name.clone(), p.value))
        .collect();
    Ok(StageRun {
        search,
        searched: ctx.params.to_vec(),
        calibrated_unit,
        calibrated_values,
        confirm,
        summary,
    })
}

/// Runs a campaign, keeping every DEM evaluation in `db` (and reusing those it holds): stage
/// 1 on the monotonic curves, then, if the campaign has one, stage 2 on the fatigue data with
/// the stage-1 material.
pub fn run_campaign(
    c: &Campaign,
    db: &dyn RunStore,
    opts: &CalibrateOptions,
    observer: &dyn CampaignObserver,
) -> Result<CalibrationRun> {
    run_campaign_with(c, db, opts, observer, None)
}

/// [`run_campaign`], with the DEM evaluations of each batch (design, infill, optimum,
/// confirmation) that the database does not hold handed to `executor` (a cluster) instead
/// of run here. P_ult of the stage-2 packings is measured here.
pub fn run_campaign_with(
    c: &Campaign,
    db: &dyn RunStore,
    opts: &CalibrateOptions,
    observer: &dyn CampaignObserver,
    executor: Option<&dyn PointExecutor>,
) -> Result<CalibrationRun> {
    let start = Instant::now();
    if let Some(p) = c
        .file
        .monotonic
        .parameters
        .iter()
        .find(|p| params::is_unset(p.lower, p.upper))
    {
        return Err(Error::Search(format!(
            "the bounds of {} are left out: derive them with calibrate::bounds::resolve before the campaign runs",
            p.name
        )));
    }
    let fidelity = fidelity_label(c);
    let target = MonotonicTarget::new(&c.curves);
    let m = &c.file.monotonic;
    let reduction = match m.stress_scale {
        StressScaleMode::Fit => StressScale::new(&m.parameters, &c.monotonic_scene.file),
        StressScaleMode::Off => None,
    };
    if let Some(r) = &reduction {
        observer.note(&format!(
            "{}: E0, σt0 and C0 are all free: stage 1 searches the strengths at the scene's E0 = {} GPa and fits the stress scale λ to every run in closed form (monotonic.stress_scale = \"off\" searches all of them with the DEM)",
            c.path.display(),
            r.reference_modulus_gpa
        ));
    }
    let mut one = run_stage(
        &monotonic_stage(
            c,
            db,
            &fidelity,
            &target,
            opts.targets.0,
            executor,
            reduction.as_ref(),
        ),
        observer,
    )?;
    let model: Vec<f64> = one.confirm.scaled_curve().iter().map(|p| p.1).collect();
    one.summary.model_form = one.confirm.misfit.and_then(|fresh| {
        misfit::ModelForm::judge(
            &target.grid,
            &target.mean,
            &model,
            fresh,
            one.summary.expected_misfit,
        )
    });
    let mut calibrated_scene = c.monotonic_scene.clone();
    let stage1_values = params::apply(
        &mut calibrated_scene.file,
        &m.parameters,
        &one.calibrated_unit,
    );
    // After a reduced stage 1, stage 2 runs at the reference stiffness too: the stage-1
    // material with its stresses / λ, and each run's Paris C times λ^m.
    let lambda = reduction
        .as_ref()
        .and_then(|_| calibrated_scale(&one.search));
    let reference_values: Option<Vec<(String, f64)>> = reduction
        .as_ref()
        .zip(lambda)
        .map(|(r, l)| r.reference_values(&stage1_values, l));
    let mut two = None;
    if let Some(f) = &c.fatigue {
        if let Some(l) = lambda {
            observer.note(&format!(
                "{}: stage 2 runs at the scene's E0 too, the stage-1 strengths / {l:.4} and each run's Paris C × {l:.4}^m (the same lives)",
                c.path.display()
            ));
        }
        let t = fatigue_stage(
            c,
            f,
            db,
            &fidelity,
            &stage1_values,
            lambda.zip(reference_values.as_deref()),
            opts.targets.1,
            observer,
            executor,
        )?;
        // The calibrated material also goes into the monotonic scene.
        calibrated_scene.file.fatigue = t.calibrated.file.fatigue.clone();
        two = Some(t);
    }
    let dem_evaluations = one.summary.dem_runs + two.as_ref().map_or(0, |t| t.run.summary.dem_runs);
    let mut q2 = vec![("monotonic".to_string(), one.summary.surrogate_q2)];
    if let Some(t) = &two {
        q2.push(("fatigue".into(), t.run.summary.surrogate_q2));
    }
    let summary = CalibrationSummary {
        campaign: c.file.name.clone(),
        campaign_file: c.path.display().to_string(),
        fidelity,
        derived_bounds: c.derived_bounds.clone(),
        fatigue_stress_scale: lambda.filter(|_| c.fatigue.is_some()),
        monotonic: one.summary.clone(),
        fatigue: two.as_ref().map(|t| t.run.summary.clone()),
        sn_static_failures: c
            .fatigue
            .as_ref()
            .map_or(vec![], |f| f.static_failures.clone()),
        fatigue_data_scatter: two.as_ref().map(|t| t.scatter),
        dem_evaluations,
        dem_evaluations_reused: db.reused_runs(),
        sensitivity_runs: 0,
        sensitivity_wall_s: 0.0,
        surrogate_q2: q2,
        dem_wall_s: db.used_wall_s(),
        wall_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    Ok(CalibrationRun {
        summary,
        monotonic: one,
        target,
        calibrated_scene,
        calibrated_cyclic: two.as_ref().map(|t| t.calibrated.clone()),
        fatigue: two.map(|t| t.run),
    })
}

/// Stage 1: the monotonic curves, with the curve emulator and a mixed-fidelity design if
/// the campaign asks for one.
fn monotonic_stage<'a>(
    c: &'a Campaign,
    db: &'a dyn RunStore,
    fidelity: &str,
    target: &'a MonotonicTarget,
    target_misfit: f64,
    executor: Option<&'a dyn PointExecutor>,
    reduction: Option<&'a StressScale>,
) -> StageSpec<'a> {
    let m = &c.file.monotonic;
    let searched: &[Parameter] = reduction.map_or(&m.parameters, |r| &r.reduced);
    let d = searched.len();
    let seeds = calibration_seeds(c.file.seed, 1, m.specimens);
    let design_packings = m.design_packings().min(seeds.len());
    // Misfit expected at the truth from packing scatter alone: data mean over `beams`, model
    // mean over `specimens` packings.
    let expected =
        target.beam_scatter * (1.0 / target.beams.max(1) as f64 + 1.0 / m.specimens as f64).sqrt();
    StageSpec {
        label: "stage 1 (monotonic)",
        context: StageContext {
            stage: "monotonic",
            scene: &c.monotonic_scene,
            params: searched,
            fidelity: fidelity.to_string(),
            db,
            data: StageData::Monotonic(target),
            executor,
            scale: reduction.cloned(),
            paris_scale: None,
        },
        plan: SearchPlan {
            dims: d,
            initial: m.initial_points.unwrap_or(10 * d),
            infill: m.infill_points,
            exploit_every: m.exploit_every,
            seed: c.file.seed,
        },
        surrogate: SurrogateKind::Curve(
            target.mean.clone(),
            (design_packings < seeds.len()).then_some(design_packings),
            reduction.cloned(),
        ),
        seeds: (seeds, design_packings),
        fresh: confirmation_seeds(c.file.seed, 1, m.confirm_specimens),
        expected: ((target.beams > 1).then_some(expected), 1e-3),
        target: target_misfit,
        seed: c.file.seed,
    }
}

/// Stage 2 as it ran, with what it adds to the campaign's outputs.
struct FatigueStageRun {
    run: StageRun,
    scatter: scatter::FatigueScatter,
    calibrated: Scene,
}

/// Stage 2: the S–N points and degradation curves, on the cyclic scene with the stage-1
/// material; P_ult of every packing first (from the store, or a monotonic DEM run).
///
/// Long because stage 2 first runs P_ult on every packing and builds its caps and noise scale.
// Each argument is one input of the stage (campaign, data, store, fidelity, stage-1 result
// and its reference, target, observer, executor); a struct would only rename them.
#[allow(clippy::too_many_arguments)]
fn fatigue_stage(
    c: &Campaign,
    f: &campaign::FatigueData,
    db: &dyn RunStore,
    fidelity: &str,
    stage1_values: &[(String, f64)],
    reference: Option<(f64, &[(String, f64)])>,
    target_misfit: f64,
    observer: &dyn CampaignObserver,
    executor: Option<&dyn PointExecutor>,
) -> Result<FatigueStageRun> {
    let m = &c.file.monotonic;
    let st = &f.stage;
    let with = |values: &[(String, f64)]| {
        let mut scene = f.scene.clone();
        for (name, v) in values {
            if let Some(p) = m.parameters.iter().find(|p| &p.name == name) {
                for field in p.fields() {
                    params::set(&mut scene.file, field, *v);
                }
            }
        }
        scene
    };
    // The runs' scene (the reference material after a reduced stage 1), and the calibrated
    // material's.
    let scene = with(reference.map_or(stage1_values, |r| r.1));
    let physical = with(stage1_values);
    for t in &f.static_failures {
        observer.note(&format!(
            "{}: the S–N test at SR {} that failed after {} cycle(s) is a static failure (≤ fatigue.static_failure_cycles = {}): left out of the fit",
            c.path.display(),
            t.stress_ratio,
            t.cycles,
            st.static_failure_cycles
        ));
    }
    if st.specimens == 1 {
        observer.note(&format!(
            "{}: stage 2 runs one packing per stress ratio (fatigue.specimens = 1): the fit follows that packing's own lives, and its ranges are wide (docs/calibration.md)",
            c.path.display()
        ));
    }
    let seeds = calibration_seeds(c.file.seed, 2, st.specimens);
    let fresh = confirmation_seeds(c.file.seed, 2, st.confirm_specimens);
    let all_seeds: Vec<u64> = seeds.iter().chain(&fresh).copied().collect();
    let fidelity = st
        .fidelity
        .map_or(fidelity.to_string(), |p| format!("{p:?}").to_lowercase());
    let material = format!(
        "{} {:?}",
        crate::solver::model_revision_tag(),
        scene.file.material
    );
    let ult: Vec<(u64, f64)> = all_seeds
        .par_iter()
        .map(|&s| ultimate(db, &scene, s, &fidelity, &material).map(|p| (s, p)))
        .collect::<Result<_>>()?;
    let caps = st.life_cap.map(|factor| {
        let max_cycles = match &scene.file.test {
            crate::scene::TestSection::Cyclic(t) => t.max_cycles,
            _ => f64::INFINITY,
        };
        misfit::life_caps(&f.sn, &f.degradation, factor, max_cycles)
    });
    // Noise scale: the data's own test-to-test scatter (module `scatter`), as stage 1 uses
    // the beam-to-beam scatter, or the optimum's misfit if larger; at least 0.05.
    let scatter = scatter::FatigueScatter::of(&f.sn, &f.degradation);
    let expected = scatter.expected_misfit((st.sn_weight, st.degradation_weight), st.specimens);
    let d = st.parameters.len();
    let n_seeds = seeds.len();
    let spec = StageSpec {
        label: "stage 2 (fatigue)",
        context: StageContext {
            stage: "fatigue",
            scene: &scene,
            params: &st.parameters,
            fidelity: fidelity.clone(),
            db,
            data: StageData::Fatigue {
                sn: &f.sn,
                degradation: &f.degradation,
                weights: (st.sn_weight, st.degradation_weight),
                ultimate: &ult,
                caps: caps.as_deref(),
            },
            executor,
            scale: None,
            paris_scale: reference.map(|r| r.0),
        },
        plan: SearchPlan {
            dims: d,
            initial: st.initial_points.unwrap_or(10 * d),
            infill: st.infill_points,
            exploit_every: st.exploit_every,
            seed: c.file.seed.wrapping_add(2),
        },
        surrogate: SurrogateKind::LogMisfit,
        seeds: (seeds, n_seeds),
        fresh,
        expected: (expected, 0.05),
        target: target_misfit,
        seed: c.file.seed + 2,
    };
    let mut run = run_stage(&spec, observer)?;
    // The P_ult runs count among the stage's DEM runs.
    run.summary.dem_runs += all_seeds.len();
    let mut calibrated = physical;
    params::apply(&mut calibrated.file, &st.parameters, &run.calibrated_unit);
    Ok(FatigueStageRun {
        run,
        scatter,
        calibrated,
    })
}

/// P_ult of one packing of the stage-2 scene, from the database or a monotonic DEM run.
fn ultimate(
    db: &dyn RunStore,
    scene: &Scene,
    seed: u64,
    fidelity: &str,
    material: &str,
) -> Result<f64> {
    let k = key("ultimate_load", &[], &[seed], fidelity, material);
    if let Some(e) = db.get(&k) {
        return e
            .features
            .first()
            .map(|f| f.1)
            .ok_or_else(|| Error::Record {
                file: "evaluations.jsonl".into(),
                message: "a P_ult record without a value".into(),
            });
    }
    let t = Instant::now();
    let (p, _) = crate::lab::ultimate_load(&scene.clone().with_seed(seed))?;
    db.append(&Evaluation {
        key: k,
        stage: "ultimate_load".into(),
        seeds: vec![seed],
        fidelity: fidelity.into(),
        dem_runs: 1,
        features: vec![("ultimate_load_n".into(), p)],
        wall_s: t.elapsed().as_secs_f64(),
        ..Default::default()
    })?;
    Ok(p)
}
