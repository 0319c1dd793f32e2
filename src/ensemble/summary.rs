//! `summary.json` of an ensemble: descriptive statistics of every output, and for cyclic
//! ensembles the P–S–N analysis.

use std::collections::BTreeMap;

use serde::Serialize;

use super::Member;
use super::psn::{E739Fit, Fit2, Life, fit_lognormal, fit_weibull};
use super::stats::Describe;

/// Statistics of one group of members (all members, or one stress ratio).
#[derive(Debug, Clone, Serialize)]
pub struct GroupStats {
    /// Stress ratio of the group (cyclic only).
    pub stress_ratio: Option<f64>,
    /// Members in the group.
    pub members: usize,
    /// Members whose run failed (excluded from the statistics).
    pub failed_runs: usize,
    /// Statistics of each scalar output.
    pub outputs: BTreeMap<String, Describe>,
    /// Log-normal fit of N_f (log10 N ~ Normal(μ, σ)), runouts censored.
    pub lognormal: Option<Fit2>,
    /// Weibull fit of N_f (shape k, scale λ), runouts censored.
    pub weibull: Option<Fit2>,
}

/// A point of a survival curve: the life that a fraction of specimens exceeds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SurvivalPoint {
    /// Stress ratio.
    pub stress_ratio: f64,
    /// Survival probability.
    pub survival: f64,
    /// Life (cycles).
    pub cycles: f64,
}

/// The ensemble's `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct EnsembleSummary {
    /// Scene file.
    pub scene: String,
    /// Base seed.
    pub base_seed: u64,
    /// Members per stress level.
    pub samples: usize,
    /// Per group (one for monotonic, one per stress ratio for cyclic).
    pub groups: Vec<GroupStats>,
    /// Cyclic members that failed in their first load cycle ([`STATIC_FAILURE_CYCLES`]):
    /// broken by the first load, not by fatigue, so left out of the life fits and the E739
    /// line (as ASTM E739 fits fatigue lives only).
    pub static_failures: Vec<StaticFailure>,
    /// ASTM E739 line of log10 N_f on SR with its 95 % band (cyclic, two or more ratios).
    pub e739: Option<E739Fit>,
    /// 10/50/90 % survival curves from the E739 line and its scatter, within the tested range.
    pub survival: Vec<SurvivalPoint>,
    /// DEM compute time of the members (s): each member's wall time as recorded when it ran,
    /// summed (a resumed ensemble keeps the original cost here).
    pub member_wall_s: f64,
    /// Wall time of this invocation (s).
    pub wall_s: f64,
}

/// A cyclic member that failed at or before this cycle broke under its first loads (a static
/// failure), the rule a calibration campaign applies to S–N data by default
/// (`fatigue.static_failure_cycles`).
pub const STATIC_FAILURE_CYCLES: f64 = 1.0;

/// A cyclic member left out of the life statistics as a static failure.
#[derive(Debug, Clone, Serialize)]
pub struct StaticFailure {
    /// Member index.
    pub member: usize,
    /// Stress ratio of the test.
    pub stress_ratio: f64,
    /// Its cycles to failure.
    pub cycles_to_failure: f64,
}

/// Whether a member's life is a static failure ([`STATIC_FAILURE_CYCLES`]).
fn is_static_failure(l: &Life) -> bool {
    !l.runout && l.cycles <= STATIC_FAILURE_CYCLES
}

/// The life of a cyclic member, if it has one.
pub fn life(m: &Member) -> Option<Life> {
    Some(Life {
        cycles: *m.values.get("cycles_to_failure")?,
        runout: m.values.get("runout").copied().unwrap_or(0.0) > 0.5,
    })
}

