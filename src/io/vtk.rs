//! VTK export (`outputs.vtk = true`): legacy-format ASCII unstructured grids that ParaView,
//! meshio and VTK read. Discs are VTK_VERTEX cells with point data `radius`, `velocity`
//! and `damage` (mean damage of the disc's bonds); bonds are VTK_LINE cells with cell data
//! `D` (damage) and `failure_mode` (0 intact, 1 broken in tension, 2 broken in shear; −1
//! on the disc cells).

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Result;
use crate::io::output::write_file_atomic;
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

    /// The legacy VTK text.
    pub fn to_vtk(&self) -> String {
        let n = self.x.len();
        let m = self.bonds.len();
        let mut t = String::with_capacity(64 * (n + m));
        let _ = writeln!(
            t,
            "# vtk DataFile Version 3.0\ncemdem step {}\nASCII\nDATASET UNSTRUCTURED_GRID",
            self.step
        );
        let _ = writeln!(t, "POINTS {n} double");
        for k in 0..n {
            let _ = writeln!(t, "{:.9e} {:.9e} 0", self.x[k], self.y[k]);
        }
        let _ = writeln!(t, "CELLS {} {}", n + m, 2 * n + 3 * m);
        for k in 0..n {
            let _ = writeln!(t, "1 {k}");
        }
        for (i, j, _, _) in &self.bonds {
            let _ = writeln!(t, "2 {i} {j}");
        }
        let _ = writeln!(t, "CELL_TYPES {}", n + m);
        for _ in 0..n {
            t.push_str("1\n");
        }
        for _ in 0..m {
            t.push_str("3\n");
        }
        let _ = writeln!(
            t,
            "POINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default"
        );
        for r in &self.radius {
            let _ = writeln!(t, "{r:.9e}");
        }
        let _ = writeln!(t, "SCALARS damage double 1\nLOOKUP_TABLE default");
        for d in &self.damage {
            let _ = writeln!(t, "{d:.6e}");
        }
        let _ = writeln!(t, "VECTORS velocity double");
        for (a, b) in &self.v {
            let _ = writeln!(t, "{a:.9e} {b:.9e} 0");
        }
        let _ = writeln!(
            t,
            "CELL_DATA {}\nSCALARS D double 1\nLOOKUP_TABLE default",
            n + m
        );
        for _ in 0..n {
            t.push_str("0\n");
        }
        for (_, _, d, _) in &self.bonds {
            let _ = writeln!(t, "{d:.6e}");
        }
        let _ = writeln!(t, "SCALARS failure_mode int 1\nLOOKUP_TABLE default");
        for _ in 0..n {
            t.push_str("-1\n");
        }
        for (_, _, _, f) in &self.bonds {
            let _ = writeln!(t, "{f}");
        }
        t
    }
}

/// Writes `beam_<step>.vtk` for every snapshot into `dir`; returns how many.
pub fn write_snapshots(dir: &Path, snaps: &[Snapshot]) -> Result<usize> {
    for s in snaps {
        write_file_atomic(
            &dir.join(format!("beam_{:09}.vtk", s.step)),
            s.to_vtk().as_bytes(),
        )?;
    }
    Ok(snaps.len())
}
