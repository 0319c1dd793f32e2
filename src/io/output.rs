//! Output files: `summary.json`, `curve.csv`, and an output directory that appears only when
//! a run completed (written as `<out>.partial`, renamed at the end).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::lab::{BeamDims, CurvePoint};
use crate::specimen::SizeClass;

/// `summary.json` of a monotonic run (units in the names).
#[derive(Debug, Clone, Serialize)]
pub struct MonotonicSummary {
    /// Scene file.
    pub scene: String,
    /// Packing seed.
    pub seed: u64,
    /// Flexural strength (MPa), eq. 14 at the peak load.
    pub flexural_strength_mpa: f64,
    /// Flexural modulus (MPa), eq. 16 on the 10–40 % chord of the rising branch.
    pub flexural_modulus_mpa: f64,
    /// Flexural strain at the peak (–), eq. 15.
    pub strain_at_peak: f64,
    /// Peak load (N) on the beam width.
    pub peak_load_n: f64,
    /// Mid-span deflection at the peak (mm).
    pub deflection_at_peak_mm: f64,
    /// Discs.
    pub particles: usize,
    /// Bonds at the start.
    pub bonds: usize,
    /// Bonds broken at the end.
    pub broken_bonds: usize,
    /// Achieved 2D porosity.
    pub porosity: f64,
    /// Mean coordination number (bonds).
    pub coordination_number: f64,
    /// Discs removed after packing because they were not in the largest bonded cluster.
    pub removed_discs: usize,
    /// Largest overlap after packing / smaller radius.
    pub max_overlap_ratio: f64,
    /// Disc counts by size class.
    pub size_classes: Vec<SizeClass>,
    /// Steps taken.
    pub steps: u64,
    /// Time step (s).
    pub time_step_s: f64,
    /// Critical time step estimate 2/ω_max (s).
    pub critical_time_step_s: f64,
    /// Density scaling factor applied (1 = none).
    pub density_scale: f64,
    /// Mass added by selective mass scaling (`mass_floor_diameter_mm`), as a fraction of the
    /// beam's mass (0 = none).
    pub added_mass_fraction: f64,
    /// Kinetic / strain energy at the peak (quasi-static if ≪ 1).
    pub kinetic_to_strain_energy_at_peak: f64,
    /// Why the test stopped.
    pub stop_reason: crate::lab::StopReason,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock time (s).
    pub wall_s: f64,
    /// Energy balance at the end of the test, if `numerics.energy_balance` asked for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_balance: Option<crate::solver::energy::EnergyBalance>,
}

/// Writes `curve.csv`: `step,deflection_mm,load_n,flexural_stress_mpa,flexural_strain`.
pub fn write_curve(path: &Path, curve: &[CurvePoint], dims: &BeamDims) -> Result<()> {
    let mut s = String::from("step,deflection_mm,load_n,flexural_stress_mpa,flexural_strain\n");
    for c in curve {
        s.push_str(&format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e}\n",
            c.step,
            c.deflection * 1e3,
            c.load,
            dims.flexural_stress(c.load) * 1e-6,
            dims.flexural_strain(c.deflection)
        ));
    }
    write_file(path, s.as_bytes())
}

/// Writes pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Other(e.to_string()))?;
    write_file(path, text.as_bytes())
}

/// Writes bytes to a file.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    f.write_all(bytes).map_err(|e| Error::io(path, e))
}

/// Writes bytes to `<path>.tmp`, syncs it, then renames it over `path`: a reader (or a
/// resumed run after a kill) sees either the old file or the complete new one.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// An output directory written under a temporary name and moved into place on `commit`;
/// dropped without commit, it removes itself, so a failed run leaves nothing behind.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Creates `<target>.partial` (replacing a stale one).
    pub fn create(target: &Path) -> Result<Self> {
        let mut name = target
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_else(|| "out".into());
        name.push(".partial");
        let partial = target.with_file_name(name);
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(|e| Error::io(&partial, e))?;
        }
        std::fs::create_dir_all(&partial).map_err(|e| Error::io(&partial, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            partial,
            committed: false,
        })
    }

    /// Path of a file inside the (partial) directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.partial.join(name)
    }

    /// The directory being written (before the commit).
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Replaces `target` with the finished directory.
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target).map_err(|e| Error::io(&self.target, e))?;
        }
        std::fs::rename(&self.partial, &self.target).map_err(|e| Error::io(&self.target, e))?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}
