//! Gaussian-process surrogate (ordinary kriging) on nalgebra.
//!
//! Inputs live in the unit cube; outputs are standardised inside. Kernel: anisotropic
//! Matérn 5/2, σ²·(1 + √5 r + 5r²/3)·exp(−√5 r) with r² = Σ ((xᵢ − xⱼ)/θ_k)², plus a nugget
//! g·σ² on the diagonal for the packing noise of a DEM response. The constant mean β and σ²
//! are concentrated out of the likelihood; θ and g are found by maximum likelihood with
//! argmin's Nelder–Mead in log space from several starts (the egobox/SMT recipe). Leave-one-out
//! predictions use the closed form of Dubrule (1983): one factorisation, no refits.
//!
//! Written here rather than taken from egobox-gp: egobox 0.3x is built on ndarray/linfa and a
//! second linear-algebra stack, and its cross-validation score is not Q². What this needs —
//! about 100 points in ≤ 7 dimensions — is a few hundred lines on nalgebra's Cholesky.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::nm::minimise;

/// Bounds on log length scale (unit-cube inputs) and log10 nugget.
const LN_THETA: (f64, f64) = (-4.0, 2.5);
const LOG10_NUGGET: (f64, f64) = (-8.0, -0.3);

/// A fitted Gaussian process.
#[derive(Debug, Clone)]
pub struct Gp {
    x: Vec<Vec<f64>>,
    y_mean: f64,
    y_scale: f64,
    /// Length scales (unit-cube units).
    pub theta: Vec<f64>,
    /// Nugget as a fraction of the process variance.
    pub nugget: f64,
    beta: f64,
    sigma2: f64,
    chol: Cholesky<f64, Dyn>,
    alpha: DVector<f64>,
}

/// Leave-one-out diagnostics.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LooReport {
    /// Q² = 1 − Σ(yᵢ − ŷ₋ᵢ)² / Σ(yᵢ − ȳ)².
    pub q2: f64,
    /// Standardised residuals (yᵢ − ŷ₋ᵢ)/σ₋ᵢ.
    pub standardised_residuals: Vec<f64>,
    /// Fraction of points inside their 95 % LOO interval.
    pub coverage_95: f64,
}

fn matern52(r: f64) -> f64 {
    let s = 5f64.sqrt() * r;
    (1.0 + s + s * s / 3.0) * (-s).exp()
}

