//! Specimen-to-specimen scatter of fatigue data, measured on the data themselves: the noise
//! scale of the stage-2 posterior.
//!
//! Stage 1 takes its noise scale from the beam-to-beam scatter of the monotonic curves
//! ([`super::misfit::MonotonicTarget::beam_scatter`]). Stage 2 does the same with the tests
//! repeated at one stress ratio: the pooled sample standard deviation of log10 N over the S–N
//! failures at each ratio, and of the modulus ratio across the degradation curves at each
//! ratio (on the cycles where the curves overlap). The fatigue misfit compares the model,
//! averaged over its packings, with each data point on its own, so the misfit expected at the
//! true parameters from scatter alone is σ·√(1 + 1/packings) for each part, combined with
//! the weights as the misfit is ([`FatigueScatter::expected_misfit`]; the noise scale built on
//! it is [`super::posterior::noise_scale`]).

use super::misfit::interpolate;
use crate::scene::lab_data::{DegradationCurve, SnPoint};

/// Pooled scatter of a fatigue data set; `None` where no stress ratio has two usable tests.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FatigueScatter {
    /// Pooled sd of log10 N over S–N failures at the same stress ratio (decades).
    pub sn_decades: Option<f64>,
    /// Pooled sd of the modulus ratio across degradation curves at the same stress ratio.
    pub degradation_ratio: Option<f64>,
}

/// Groups values by stress ratio (equal within 1e-9), in order of first appearance.
fn by_ratio<T>(items: impl Iterator<Item = (f64, T)>) -> Vec<Vec<T>> {
    let mut keys: Vec<f64> = Vec::new();
    let mut groups: Vec<Vec<T>> = Vec::new();
    for (sr, v) in items {
        match keys.iter().position(|k| (k - sr).abs() < 1e-9) {
            Some(i) => groups[i].push(v),
            None => {
                keys.push(sr);
                groups.push(vec![v]);
            }
        }
    }
    groups
}

/// Sum of squares about the mean and its degrees of freedom (n − 1).
fn sum_of_squares(v: &[f64]) -> (f64, usize) {
    if v.len() < 2 {
        return (0.0, 0);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - mean).powi(2)).sum(), v.len() - 1)
}

