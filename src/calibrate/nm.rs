//! Nelder–Mead minimisation (argmin) of a closure over `Vec<f64>`: the one optimiser of the
//! calibration layer (GP hyper-parameters, expected-improvement search, the final search on
//! the surrogate, and the direct-on-DEM baseline of the benchmark).

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;

struct Cost<'a>(&'a dyn Fn(&[f64]) -> f64);

impl CostFunction for Cost<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, argmin::core::Error> {
        let v = (self.0)(p);
        Ok(if v.is_finite() { v } else { f64::MAX })
    }
}

/// Minimum of `f` from `x0` with an axis-aligned initial simplex of edge `step`, at most
/// `max_iters` iterations; returns (x, f(x)). `None` only if argmin refuses the simplex.
pub fn minimise(
    f: &dyn Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_iters: u64,
    sd_tolerance: f64,
) -> Option<(Vec<f64>, f64)> {
    let mut simplex = vec![x0.to_vec()];
    for k in 0..x0.len() {
        let mut v = x0.to_vec();
        v[k] += step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(sd_tolerance)
        .ok()?;
    let res = Executor::new(Cost(f), solver)
        .configure(|s| s.max_iters(max_iters))
        .run()
        .ok()?;
    let best = res.state().get_best_param()?.clone();
    let fb = f(&best);
    Some((best, fb))
}

#[cfg(test)]
mod tests {
    #[test]
    fn finds_the_minimum_of_a_quadratic() {
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + 4.0 * (x[1] + 0.2).powi(2);
        let (x, v) = super::minimise(&f, &[0.0, 0.0], 0.1, 500, 1e-12).expect("runs");
        assert!(
            (x[0] - 0.3).abs() < 1e-4 && (x[1] + 0.2).abs() < 1e-4,
            "{x:?}"
        );
        assert!(v < 1e-8);
    }
}
