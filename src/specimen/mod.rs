//! Virtual specimens: grading, seeded packing, and bonding of the packed discs.

pub mod grading;
pub mod packing;

pub use grading::Grading;
pub use packing::{Packing, PackingSpec, SizeClass, pack};

use crate::error::{Error, Result, SimFailure};
use crate::solver::grid::pairs_within;

/// Statistics of a generated specimen, reported in `summary.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SpecimenStats {
    /// Number of discs.
    pub particles: usize,
    /// Number of bonds.
    pub bonds: usize,
    /// Achieved nominal 2D porosity.
    pub porosity: f64,
    /// Mean coordination number 2 bonds / discs.
    pub coordination: f64,
    /// Largest overlap after relaxation / smaller radius.
    pub max_overlap_ratio: f64,
    /// Discs removed after packing because they are outside the largest bonded cluster (loose
    /// discs in pores and fragments; they carry no load).
    pub removed_discs: usize,
    /// Fraction of discs in the largest bonded cluster.
    pub largest_cluster_fraction: f64,
    /// Disc counts per size class (the first is the filler).
    pub classes: Vec<SizeClass>,
    /// Relaxation iterations of the packing.
    pub packing_iterations: usize,
}

/// A packed and bonded specimen.
#[derive(Debug, Clone)]
pub struct Specimen {
    /// The disc packing.
    pub packing: Packing,
    /// Bonded pairs (i < j), sorted.
    pub bonds: Vec<(u32, u32)>,
    /// Statistics.
    pub stats: SpecimenStats,
}

/// Packs the discs and bonds every pair whose gap is at most `bond_gap_ratio × min(Ri, Rj)`
/// (contact_model.md §3.2). Fails with `no_contact_network` if the largest bonded cluster
/// holds less than half of the discs.
///
/// Long because packing, bonding, the largest-cluster filter and the statistics in one pass.
pub fn generate(spec: &PackingSpec, bond_gap_ratio: f64) -> Result<Specimen> {
    let mut packing = pack(spec)?;
    let (x, y, r) = (&packing.x, &packing.y, &packing.r);
    let n = x.len();
    let rmax_small = r.iter().cloned().fold(0.0, f64::max);
    let reach = bond_gap_ratio * rmax_small;
    let bonds: Vec<(u32, u32)> = pairs_within(x, y, r, reach)
        .into_iter()
        .filter(|&(a, b)| {
            let (a, b) = (a as usize, b as usize);
            let d = ((x[b] - x[a]).powi(2) + (y[b] - y[a]).powi(2)).sqrt();
            d - r[a] - r[b] <= bond_gap_ratio * r[a].min(r[b])
        })
        .collect();
    let mut uf = UnionFind::new(n);
    for &(a, b) in &bonds {
        uf.union(a as usize, b as usize);
    }
    let mut size = vec![0usize; n];
    for k in 0..n {
        size[uf.find(k)] += 1;
    }
    let (root, largest) = size
        .iter()
        .enumerate()
        .max_by_key(|&(k, &c)| (c, std::cmp::Reverse(k)))
        .map_or((0, 0), |(k, &c)| (k, c));
    let fraction = largest as f64 / n as f64;
    if fraction < 0.5 {
        return Err(Error::sim(
            SimFailure::NoContactNetwork,
            format!(
                "the largest bonded cluster holds only {:.1} % of the {n} discs; \
                 raise bond_gap_ratio or lower the porosity",
                fraction * 100.0
            ),
        ));
    }
    // Keep the largest bonded cluster (loose discs in pores and detached fragments carry no
    // load; a roller would only push them around).
    let alive: Vec<bool> = (0..n).map(|k| uf.find(k) == root).collect();
    let mut new_id = vec![u32::MAX; n];
    let mut kept = 0u32;
    for k in 0..n {
        if alive[k] {
            new_id[k] = kept;
            kept += 1;
        }
    }
    let keep = |v: &[f64]| -> Vec<f64> {
        (0..n)
            .filter(|&k| new_id[k] != u32::MAX)
            .map(|k| v[k])
            .collect()
    };
    packing.x = keep(&packing.x);
    packing.y = keep(&packing.y);
    let solid_before: f64 = packing.r.iter().map(|r| std::f64::consts::PI * r * r).sum();
    let removed_r: Vec<f64> = (0..n)
        .filter(|&k| new_id[k] == u32::MAX)
        .map(|k| packing.r[k])
        .collect();
    packing.r = keep(&packing.r);
    for r in &removed_r {
        if let Some(c) = packing
            .classes
            .iter_mut()
            .find(|c| 2e3 * r >= c.from_mm - 1e-9 && 2e3 * r <= c.to_mm + 1e-9)
        {
            c.count -= 1;
        }
    }
    let solid_after: f64 = packing.r.iter().map(|r| std::f64::consts::PI * r * r).sum();
    packing.porosity = 1.0 - (1.0 - packing.porosity) * solid_after / solid_before;
    let bonds: Vec<(u32, u32)> = bonds
        .into_iter()
        .filter(|&(a, b)| new_id[a as usize] != u32::MAX && new_id[b as usize] != u32::MAX)
        .map(|(a, b)| (new_id[a as usize], new_id[b as usize]))
        .collect();
    let kept = kept as usize;
    let stats = SpecimenStats {
        particles: kept,
        bonds: bonds.len(),
        porosity: packing.porosity,
        coordination: 2.0 * bonds.len() as f64 / kept as f64,
        max_overlap_ratio: packing.max_overlap_ratio,
        removed_discs: n - kept,
        largest_cluster_fraction: fraction,
        classes: packing.classes.clone(),
        packing_iterations: packing.iterations,
    };
    Ok(Specimen {
        packing,
        bonds,
        stats,
    })
}

struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
        }
    }
    fn find(&mut self, mut a: usize) -> usize {
        while self.parent[a] != a {
            self.parent[a] = self.parent[self.parent[a]];
            a = self.parent[a];
        }
        a
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb)] = ra.min(rb);
        }
    }
}
