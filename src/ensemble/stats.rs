//! Descriptive statistics of one ensemble output (statrs for the order statistics).

use serde::Serialize;
use statrs::statistics::{Data, OrderStatistics, Statistics};

/// Mean, spread and quantiles of a sample.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Describe {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation (n − 1 in the denominator; 0 for one value).
    pub std_dev: f64,
    /// Coefficient of variation std_dev / |mean|.
    pub cov: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// 5 % quantile.
    pub q05: f64,
    /// Median.
    pub q50: f64,
    /// 95 % quantile.
    pub q95: f64,
}

impl Describe {
    /// Statistics of the finite values of `v`; `None` if there are none.
    pub fn of(v: &[f64]) -> Option<Self> {
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if finite.is_empty() {
            return None;
        }
        let n = finite.len();
        let mean = finite.iter().mean();
        let std_dev = if n > 1 { finite.iter().std_dev() } else { 0.0 };
        let (min, max) = (
            Statistics::min(finite.iter()),
            Statistics::max(finite.iter()),
        );
        let mut data = Data::new(finite);
        Some(Self {
            n,
            mean,
            std_dev,
            cov: if mean != 0.0 {
                std_dev / mean.abs()
            } else {
                f64::NAN
            },
            min,
            max,
            q05: data.quantile(0.05),
            q50: data.median(),
            q95: data.quantile(0.95),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describes_a_known_sample() {
        let d = Describe::of(&[1.0, 2.0, 3.0, 4.0, f64::NAN]).unwrap();
        assert_eq!(d.n, 4);
        assert_eq!(d.mean, 2.5);
        assert!((d.std_dev - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!((d.min, d.max, d.q50), (1.0, 4.0, 2.5));
        assert!(d.q05 >= 1.0 && d.q05 < 1.5 && d.q95 > 3.5 && d.q95 <= 4.0);
        assert!(Describe::of(&[f64::NAN]).is_none());
    }
}
