//! One calibration stage: maximin Latin hypercube → GP of the log misfit → expected
//! improvement infill with true DEM runs → Nelder–Mead on the GP mean → the optimum run on
//! the calibration packings (the posterior over the surrogate is in `posterior.rs`).

use serde::Serialize;

use super::database::{Evaluation, Purpose};
use super::design::{distance, maximin_lhs};
use super::emulator::CurveEmulator;
use super::gp::{Gp, LooReport};
use super::infill::next_point;
use super::multifidelity::{assemble, full_packings};
use super::nm::minimise;
use super::scale::StressScale;
use crate::error::{Error, Result};

/// Runs a batch of unit points with the DEM (or finds them in the run database).
pub type Evaluator<'a> = dyn Fn(&[Vec<f64>], Purpose) -> Result<Vec<Evaluation>> + 'a;

/// Settings of a stage's search.
#[derive(Debug, Clone, Copy)]
pub struct SearchPlan {
    /// Free parameters.
    pub dims: usize,
    /// Initial design points.
    pub initial: usize,
    /// Infill points.
    pub infill: usize,
    /// Every how many infill points one is the surrogate's minimum instead of the expected
    /// improvement maximum (0: never). Exploitation steps move the search to the basin the
    /// surrogate already sees; EI steps keep it from settling on a wrong one.
    pub exploit_every: usize,
    /// Sampler seed.
    pub seed: u64,
}

/// What the surrogate models.
#[derive(Debug, Clone)]
pub enum Surrogate {
    /// A GP of ln(misfit) (stage 2: few outputs of mixed kinds).
    LogMisfit(Gp),
    /// A curve emulator and the data curve the misfit is taken against (stage 1).
    Curve {
        /// The emulator.
        em: CurveEmulator,
        /// The data curve (MPa on the misfit grid).
        data: Vec<f64>,
        /// The design ran on fewer packings and the emulator is linked to the mean over all
        /// of them (`multifidelity.rs`).
        mixed: bool,
        /// The stress-scale reduction, if the stage uses it: the emulated curves are at the
        /// reference stiffness and every misfit is at its best λ ([`super::scale`]).
        scale: Option<StressScale>,
    },
}

impl Surrogate {
    /// Fits the surrogate of the kind `like` to the evaluations (points with a misfit).
    fn fit(like: &SurrogateKind, evals: &[Evaluation]) -> Option<Self> {
        match like {
            SurrogateKind::LogMisfit => {
                let (x, y) = training(evals);
                Gp::fit(&x, &y).map(Surrogate::LogMisfit)
            }
            SurrogateKind::Curve(data, Some(low), scale) => {
                let m = assemble(evals, *low, data.len());
                let d: Vec<f64> = data.iter().map(|v| v * 1e-6).collect();
                CurveEmulator::fit(&m.x, &m.low).map(|em| Surrogate::Curve {
                    em: em.with_scale(m.scale),
                    data: d,
                    mixed: true,
                    scale: scale.clone(),
                })
            }
            SurrogateKind::Curve(data, None, scale) => {
                let ok: Vec<&Evaluation> = evals
                    .iter()
                    .filter(|e| e.misfit.is_some() && e.curve.len() == data.len())
                    .collect();
                let x: Vec<Vec<f64>> = ok.iter().map(|e| e.unit.clone()).collect();
                let c: Vec<Vec<f64>> = ok
                    .iter()
                    .map(|e| e.curve.iter().map(|p| p.1 * 1e-6).collect())
                    .collect();
                let d: Vec<f64> = data.iter().map(|v| v * 1e-6).collect();
                CurveEmulator::fit(&x, &c).map(|em| Surrogate::Curve {
                    em,
                    data: d,
                    mixed: false,
                    scale: scale.clone(),
                })
            }
        }
    }

    /// Predicted misfit, its sd and the stress scale λ it is at (1 without the reduction;
    /// NaN where no λ is admissible, with an infinite misfit). A log-misfit GP has no λ.
    fn curve_terms(&self, u: &[f64]) -> Option<(f64, f64, f64)> {
        match self {
            Surrogate::LogMisfit(_) => None,
            Surrogate::Curve {
                em, data, scale, ..
            } => Some(em.scaled_misfit(u, data, scale.as_ref().map(|s| s.lambda_range(u)))),
        }
    }

