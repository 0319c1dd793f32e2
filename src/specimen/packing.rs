//! Seeded generation of a poly-disperse disc packing in the beam box.
//!
//! 1. Disc sizes: the solid area (1 − n) A_box is split over the grading's size classes by
//!    mass fraction (equal density, so area fraction = mass fraction in 2D); diameters are drawn
//!    uniformly inside each class. The mass finer than the filler size becomes filler discs of
//!    that diameter, and their count is set so the nominal porosity meets the target to within
//!    one filler disc (seed paper §3.1: "filled by particles of 1 mm diameter until reaching a
//!    pre-defined porosity").
//! 2. Placement: largest first, random sequential placement at a shrunk radius.
//! 3. Growth and relaxation: radii grow to full size in stages; overlaps are removed by a
//!    Jacobi projection (each overlapping pair is pushed apart in proportion to the other
//!    disc's area, walls project discs back inside) until no overlap exceeds the tolerance.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Uniform};

use super::grading::Grading;
use crate::error::{Error, Result, SimFailure};
use crate::solver::grid::pairs_within;

/// What to pack.
#[derive(Debug, Clone)]
pub struct PackingSpec {
    /// Box length (m).
    pub length: f64,
    /// Box depth (m).
    pub depth: f64,
    /// Aggregate grading.
    pub grading: Grading,
    /// Largest disc diameter (m).
    pub max_diameter: f64,
    /// Filler disc diameter (m); also the smallest graded size.
    pub filler_diameter: f64,
    /// Target 2D porosity (–).
    pub porosity: f64,
    /// Largest overlap allowed after relaxation, as a fraction of the smaller radius.
    pub overlap_tolerance: f64,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
}

/// One size class of the generated packing.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SizeClass {
    /// Lower diameter (mm).
    pub from_mm: f64,
    /// Upper diameter (mm).
    pub to_mm: f64,
    /// Number of discs.
    pub count: usize,
}

/// A relaxed packing.
#[derive(Debug, Clone)]
pub struct Packing {
    /// Centres x (m).
    pub x: Vec<f64>,
    /// Centres y (m).
    pub y: Vec<f64>,
    /// Radii (m).
    pub r: Vec<f64>,
    /// Nominal porosity 1 − Σ π r² / A_box.
    pub porosity: f64,
    /// Largest remaining overlap / smaller radius.
    pub max_overlap_ratio: f64,
    /// Discs per size class.
    pub classes: Vec<SizeClass>,
    /// Relaxation iterations used.
    pub iterations: usize,
}

/// Draws the disc diameters of a specimen (m), descending.
pub fn disc_sizes(spec: &PackingSpec, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<SizeClass>) {
    let area_box = spec.length * spec.depth;
    let solid = (1.0 - spec.porosity) * area_box;
    let disc_area = |d: f64| std::f64::consts::PI * 0.25 * d * d;
    let mut sizes = Vec::new();
    let mut classes = Vec::new();
    let mut coarse_area = 0.0;
    for (lo, hi, frac) in spec
        .grading
        .classes(spec.filler_diameter, spec.max_diameter)
    {
        let target = frac * solid;
        let dist = Uniform::new_inclusive(lo, hi).expect("class bounds ordered");
        let mut area = 0.0;
        let mut count = 0;
        loop {
            let d = dist.sample(rng);
            // Accept the disc if it brings the class area closer to its target.
            if area + 0.5 * disc_area(d) > target {
                break;
            }
            area += disc_area(d);
            sizes.push(d);
            count += 1;
        }
        coarse_area += area;
        classes.push(SizeClass {
            from_mm: lo * 1e3,
            to_mm: hi * 1e3,
            count,
        });
    }
    let fill = ((solid - coarse_area) / disc_area(spec.filler_diameter))
        .round()
        .max(0.0) as usize;
    sizes.extend(std::iter::repeat_n(spec.filler_diameter, fill));
    classes.insert(
        0,
        SizeClass {
            from_mm: spec.filler_diameter * 1e3,
            to_mm: spec.filler_diameter * 1e3,
            count: fill,
        },
    );
    sizes.sort_by(|a, b| b.total_cmp(a));
    (sizes, classes)
}

