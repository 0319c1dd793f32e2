//! Crack pattern: cracked (D ≥ 0.5) and broken bonds with where, when and how they failed.
//! Computed on request from the bond records (the solver keeps only two steps per bond).

use serde::Serialize;

use crate::solver::{BondLaw, Solver};

/// Dominant failure mode of a cracked bond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CrackMode {
    /// Plastic opening (mode I) contributed most of the damage variable κ.
    Tension,
    /// Plastic slip (mode II) contributed most of κ.
    Shear,
}

/// One cracked bond.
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
    /// Step at which the damage reached 0.5.
    pub step: u32,
    /// Tension (mode I dominated) or shear.
    pub mode: CrackMode,
    /// Damage at the end of the test.
    pub damage: f64,
    /// True if the bond broke (D ≥ D_break) and is now a frictional contact.
    pub broken: bool,
    /// Step at which it broke (`u32::MAX` if intact).
    #[serde(skip)]
    pub broken_step: u32,
}

impl Crack {
    /// This crack as it was at step `step`: `None` if it had not cracked yet, else with
    /// `broken` as it was then.
    pub fn at_step(&self, step: u64) -> Option<Crack> {
        let step = step.min(u32::MAX as u64 - 1) as u32;
        (self.step <= step).then_some(Crack {
            broken: self.broken && self.broken_step <= step,
            ..*self
        })
    }
}

/// The contact point of discs `i` and `j`: on the line of centres, midway across their gap
/// or overlap.
pub fn contact_point(p: &crate::solver::Particles, i: usize, j: usize) -> (f64, f64) {
    let (dx, dy) = (p.x[j] - p.x[i], p.y[j] - p.y[i]);
    let l = (dx * dx + dy * dy).sqrt().max(f64::MIN_POSITIVE);
    let t = (p.radius[i] + 0.5 * (l - p.radius[i] - p.radius[j])) / l;
    (p.x[i] + t * dx, p.y[i] + t * dy)
}

/// Cracked bonds, in the order they cracked (ties by bond index).
pub fn cracks<L: BondLaw>(s: &Solver<L>) -> Vec<Crack> {
    let p = &s.particles;
    let mut out: Vec<Crack> = s
        .bonds
        .iter()
        .filter(|b| b.cracked_step != u32::MAX)
        .map(|b| {
            let (i, j) = (b.i as usize, b.j as usize);
            let (x, y) = contact_point(p, i, j);
            Crack {
                x,
                y,
                xi: p.x[i],
                yi: p.y[i],
                xj: p.x[j],
                yj: p.y[j],
                step: b.cracked_step,
                mode: if b.state.kappa_normal >= 0.5 * b.state.kappa {
                    CrackMode::Tension
                } else {
                    CrackMode::Shear
                },
                damage: b.state.damage,
                broken: !b.is_intact(),
                broken_step: b.broken_step,
            }
        })
        .collect();
    out.sort_by_key(|c| c.step);
    out
}
