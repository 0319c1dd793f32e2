//! Space-filling initial designs: maximin Latin hypercubes in the unit cube.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Euclidean distance of two points (of the unit cube).
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Smallest pairwise Euclidean distance of a design.
pub fn min_distance(points: &[Vec<f64>]) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..points.len() {
        for j in 0..i {
            best = best.min(distance(&points[i], &points[j]));
        }
    }
    best
}

/// One random Latin hypercube: `n` points, one in each of the `n` strata of every axis,
/// jittered inside its stratum.
pub fn latin_hypercube(n: usize, d: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut pts = vec![vec![0.0; d]; n];
    for k in 0..d {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            perm.swap(i, rng.random_range(0..=i));
        }
        for (i, p) in pts.iter_mut().enumerate() {
            p[k] = (perm[i] as f64 + rng.random::<f64>()) / n as f64;
        }
    }
    pts
}

/// The best of `tries` random Latin hypercubes by the maximin criterion (largest smallest
/// distance), improved by pairwise swaps within one axis that increase it. Deterministic in
/// `seed`.
pub fn maximin_lhs(n: usize, d: usize, seed: u64, tries: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best = latin_hypercube(n, d, &mut rng);
    let mut score = min_distance(&best);
    for _ in 1..tries.max(1) {
        let c = latin_hypercube(n, d, &mut rng);
        let s = min_distance(&c);
        if s > score {
            best = c;
            score = s;
        }
    }
    // Swap coordinates of two points on one axis (keeps the Latin property).
    for _ in 0..(50 * n) {
        if n < 2 {
            break;
        }
        let (i, j, k) = (
            rng.random_range(0..n),
            rng.random_range(0..n),
            rng.random_range(0..d),
        );
        if i == j {
            continue;
        }
        let (a, b) = (best[i][k], best[j][k]);
        best[i][k] = b;
        best[j][k] = a;
        let s = min_distance(&best);
        if s > score {
            score = s;
        } else {
            best[i][k] = a;
            best[j][k] = b;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stratum_of_every_axis_holds_one_point() {
        let pts = maximin_lhs(20, 3, 7, 20);
        for k in 0..3 {
            let mut seen = [false; 20];
            for p in &pts {
                let s = (p[k] * 20.0).floor() as usize;
                assert!(!seen[s], "stratum {s} of axis {k} twice");
                seen[s] = true;
            }
        }
    }

    #[test]
    fn maximin_spreads_better_than_one_random_hypercube() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mean_random: f64 = (0..20)
            .map(|_| min_distance(&latin_hypercube(20, 3, &mut rng)))
            .sum::<f64>()
            / 20.0;
        let m = min_distance(&maximin_lhs(20, 3, 1, 20));
        assert!(m > 1.3 * mean_random, "{m} vs {mean_random}");
    }

    #[test]
    fn the_design_is_fixed_by_its_seed_and_changes_with_it() {
        // A fixed seed gives the same points (the run database keys on them), another seed
        // other points, all inside the unit cube.
        let a = maximin_lhs(10, 2, 4, 5);
        assert_eq!(a, maximin_lhs(10, 2, 4, 5));
        assert_ne!(a, maximin_lhs(10, 2, 5, 5));
        assert!(a.iter().flatten().all(|&v| (0.0..=1.0).contains(&v)));
    }
}
