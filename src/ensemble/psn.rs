//! Probabilistic S–N (P–S–N) analysis of fatigue lives: the ASTM E739 regression of log10 N on
//! the stress ratio with its confidence band, and maximum-likelihood log-normal and Weibull fits
//! of the lives at one stress level with runouts as right-censored observations.
//!
//! Distributions (normal and Student-t quantiles) come from statrs; the likelihoods are
//! minimised with argmin's Nelder–Mead on (location, log scale), and the standard errors come
//! from the inverse of the numerical Hessian of the negative log-likelihood there.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// One fatigue life: cycles N and whether it was a runout (censored: the life is > N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Life {
    /// Cycles to failure, or at runout.
    pub cycles: f64,
    /// True if the specimen had not failed.
    pub runout: bool,
}

/// The ASTM E739 line log10 N = a + b · SR fitted to the failures (runouts left out, as E739
/// prescribes for its linear model), with the pieces of its confidence band.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct E739Fit {
    /// Intercept a.
    pub a: f64,
    /// Slope b (per unit stress ratio).
    pub b: f64,
    /// Residual standard deviation of log10 N, s (n − 2 degrees of freedom).
    pub s: f64,
    /// Failures used.
    pub n: usize,
    /// Mean stress ratio of the failures.
    pub sr_mean: f64,
    /// Σ (SR − mean)².
    pub sxx: f64,
    /// Lowest and highest stress ratio tested.
    pub sr_range: (f64, f64),
}

impl E739Fit {
    /// Least-squares fit to `(stress ratio, life)` pairs; needs three failures at two or more
    /// stress ratios.
    pub fn fit(points: &[(f64, Life)]) -> Option<Self> {
        let f: Vec<(f64, f64)> = points
            .iter()
            .filter(|(_, l)| !l.runout && l.cycles > 0.0)
            .map(|(x, l)| (*x, l.cycles.log10()))
            .collect();
        let n = f.len();
        if n < 3 {
            return None;
        }
        let xm = f.iter().map(|p| p.0).sum::<f64>() / n as f64;
        let ym = f.iter().map(|p| p.1).sum::<f64>() / n as f64;
        let sxx: f64 = f.iter().map(|p| (p.0 - xm).powi(2)).sum();
        if sxx <= 0.0 {
            return None;
        }
        let sxy: f64 = f.iter().map(|p| (p.0 - xm) * (p.1 - ym)).sum();
        let b = sxy / sxx;
        let a = ym - b * xm;
        let sse: f64 = f.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
        let lo = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let hi = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        Some(Self {
            a,
            b,
            s: (sse / (n - 2) as f64).sqrt(),
            n,
            sr_mean: xm,
            sxx,
            sr_range: (lo, hi),
        })
    }

    /// Median (mean of log10) life at `sr`.
    pub fn log10_median(&self, sr: f64) -> f64 {
        self.a + self.b * sr
    }

    /// Two-sided `confidence` band of the mean line at `sr` (E739 eq. with Student t on n − 2
    /// degrees of freedom): (lower, upper) log10 N.
    pub fn band(&self, sr: f64, confidence: f64) -> (f64, f64) {
        let t = student_t(self.n - 2, 0.5 + 0.5 * confidence);
        let half =
            t * self.s * (1.0 / self.n as f64 + (sr - self.sr_mean).powi(2) / self.sxx).sqrt();
        let m = self.log10_median(sr);
        (m - half, m + half)
    }

    /// log10 of the life that a fraction `survival` of specimens exceeds at `sr`, from the
    /// normal scatter of log10 N about the line; `None` outside the tested range.
    pub fn survival_life(&self, sr: f64, survival: f64) -> Option<f64> {
        let (lo, hi) = self.sr_range;
        if sr < lo - 1e-12 || sr > hi + 1e-12 {
            return None;
        }
        Some(self.log10_median(sr) + self.s * std_normal(1.0 - survival))
    }
}

