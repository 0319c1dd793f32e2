//! VTK export (`outputs.vtk = true`): legacy-format ASCII unstructured grids that ParaView,
//! meshio and VTK read. Discs are VTK_VERTEX cells with point data `radius`, `velocity`
//! and `damage` (mean damage of the disc's bonds); bonds are VTK_LINE cells with cell data
//! `D` (damage) and `failure_mode` (0 intact, 1 broken in tension, 2 broken in shear; −1
//! on the disc cells).

use std::fmt::Write as _;
use std::path::Path;

use super::files::write_file_atomic;
use crate::error::Result;
use crate::lab::Snapshot;

/// The legacy VTK text of a snapshot.
pub fn vtk_text(s: &Snapshot) -> String {
    let n = s.x.len();
    let m = s.bonds.len();
    let mut t = String::with_capacity(64 * (n + m));
    let _ = writeln!(
        t,
        "# vtk DataFile Version 3.0\ncemdem step {}\nASCII\nDATASET UNSTRUCTURED_GRID",
        s.step
    );
    let _ = writeln!(t, "POINTS {n} double");
    for k in 0..n {
        let _ = writeln!(t, "{:.9e} {:.9e} 0", s.x[k], s.y[k]);
    }
    let _ = writeln!(t, "CELLS {} {}", n + m, 2 * n + 3 * m);
    for k in 0..n {
        let _ = writeln!(t, "1 {k}");
    }
    for (i, j, _, _) in &s.bonds {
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
    for r in &s.radius {
        let _ = writeln!(t, "{r:.9e}");
    }
    let _ = writeln!(t, "SCALARS damage double 1\nLOOKUP_TABLE default");
    for d in &s.damage {
        let _ = writeln!(t, "{d:.6e}");
    }
    let _ = writeln!(t, "VECTORS velocity double");
    for (a, b) in &s.v {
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
    for (_, _, d, _) in &s.bonds {
        let _ = writeln!(t, "{d:.6e}");
    }
    let _ = writeln!(t, "SCALARS failure_mode int 1\nLOOKUP_TABLE default");
    for _ in 0..n {
        t.push_str("-1\n");
    }
    for (_, _, _, f) in &s.bonds {
        let _ = writeln!(t, "{f}");
    }
    t
}

/// Writes `beam_<step>.vtk` for every snapshot into `dir`; returns how many.
pub fn write_snapshots(dir: &Path, snaps: &[Snapshot]) -> Result<usize> {
    for s in snaps {
        write_file_atomic(
            &dir.join(format!("beam_{:09}.vtk", s.step)),
            vtk_text(s).as_bytes(),
        )?;
    }
    Ok(snaps.len())
}
