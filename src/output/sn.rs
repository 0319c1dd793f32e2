//! The files of `cemdem sn`: `sn.csv` (`stress_ratio,cycles_to_failure,runout`),
//! `summary.json` (the S–N behaviours: falling life, slope b, endurance limit), `sn.svg` and
//! the report bundle.

use std::path::Path;

use super::bundle::write_index;
use super::files::{OutputDir, write_file, write_json, write_svg};
use crate::error::Result;
use crate::scene::Scene;
use crate::scene::lab_data::SnPoint;

/// Failures count within this many cycles for the endurance limit (the seed's 10⁶).
pub const SN_HORIZON: f64 = 1e6;

/// Writes the S–N points of `scene` into `out` (all or nothing).
pub fn write_sn_outputs(points: &[SnPoint], scene: &Scene, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    let mut csv = String::from("stress_ratio,cycles_to_failure,runout\n");
    for p in points {
        csv.push_str(&format!("{},{},{}\n", p.stress_ratio, p.cycles, p.runout));
    }
    write_file(&dir.file("sn.csv"), csv.as_bytes())?;
    let triples: Vec<(f64, f64, bool)> = points
        .iter()
        .map(|p| (p.stress_ratio, p.cycles, p.runout))
        .collect();
    write_json(
        &dir.file("summary.json"),
        &crate::design::fits::sn_behaviour(&triples, SN_HORIZON),
    )?;
    let name = scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!("S–N curve — {name}, seed {}", scene.file.specimen.seed);
    write_svg(&dir.file("sn.svg"), &crate::report::sn_svg(points, &title)?)?;
    dir.commit()?;
    write_index(out, "cemdem sn — figures")?;
    Ok(())
}
