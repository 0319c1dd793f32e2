//! What a calibration reports: the fitted parameters with their posterior, each stage's
//! summary (misfits, surrogate quality, identifiability, the Paris pivot) and the campaign's
//! `summary.json`, built from a stage's search outcome.

use serde::Serialize;

use super::database::Evaluation;
use super::params::{self, Parameter};
use super::pivot::{ParisPivot, RidgePoint, paris_indices, paris_pivot};
use super::posterior::{Bound, Marginal, Posterior, is_identifiable, on_bound};
use super::scale::StressScale;
use super::stage::{self, SearchOutcome};
use super::{misfit, multifidelity, scatter};

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct FittedParameter {
    /// Scene field.
    pub name: String,
    /// Calibrated value (scene-file units): the surrogate's optimum or the best evaluated
    /// point (`StageSummary::choice`).
    pub value: f64,
    /// Posterior mean (scene-file units).
    pub posterior_mean: f64,
    /// Posterior 95 % range (scene-file units).
    pub range95: (f64, f64),
    /// Posterior sd in the unit cube (uniform: 0.289).
    pub sd_unit: f64,
    /// Posterior sd of ln(value), about the relative sd: how closely the data pin the value,
    /// whatever the bounds (0.1: to about ±10 %). For a parameter whose bounds reach 0 or
    /// below, the posterior sd over |posterior mean| (`None` if that mean is 0).
    pub relative_sd: Option<f64>,
    /// The bound the calibrated value lies on (within 2 % of the search range), if any: the
    /// data may want a value beyond it.
    pub on_bound: Option<Bound>,
    /// What to do about a value on a bound: the bound to widen, and a value to widen it to.
    pub advice: Option<String>,
    /// True when the data pin the value: `relative_sd` below 0.2 and the value not on a
    /// bound ([`super::posterior::is_identifiable`]).
    pub identifiable: bool,
    /// The value the twin data were generated with, if the campaign states it.
    pub true_value: Option<f64>,
    /// Relative error against `true_value`.
    pub relative_error: Option<f64>,
}

/// The outcome of one stage.
#[derive(Debug, Clone, Serialize)]
pub struct StageSummary {
    /// Fitted parameters.
    pub parameters: Vec<FittedParameter>,
    /// Posterior correlations (order of `parameters`).
    pub correlation: Vec<Vec<f64>>,
    /// Where the calibrated point comes from: the surrogate's optimum, or the best point
    /// evaluated on all calibration packings when its DEM misfit is lower.
    pub choice: stage::Choice,
    /// Misfit of the calibrated point on the calibration packings.
    pub misfit_calibration_packings: Option<f64>,
    /// Misfit of the surrogate optimum's DEM run on the calibration packings (the same as
    /// `misfit_calibration_packings` when it was chosen).
    pub misfit_surrogate_optimum: Option<f64>,
    /// Misfit of the optimum on fresh packings.
    pub misfit_fresh_packings: Option<f64>,
    /// Leave-one-out Q² of the final surrogate (of ln misfit).
    pub surrogate_q2: f64,
    /// Fraction of LOO standardised residuals inside ±1.96.
    pub surrogate_loo_coverage_95: f64,
    /// Largest |standardised LOO residual|.
    pub surrogate_loo_max_abs_residual: f64,
    /// GP length scales (unit cube) and nugget.
    pub surrogate_length_scales: Vec<f64>,
    /// GP nugget (fraction of the process variance).
    pub surrogate_nugget: f64,
    /// Misfit expected at the true parameters from the data's own scatter (beam to beam in
    /// stage 1, test to test at one stress ratio in stage 2), if the data repeat a test.
    pub expected_misfit: Option<f64>,
    /// Noise scale of the misfit used by the posterior: the larger of `expected_misfit` and
    /// the misfit at the calibrated point.
    pub noise_scale: f64,
    /// Kish effective sample size of the posterior sampling.
    pub posterior_effective_samples: f64,
    /// When both Paris C and m are free: their best-determined combination, the Paris rate
    /// C·ΔK*^m at the ΔK* whose rate best explains the evaluated misfits, with its range.
    pub paris_pivot: Option<ParisPivot>,
    /// Stage 1: whether the best fit is limited by the model rather than by packing
    /// scatter, and where its curve differs from the lab's ([`misfit::ModelForm`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_form: Option<misfit::ModelForm>,
    /// Stage 1: the sensitivity of the curve shape to every `[material]` field at the
    /// calibrated point, when it was run (`cemdem calibrate --sensitivity`; the rows of
    /// `study::sensitivity::Sensitivity`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<serde_json::Value>,
    /// Parameter points evaluated with the DEM.
    pub points: usize,
    /// DEM runs of the stage (packings × stress ratios per point, plus P_ult runs).
    pub dem_runs: usize,
    /// DEM runs until the misfit first reached the target (None: never).
    pub dem_runs_to_target: Option<usize>,
    /// The target misfit.
    pub target_misfit: f64,
    /// Points without a misfit, left out of the fit: infeasible (no DEM run) or every DEM
    /// run failed.
    pub failed_points: usize,
}

