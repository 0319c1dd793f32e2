//! Laboratory fatigue relationships fitted to S–N results (failures only; runouts are left
//! out of these least-squares lines, as in ASTM E739):
//! strain form N = (K/με)^n, by regression of log10 N on log10 με, and stress-ratio form
//! SR = a − b·log10 N, by regression of SR on log10 N.

use serde::Serialize;

/// N = (K/με)^n.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrainForm {
    /// K (με).
    pub k_micro: f64,
    /// Exponent n.
    pub n: f64,
    /// Residual sd of log10 N about the line.
    pub s_log10_n: f64,
    /// Failures fitted.
    pub points: usize,
}

/// SR = a − b·log10 N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StressRatioForm {
    /// Intercept a.
    pub a: f64,
    /// Slope b (per decade).
    pub b: f64,
    /// Residual sd of log10 N about the line, taken horizontally (= s_SR / b).
    pub s_log10_n: f64,
    /// Failures fitted.
    pub points: usize,
}

/// Least squares y = c0 + c1·x; returns (c0, c1, residual sd with n − 2 dof).
fn line(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let c1 = sxy / sxx;
    let c0 = my - c1 * mx;
    let ss: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - c0 - c1 * a).powi(2))
        .sum();
    Some((c0, c1, (ss / (n - 2) as f64).sqrt()))
}

/// Fits the strain form to (με, N) failures; `None` with fewer than 3 points, one strain
/// level only, or a line that does not fall with strain.
pub fn fit_strain_form(points: &[(f64, f64)]) -> Option<StrainForm> {
    let x: Vec<f64> = points.iter().map(|p| p.0.log10()).collect();
    let y: Vec<f64> = points.iter().map(|p| p.1.log10()).collect();
    let (c0, c1, s) = line(&x, &y)?;
    let n = -c1;
    (n > 0.0).then(|| StrainForm {
        k_micro: 10f64.powf(c0 / n),
        n,
        s_log10_n: s,
        points: points.len(),
    })
}

/// Fits the stress-ratio form to (SR, N) failures.
pub fn fit_stress_ratio_form(points: &[(f64, f64)]) -> Option<StressRatioForm> {
    let x: Vec<f64> = points.iter().map(|p| p.1.log10()).collect();
    let y: Vec<f64> = points.iter().map(|p| p.0).collect();
    let (c0, c1, s) = line(&x, &y)?;
    let b = -c1;
    (b > 0.0).then(|| StressRatioForm {
        a: c0,
        b,
        s_log10_n: s / b,
        points: points.len(),
    })
}

impl StrainForm {
    /// Strain (με) at `n` cycles.
    pub fn strain_at(&self, cycles: f64) -> f64 {
        self.k_micro * cycles.powf(-1.0 / self.n)
    }
}

impl StressRatioForm {
    /// Stress ratio at `n` cycles.
    pub fn ratio_at(&self, cycles: f64) -> f64 {
        self.a - self.b * cycles.log10()
    }
}

/// The seed's S–N behaviours measured on a set of cyclic tests: life falls as the stress
/// ratio rises, the slope of SR = a − b·log10 N, and the endurance limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SnBehaviour {
    /// The median life falls from each tested stress ratio to the next higher one: strictly
    /// where the higher one fails, ties allowed between runouts (a runout counts at its cycle
    /// count or the horizon, so a runout above a failure breaks it).
    pub life_decreasing: bool,
    /// SR = a − b·log10 N over the failures (absent with fewer than 3 or a rising line).
    pub stress_ratio_form: Option<StressRatioForm>,
    /// Endurance limit: the lowest tested stress ratio at which at least half the tests
    /// failed within `horizon` cycles, if there is a lower tested ratio at which fewer did
    /// (else the limit lies below the lowest tested ratio and is absent).
    pub endurance_limit: Option<f64>,
    /// The highest tested stress ratio at which fewer than half failed within `horizon`.
    pub highest_runout_ratio: Option<f64>,
    /// The horizon (cycles).
    pub horizon: f64,
}

