//! Four-point-bending rig: rollers placed against the specimen, deflection gauges, load cell.

use super::reduction::BeamDims;
use crate::solver::{BondLaw, Particles, Roller, Solver};

/// Rig geometry (m).
#[derive(Debug, Clone, Copy)]
pub struct Rig {
    /// Beam length (m).
    pub length: f64,
    /// Beam depth (m).
    pub depth: f64,
    /// Beam width = model thickness (m).
    pub width: f64,
    /// Support span (m).
    pub span: f64,
    /// Distance between loading rollers (m).
    pub loading_span: f64,
    /// Roller radius (m).
    pub roller_radius: f64,
}

impl Rig {
    /// Dimensions for the data reduction.
    pub fn dims(&self) -> BeamDims {
        BeamDims {
            span: self.span,
            width: self.width,
            depth: self.depth,
        }
    }

    /// x of the supports and of the loading rollers (m).
    pub fn roller_x(&self) -> ([f64; 2], [f64; 2]) {
        let c = 0.5 * self.length;
        (
            [c - 0.5 * self.span, c + 0.5 * self.span],
            [c - 0.5 * self.loading_span, c + 0.5 * self.loading_span],
        )
    }
}

/// Disc sets whose mean vertical displacement gives the mid-span deflection: a window at
/// mid-span and one above each support, all around mid-depth (the neutral axis), so local
/// indentation under the rollers is excluded.
#[derive(Debug, Clone)]
pub struct Gauges {
    /// Discs at mid-span.
    pub mid: Vec<u32>,
    /// Discs above the left support.
    pub left: Vec<u32>,
    /// Discs above the right support.
    pub right: Vec<u32>,
}

impl Gauges {
    /// Picks discs whose centre lies within ±half_width of x and within the middle half of
    /// the depth.
    pub fn new(p: &Particles, rig: &Rig) -> Self {
        let half = 0.05 * rig.span;
        let pick = |xc: f64| -> Vec<u32> {
            (0..p.len())
                .filter(|&k| {
                    (p.x[k] - xc).abs() <= half
                        && (p.y[k] - 0.5 * rig.depth).abs() <= 0.25 * rig.depth
                })
                .map(|k| k as u32)
                .collect()
        };
        let (sup, _) = rig.roller_x();
        Self {
            mid: pick(0.5 * rig.length),
            left: pick(sup[0]),
            right: pick(sup[1]),
        }
    }

    /// Mid-span deflection δ relative to the supports (m), positive downward.
    pub fn deflection(&self, p: &Particles) -> f64 {
        let mean = |set: &[u32]| {
            set.iter()
                .map(|&k| p.y[k as usize] - p.y0[k as usize])
                .sum::<f64>()
                / set.len().max(1) as f64
        };
        0.5 * (mean(&self.left) + mean(&self.right)) - mean(&self.mid)
    }

    /// True if every window holds at least one disc.
    pub fn is_complete(&self) -> bool {
        !self.mid.is_empty() && !self.left.is_empty() && !self.right.is_empty()
    }
}

/// The solver's rollers of a four-point rig, by role: the two supports, then the two loading
/// rollers (the order [`install_rollers`] adds them in).
pub const SUPPORTS: [usize; 2] = [0, 1];
/// The loading rollers' indices in the solver's roller list.
pub const LOADING_ROLLERS: [usize; 2] = [2, 3];

/// Moves both loading rollers together at vertical velocity `vy` (m/s, up positive).
pub fn drive_loading_rollers<L: BondLaw>(s: &mut Solver<L>, vy: f64) {
    for k in LOADING_ROLLERS {
        s.rollers[k].vy = vy;
    }
}

/// Adds the four rollers, each bearing-strip just touching the beam's outermost disc points
/// over its width: the [`SUPPORTS`] below, the [`LOADING_ROLLERS`] above. Stiffness
/// λ̄ E0 t_z (the bond rule kn0 A for a disc against an equal disc).
pub fn install_rollers<L: BondLaw>(s: &mut Solver<L>, rig: &Rig) {
    let p = &s.particles;
    let stiffness =
        s.law.params().contact_modulus * s.numerics.thickness * s.numerics.bond_width_ratio;
    let rr = rig.roller_radius;
    let touch = |xr: f64, below: bool| -> f64 {
        let over = (0..p.len()).filter(|&k| (p.x[k] - xr).abs() <= rr);
        if below {
            over.map(|k| p.y[k] - p.radius[k])
                .fold(f64::INFINITY, f64::min)
                - rr
        } else {
            over.map(|k| p.y[k] + p.radius[k])
                .fold(f64::NEG_INFINITY, f64::max)
                + rr
        }
    };
    let (sup, load) = rig.roller_x();
    let mut rollers = Vec::new();
    for xr in sup {
        rollers.push(Roller::new(xr, touch(xr, true), rr, stiffness, true));
    }
    for xr in load {
        rollers.push(Roller::new(xr, touch(xr, false), rr, stiffness, false));
    }
    for r in &mut rollers {
        r.select(p);
    }
    s.rollers = rollers;
}

/// Total load on the loading rollers (N), positive when the beam pushes them up.
pub fn load<L: BondLaw>(s: &Solver<L>) -> f64 {
    let [a, b] = LOADING_ROLLERS;
    s.rollers[a].reaction_y + s.rollers[b].reaction_y
}
