//! Posterior over a stage's unit cube from its surrogate, by self-normalised importance
//! sampling: marginals, correlations, identifiability, and the posterior of quantities
//! derived from the parameters (such as the Paris rate at the ridge's pivot,
//! [`super::pivot::paris_pivot`]).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Posterior summary of one parameter (or derived quantity).
#[derive(Debug, Clone, Serialize)]
pub struct Marginal {
    /// Posterior mean (unit cube).
    pub mean_unit: f64,
    /// Posterior standard deviation (unit cube; a uniform has 0.289).
    pub sd_unit: f64,
    /// 2.5 % and 97.5 % quantiles (unit cube).
    pub range95_unit: (f64, f64),
}

/// Weighted samples of the posterior.
#[derive(Debug, Clone)]
pub struct Posterior {
    /// Sample points (unit cube).
    pub points: Vec<Vec<f64>>,
    /// Their importance weights (not normalised).
    pub weights: Vec<f64>,
    /// Kish effective sample size.
    pub effective_samples: f64,
}

impl Posterior {
    /// Samples the posterior with a uniform prior on the bounds and likelihood
    /// exp(−m(u)²/(2s²)), m the GP-mean misfit and s the noise scale of the misfit, by
    /// self-normalised importance sampling of `samples` uniform points. When the posterior
    /// is too narrow for that (Kish effective sample size < 200), the sampling box shrinks to
    /// the weighted points' range ± 4 sd and is drawn again (at most four times).
    pub fn sample(
        misfit: &dyn Fn(&[f64]) -> f64,
        dims: usize,
        noise: f64,
        samples: usize,
        seed: u64,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut lo, mut hi) = (vec![0.0; dims], vec![1.0; dims]);
        let mut round = 0;
        loop {
            let points: Vec<Vec<f64>> = (0..samples)
                .map(|_| {
                    (0..dims)
                        .map(|k| lo[k] + (hi[k] - lo[k]) * rng.random::<f64>())
                        .collect()
                })
                .collect();
            let logw: Vec<f64> = points
                .iter()
                .map(|u| -0.5 * (misfit(u) / noise).powi(2))
                .collect();
            let top = logw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let weights: Vec<f64> = logw.iter().map(|l| (l - top).exp()).collect();
            let sw: f64 = weights.iter().sum();
            let effective_samples = sw * sw / weights.iter().map(|v| v * v).sum::<f64>();
            let post = Self {
                points,
                weights,
                effective_samples,
            };
            if effective_samples >= 200.0 || round >= 4 {
                return post;
            }
            round += 1;
            for k in 0..dims {
                let (a, b) = post
                    .points
                    .iter()
                    .zip(&post.weights)
                    .filter(|(_, w)| **w > 1e-6)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (p, _)| {
                        (a.min(p[k]), b.max(p[k]))
                    });
                let sd = post.covariance(k, k).sqrt().max(1e-4);
                lo[k] = (a - 4.0 * sd).max(lo[k]);
                hi[k] = (b + 4.0 * sd).min(hi[k]);
            }
        }
    }

    fn total_weight(&self) -> f64 {
        self.weights.iter().sum()
    }

    /// Posterior mean of a quantity of the unit point.
    pub fn mean_of(&self, f: &dyn Fn(&[f64]) -> f64) -> f64 {
        self.points
            .iter()
            .zip(&self.weights)
            .map(|(p, w)| f(p) * w)
            .sum::<f64>()
            / self.total_weight()
    }

    /// Posterior covariance of two quantities of the unit point.
    pub fn covariance_of(&self, f: &dyn Fn(&[f64]) -> f64, g: &dyn Fn(&[f64]) -> f64) -> f64 {
        let (mf, mg) = (self.mean_of(f), self.mean_of(g));
        self.points
            .iter()
            .zip(&self.weights)
            .map(|(p, w)| (f(p) - mf) * (g(p) - mg) * w)
            .sum::<f64>()
            / self.total_weight()
    }

    /// Posterior covariance of coordinates `a` and `b`.
    pub fn covariance(&self, a: usize, b: usize) -> f64 {
        self.covariance_of(&|u| u[a], &|u| u[b])
    }

    /// Mean, sd and 95 % range of a quantity of the unit point.
    pub fn marginal_of(&self, f: &dyn Fn(&[f64]) -> f64) -> Marginal {
        let values: Vec<f64> = self.points.iter().map(|p| f(p)).collect();
        let sw = self.total_weight();
        let mut idx: Vec<usize> = (0..values.len()).collect();
        idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let q = |p: f64| {
            let mut acc = 0.0;
            for &i in &idx {
                acc += self.weights[i] / sw;
                if acc >= p {
                    return values[i];
                }
            }
            idx.last().map_or(f64::NAN, |&i| values[i])
        };
        Marginal {
            mean_unit: self.mean_of(f),
            sd_unit: self.covariance_of(f, f).sqrt(),
            range95_unit: (q(0.025), q(0.975)),
        }
    }

    /// Marginals of every coordinate.
    pub fn marginals(&self) -> Vec<Marginal> {
        let dims = self.points.first().map_or(0, Vec::len);
        (0..dims).map(|k| self.marginal_of(&|u| u[k])).collect()
    }

    /// Correlation matrix of the coordinates.
    pub fn correlation(&self) -> Vec<Vec<f64>> {
        let dims = self.points.first().map_or(0, Vec::len);
        (0..dims)
            .map(|a| {
                (0..dims)
                    .map(|b| {
                        self.covariance(a, b)
                            / (self.covariance(a, a) * self.covariance(b, b))
                                .sqrt()
                                .max(1e-300)
                    })
                    .collect()
            })
            .collect()
    }
}