/// Generates and relaxes a packing.
///
/// Long because the packing algorithm's stages (sizes, placement, growth, relaxation) read in order.
pub fn pack(spec: &PackingSpec) -> Result<Packing> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let (diameters, classes) = disc_sizes(spec, &mut rng);
    let radii: Vec<f64> = diameters.iter().map(|d| 0.5 * d).collect();
    let n = radii.len();
    if n < 2 {
        return Err(Error::sim(
            SimFailure::PackingFailed,
            "fewer than two discs",
        ));
    }
    let (l, h) = (spec.length, spec.depth);
    let s0 = 0.7;

    // Random sequential placement at the shrunk radius, largest first.
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    let small_max = radii[n - 1] * 4.0;
    let cell = 2.0 * small_max * s0;
    let (nx, ny) = (
        (l / cell).ceil() as usize + 1,
        (h / cell).ceil() as usize + 1,
    );
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut large: Vec<u32> = Vec::new();
    let cell_of = |px: f64, py: f64| {
        (
            ((px / cell).max(0.0) as usize).min(nx - 1),
            ((py / cell).max(0.0) as usize).min(ny - 1),
        )
    };
    for (k, &r0) in radii.iter().enumerate() {
        let r = s0 * r0;
        let mut best = (0.0, 0.0);
        for attempt in 0..60 {
            let px = rng.random_range(r.min(0.5 * l)..=(l - r).max(0.5 * l));
            let py = rng.random_range(r.min(0.5 * h)..=(h - r).max(0.5 * h));
            best = (px, py);
            let clear = |q: u32| {
                let q = q as usize;
                let lim = r + s0 * radii[q];
                (x[q] - px) * (x[q] - px) + (y[q] - py) * (y[q] - py) >= lim * lim
            };
            let mut ok = large.iter().all(|&q| clear(q));
            if ok {
                let span = r + s0 * small_max;
                let (c0x, c0y) = cell_of(px - span, py - span);
                let (c1x, c1y) = cell_of(px + span, py + span);
                'cells: for cy in c0y..=c1y {
                    for cx in c0x..=c1x {
                        if !buckets[cy * nx + cx].iter().all(|&q| clear(q)) {
                            ok = false;
                            break 'cells;
                        }
                    }
                }
            }
            if ok || attempt == 59 {
                break;
            }
        }
        x.push(best.0);
        y.push(best.1);
        if r0 > small_max {
            large.push(k as u32);
        } else {
            let (cx, cy) = cell_of(best.0, best.1);
            buckets[cy * nx + cx].push(k as u32);
        }
    }

    // Staged growth with relaxation.
    let stages = 12;
    let mut iterations = 0;
    let mut r_cur = vec![0.0; n];
    let mut worst = f64::INFINITY;
    for stage in 1..=stages {
        let s = s0 + (1.0 - s0) * stage as f64 / stages as f64;
        for k in 0..n {
            r_cur[k] = s * radii[k];
        }
        let budget = if stage == stages { 6000 } else { 300 };
        let tol = if stage == stages {
            spec.overlap_tolerance
        } else {
            4.0 * spec.overlap_tolerance
        };
        let (w, it) = relax(&mut x, &mut y, &r_cur, l, h, tol, budget);
        worst = w;
        iterations += it;
    }
    // Stall breaker: relocate filler discs still overlapping beyond the tolerance to free spots
    // (fillers are interchangeable, so the grading is unchanged), then relax again.
    for _ in 0..4 {
        if worst <= spec.overlap_tolerance {
            break;
        }
        relocate_stuck_fillers(
            &mut x,
            &mut y,
            &radii,
            l,
            h,
            spec.overlap_tolerance,
            &mut rng,
        );
        let (w, it) = relax(&mut x, &mut y, &radii, l, h, spec.overlap_tolerance, 4000);
        worst = w;
        iterations += it;
    }
    if worst > spec.overlap_tolerance {
        return Err(Error::sim(
            SimFailure::PackingFailed,
            format!(
                "porosity {:.3} is not reachable with this grading: the largest overlap is {:.2} % \
                 of the smaller radius after {iterations} relaxation iterations (tolerance {:.2} %); \
                 raise the porosity",
                spec.porosity,
                worst * 100.0,
                spec.overlap_tolerance * 100.0
            ),
        ));
    }
    let solid: f64 = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
    let (x, y, radii) = spatial_order(&x, &y, &radii, 4.0 * radii[n - 1]);
    Ok(Packing {
        x,
        y,
        r: radii,
        porosity: 1.0 - solid / (l * h),
        max_overlap_ratio: worst,
        classes,
        iterations,
    })
}

/// Moves each smallest-size disc whose worst overlap exceeds `tol` to a random position where
/// it overlaps nothing (up to 400 tries each).
fn relocate_stuck_fillers(
    x: &mut [f64],
    y: &mut [f64],
    r: &[f64],
    l: f64,
    h: f64,
    tol: f64,
    rng: &mut ChaCha8Rng,
) {
    let rmin = r.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut stuck = vec![false; x.len()];
    for (a, b) in pairs_within(x, y, r, 0.0) {
        let (a, b) = (a as usize, b as usize);
        let d = ((x[b] - x[a]).powi(2) + (y[b] - y[a]).powi(2)).sqrt();
        if r[a] + r[b] - d > tol * r[a].min(r[b]) {
            for k in [a, b] {
                if r[k] <= rmin * (1.0 + 1e-9) {
                    stuck[k] = true;
                }
            }
        }
    }
    for k in 0..x.len() {
        if !stuck[k] {
            continue;
        }
        for _ in 0..400 {
            let px = rng.random_range(r[k]..=l - r[k]);
            let py = rng.random_range(r[k]..=h - r[k]);
            let free = (0..x.len()).all(|q| {
                q == k || (x[q] - px).powi(2) + (y[q] - py).powi(2) >= (r[q] + r[k]).powi(2)
            });
            if free {
                x[k] = px;
                y[k] = py;
                break;
            }
        }
    }
}

