//! The state of the beam at one step, captured from the solver for output (VTK).

use crate::solver::{BondLaw, BondStatus, Solver};

/// The state of the beam at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Step number.
    pub step: u64,
    /// Disc centres (m).
    pub x: Vec<f64>,
    /// Disc centres (m).
    pub y: Vec<f64>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Velocities (m/s).
    pub v: Vec<(f64, f64)>,
    /// Mean damage of each disc's bonds.
    pub damage: Vec<f64>,
    /// Bonds: (i, j, D, failure mode).
    pub bonds: Vec<(u32, u32, f64, i32)>,
}

impl Snapshot {
    /// Captures the solver's state.
    pub fn capture<L: BondLaw>(s: &Solver<L>) -> Self {
        let p = &s.particles;
        let n = p.len();
        let (mut dsum, mut dcount) = (vec![0.0; n], vec![0u32; n]);
        let bonds = s
            .bonds
            .iter()
            .map(|b| {
                let d = if b.is_intact() { b.state.damage } else { 1.0 };
                for k in [b.i as usize, b.j as usize] {
                    dsum[k] += d;
                    dcount[k] += 1;
                }
                let mode = match b.status {
                    BondStatus::Intact => 0,
                    BondStatus::BrokenTension => 1,
                    BondStatus::BrokenShear => 2,
                };
                (b.i, b.j, d, mode)
            })
            .collect();
        Self {
            step: s.step_count,
            x: p.x.clone(),
            y: p.y.clone(),
            radius: p.radius.clone(),
            v: p.vx.iter().zip(&p.vy).map(|(a, b)| (*a, *b)).collect(),
            damage: dsum
                .iter()
                .zip(&dcount)
                .map(|(s, c)| if *c > 0 { s / f64::from(*c) } else { 0.0 })
                .collect(),
            bonds,
        }
    }
}