/// Pooled sd from (sum of squares, degrees of freedom) pairs.
fn pooled(parts: impl Iterator<Item = (f64, usize)>) -> Option<f64> {
    let (ss, dof) = parts.fold((0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    (dof > 0).then(|| (ss / dof as f64).sqrt())
}

impl FatigueScatter {
    /// Measures the scatter of the S–N failures (runouts carry no life and are left out) and
    /// of the degradation curves.
    pub fn of(sn: &[SnPoint], degradation: &[(f64, DegradationCurve)]) -> Self {
        let lives = by_ratio(
            sn.iter()
                .filter(|p| !p.runout && p.cycles > 0.0)
                .map(|p| (p.stress_ratio, p.cycles.log10())),
        );
        let sn_decades = pooled(lives.iter().map(|g| sum_of_squares(g)));
        let curves = by_ratio(degradation.iter().map(|(sr, c)| (*sr, c)));
        let degradation_ratio = pooled(curves.iter().flat_map(|g| curve_scatter(g)));
        Self {
            sn_decades,
            degradation_ratio,
        }
    }

    /// Misfit expected at the true parameters from scatter alone, for a model averaged over
    /// `packings` packings: √(w_sn·σ_sn² + w_deg·σ_deg²)·√(1 + 1/packings), a missing part
    /// counting 0. `None` if neither part could be measured.
    pub fn expected_misfit(&self, weights: (f64, f64), packings: usize) -> Option<f64> {
        if self.sn_decades.is_none() && self.degradation_ratio.is_none() {
            return None;
        }
        let a = self.sn_decades.unwrap_or(0.0);
        let b = self.degradation_ratio.unwrap_or(0.0);
        let factor = (1.0 + 1.0 / packings.max(1) as f64).sqrt();
        Some((weights.0 * a * a + weights.1 * b * b).sqrt() * factor)
    }
}

/// Sums of squares of the modulus ratio across the curves of one stress ratio, one per cycle
/// of any curve inside the range all curves cover (interpolated in log10 cycle).
fn curve_scatter(curves: &[&DegradationCurve]) -> Vec<(f64, usize)> {
    if curves.len() < 2 {
        return vec![];
    }
    let logs: Vec<Vec<f64>> = curves
        .iter()
        .map(|c| c.cycle.iter().map(|n| n.max(1.0).log10()).collect())
        .collect();
    let lo = logs
        .iter()
        .filter_map(|l| l.first())
        .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let hi = logs
        .iter()
        .filter_map(|l| l.last())
        .fold(f64::INFINITY, |a, &b| a.min(b));
    let mut grid: Vec<f64> = logs
        .iter()
        .flatten()
        .copied()
        .filter(|&t| t >= lo && t <= hi)
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    grid.iter()
        .map(|&t| {
            let v: Vec<f64> = logs
                .iter()
                .zip(curves)
                .map(|(x, c)| interpolate(x, &c.ratio, t))
                .collect();
            sum_of_squares(&v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::posterior::noise_scale;
    use super::*;

    fn pt(stress_ratio: f64, cycles: f64, runout: bool) -> SnPoint {
        SnPoint {
            stress_ratio,
            cycles,
            runout,
        }
    }

    #[test]
    fn sn_scatter_pools_the_repeats_at_each_ratio_and_skips_runouts() {
        // SR 0.85: lives 100 and 1000 (log 2 and 3: ss 0.5, 1 dof); SR 0.9: 10, 100, 1000
        // (ss 2, 2 dof); a single test and runouts add nothing.
        let sn = [
            pt(0.85, 100.0, false),
            pt(0.85, 1000.0, false),
            pt(0.85, 1e6, true),
            pt(0.9, 10.0, false),
            pt(0.9, 100.0, false),
            pt(0.9, 1000.0, false),
            pt(0.7, 1e5, false),
        ];
        let s = FatigueScatter::of(&sn, &[]);
        let expected = (2.5f64 / 3.0).sqrt();
        assert!((s.sn_decades.expect("repeats") - expected).abs() < 1e-12);
        assert_eq!(s.degradation_ratio, None);
        // One packing: √2 × σ; the degradation part counts 0.
        let e = s.expected_misfit((1.0, 5.0), 1).expect("measured");
        assert!((e - expected * 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(
            FatigueScatter::of(&sn[..1], &[]).expected_misfit((1.0, 1.0), 1),
            None
        );
    }

    #[test]
    fn degradation_scatter_uses_the_overlap_of_the_curves() {
        let curve = |cycle: Vec<f64>, ratio: Vec<f64>| DegradationCurve {
            file: "d.csv".into(),
            cycle,
            ratio,
        };
        // Two curves 0.1 apart wherever both exist (cycles 1–100); the first goes on to 1000
        // with a value far off, which is outside the overlap and must not count.
        let a = curve(vec![1.0, 10.0, 100.0, 1000.0], vec![1.0, 0.9, 0.8, 0.1]);
        let b = curve(vec![1.0, 100.0], vec![0.9, 0.7]);
        let s = FatigueScatter::of(&[], &[(0.85, a.clone()), (0.85, b)]);
        // Each cycle: two values 0.1 apart, ss = 0.005 on 1 dof, sd = √0.005.
        let sd = s.degradation_ratio.expect("two curves");
        assert!((sd - 0.005f64.sqrt()).abs() < 1e-12, "{sd}");
        // A single curve at a ratio gives nothing.
        let one = FatigueScatter::of(&[], &[(0.85, a.clone()), (0.9, a)]);
        assert_eq!(one.degradation_ratio, None);
        // The noise scale takes the larger of the expected misfit, the optimum's and the floor.
        let e = s.expected_misfit((0.0, 2.0), 1).expect("measured");
        assert!((e - (2.0 * 0.005f64).sqrt() * 2f64.sqrt()).abs() < 1e-12);
        let noise = |w, optimum| noise_scale(s.expected_misfit(w, 1), optimum, 0.05);
        assert_eq!(noise((0.0, 2.0), Some(0.5)), 0.5);
        assert_eq!(noise((0.0, 2.0), Some(0.01)), e);
        assert_eq!(noise((0.0, 0.0), None), 0.05);
    }
}
