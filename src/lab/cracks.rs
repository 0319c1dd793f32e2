//! Crack pattern: broken bonds with where, when and how they failed. Computed on request
//! from the bond records (the solver keeps only the break step and mode per bond).

use serde::Serialize;

use crate::solver::{BondLaw, BondStatus, Solver};

/// One broken bond.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Crack {
    /// Contact point x at the end of the test (m).
    pub x: f64,
    /// Contact point y (m).
    pub y: f64,
    /// Centre of disc i (m).
    pub xi: f64,
    /// Centre of disc i (m).
    pub yi: f64,
    /// Centre of disc j (m).
    pub xj: f64,
    /// Centre of disc j (m).
    pub yj: f64,
    /// Step of failure.
    pub step: u32,
    /// Tension (mode I dominated) or shear.
    pub mode: BondStatus,
}

/// Broken bonds, in the order they broke (ties by bond index).
pub fn cracks<L: BondLaw>(s: &Solver<L>) -> Vec<Crack> {
    let p = &s.particles;
    let mut out: Vec<Crack> = s
        .bonds
        .iter()
        .filter(|b| !b.is_intact())
        .map(|b| {
            let (i, j) = (b.i as usize, b.j as usize);
            let (dx, dy) = (p.x[j] - p.x[i], p.y[j] - p.y[i]);
            let l = (dx * dx + dy * dy).sqrt();
            let t = (p.radius[i] + 0.5 * (l - p.radius[i] - p.radius[j])) / l;
            Crack {
                x: p.x[i] + t * dx,
                y: p.y[i] + t * dy,
                xi: p.x[i],
                yi: p.y[i],
                xj: p.x[j],
                yj: p.y[j],
                step: b.broken_step,
                mode: b.status,
            }
        })
        .collect();
    out.sort_by_key(|c| c.step);
    out
}
