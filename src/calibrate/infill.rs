//! Sequential infill: expected improvement on the GP of the (log) misfit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{Continuous, ContinuousCDF, Normal};

use super::design::distance;
use super::nm::minimise;

/// Closed-form expected improvement below `f_min` of a normal prediction (μ, σ) (Jones,
/// Schonlau & Welch 1998): (f_min − μ)Φ(z) + σφ(z), z = (f_min − μ)/σ.
pub fn expected_improvement(mu: f64, sigma: f64, f_min: f64) -> f64 {
    if sigma <= 1e-12 {
        return (f_min - mu).max(0.0);
    }
    let n = Normal::standard();
    let z = (f_min - mu) / sigma;
    ((f_min - mu) * n.cdf(z) + sigma * n.pdf(z)).max(0.0)
}

fn clamp_unit(u: &[f64]) -> Vec<f64> {
    u.iter().map(|v| v.clamp(0.0, 1.0)).collect()
}

/// The point of the unit cube with the largest expected improvement below `f_min` of a
/// normal prediction `predict(u) = (μ, σ)`: the best of `candidates` random points, polished
/// by Nelder–Mead. Points closer than `min_gap` to an evaluated point (failed ones
/// included), and infeasible points, are not proposed. Deterministic in `seed`.
pub fn next_point(
    predict: &dyn Fn(&[f64]) -> (f64, f64),
    f_min: f64,
    evaluated: &[Vec<f64>],
    seed: u64,
    candidates: usize,
    min_gap: f64,
    feasible: &dyn Fn(&[f64]) -> bool,
) -> (Vec<f64>, f64) {
    let d = evaluated.first().map_or(1, Vec::len);
    let too_close = |u: &[f64]| evaluated.iter().any(|e| distance(e, u) < min_gap);
    let ei = |u: &[f64]| {
        let u = clamp_unit(u);
        if too_close(&u) || !feasible(&u) {
            return 0.0;
        }
        let (m, s) = predict(&u);
        expected_improvement(m, s, f_min)
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pool: Vec<(Vec<f64>, f64)> = (0..candidates)
        .map(|_| {
            let u: Vec<f64> = (0..d).map(|_| rng.random()).collect();
            let v = ei(&u);
            (u, v)
        })
        .collect();
    pool.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut best = pool[0].clone();
    for (u, _) in pool.iter().take(3) {
        if let Some((x, v)) = minimise(&|p: &[f64]| -ei(p), u, 0.05, 200, 1e-10)
            && -v > best.1
        {
            best = (clamp_unit(&x), -v);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::gp::Gp;

    #[test]
    fn ei_closed_form_limits() {
        // Far above the current minimum with no uncertainty: nothing to gain.
        assert_eq!(expected_improvement(2.0, 0.0, 1.0), 0.0);
        // At the minimum: σ φ(0).
        let v = expected_improvement(1.0, 0.5, 1.0);
        assert!((v - 0.5 * 0.398_942_280_4).abs() < 1e-9);
        // Far below: the improvement itself.
        assert!((expected_improvement(-9.0, 0.1, 1.0) - 10.0).abs() < 1e-9);
    }

    #[test]
    fn infill_heads_for_the_minimum_of_a_known_function() {
        let f = |u: &[f64]| (u[0] - 0.8).powi(2) + (u[1] - 0.25).powi(2);
        let mut x = super::super::design::maximin_lhs(12, 2, 2, 10);
        for it in 0..8 {
            let y: Vec<f64> = x.iter().map(|u| f(u)).collect();
            let gp = Gp::fit(&x, &y).expect("fits");
            let f_min = x.iter().map(|u| gp.mean(u)).fold(f64::INFINITY, f64::min);
            let (u, _) = next_point(
                &|u: &[f64]| gp.predict(u),
                f_min,
                &x,
                it,
                500,
                1e-4,
                &|_| true,
            );
            x.push(u);
        }
        let best = x.iter().map(|u| f(u)).fold(f64::INFINITY, f64::min);
        assert!(best < 2e-3, "best {best}");
    }
}
