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
            let lives: Vec<Life> = ok.iter().filter_map(|m| life(m)).collect();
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
        e739,
        survival,
        member_wall_s: members.iter().map(|m| m.wall_s).sum(),
        wall_s: 0.0,
    }
}
