//! The combination of Paris C and m that fatigue data determine: the Paris rate C·ΔK*^m at a
//! pivot ΔK*.
//!
//! Fatigue lives constrain the Paris rate near the stress-intensity ranges the tiring bonds
//! see, not C and m apart. The fatigue criterion confines the tiring bonds to loading levels
//! between ω and the yield surface whatever the stress ratio, so their ΔK spans a narrow band,
//! and in it C·ΔK^m with m one way and C the other gives the same lives
//! (`reports/identifiability/paris_ridge/`). The misfit is then a function of ln C + m ln ΔK*
//! alone: a ridge in the (ln C, m) plane.
//!
//! **How ΔK* is found.** For each trial ΔK on a log grid over 1 Pa·√m–10 MPa·√m, the misfits of
//! the points evaluated with the DEM are fitted by least squares with a rounded V in
//! x = ln C + m ln ΔK (a + b·|x − x0| + c·(x − x0)², the best x0 on a grid): the misfit of log
//! lives grows with the distance from the ridge, on either side. ΔK* is the trial with the
//! largest R², and that R² is reported (the share of the misfits' variance the rate alone
//! explains). This uses the DEM runs only, which span the bounds (the design is
//! space-filling), and so does not depend on where the bounds cut the ridge. On a noisy
//! 16-point synthetic ridge it finds ΔK* to within a factor of about 1.6 (unit tests); a
//! plain quadratic in x, which cannot take the V, was off by up to 60×. (Sessions before 2026-12-16 took ΔK* = exp(−cov(ln C, m)/var(m)) of
//! the posterior, where the rate's posterior spread is smallest. With a broad posterior the
//! bounds truncate the ridge and tilt that estimate: it gave 40–70 Pa·√m on the shipped
//! campaigns, where this one gives 3–4 kPa·√m, the band the tiring bonds see.)

use serde::Serialize;

use super::params::Parameter;
use super::posterior::Posterior;

/// The Paris rate at the ridge's pivot ΔK*.
#[derive(Debug, Clone, Serialize)]
pub struct ParisPivot {
    /// ΔK* (Pa·√m).
    pub reference_dk_pa_sqrt_m: f64,
    /// Share of the variance of the evaluated points' misfits that a rounded V in
    /// ln(C·ΔK*^m) explains (1: the misfit depends on the rate alone).
    pub misfit_r2: f64,
    /// Evaluated points the pivot was found from.
    pub points: usize,
    /// C·ΔK*^m at the calibrated point (m per cycle: the fatigue length a bond of unit
    /// length loses per cycle, dD_f/dN = C·ΔK^m/d).
    pub rate: f64,
    /// Posterior 95 % range of the rate.
    pub range95: (f64, f64),
    /// Posterior sd of log10 of the rate (decades).
    pub sd_decades: f64,
    /// The rate at ΔK* of the true C and m, for twin data.
    pub true_value: Option<f64>,
    /// Relative error against `true_value`.
    pub relative_error: Option<f64>,
}

/// Positions of `paris_c` and `paris_m` among a stage's free parameters, if both are free
/// and C's bounds stay above 0 (so ln C exists).
pub fn paris_indices(params: &[Parameter]) -> Option<(usize, usize)> {
    let find = |name: &str| params.iter().position(|p| p.name == name);
    let (ic, im) = (find("paris_c")?, find("paris_m")?);
    (params[ic].lower > 0.0).then_some((ic, im))
}

/// One DEM-evaluated point: (ln C, m, misfit).
pub type RidgePoint = (f64, f64, f64);

/// Fewest points the pivot is looked for from (a quadratic has three coefficients).
pub const MIN_POINTS: usize = 6;