/// Renumbers discs column by column of cells of side `cell` (y within a column), so that
/// bonded neighbours sit close together in memory.
pub fn spatial_order(x: &[f64], y: &[f64], r: &[f64], cell: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| {
        let (ca, cb) = ((x[a] / cell).floor() as i64, (x[b] / cell).floor() as i64);
        ca.cmp(&cb).then(y[a].total_cmp(&y[b])).then(a.cmp(&b))
    });
    (
        idx.iter().map(|&k| x[k]).collect(),
        idx.iter().map(|&k| y[k]).collect(),
        idx.iter().map(|&k| r[k]).collect(),
    )
}

/// Jacobi overlap projection until the largest overlap ratio is below `tol` or the budget is
/// spent. Returns (largest overlap ratio, iterations).
fn relax(
    x: &mut [f64],
    y: &mut [f64],
    r: &[f64],
    l: f64,
    h: f64,
    tol: f64,
    budget: usize,
) -> (f64, usize) {
    let n = x.len();
    let rmin = r.iter().cloned().fold(f64::INFINITY, f64::min);
    let skin = 0.5 * rmin;
    let mut pairs = Vec::new();
    let (mut ref_x, mut ref_y) = (x.to_vec(), y.to_vec());
    let mut dx = vec![0.0; n];
    let mut dy = vec![0.0; n];
    let mut worst = f64::INFINITY;
    // Push weights by radius (not area): a coarse disc pressed on a filler at a wall must move too.
    let area: Vec<f64> = r.to_vec();
    for it in 0..budget {
        let moved = (0..n)
            .any(|k| (x[k] - ref_x[k]).powi(2) + (y[k] - ref_y[k]).powi(2) > 0.16 * skin * skin);
        if it == 0 || moved {
            pairs = pairs_within(x, y, r, skin);
            ref_x.copy_from_slice(x);
            ref_y.copy_from_slice(y);
        }
        dx.iter_mut().for_each(|v| *v = 0.0);
        dy.iter_mut().for_each(|v| *v = 0.0);
        worst = 0.0f64;
        for &(a, b) in &pairs {
            let (a, b) = (a as usize, b as usize);
            let (ex, ey) = (x[b] - x[a], y[b] - y[a]);
            let d = (ex * ex + ey * ey).sqrt().max(1e-12 * rmin);
            let ov = r[a] + r[b] - d;
            if ov > 0.0 {
                worst = worst.max(ov / r[a].min(r[b]));
                let (nx, ny) = (ex / d, ey / d);
                let wa = area[b] / (area[a] + area[b]);
                let push = 0.6 * ov;
                dx[a] -= push * wa * nx;
                dy[a] -= push * wa * ny;
                dx[b] += push * (1.0 - wa) * nx;
                dy[b] += push * (1.0 - wa) * ny;
            }
        }
        for k in 0..n {
            x[k] = (x[k] + dx[k]).clamp(r[k], l - r[k]);
            y[k] = (y[k] + dy[k]).clamp(r[k], h - r[k]);
        }
        if worst <= tol {
            return (worst, it + 1);
        }
    }
    (worst, budget)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(seed: u64) -> PackingSpec {
        let g = Grading::parse(
            "sieve_mm,passing_pct\n19,100\n13.2,85\n9.5,72\n4.75,52\n2.36,38\n1.0,26\n",
            "t.csv",
        )
        .unwrap();
        PackingSpec {
            length: 0.1,
            depth: 0.05,
            grading: g,
            max_diameter: 0.019,
            filler_diameter: 0.002,
            porosity: 0.2,
            overlap_tolerance: 0.01,
            seed,
        }
    }

    #[test]
    fn packing_meets_porosity_and_overlap_and_is_seeded() {
        let p = pack(&spec(7)).unwrap();
        assert!((p.porosity - 0.2).abs() < 0.005, "porosity {}", p.porosity);
        // Every pair of the discs as placed, measured here, not the packer's own account.
        let mut worst = 0.0f64;
        for a in 0..p.x.len() {
            for b in a + 1..p.x.len() {
                let d = (p.x[b] - p.x[a]).hypot(p.y[b] - p.y[a]);
                worst = worst.max((p.r[a] + p.r[b] - d) / p.r[a].min(p.r[b]));
            }
        }
        assert!(worst <= 0.01, "largest overlap {worst}");
        for k in 0..p.x.len() {
            assert!(p.x[k] >= p.r[k] - 1e-12 && p.x[k] <= 0.1 - p.r[k] + 1e-12);
        }
        let q = pack(&spec(7)).unwrap();
        assert_eq!(p.x, q.x);
        let other = pack(&spec(8)).unwrap();
        assert_ne!(p.x, other.x);
        let total: usize = p.classes.iter().map(|c| c.count).sum();
        assert_eq!(total, p.x.len());
    }
}