/// A two-parameter fit with 95 % confidence intervals.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Fit2 {
    /// First parameter (log-normal: μ of log10 N; Weibull: shape k).
    pub p1: f64,
    /// Its 95 % interval.
    pub p1_ci: (f64, f64),
    /// Second parameter (log-normal: σ of log10 N; Weibull: scale λ in cycles).
    pub p2: f64,
    /// Its 95 % interval.
    pub p2_ci: (f64, f64),
    /// Lives used, and how many of them were runouts.
    pub n: usize,
    /// Runouts among them.
    pub censored: usize,
    /// Maximised log-likelihood.
    pub log_likelihood: f64,
}

/// Maximum-likelihood log-normal fit of lives (log10 N ~ Normal(μ, σ)), runouts censored.
/// Needs at least two failures.
pub fn fit_lognormal(lives: &[Life]) -> Option<Fit2> {
    let (y, m, sd) = transformed(lives, f64::log10)?;
    let nll = move |p: &[f64]| {
        let (mu, s) = (p[0], p[1].exp());
        -y.iter()
            .map(|&(v, cens)| {
                let z = (v - mu) / s;
                if cens {
                    ln_normal_sf(z)
                } else {
                    -0.5 * z * z - s.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
                }
            })
            .sum::<f64>()
    };
    let (best, se, ll) = minimise(&nll, [m, sd.ln()], [0.5 * sd, 0.3])?;
    let z = 1.959964;
    Some(Fit2 {
        p1: best[0],
        p1_ci: (best[0] - z * se[0], best[0] + z * se[0]),
        p2: best[1].exp(),
        p2_ci: ((best[1] - z * se[1]).exp(), (best[1] + z * se[1]).exp()),
        n: lives.len(),
        censored: lives.iter().filter(|l| l.runout).count(),
        log_likelihood: ll,
    })
}

/// Maximum-likelihood two-parameter Weibull fit of lives N, runouts censored:
/// S(N) = exp(−(N/λ)^k). Needs at least two failures.
pub fn fit_weibull(lives: &[Life]) -> Option<Fit2> {
    let (d, m, sd) = transformed(lives, f64::ln)?;
    // Start from the Gumbel moments of ln N: sd = π / (k √6), mean = ln λ − γ / k.
    let k0 = std::f64::consts::PI / (sd * 6f64.sqrt());
    let l0 = m + 0.5772 / k0;
    let nll = move |p: &[f64]| {
        let (k, ln_l) = (p[0].exp(), p[1]);
        -d.iter()
            .map(|&(ln_n, cens)| {
                let u = k * (ln_n - ln_l);
                let h = u.exp();
                if cens { -h } else { k.ln() - ln_n + u - h }
            })
            .sum::<f64>()
    };
    let (best, se, ll) = minimise(&nll, [k0.ln(), l0], [0.3, 0.5 * sd])?;
    let z = 1.959964;
    Some(Fit2 {
        p1: best[0].exp(),
        p1_ci: ((best[0] - z * se[0]).exp(), (best[0] + z * se[0]).exp()),
        p2: best[1].exp(),
        p2_ci: ((best[1] - z * se[1]).exp(), (best[1] + z * se[1]).exp()),
        n: lives.len(),
        censored: lives.iter().filter(|l| l.runout).count(),
        log_likelihood: ll,
    })
}

/// (t(N), runout) of each life, and the mean and standard deviation of t over the failures.
type Transformed = (Vec<(f64, bool)>, f64, f64);