/// The S–N behaviours of (stress ratio, cycles, runout) points, failures counted within
/// `horizon` cycles.
pub fn sn_behaviour(points: &[(f64, f64, bool)], horizon: f64) -> SnBehaviour {
    let mut ratios: Vec<f64> = points.iter().map(|p| p.0).collect();
    ratios.sort_by(f64::total_cmp);
    ratios.dedup();
    let level = |sr: f64| -> (f64, bool) {
        let mut lives: Vec<f64> = points
            .iter()
            .filter(|p| p.0 == sr)
            .map(|p| if p.2 { p.1.max(horizon) } else { p.1 })
            .collect();
        lives.sort_by(f64::total_cmp);
        let failed = points
            .iter()
            .filter(|p| p.0 == sr && !p.2 && p.1 <= horizon)
            .count();
        let median = if lives.len() % 2 == 1 {
            lives[lives.len() / 2]
        } else {
            0.5 * (lives[lives.len() / 2 - 1] + lives[lives.len() / 2])
        };
        (median, 2 * failed >= lives.len())
    };
    let levels: Vec<(f64, f64, bool)> = ratios
        .iter()
        .map(|&sr| {
            let (m, f) = level(sr);
            (sr, m, f)
        })
        .collect();
    // Censored lives at the horizon may tie; a failing level must fall below the one before.
    let life_decreasing = levels.len() >= 2
        && levels
            .windows(2)
            .all(|w| w[1].1 < w[0].1 || (!w[1].2 && w[1].1 <= w[0].1));
    let failures: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| !p.2 && p.1 <= horizon)
        .map(|p| (p.0, p.1))
        .collect();
    let highest_runout_ratio = levels.iter().rev().find(|l| !l.2).map(|l| l.0);
    let endurance_limit = levels
        .iter()
        .filter(|l| l.2 && highest_runout_ratio.is_some_and(|r| l.0 > r))
        .map(|l| l.0)
        .next();
    SnBehaviour {
        life_decreasing,
        stress_ratio_form: fit_stress_ratio_form(&failures),
        endurance_limit,
        highest_runout_ratio,
        horizon,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_lines_are_recovered() {
        // N = (400/με)^10 at 150, 180, 200, 250 με.
        let pts: Vec<(f64, f64)> = [150.0, 180.0, 200.0, 250.0]
            .iter()
            .map(|&e| (e, (400.0f64 / e).powf(10.0)))
            .collect();
        let f = fit_strain_form(&pts).expect("fits");
        assert!((f.k_micro - 400.0).abs() < 1e-6 && (f.n - 10.0).abs() < 1e-9);
        assert!((f.strain_at(1e5) - 400.0 * 1e5f64.powf(-0.1)).abs() < 1e-9);
        // SR = 1.05 − 0.06 log10 N.
        let pts: Vec<(f64, f64)> = [2.0, 3.0, 4.0, 5.0]
            .iter()
            .map(|&l| (1.05 - 0.06 * l, 10f64.powf(l)))
            .collect();
        let f = fit_stress_ratio_form(&pts).expect("fits");
        assert!((f.a - 1.05).abs() < 1e-12 && (f.b - 0.06).abs() < 1e-12);
        assert!(f.s_log10_n < 1e-9);
        assert!((f.ratio_at(1e5) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn scatter_is_reported_in_decades() {
        // Two failures per level, ±0.2 decades about SR = 1 − 0.05 log10 N.
        let mut pts = vec![];
        for l in [2.0, 3.0, 4.0] {
            for d in [-0.2, 0.2] {
                pts.push((1.0 - 0.05 * l, 10f64.powf(l + d)));
            }
        }
        let f = fit_stress_ratio_form(&pts).expect("fits");
        // Regressing SR on log N shrinks the slope; the horizontal scatter is still near 0.2.
        assert!(f.s_log10_n > 0.15 && f.s_log10_n < 0.3, "{}", f.s_log10_n);
    }

    #[test]
    fn the_endurance_limit_lies_above_the_highest_runout() {
        let pts = [
            (0.65, 1e6, true),
            (0.70, 1e6, true),
            (0.77, 2e5, false),
            (0.85, 3e4, false),
            (0.95, 2e3, false),
        ];
        let b = sn_behaviour(&pts, 1e6);
        assert!(b.life_decreasing);
        assert_eq!(b.endurance_limit, Some(0.77));
        assert_eq!(b.highest_runout_ratio, Some(0.70));
        let f = b.stress_ratio_form.expect("three failures");
        assert!(f.b > 0.0 && f.points == 3);
        // Every ratio fails: the limit lies below the tested range.
        let b = sn_behaviour(&pts[2..], 1e6);
        assert_eq!((b.endurance_limit, b.highest_runout_ratio), (None, None));
        // A runout above a failure: life does not fall with the stress ratio.
        let b = sn_behaviour(
            &[(0.7, 5e5, false), (0.8, 1e6, true), (0.9, 1e3, false)],
            1e6,
        );
        assert!(!b.life_decreasing);
    }
}
