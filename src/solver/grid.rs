//! Cell grid for neighbour search of poly-disperse discs.
//!
//! Discs up to `small_radius` are binned by centre into square cells of side
//! `2 small_radius + reach`; larger discs (a few dozen coarse aggregates) are kept in a
//! separate list and searched over the cells their reach covers. Output pairs are sorted, so
//! the result does not depend on insertion order.

/// Finds all pairs (i < j) whose surface gap is at most `reach` (m).
///
/// Long because the cell-grid search of small discs and the brute-force pass of large ones, one kernel.
pub fn pairs_within(x: &[f64], y: &[f64], r: &[f64], reach: f64) -> Vec<(u32, u32)> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let mut radii: Vec<f64> = r.to_vec();
    radii.sort_by(f64::total_cmp);
    // Small discs: up to 4× the median radius.
    let small_radius = (4.0 * radii[n / 2]).min(radii[n - 1]);
    let (xmin, xmax) = bounds(x);
    let (ymin, ymax) = bounds(y);
    if !(xmax - xmin).is_finite() || !(ymax - ymin).is_finite() {
        // A diverged state has no meaningful neighbours; the caller's guard reports it.
        return Vec::new();
    }
    // Cap the grid at about 4 cells per disc, whatever the spread of the discs (also when
    // they lie on one line, with no area between them).
    let cells = 4.0 * n as f64;
    let cap = ((xmax - xmin) * (ymax - ymin) / cells)
        .sqrt()
        .max((xmax - xmin).max(ymax - ymin) / cells);
    let cell = (2.0 * small_radius + reach).max(cap);
    let nx = (((xmax - xmin) / cell).floor() as usize + 1).max(1);
    let ny = (((ymax - ymin) / cell).floor() as usize + 1).max(1);
    let cell_of = |xi: f64, yi: f64| -> (usize, usize) {
        let cx = (((xi - xmin) / cell) as usize).min(nx - 1);
        let cy = (((yi - ymin) / cell) as usize).min(ny - 1);
        (cx, cy)
    };
    // Counting sort of small discs into cells.
    let mut start = vec![0u32; nx * ny + 1];
    let mut large = Vec::new();
    for k in 0..n {
        if r[k] > small_radius {
            large.push(k as u32);
        } else {
            let (cx, cy) = cell_of(x[k], y[k]);
            start[cy * nx + cx + 1] += 1;
        }
    }
    for c in 0..nx * ny {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; start[nx * ny] as usize];
    for k in 0..n {
        if r[k] <= small_radius {
            let (cx, cy) = cell_of(x[k], y[k]);
            let c = cy * nx + cx;
            items[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
    }
    let close = |a: usize, b: usize| {
        let (dx, dy) = (x[b] - x[a], y[b] - y[a]);
        let lim = r[a] + r[b] + reach;
        dx * dx + dy * dy <= lim * lim
    };
    let mut out = Vec::new();
    // Small–small: own cell and the half neighbourhood.
    for cy in 0..ny {
        for cx in 0..nx {
            let c = cy * nx + cx;
            let own = &items[start[c] as usize..start[c + 1] as usize];
            for (ia, &a) in own.iter().enumerate() {
                for &b in &own[ia + 1..] {
                    if close(a as usize, b as usize) {
                        out.push((a.min(b), a.max(b)));
                    }
                }
            }
            for (dx, dy) in [(1i64, 0i64), (-1, 1), (0, 1), (1, 1)] {
                let (ox, oy) = (cx as i64 + dx, cy as i64 + dy);
                if ox < 0 || oy < 0 || ox >= nx as i64 || oy >= ny as i64 {
                    continue;
                }
                let o = oy as usize * nx + ox as usize;
                let other = &items[start[o] as usize..start[o + 1] as usize];
                for &a in own {
                    for &b in other {
                        if close(a as usize, b as usize) {
                            out.push((a.min(b), a.max(b)));
                        }
                    }
                }
            }
        }
    }
    // Large–small over the covered cells, large–large by brute force.
    for (ia, &a) in large.iter().enumerate() {
        let a = a as usize;
        let span = r[a] + small_radius + reach;
        let (c0x, c0y) = cell_of(x[a] - span, y[a] - span);
        let (c1x, c1y) = cell_of(x[a] + span, y[a] + span);
        for cy in c0y..=c1y {
            for cx in c0x..=c1x {
                let c = cy * nx + cx;
                for &b in &items[start[c] as usize..start[c + 1] as usize] {
                    if close(a, b as usize) {
                        let b = b as usize;
                        out.push((a.min(b) as u32, a.max(b) as u32));
                    }
                }
            }
        }
        for &b in &large[ia + 1..] {
            if close(a, b as usize) {
                out.push((a.min(b as usize) as u32, a.max(b as usize) as u32));
            }
        }
    }
    out.sort_unstable();
    out
}

fn bounds(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| {
            (lo.min(a), hi.max(a))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn grid_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let n = 600;
        let x: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.2)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.05)).collect();
        let r: Vec<f64> = (0..n)
            .map(|k| {
                if k % 50 == 0 {
                    0.008
                } else {
                    rng.random_range(0.0005..0.0015)
                }
            })
            .collect();
        let reach = 2e-4;
        let fast = pairs_within(&x, &y, &r, reach);
        let mut slow = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                let d = ((x[b] - x[a]).powi(2) + (y[b] - y[a]).powi(2)).sqrt();
                if d <= r[a] + r[b] + reach {
                    slow.push((a as u32, b as u32));
                }
            }
        }
        assert!(!slow.is_empty());
        assert_eq!(fast, slow);
    }

    #[test]
    fn discs_on_a_line_far_apart_get_a_small_grid() {
        // Three nanometre discs on one line a metre apart: without the line cap the cells
        // would be nanometres wide and the grid 10⁹ cells long.
        let x = [0.0, 1e-9, 1.0];
        let (y, r) = ([0.0; 3], [1e-9; 3]);
        assert_eq!(pairs_within(&x, &y, &r, 1e-10), vec![(0, 1)]);
    }
}
