//! The beam as a crack picture draws it: discs, rollers and the cracked and broken bonds.

use super::{Crack, Rig};
use crate::solver::{BondLaw, Solver};

/// Discs and rollers to draw (m).
#[derive(Debug, Clone, Default)]
pub struct BeamPicture {
    /// Discs (x, y, r).
    pub discs: Vec<(f64, f64, f64)>,
    /// Rollers (x, y, r).
    pub rollers: Vec<(f64, f64, f64)>,
    /// Cracked and broken bonds.
    pub cracks: Vec<Crack>,
    /// Beam length (m).
    pub length: f64,
    /// Beam depth (m).
    pub depth: f64,
}

impl BeamPicture {
    /// The solver's beam in its rig, with the given cracks.
    pub fn of<L: BondLaw>(s: &Solver<L>, rig: &Rig, cracks: Vec<Crack>) -> Self {
        let p = &s.particles;
        Self {
            discs: (0..p.len())
                .map(|k| (p.x[k], p.y[k], p.radius[k]))
                .collect(),
            rollers: s.rollers.iter().map(|r| (r.x, r.y, r.radius)).collect(),
            cracks,
            length: rig.length,
            depth: rig.depth,
        }
    }
}