    /// Predicted misfit.
    pub fn misfit(&self, u: &[f64]) -> f64 {
        match self {
            Surrogate::LogMisfit(gp) => gp.mean(u).exp(),
            Surrogate::Curve { .. } => self.curve_terms(u).map_or(f64::INFINITY, |t| t.0),
        }
    }

    /// The stress scale λ at `u` that the predicted misfit is at, if the stage fits λ
    /// ([`super::scale`]).
    pub fn stress_scale(&self, u: &[f64]) -> Option<f64> {
        match self {
            Surrogate::Curve { scale: Some(_), .. } => self.curve_terms(u).map(|t| t.2),
            _ => None,
        }
    }

    /// The quantity expected improvement works on, with its sd, and its value to beat.
    fn ei_terms(&self, u: &[f64]) -> (f64, f64) {
        match self {
            Surrogate::LogMisfit(gp) => gp.predict(u),
            Surrogate::Curve { .. } => self
                .curve_terms(u)
                .map_or((f64::INFINITY, 0.0), |t| (t.0, t.1)),
        }
    }

    fn ei_floor(&self, evals: &[Evaluation]) -> f64 {
        match self {
            // Noisy plug-in: the smallest GP mean at the evaluated points.
            Surrogate::LogMisfit(gp) => training(evals)
                .0
                .iter()
                .map(|u| gp.mean(u))
                .fold(f64::INFINITY, f64::min),
            Surrogate::Curve { mixed: false, .. } => evals
                .iter()
                .filter_map(|e| e.misfit)
                .fold(f64::INFINITY, f64::min),
            // Misfits of points run on fewer packings are of another curve: the surrogate's
            // prediction stands in for them.
            Surrogate::Curve { mixed: true, .. } => {
                let full = full_packings(evals);
                evals
                    .iter()
                    .filter_map(|e| {
                        e.misfit.map(|m| {
                            if e.seeds.len() == full {
                                m
                            } else {
                                self.misfit(&e.unit)
                            }
                        })
                    })
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// Leave-one-out diagnostics, on the modelled quantity: ln misfit, or the misfit computed
    /// from leave-one-out curves.
    fn loo(&self, evals: &[Evaluation]) -> LooReport {
        match self {
            Surrogate::LogMisfit(gp) => gp.leave_one_out(&training(evals).1),
            Surrogate::Curve {
                em,
                data: d,
                mixed,
                scale,
            } => {
                let range = scale.as_ref().map(|s| move |u: &[f64]| s.lambda_range(u));
                let range = range.as_ref().map(|r| r as &super::emulator::RangeAt<'_>);
                // Mixed fidelity: the emulated (linked) curves' own misfits.
                let actual: Vec<f64> = if *mixed {
                    em.training_misfits(d, range)
                } else {
                    evals
                        .iter()
                        .filter(|e| e.misfit.is_some() && e.curve.len() == d.len())
                        .filter_map(|e| e.misfit)
                        .collect()
                };
                let pred = em.loo_misfits(d, range);
                let mean = actual.iter().sum::<f64>() / actual.len().max(1) as f64;
                let press: f64 = actual.iter().zip(&pred).map(|(a, p)| (a - p).powi(2)).sum();
                let total: f64 = actual.iter().map(|a| (a - mean).powi(2)).sum();
                // Per-component standardised residuals, pooled.
                let z = em.loo_standardised();
                let inside = z.iter().filter(|v| v.abs() <= 1.96).count();
                LooReport {
                    q2: if total > 0.0 {
                        1.0 - press / total
                    } else {
                        0.0
                    },
                    coverage_95: inside as f64 / z.len().max(1) as f64,
                    standardised_residuals: z,
                }
            }
        }
    }

    /// Length scales (of the first GP) and nugget, for the summary.
    pub fn hyper(&self) -> (Vec<f64>, f64) {
        match self {
            Surrogate::LogMisfit(gp) => (gp.theta.clone(), gp.nugget),
            Surrogate::Curve { em, .. } => em
                .gps
                .first()
                .map_or((vec![], 0.0), |g| (g.theta.clone(), g.nugget)),
        }
    }
}

/// Which surrogate a stage uses.
#[derive(Debug, Clone)]
pub enum SurrogateKind {
    /// GP of ln misfit.
    LogMisfit,
    /// Curve emulator against this data curve (Pa on the misfit grid); with `Some(n)`, the
    /// design points ran on the first n packings only (`multifidelity.rs`); with a
    /// stress-scale reduction, misfits at the best λ ([`super::scale`]).
    Curve(Vec<f64>, Option<usize>, Option<StressScale>),
}

/// What a stage's search produced.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    /// Every evaluation, in order (design, infill, optimum).
    pub evaluations: Vec<Evaluation>,
    /// The final surrogate.
    pub surrogate: Surrogate,
    /// Leave-one-out diagnostics of the final surrogate.
    pub loo: LooReport,
    /// The calibrated point (unit cube): the surrogate's optimum, or the best point evaluated
    /// on all calibration packings where its DEM misfit is lower (`choice`).
    pub optimum: Vec<f64>,
    /// Misfit of the calibrated point's DEM run on the calibration packings.
    pub optimum_misfit: Option<f64>,
    /// Which point was chosen.
    pub choice: Choice,
    /// Misfit of the surrogate optimum's own DEM run (equals `optimum_misfit` when chosen).
    pub surrogate_optimum_misfit: Option<f64>,
}

/// Where the calibrated point comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Choice {
    /// The minimum of the final surrogate, confirmed by its DEM run.
    SurrogateOptimum,
    /// An evaluated point whose DEM misfit (on all calibration packings) beat the surrogate
    /// optimum's run: the surrogate's mean is an estimate, the DEM run is the measurement.
    BestEvaluated,
}

/// The calibrated point: the surrogate optimum (the last evaluation) unless an earlier point
/// run on all calibration packings has a lower DEM misfit. Returns (point, misfit, choice).
pub fn choose(evals: &[Evaluation]) -> (Vec<f64>, Option<f64>, Choice) {
    let Some((optimum, earlier)) = evals.split_last() else {
        return (vec![], None, Choice::SurrogateOptimum);
    };
    let full = full_packings(evals);
    let best = earlier
        .iter()
        .filter(|e| e.seeds.len() == full)
        .filter_map(|e| e.misfit.map(|m| (e, m)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((e, m)) if optimum.misfit.is_none_or(|o| m < o) => {
            (e.unit.clone(), Some(m), Choice::BestEvaluated)
        }
        _ => (
            optimum.unit.clone(),
            optimum.misfit,
            Choice::SurrogateOptimum,
        ),
    }
}

/// Training set: points with a misfit, y = ln misfit.
pub fn training(evals: &[Evaluation]) -> (Vec<Vec<f64>>, Vec<f64>) {
    evals
        .iter()
        .filter_map(|e| {
            e.misfit
                .filter(|m| *m > 0.0)
                .map(|m| (e.unit.clone(), m.ln()))
        })
        .unzip()
}

/// Runs the search. `feasible` says whether a point is a valid material (infeasible points
/// of the design are recorded without DEM runs; infill and the final search avoid them).
/// `evaluate` runs a batch of unit points with the DEM (or finds them in the run database)
/// and returns them in order; `progress` gets (points done, points planned).
pub fn search(
    plan: SearchPlan,
    kind: &SurrogateKind,
    evaluate: &Evaluator<'_>,
    feasible: &(dyn Fn(&[f64]) -> bool + Sync),
    progress: &dyn Fn(usize, usize),
) -> Result<SearchOutcome> {
    let total = plan.initial + plan.infill + 1;
    let design = maximin_lhs(plan.initial, plan.dims, plan.seed, 50);
    let mut evals = evaluate(&design, Purpose::Design)?;
    progress(evals.len(), total);
    for k in 0..plan.infill {
        let sur = Surrogate::fit(kind, &evals).ok_or_else(|| no_surrogate(&evals))?;
        let failed = failed_points(&evals);
        let feasible = |u: &[f64]| feasible(u) && !near_failure(u, &failed);
        let all: Vec<Vec<f64>> = evals.iter().map(|e| e.unit.clone()).collect();
        let exploit = plan.exploit_every > 0 && k % plan.exploit_every == 0;
        let minimum = exploit
            .then(|| best_points(&evals, 3))
            .filter(|starts| !starts.is_empty())
            .map(|starts| surrogate_minimum(&|u| sur.misfit(u), &starts, &feasible))
            .filter(|u| nearest_distance(u, &all) > EXPLOIT_MIN_DISTANCE);
        let u = match minimum {
            Some(u) => u,
            None => {
                let f_min = sur.ei_floor(&evals);
                next_point(
                    &|u: &[f64]| sur.ei_terms(u),
                    f_min,
                    &all,
                    plan.seed.wrapping_add(1 + k as u64),
                    4000,
                    1e-3,
                    &feasible,
                )
                .0
            }
        };
        evals.extend(evaluate(&[u], Purpose::Infill)?);
        progress(evals.len(), total);
    }
    let sur = Surrogate::fit(kind, &evals).ok_or_else(|| no_surrogate(&evals))?;
    let starts = best_points(&evals, 3);
    let failed = failed_points(&evals);
    let optimum = surrogate_minimum(&|u| sur.misfit(u), &starts, &|u: &[f64]| {
        feasible(u) && !near_failure(u, &failed)
    });
    let opt = evaluate(std::slice::from_ref(&optimum), Purpose::Optimum)?;
    let surrogate_optimum_misfit = opt.first().and_then(|e| e.misfit);
    evals.extend(opt);
    progress(evals.len(), total);
    let (optimum, optimum_misfit, choice) = choose(&evals);
    // The final surrogate includes the optimum's run.
    let surrogate = Surrogate::fit(kind, &evals).ok_or_else(|| no_surrogate(&evals))?;
    let loo = surrogate.loo(&evals);
    Ok(SearchOutcome {
        evaluations: evals,
        surrogate,
        loo,
        optimum,
        optimum_misfit,
        choice,
        surrogate_optimum_misfit,
    })
}

/// An exploitation step closer than this (unit cube) to an evaluated point is replaced by an
/// EI step: a repeat would teach the surrogate nothing new.
const EXPLOIT_MIN_DISTANCE: f64 = 0.02;

/// The `n` evaluated points of lowest misfit, best first.
fn best_points(evals: &[Evaluation], n: usize) -> Vec<Vec<f64>> {
    let mut ok: Vec<&Evaluation> = evals.iter().filter(|e| e.misfit.is_some()).collect();
    ok.sort_by(|a, b| {
        a.misfit
            .unwrap_or(f64::MAX)
            .total_cmp(&b.misfit.unwrap_or(f64::MAX))
    });
    ok.iter().take(n).map(|e| e.unit.clone()).collect()
}

/// Distance (unit cube) from `u` to the nearest of `points` (infinite if there are none).
fn nearest_distance(u: &[f64], points: &[Vec<f64>]) -> f64 {
    points
        .iter()
        .map(|p| distance(p, u))
        .fold(f64::INFINITY, f64::min)
}

/// Radius (unit cube) around a point whose DEM runs failed inside which the infill and the
/// final search do not go: the surrogate has no response there, and neighbours of an unstable
/// setting tend to be unstable too.
pub const FAILURE_RADIUS: f64 = 0.08;

/// Points whose DEM runs failed (not the infeasible ones, which `feasible` already excludes).
fn failed_points(evals: &[Evaluation]) -> Vec<Vec<f64>> {
    evals
        .iter()
        .filter(|e| e.misfit.is_none() && e.dem_runs > 0)
        .map(|e| e.unit.clone())
        .collect()
}

fn near_failure(u: &[f64], failed: &[Vec<f64>]) -> bool {
    failed.iter().any(|f| distance(f, u) < FAILURE_RADIUS)
}

fn no_surrogate(evals: &[Evaluation]) -> Error {
    let failed = evals.iter().filter(|e| e.misfit.is_none()).count();
    Error::Search(format!(
        "no surrogate could be fitted: {} of {} points have a misfit, and it needs at least 3 ({failed} points are infeasible or all their DEM runs failed); give more initial points, or widen the bounds away from infeasible or unstable settings",
        evals.len() - failed,
        evals.len()
    ))
}

/// Nelder–Mead on the surrogate misfit from the given starts, inside the unit cube and the
/// feasible region.
pub fn surrogate_minimum(
    misfit: &dyn Fn(&[f64]) -> f64,
    starts: &[Vec<f64>],
    feasible: &dyn Fn(&[f64]) -> bool,
) -> Vec<f64> {
    let clamp = |u: &[f64]| u.iter().map(|v| v.clamp(0.0, 1.0)).collect::<Vec<_>>();
    let f = |u: &[f64]| {
        let out: f64 = u.iter().map(|v| (-v).max(0.0) + (v - 1.0).max(0.0)).sum();
        let c = clamp(u);
        if !feasible(&c) {
            return f64::MAX;
        }
        misfit(&c) + 10.0 * out
    };
    let mut best = (starts[0].clone(), misfit(&starts[0]));
    for s0 in starts {
        if let Some((u, v)) = minimise(&f, s0, 0.05, 400, 1e-9)
            && v < best.1
        {
            best = (clamp(&u), v);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quadratic bowl with its minimum 0.02 at (0.3, 0.7), as a stand-in for the DEM.
    fn bowl(points: &[Vec<f64>], purpose: Purpose) -> Result<Vec<Evaluation>> {
        Ok(points
            .iter()
            .map(|u| Evaluation {
                stage: "monotonic".into(),
                purpose,
                unit: u.clone(),
                misfit: Some(0.02 + (u[0] - 0.3).powi(2) + (u[1] - 0.7).powi(2)),
                dem_runs: 1,
                ..Default::default()
            })
            .collect())
    }

    fn run(exploit_every: usize) -> SearchOutcome {
        let plan = SearchPlan {
            dims: 2,
            initial: 6,
            infill: 6,
            exploit_every,
            seed: 7,
        };
        search(
            plan,
            &SurrogateKind::LogMisfit,
            &bowl,
            &|_| true,
            &|_, _| {},
        )
        .unwrap()
    }

    #[test]
    fn exploitation_steps_go_to_the_surrogate_minimum() {
        let out = run(2);
        let design: Vec<Evaluation> = out
            .evaluations
            .iter()
            .filter(|e| e.purpose == Purpose::Design)
            .cloned()
            .collect();
        let infill: Vec<&Evaluation> = out
            .evaluations
            .iter()
            .filter(|e| e.purpose == Purpose::Infill)
            .collect();
        assert_eq!((design.len(), infill.len()), (6, 6));
        // The first infill point is an exploitation step: the minimum of the surrogate of
        // the design, searched from the design's three best points.
        let sur = Surrogate::fit(&SurrogateKind::LogMisfit, &design).unwrap();
        let expect = surrogate_minimum(&|u| sur.misfit(u), &best_points(&design, 3), &|_| true);
        assert_eq!(infill[0].unit, expect);
        // EI only: the first infill point differs; both searches find the bowl's bottom.
        let ei = run(0);
        let best = |o: &SearchOutcome| {
            o.evaluations
                .iter()
                .filter(|e| e.purpose != Purpose::Optimum)
                .filter_map(|e| e.misfit)
                .fold(f64::INFINITY, f64::min)
        };
        assert_ne!(&ei.evaluations[6].unit, &infill[0].unit);
        assert!(
            best(&ei) < 0.02 + 0.1f64.powi(2),
            "EI only: best misfit {}",
            best(&ei)
        );
        assert!(
            best(&out) < 0.02 + 0.1f64.powi(2),
            "best misfit {}",
            best(&out)
        );
    }

    fn point(u: f64, misfit: Option<f64>, packings: usize) -> Evaluation {
        Evaluation {
            unit: vec![u],
            misfit,
            seeds: (0..packings as u64).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn the_best_full_fidelity_point_replaces_a_worse_surrogate_optimum() {
        // Last evaluation = the surrogate optimum at 0.9 (misfit 0.05).
        let mut evals = vec![
            point(0.1, Some(0.01), 1), // better, but on one packing only: not comparable
            point(0.2, Some(0.04), 3),
            point(0.3, None, 3), // failed
            point(0.4, Some(0.03), 3),
            point(0.9, Some(0.05), 3),
        ];
        assert_eq!(
            choose(&evals),
            (vec![0.4], Some(0.03), Choice::BestEvaluated)
        );
        // An optimum at least as good as every evaluated point is kept.
        evals.last_mut().unwrap().misfit = Some(0.03);
        assert_eq!(
            choose(&evals),
            (vec![0.9], Some(0.03), Choice::SurrogateOptimum)
        );
        // A failed optimum run gives way to the best evaluated point.
        evals.last_mut().unwrap().misfit = None;
        assert_eq!(choose(&evals).2, Choice::BestEvaluated);
    }
}