/// The lives as (t(N), runout) with the mean and standard deviation (≥ 1e-3) of t over the
/// failures, the starting point of a fit; `None` with fewer than two failures.
fn transformed(lives: &[Life], t: fn(f64) -> f64) -> Option<Transformed> {
    let d: Vec<(f64, bool)> = lives
        .iter()
        .filter(|l| l.cycles > 0.0)
        .map(|l| (t(l.cycles), l.runout))
        .collect();
    let fails: Vec<f64> = d.iter().filter(|p| !p.1).map(|p| p.0).collect();
    if fails.len() < 2 {
        return None;
    }
    let m = fails.iter().sum::<f64>() / fails.len() as f64;
    let sd = (fails.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (fails.len() - 1) as f64)
        .sqrt()
        .max(1e-3);
    Some((d, m, sd))
}

/// Quantile of the standard normal distribution.
pub fn std_normal(p: f64) -> f64 {
    Normal::new(0.0, 1.0).map_or(f64::NAN, |d| d.inverse_cdf(p))
}

fn student_t(dof: usize, p: f64) -> f64 {
    StudentsT::new(0.0, 1.0, dof.max(1) as f64).map_or(f64::NAN, |d| d.inverse_cdf(p))
}

/// ln(1 − Φ(z)), accurate in the far tail.
fn ln_normal_sf(z: f64) -> f64 {
    let sf = Normal::new(0.0, 1.0).map_or(f64::NAN, |d| d.sf(z));
    if sf > 1e-300 {
        sf.ln()
    } else {
        // Mills ratio: 1 − Φ(z) ≈ φ(z)/z for large z.
        -0.5 * z * z - z.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
    }
}

struct Nll<'a>(&'a dyn Fn(&[f64]) -> f64);

impl CostFunction for Nll<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, argmin::core::Error> {
        let v = (self.0)(p);
        Ok(if v.is_finite() { v } else { f64::MAX })
    }
}

/// Nelder–Mead minimum of a two-parameter negative log-likelihood from `x0` with initial
/// simplex steps `h`; returns (parameters, standard errors, log-likelihood).
fn minimise(
    f: &dyn Fn(&[f64]) -> f64,
    x0: [f64; 2],
    h: [f64; 2],
) -> Option<(Vec<f64>, [f64; 2], f64)> {
    let simplex = vec![
        x0.to_vec(),
        vec![x0[0] + h[0], x0[1]],
        vec![x0[0], x0[1] + h[1]],
    ];
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-12).ok()?;
    let res = Executor::new(Nll(f), solver)
        .configure(|s| s.max_iters(4000))
        .run()
        .ok()?;
    let best = res.state().get_best_param()?.clone();
    let hess = hessian(f, &best);
    let det = hess[0][0] * hess[1][1] - hess[0][1] * hess[1][0];
    if !(det > 0.0 && hess[0][0] > 0.0) {
        return None;
    }
    let se = [(hess[1][1] / det).sqrt(), (hess[0][0] / det).sqrt()];
    Some((best.clone(), se, -f(&best)))
}