/// `summary.json` of a calibration.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationSummary {
    /// Campaign name.
    pub campaign: String,
    /// Campaign file.
    pub campaign_file: String,
    /// Fidelity preset of the DEM runs.
    pub fidelity: String,
    /// The stage-1 bounds derived from the data (those the campaign left out), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub derived_bounds: Option<params::DerivedBounds>,
    /// After a reduced stage 1: the stress scale λ at which stage 2 ran its DEM tests at the
    /// reference stiffness (stage-1 strengths / λ, Paris C × λ^m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fatigue_stress_scale: Option<f64>,
    /// Stage 1.
    pub monotonic: StageSummary,
    /// Stage 2.
    pub fatigue: Option<StageSummary>,
    /// S–N tests left out of stage 2 as static failures (`static_failure_cycles`).
    pub sn_static_failures: Vec<crate::scene::lab_data::SnPoint>,
    /// Test-to-test scatter of the fatigue data at equal stress ratios (stage 2's noise).
    pub fatigue_data_scatter: Option<scatter::FatigueScatter>,
    /// DEM runs of the whole campaign (including ones reused from the run database, and the
    /// sensitivity study's runs).
    pub dem_evaluations: usize,
    /// Of those, the runs of the sensitivity study at the calibrated point (0 if none ran).
    pub sensitivity_runs: usize,
    /// Wall time of that study (s), included in `wall_s`.
    pub sensitivity_wall_s: f64,
    /// Of those, runs found in the run database instead of being run again.
    pub dem_evaluations_reused: usize,
    /// Q² by stage.
    pub surrogate_q2: Vec<(String, f64)>,
    /// DEM compute time of the campaign (s): the wall times of its evaluations, summed from
    /// the run database, as they were when each ran (a rerun that reuses them keeps the
    /// original cost here).
    pub dem_wall_s: f64,
    /// Wall time of this invocation (s), the sensitivity study's included.
    pub wall_s: f64,
    /// Threads.
    pub threads: usize,
}

/// The Paris rate at the ridge's pivot, if `paris_c` (bounds above 0) and `paris_m` are
/// both free, found from the stage's evaluated points.
fn pivot(
    post: &Posterior,
    params: &[Parameter],
    evaluations: &[Evaluation],
    at: &[f64],
) -> Option<ParisPivot> {
    let (ic, im) = paris_indices(params)?;
    let (pc, pm) = (&params[ic], &params[im]);
    let points: Vec<RidgePoint> = evaluations
        .iter()
        .filter_map(|e| {
            let f = e.misfit?;
            Some((pc.value(e.unit[ic]).ln(), pm.value(e.unit[im]), f))
        })
        .collect();
    let truth = pc.truth.zip(pm.truth);
    paris_pivot(
        &points,
        post,
        &|u| pc.value(u[ic]).ln(),
        &|u| pm.value(u[im]),
        at,
        truth,
    )
}

/// The advice for a value on bound `b` of `p`: widen that bound by the range's own width (a
/// factor of upper/lower for a log scale; a positive lower bound at most to half of it).
fn widen_advice(p: &Parameter, b: Bound) -> String {
    let (which, to) = match (b, p.scale) {
        (Bound::Lower, params::Scale::Log) => ("lower", p.lower * p.lower / p.upper),
        (Bound::Upper, params::Scale::Log) => ("upper", p.upper * p.upper / p.lower),
        // A positive lower bound is not widened past 0 (half of it instead).
        (Bound::Lower, params::Scale::Linear) => {
            let to = p.lower - (p.upper - p.lower);
            (
                "lower",
                if p.lower > 0.0 && to <= 0.0 {
                    0.5 * p.lower
                } else {
                    to
                },
            )
        }
        (Bound::Upper, params::Scale::Linear) => ("upper", p.upper + (p.upper - p.lower)),
    };
    let at = if which == "lower" { p.lower } else { p.upper };
    format!(
        "{} is on its {which} bound ({at:.4e}): the data may want a value beyond it; widen the \
         {which} bound (for example to {to:.4e}) where the material allows, and run again",
        p.name
    )
}

/// The stress scale λ of the calibrated point: that of its DEM run on the calibration
/// packings (the last such run of the point).
pub(super) fn calibrated_scale(s: &SearchOutcome) -> Option<f64> {
    s.evaluations
        .iter()
        .rev()
        .filter(|e| e.unit == s.optimum)
        .find_map(|e| e.stress_scale())
        .or_else(|| s.surrogate.stress_scale(&s.optimum))
        .filter(|l| l.is_finite())
}