/// ln ΔK* and its R² ([module docs](self)), or `None` with fewer than [`MIN_POINTS`] points,
/// no spread in m or in the misfit, or when the best trial lies on the grid's edge (the
/// misfit is then not a function of the rate at any ΔK in range, e.g. it depends on m
/// alone).
pub fn ridge_pivot(points: &[RidgePoint]) -> Option<(f64, f64)> {
    if points.len() < MIN_POINTS {
        return None;
    }
    let spread = |f: &dyn Fn(&RidgePoint) -> f64| {
        let (lo, hi) = points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        hi - lo
    };
    if spread(&|p| p.1) <= 0.0 || spread(&|p| p.2) <= 0.0 {
        return None;
    }
    const STEPS: usize = 700;
    let (lo, hi) = (0.0f64, (1e7f64).ln());
    let (mut best, mut best_r2) = (0, f64::NEG_INFINITY);
    for i in 0..=STEPS {
        let ln_dk = lo + (hi - lo) * i as f64 / STEPS as f64;
        let r2 = v_shape_r2(points, ln_dk);
        if r2 > best_r2 {
            (best, best_r2) = (i, r2);
        }
    }
    (best > 0 && best < STEPS && best_r2.is_finite())
        .then(|| (lo + (hi - lo) * best as f64 / STEPS as f64, best_r2))
}

/// R² of the best least-squares fit of the misfits by a + b·|x − x0| + c·(x − x0)² in
/// x = ln C + m·ln ΔK, over x0 on a grid across the points' x (the misfit of log lives is
/// V-shaped across the ridge, rounded at its floor).
fn v_shape_r2(points: &[RidgePoint], ln_dk: f64) -> f64 {
    const X0_STEPS: usize = 60;
    let n = points.len() as f64;
    let xs: Vec<f64> = points.iter().map(|p| p.0 + p.1 * ln_dk).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let width = hi - lo;
    if width <= 0.0 {
        return f64::NEG_INFINITY;
    }
    let fmean = points.iter().map(|p| p.2).sum::<f64>() / n;
    let ss_tot: f64 = points.iter().map(|p| (p.2 - fmean).powi(2)).sum();
    let mut best = f64::INFINITY;
    for k in 0..=X0_STEPS {
        let x0 = lo + width * k as f64 / X0_STEPS as f64;
        let row = |x: f64| {
            let z = (x - x0) / width;
            nalgebra::Vector3::new(1.0, z.abs(), z * z)
        };
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut b = nalgebra::Vector3::<f64>::zeros();
        for (&x, p) in xs.iter().zip(points) {
            let r = row(x);
            a += r * r.transpose();
            b += r * p.2;
        }
        let Some(coef) = a.cholesky().map(|c| c.solve(&b)) else {
            continue;
        };
        let ss_res: f64 = xs
            .iter()
            .zip(points)
            .map(|(&x, p)| (p.2 - row(x).dot(&coef)).powi(2))
            .sum();
        best = best.min(ss_res);
    }
    1.0 - best / ss_tot
}