/// Central-difference Hessian of `f` at `x`.
fn hessian(f: &dyn Fn(&[f64]) -> f64, x: &[f64]) -> [[f64; 2]; 2] {
    let h = [1e-4 * x[0].abs().max(1e-2), 1e-4 * x[1].abs().max(1e-2)];
    let at = |d0: f64, d1: f64| f(&[x[0] + d0, x[1] + d1]);
    let f0 = at(0.0, 0.0);
    let d00 = (at(h[0], 0.0) - 2.0 * f0 + at(-h[0], 0.0)) / (h[0] * h[0]);
    let d11 = (at(0.0, h[1]) - 2.0 * f0 + at(0.0, -h[1])) / (h[1] * h[1]);
    let d01 = (at(h[0], h[1]) - at(h[0], -h[1]) - at(-h[0], h[1]) + at(-h[0], -h[1]))
        / (4.0 * h[0] * h[1]);
    [[d00, d01], [d01, d11]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal as RNormal, Weibull};

    fn inside(v: f64, ci: (f64, f64)) -> bool {
        ci.0 <= v && v <= ci.1
    }

    #[test]
    fn lognormal_fit_recovers_known_parameters_with_and_without_censoring() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let law = RNormal::new(4.0, 0.3).unwrap();
        let y: Vec<f64> = (0..300).map(|_| law.sample(&mut rng)).collect();
        let full: Vec<Life> = y
            .iter()
            .map(|v| Life {
                cycles: 10f64.powf(*v),
                runout: false,
            })
            .collect();
        // Runouts at N = 10^4.3 (about 16 % of the sample censored).
        let cens: Vec<Life> = y
            .iter()
            .map(|v| Life {
                cycles: 10f64.powf(v.min(4.3)),
                runout: *v > 4.3,
            })
            .collect();
        for lives in [&full, &cens] {
            let f = fit_lognormal(lives).unwrap();
            assert!(inside(4.0, f.p1_ci), "μ {f:?}");
            assert!(inside(0.3, f.p2_ci), "σ {f:?}");
            assert!(f.p1_ci.1 - f.p1_ci.0 < 0.1, "interval too wide: {f:?}");
        }
        let f = fit_lognormal(&cens).unwrap();
        assert!(f.censored > 20);
        // Ignoring the censoring biases σ low: the censored fit must be closer to 0.3.
        let naive = fit_lognormal(
            &cens
                .iter()
                .map(|l| Life {
                    runout: false,
                    ..*l
                })
                .collect::<Vec<_>>(),
        )
        .unwrap();
        assert!((f.p2 - 0.3).abs() < (naive.p2 - 0.3).abs());
    }

    #[test]
    fn weibull_fit_recovers_known_parameters_with_censoring() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let law = Weibull::new(1.0e5, 2.5).unwrap(); // scale λ, shape k
        let n: Vec<f64> = (0..300).map(|_| law.sample(&mut rng)).collect();
        let lives: Vec<Life> = n
            .iter()
            .map(|&v| Life {
                cycles: v.min(1.3e5),
                runout: v > 1.3e5,
            })
            .collect();
        let f = fit_weibull(&lives).unwrap();
        assert!(f.censored > 30, "{f:?}");
        assert!(inside(2.5, f.p1_ci), "k {f:?}");
        assert!(inside(1.0e5, f.p2_ci), "λ {f:?}");
    }

    #[test]
    fn e739_line_through_exact_points_and_its_band() {
        // log10 N = 12 − 10 SR with ±0.1 scatter at each level.
        let mut pts = Vec::new();
        for sr in [0.7, 0.8, 0.9] {
            for e in [-0.1, 0.0, 0.1] {
                pts.push((
                    sr,
                    Life {
                        cycles: 10f64.powf(12.0 - 10.0 * sr + e),
                        runout: false,
                    },
                ));
            }
        }
        pts.push((
            0.6,
            Life {
                cycles: 1e9,
                runout: true,
            },
        ));
        let f = E739Fit::fit(&pts).unwrap();
        assert_eq!(f.n, 9);
        assert!(
            (f.a - 12.0).abs() < 1e-9 && (f.b + 10.0).abs() < 1e-9,
            "{f:?}"
        );
        // s² = SSE / (n − 2) = 6 × 0.01 / 7.
        assert!((f.s - (0.06f64 / 7.0).sqrt()).abs() < 1e-12);
        let (lo, hi) = f.band(0.8, 0.95);
        assert!(lo < 4.0 && hi > 4.0 && hi - lo < 0.2);
        // The band is narrowest at the mean stress ratio.
        let w = |sr: f64| {
            let (l, h) = f.band(sr, 0.95);
            h - l
        };
        assert!(w(0.8) < w(0.7) && w(0.8) < w(0.9));
        // Survival curves: 90 % survive a shorter life than 10 %; none outside the range.
        assert!(f.survival_life(0.8, 0.9).unwrap() < f.survival_life(0.8, 0.1).unwrap());
        assert!(f.survival_life(0.95, 0.5).is_none());
    }
}