/// The stage's summary, and the calibrated point in the unit cube of the campaign's
/// parameters. With the stress-scale reduction (and the calibrated λ), the posterior over the
/// reduced parameters is carried to the campaign's: each sample point goes to its values at
/// the λ the surrogate fits there.
pub(super) fn summarise(
    s: &SearchOutcome,
    confirm: &Evaluation,
    searched: &[Parameter],
    reduction: Option<(&StressScale, f64)>,
    (expected, noise): (Option<f64>, f64),
    target: f64,
    seed: u64,
) -> (StageSummary, Vec<f64>) {
    let d = searched.len();
    let sampled = Posterior::sample(&|u| s.surrogate.misfit(u), d, noise, 20_000, seed ^ 0xABCD);
    let (params, post, at): (&[Parameter], Posterior, Vec<f64>) = match reduction {
        None => (searched, sampled, s.optimum.clone()),
        Some((r, lambda)) => {
            let (points, weights): (Vec<Vec<f64>>, Vec<f64>) = sampled
                .points
                .iter()
                .zip(&sampled.weights)
                .filter_map(|(u, &w)| {
                    let l = s.surrogate.stress_scale(u)?;
                    (l.is_finite() && w > 0.0).then(|| (r.original_unit(u, l), w))
                })
                .unzip();
            let post = Posterior {
                points,
                weights,
                effective_samples: sampled.effective_samples,
            };
            (&r.original[..], post, r.original_unit(&s.optimum, lambda))
        }
    };
    let (marginals, correlation) = (post.marginals(), post.correlation());
    let (theta, nugget) = s.surrogate.hyper();
    let parameters = params
        .iter()
        .enumerate()
        .zip(&marginals)
        .zip(&at)
        .map(
            |(((k, p), m), &u): (((usize, &Parameter), &Marginal), &f64)| {
                let value = p.value(u);
                let true_value = p.truth;
                // Precision independent of the bounds: the posterior sd of ln(value).
                let relative_sd = if p.lower > 0.0 {
                    Some(
                        post.covariance_of(&|x| p.value(x[k]).ln(), &|x| p.value(x[k]).ln())
                            .sqrt(),
                    )
                } else {
                    let mean = post.mean_of(&|x| p.value(x[k]));
                    let sd = post
                        .covariance_of(&|x| p.value(x[k]), &|x| p.value(x[k]))
                        .sqrt();
                    (mean != 0.0).then(|| sd / mean.abs())
                };
                let bound = on_bound(u);
                FittedParameter {
                    name: p.name.clone(),
                    value,
                    posterior_mean: p.value(m.mean_unit),
                    range95: (p.value(m.range95_unit.0), p.value(m.range95_unit.1)),
                    sd_unit: m.sd_unit,
                    relative_sd,
                    on_bound: bound,
                    advice: bound.map(|b| widen_advice(p, b)),
                    identifiable: is_identifiable(relative_sd, bound),
                    true_value,
                    relative_error: true_value.map(|t| (value - t) / t),
                }
            },
        )
        .collect();
    let mut runs = 0;
    let mut to_target = None;
    // Only a point run on all calibration packings can reach the target (design points may
    // have run on fewer: their misfit is of another curve).
    let full = multifidelity::full_packings(&s.evaluations);
    for e in &s.evaluations {
        runs += e.dem_runs;
        if to_target.is_none() && e.seeds.len() == full && e.misfit.is_some_and(|m| m <= target) {
            to_target = Some(runs);
        }
    }
    let summary = StageSummary {
        parameters,
        correlation,
        choice: s.choice,
        misfit_calibration_packings: s.optimum_misfit,
        misfit_surrogate_optimum: s.surrogate_optimum_misfit,
        misfit_fresh_packings: confirm.misfit,
        surrogate_q2: s.loo.q2,
        surrogate_loo_coverage_95: s.loo.coverage_95,
        surrogate_loo_max_abs_residual: s
            .loo
            .standardised_residuals
            .iter()
            .fold(0.0, |a: f64, v| a.max(v.abs())),
        surrogate_length_scales: theta,
        surrogate_nugget: nugget,
        expected_misfit: expected,
        noise_scale: noise,
        posterior_effective_samples: post.effective_samples,
        paris_pivot: pivot(&post, params, &s.evaluations, &at),
        model_form: None,
        sensitivity: None,
        points: s.evaluations.len(),
        dem_runs: runs + confirm.dem_runs,
        dem_runs_to_target: to_target,
        target_misfit: target,
        failed_points: s.evaluations.iter().filter(|e| e.misfit.is_none()).count(),
    };
    (summary, at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advice_widens_the_bound_the_value_is_on() {
        let p = Parameter {
            name: "cohesion_kpa".into(),
            lower: 30.0,
            upper: 300.0,
            scale: params::Scale::Log,
            also: vec![],
            truth: None,
        };
        let up = widen_advice(&p, Bound::Upper);
        assert!(
            up.contains("upper bound (3.0000e2)") && up.contains("3.0000e3"),
            "{up}"
        );
        let lin = Parameter {
            scale: params::Scale::Linear,
            ..p
        };
        let low = widen_advice(&lin, Bound::Lower);
        assert!(
            low.contains("lower bound (3.0000e1)") && low.contains("1.5000e1"),
            "{low}"
        );
    }
}