/// Groups members by stress ratio (in plan order) and computes every statistic.
pub fn summarise(
    members: &[Member],
    scene: &str,
    base_seed: u64,
    samples: usize,
) -> EnsembleSummary {
    let mut ratios: Vec<Option<f64>> = Vec::new();
    for m in members {
        if !ratios.contains(&m.stress_ratio) {
            ratios.push(m.stress_ratio);
        }
    }
    let groups: Vec<GroupStats> = ratios
        .iter()
        .map(|sr| {
            let g: Vec<&Member> = members.iter().filter(|m| m.stress_ratio == *sr).collect();
            let ok: Vec<&&Member> = g.iter().filter(|m| m.error.is_none()).collect();
            let mut names: Vec<&String> = ok.iter().flat_map(|m| m.values.keys()).collect();
            names.sort();
            names.dedup();
            let outputs = names
                .into_iter()
                .filter_map(|n| {
                    let v: Vec<f64> = ok.iter().filter_map(|m| m.values.get(n).copied()).collect();
                    Describe::of(&v).map(|d| (n.clone(), d))
                })
                .collect();
            let lives: Vec<Life> = ok
                .iter()
                .filter_map(|m| life(m))
                .filter(|l| !is_static_failure(l))
                .collect();
            GroupStats {
                stress_ratio: *sr,
                members: g.len(),
                failed_runs: g.len() - ok.len(),
                outputs,
                lognormal: fit_lognormal(&lives),
                weibull: fit_weibull(&lives),
            }
        })
        .collect();
    let points: Vec<(f64, Life)> = members
        .iter()
        .filter(|m| m.error.is_none())
        .filter_map(|m| Some((m.stress_ratio?, life(m)?)))
        .filter(|(_, l)| !is_static_failure(l))
        .collect();
    let static_failures = members
        .iter()
        .filter(|m| m.error.is_none())
        .filter_map(|m| {
            let l = life(m)?;
            is_static_failure(&l).then_some(StaticFailure {
                member: m.index,
                stress_ratio: m.stress_ratio?,
                cycles_to_failure: l.cycles,
            })
        })
        .collect();
    let e739 = E739Fit::fit(&points);
    let mut survival = Vec::new();
    if let Some(f) = &e739 {
        let (lo, hi) = f.sr_range;
        for k in 0..=20 {
            let sr = lo + (hi - lo) * k as f64 / 20.0;
            for p in [0.1, 0.5, 0.9] {
                if let Some(y) = f.survival_life(sr, p) {
                    survival.push(SurvivalPoint {
                        stress_ratio: sr,
                        survival: p,
                        cycles: 10f64.powf(y),
                    });
                }
            }
        }
    }
    EnsembleSummary {
        scene: scene.to_string(),
        base_seed,
        samples,
        groups,
        static_failures,
        e739,
        survival,
        member_wall_s: members.iter().map(|m| m.wall_s).sum(),
        wall_s: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cyclic(index: usize, sr: f64, cycles: f64, runout: bool) -> Member {
        let values = [
            ("cycles_to_failure".to_string(), cycles),
            ("runout".to_string(), if runout { 1.0 } else { 0.0 }),
        ]
        .into_iter()
        .collect();
        Member {
            index,
            seed: index as u64,
            stress_ratio: Some(sr),
            values,
            degradation: Vec::new(),
            wall_s: 0.0,
            error: None,
            scene_key: 0,
        }
    }

    #[test]
    fn a_first_cycle_failure_is_listed_and_left_out_of_the_life_fits() {
        // Lives on log10 N = 10 − 8 SR exactly, and one first-cycle failure at SR 0.9.
        let exact = |sr: f64| 10f64.powf(10.0 - 8.0 * sr);
        let mut members = vec![
            cyclic(0, 0.8, exact(0.8), false),
            cyclic(1, 0.8, exact(0.8) * 1.1, false),
            cyclic(0, 0.9, exact(0.9), false),
            cyclic(1, 0.9, exact(0.9) * 1.1, false),
        ];
        let clean = summarise(&members, "s", 1, 2);
        members.push(cyclic(2, 0.9, 1.0, false));
        let with = summarise(&members, "s", 1, 3);
        assert_eq!(with.static_failures.len(), 1);
        assert_eq!(with.static_failures[0].member, 2);
        assert_eq!(with.static_failures[0].stress_ratio, 0.9);
        let (a, b) = (clean.e739.expect("line"), with.e739.expect("line"));
        assert_eq!((a.a, a.b, a.n), (b.a, b.b, b.n));
        // A runout in the first cycle's range is not a static failure.
        members.push(cyclic(3, 0.9, 1.0, true));
        assert_eq!(summarise(&members, "s", 1, 4).static_failures.len(), 1);
    }
}