fn scaled_distance(a: &[f64], b: &[f64], theta: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(theta)
        .map(|((x, y), t)| ((x - y) / t).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Correlation matrix with the nugget on the diagonal.
fn correlation(x: &[Vec<f64>], theta: &[f64], nugget: f64) -> DMatrix<f64> {
    let n = x.len();
    DMatrix::from_fn(n, n, |i, j| {
        matern52(scaled_distance(&x[i], &x[j], theta)) + if i == j { nugget } else { 0.0 }
    })
}

struct Concentrated {
    chol: Cholesky<f64, Dyn>,
    beta: f64,
    sigma2: f64,
    alpha: DVector<f64>,
    neg2_log_lik: f64,
}

fn concentrate(
    x: &[Vec<f64>],
    y: &DVector<f64>,
    theta: &[f64],
    nugget: f64,
) -> Option<Concentrated> {
    let n = x.len();
    let chol = correlation(x, theta, nugget).cholesky()?;
    let ones = DVector::from_element(n, 1.0);
    let ri1 = chol.solve(&ones);
    let riy = chol.solve(y);
    let beta = ones.dot(&riy) / ones.dot(&ri1);
    let resid = y - DVector::from_element(n, beta);
    let alpha = chol.solve(&resid);
    let sigma2 = (resid.dot(&alpha) / n as f64).max(1e-300);
    let log_det: f64 = 2.0
        * chol
            .l_dirty()
            .diagonal()
            .iter()
            .map(|d| d.ln())
            .sum::<f64>();
    let neg2_log_lik = n as f64 * sigma2.ln() + log_det;
    neg2_log_lik.is_finite().then_some(Concentrated {
        chol,
        beta,
        sigma2,
        alpha,
        neg2_log_lik,
    })
}

impl Gp {
    /// Fits a GP to `x` (unit cube, n × d) and `y` by maximum likelihood. `None` if fewer
    /// than two points, or no start gives a positive-definite correlation matrix.
    pub fn fit(x: &[Vec<f64>], y: &[f64]) -> Option<Self> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return None;
        }
        let d = x[0].len();
        let y_mean = y.iter().sum::<f64>() / n as f64;
        let var = y.iter().map(|v| (v - y_mean).powi(2)).sum::<f64>() / n as f64;
        let y_scale = if var > 0.0 { var.sqrt() } else { 1.0 };
        let ys = DVector::from_iterator(n, y.iter().map(|v| (v - y_mean) / y_scale));
        let unpack = |p: &[f64]| -> (Vec<f64>, f64) {
            let th = p[..d]
                .iter()
                .map(|v| v.clamp(LN_THETA.0, LN_THETA.1).exp())
                .collect();
            (th, 10f64.powf(p[d].clamp(LOG10_NUGGET.0, LOG10_NUGGET.1)))
        };
        let objective = |p: &[f64]| -> f64 {
            // Outside the box: the clamped value plus a penalty, so the simplex comes back.
            let out: f64 = p[..d]
                .iter()
                .map(|v| (LN_THETA.0 - v).max(0.0) + (v - LN_THETA.1).max(0.0))
                .sum::<f64>()
                + (LOG10_NUGGET.0 - p[d]).max(0.0)
                + (p[d] - LOG10_NUGGET.1).max(0.0);
            let (th, g) = unpack(p);
            concentrate(x, &ys, &th, g).map_or(f64::MAX, |c| c.neg2_log_lik + 100.0 * out)
        };
        let mut best: Option<(Vec<f64>, f64)> = None;
        for &(lt, lg) in &[(-1.2, -4.0), (-0.3, -2.0), (0.7, -6.0), (-2.0, -1.0)] {
            let mut x0 = vec![lt; d];
            x0.push(lg);
            if let Some((p, v)) = minimise(&objective, &x0, 0.7, 150 * (d as u64 + 1), 1e-6)
                && best.as_ref().is_none_or(|b| v < b.1)
            {
                best = Some((p, v));
            }
        }
        let (p, v) = best?;
        if v == f64::MAX {
            return None;
        }
        let (theta, nugget) = unpack(&p);
        let c = concentrate(x, &ys, &theta, nugget)?;
        Some(Self {
            x: x.to_vec(),
            y_mean,
            y_scale,
            theta,
            nugget,
            beta: c.beta,
            sigma2: c.sigma2,
            chol: c.chol,
            alpha: c.alpha,
        })
    }

    /// Predictive mean and standard deviation of the latent (noise-free) response at `u`.
    pub fn predict(&self, u: &[f64]) -> (f64, f64) {
        let n = self.x.len();
        let r = DVector::from_iterator(
            n,
            self.x
                .iter()
                .map(|xi| matern52(scaled_distance(u, xi, &self.theta))),
        );
        let mean = self.beta + r.dot(&self.alpha);
        let v = self.chol.solve(&r);
        let ones = DVector::from_element(n, 1.0);
        let ri1 = self.chol.solve(&ones);
        // Ordinary-kriging variance: the uncertainty of β included.
        let u1 = 1.0 - ones.dot(&v);
        let var = self.sigma2 * (1.0 - r.dot(&v) + u1 * u1 / ones.dot(&ri1));
        (
            self.y_mean + self.y_scale * mean,
            self.y_scale * var.max(0.0).sqrt(),
        )
    }

    /// Predictive mean only (cheaper: no solve).
    pub fn mean(&self, u: &[f64]) -> f64 {
        let m: f64 = self
            .x
            .iter()
            .zip(self.alpha.iter())
            .map(|(xi, a)| matern52(scaled_distance(u, xi, &self.theta)) * a)
            .sum();
        self.y_mean + self.y_scale * (self.beta + m)
    }

    /// Closed-form leave-one-out predictions (mean, sd) of the observed values `y`.
    pub fn loo_predictions(&self, y: &[f64]) -> Vec<(f64, f64)> {
        let rinv = self.chol.inverse();
        (0..self.x.len())
            .map(|i| {
                let e = self.alpha[i] / rinv[(i, i)] * self.y_scale;
                let sd = (self.sigma2 / rinv[(i, i)]).sqrt() * self.y_scale;
                (y[i] - e, sd)
            })
            .collect()
    }

    /// Closed-form leave-one-out (Dubrule 1983, β held at its fitted value): residual
    /// eᵢ = [R⁻¹(y − β)]ᵢ / [R⁻¹]ᵢᵢ, variance σ²/[R⁻¹]ᵢᵢ, against the observed values.
    pub fn leave_one_out(&self, y: &[f64]) -> LooReport {
        let n = self.x.len();
        let rinv = self.chol.inverse();
        let ybar = y.iter().sum::<f64>() / n as f64;
        let mut press = 0.0;
        let mut total = 0.0;
        let mut z = Vec::with_capacity(n);
        for i in 0..n {
            let e = self.alpha[i] / rinv[(i, i)] * self.y_scale;
            let sd = (self.sigma2 / rinv[(i, i)]).sqrt() * self.y_scale;
            press += e * e;
            total += (y[i] - ybar).powi(2);
            z.push(if sd > 0.0 { e / sd } else { 0.0 });
        }
        let inside = z.iter().filter(|v| v.abs() <= 1.96).count();
        LooReport {
            q2: if total > 0.0 {
                1.0 - press / total
            } else {
                0.0
            },
            standardised_residuals: z,
            coverage_95: inside as f64 / n as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn branin_like(u: &[f64]) -> f64 {
        (3.0 * u[0]).sin() + (u[1] - 0.4).powi(2) * 2.0
    }

    #[test]
    fn interpolates_a_smooth_function_and_reports_a_high_q2() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let x: Vec<Vec<f64>> = (0..30).map(|_| vec![rng.random(), rng.random()]).collect();
        let y: Vec<f64> = x.iter().map(|u| branin_like(u)).collect();
        let gp = Gp::fit(&x, &y).expect("fits");
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let u = [rng.random::<f64>(), rng.random::<f64>()];
            worst = worst.max((gp.predict(&u).0 - branin_like(&u)).abs());
        }
        assert!(worst < 0.05, "worst error {worst}");
        let loo = gp.leave_one_out(&y);
        assert!(loo.q2 > 0.98, "Q² {}", loo.q2);
        // The mean-only path agrees with the full prediction.
        assert!((gp.mean(&[0.3, 0.7]) - gp.predict(&[0.3, 0.7]).0).abs() < 1e-9);
    }

    #[test]
    fn loo_closed_form_matches_refitting_without_the_point() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let x: Vec<Vec<f64>> = (0..12).map(|_| vec![rng.random()]).collect();
        let y: Vec<f64> = x.iter().map(|u| (5.0 * u[0]).cos()).collect();
        let gp = Gp::fit(&x, &y).expect("fits");
        let loo = gp.leave_one_out(&y);
        // Refit by hand with the same hyper-parameters, leaving point 4 out.
        let i = 4;
        let xs: Vec<Vec<f64>> = x
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != i)
            .map(|(_, v)| v.clone())
            .collect();
        let ys: Vec<f64> = (0..12)
            .filter(|k| *k != i)
            .map(|k| (y[k] - gp.y_mean) / gp.y_scale)
            .collect();
        let c = concentrate(&xs, &DVector::from_vec(ys), &gp.theta, gp.nugget).expect("pd");
        let r = DVector::from_iterator(
            11,
            xs.iter()
                .map(|xi| matern52(scaled_distance(&x[i], xi, &gp.theta))),
        );
        // Dubrule's form keeps β and σ² of the full fit.
        let alpha_b = c.chol.solve(
            &(DVector::from_iterator(
                11,
                (0..12)
                    .filter(|k| *k != i)
                    .map(|k| (y[k] - gp.y_mean) / gp.y_scale - gp.beta),
            )),
        );
        let pred = gp.y_mean + gp.y_scale * (gp.beta + r.dot(&alpha_b));
        let v = c.chol.solve(&r);
        let sd = gp.y_scale * (gp.sigma2 * (1.0 + gp.nugget - r.dot(&v))).sqrt();
        let z = (y[i] - pred) / sd;
        assert!(
            (z - loo.standardised_residuals[i]).abs() < 1e-6,
            "{z} vs {}",
            loo.standardised_residuals[i]
        );
    }

    #[test]
    fn a_noisy_response_gets_a_nugget() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let x: Vec<Vec<f64>> = (0..40).map(|_| vec![rng.random()]).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|u| u[0] * 2.0 + 0.3 * (rng.random::<f64>() - 0.5))
            .collect();
        let gp = Gp::fit(&x, &y).expect("fits");
        assert!(gp.nugget > 1e-3, "nugget {}", gp.nugget);
        assert!((gp.predict(&[0.5]).0 - 1.0).abs() < 0.1);
    }
}