/// The Paris rate at the pivot of `points` ([`ridge_pivot`]) with its posterior. `ln_c(u)` and
/// `m(u)` give ln C and m at a unit point, `at` is the calibrated point, and `truth` the true
/// (C, m) if known.
pub fn paris_pivot(
    points: &[RidgePoint],
    post: &Posterior,
    ln_c: &dyn Fn(&[f64]) -> f64,
    m: &dyn Fn(&[f64]) -> f64,
    at: &[f64],
    truth: Option<(f64, f64)>,
) -> Option<ParisPivot> {
    let (ln_dk, misfit_r2) = ridge_pivot(points)?;
    let ln_rate = |u: &[f64]| ln_c(u) + m(u) * ln_dk;
    let marginal = post.marginal_of(&ln_rate);
    let rate = ln_rate(at).exp();
    let true_value = truth.map(|(c, mt)| c * (mt * ln_dk).exp());
    Some(ParisPivot {
        reference_dk_pa_sqrt_m: ln_dk.exp(),
        misfit_r2,
        points: points.len(),
        rate,
        range95: (marginal.range95_unit.0.exp(), marginal.range95_unit.1.exp()),
        sd_decades: marginal.sd_unit / std::f64::consts::LN_10,
        true_value,
        relative_error: true_value.map(|t| (rate - t) / t),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// ln C over [ln 1e-12, ln 1e-10] and m over [0.8, 2.0], as in the shipped campaigns.
    fn ln_c(u: &[f64]) -> f64 {
        (1e-12f64).ln() + u[0] * 100f64.ln()
    }
    fn m(u: &[f64]) -> f64 {
        0.8 + 1.2 * u[1]
    }

    /// Misfit V-shaped across the ridge ln C + m ln 3000 = const through the truth
    /// (1e-11, 1.3), with a weak dependence on m along it and some noise.
    fn ridge_misfit(u: &[f64], noise: f64) -> f64 {
        let ridge = (1e-11f64).ln() + 1.3 * 3000f64.ln();
        0.05 + (ln_c(u) + m(u) * 3000f64.ln() - ridge).abs() / 5.0
            + 0.05 * (m(u) - 1.3).powi(2)
            + noise
    }

    fn points(n: usize, noise: f64) -> (Vec<Vec<f64>>, Vec<RidgePoint>) {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let units: Vec<Vec<f64>> = (0..n)
            .map(|_| vec![rng.random::<f64>(), rng.random::<f64>()])
            .collect();
        let pts = units
            .iter()
            .map(|u| {
                let e = noise * (rng.random::<f64>() - 0.5);
                (ln_c(u), m(u), ridge_misfit(u, e))
            })
            .collect();
        (units, pts)
    }

    #[test]
    fn the_pivot_is_where_the_misfit_depends_on_the_rate_alone() {
        // 16 points as a 12 + 4 stage-2 campaign has, with packing-like noise of ±0.03.
        let (_, pts) = points(16, 0.06);
        let (ln_dk, r2) = ridge_pivot(&pts).expect("a ridge");
        let dk = ln_dk.exp();
        assert!((dk / 3000.0).ln().abs() < 0.5, "ΔK* {dk}");
        assert!(r2 > 0.8, "R² {r2}");
    }

    #[test]
    fn the_pivot_does_not_follow_the_bounds_where_the_posterior_covariance_does() {
        // A broad posterior (noise scale 0.3, as in the shipped stage 2) is cut by the bounds:
        // exp(−cov(ln C, m)/var(m)) of the posterior then lands far from 3000, while the
        // regression pivot stays near it and holds the truth's rate in its range.
        let (_, pts) = points(16, 0.06);
        let misfit = |u: &[f64]| ridge_misfit(u, 0.0);
        let post = Posterior::sample(&misfit, 2, 0.3, 20_000, 3);
        let cov_dk = (-post.covariance_of(&ln_c, &m) / post.covariance_of(&m, &m)).exp();
        let at = [0.5, 0.5 / 1.2];
        let p = paris_pivot(&pts, &post, &ln_c, &m, &at, Some((1e-11, 1.3))).expect("ridge");
        let err = |dk: f64| (dk / 3000.0).ln().abs();
        assert!(
            err(p.reference_dk_pa_sqrt_m) < 0.5
                && err(cov_dk) > 2.0 * err(p.reference_dk_pa_sqrt_m),
            "regression {} covariance {cov_dk}",
            p.reference_dk_pa_sqrt_m
        );
        let t = p.true_value.expect("truth");
        assert!(p.range95.0 < t && t < p.range95.1, "{p:?}");
    }

    #[test]
    fn no_pivot_when_the_misfit_depends_on_m_alone_or_points_are_few() {
        let (units, _) = points(16, 0.0);
        let by_m: Vec<RidgePoint> = units
            .iter()
            .map(|u| (ln_c(u), m(u), (m(u) - 1.3).abs()))
            .collect();
        assert!(ridge_pivot(&by_m).is_none());
        let (_, pts) = points(MIN_POINTS - 1, 0.0);
        assert!(ridge_pivot(&pts).is_none());
    }
}
