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
}