/// The noise scale of a stage's misfit: the misfit expected at the truth from the data's own
/// scatter, or the misfit at the calibrated point if larger (the model cannot fit better
/// than it does), at least `floor`.
pub fn noise_scale(expected: Option<f64>, optimum: Option<f64>, floor: f64) -> f64 {
    expected
        .unwrap_or(0.0)
        .max(optimum.unwrap_or(0.0))
        .max(floor)
}

/// Relative posterior sd below which the data are said to pin a parameter: 0.2, about ±20 %.
pub const IDENTIFIABLE_RELATIVE_SD: f64 = 0.2;

/// Fraction of the search range (in the unit cube) within which a calibrated value counts as
/// on its bound.
pub const BOUND_MARGIN: f64 = 0.02;

/// Which bound a calibrated unit coordinate lies on (within [`BOUND_MARGIN`] of the range),
/// if any.
pub fn on_bound(u: f64) -> Option<Bound> {
    if u <= BOUND_MARGIN {
        Some(Bound::Lower)
    } else if u >= 1.0 - BOUND_MARGIN {
        Some(Bound::Upper)
    } else {
        None
    }
}

/// A bound of a parameter's search range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The lower bound.
    Lower,
    /// The upper bound.
    Upper,
}

/// Whether the data pin a parameter: its relative posterior sd (of ln value, or sd/|mean|
/// for a parameter whose range reaches 0) is below [`IDENTIFIABLE_RELATIVE_SD`], and its
/// calibrated value is not on a bound (there the posterior is cut by the bound, and the
/// value is the bound's, not the data's). The rule does not depend on how wide the bounds
/// are.
pub fn is_identifiable(relative_sd: Option<f64>, bound: Option<Bound>) -> bool {
    bound.is_none() && relative_sd.is_some_and(|r| r < IDENTIFIABLE_RELATIVE_SD)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiability_is_a_small_relative_sd_off_the_bounds() {
        assert!(is_identifiable(Some(0.1), None));
        assert!(!is_identifiable(Some(0.3), None));
        assert!(!is_identifiable(None, None));
        // Pinned, but by a bound: not the data's value.
        assert!(!is_identifiable(Some(0.05), Some(Bound::Upper)));
        assert_eq!(on_bound(0.0), Some(Bound::Lower));
        assert_eq!(on_bound(0.019), Some(Bound::Lower));
        assert_eq!(on_bound(0.5), None);
        assert_eq!(on_bound(0.981), Some(Bound::Upper));
        assert_eq!(on_bound(0.97), None);
    }
}
