//! Scene files (TOML): specimen, material, test, numerics, outputs, fidelity preset.
//!
//! Unknown keys are rejected; every numeric field is range-checked after parsing, and errors
//! name the file, the line, the field, its value and the allowed range. Names at this edge carry
//! their units (`span_mm`, `tensile_strength_kpa`); [`Scene`] converts to SI for the solver.

mod file;
pub mod lab_data;
pub mod preset;
pub mod text;
mod validate;

use std::path::{Path, PathBuf};

pub use file::{
    CyclicSection, DEFAULT_CROSSING_SLACK, FatigueSection, MaterialSection, MonotonicSection,
    NumericsSection, OutputsSection, SceneFile, SnapSolver, SolverChoice, SpecimenSection,
    TestSection,
};
pub use preset::Preset;
pub use text::{find_line, toml_error};
pub use validate::{MAX_CYCLES, MAX_DISCS, MAX_THREADS, validate_file};

use crate::error::InputError;
use crate::solver::CohesiveParams;
use crate::specimen::{Grading, PackingSpec};

/// A validated scene with the grading loaded.
#[derive(Debug, Clone)]
pub struct Scene {
    /// What the file said, with the numerical settings of its fidelity preset applied.
    pub file: SceneFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// The loaded grading.
    pub grading: Grading,
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| InputError {
            file: name.clone(),
            line: None,
            field: "scene".into(),
            value: format!("unreadable ({e})"),
            allowed: "a readable TOML scene file".into(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scene text; `path` locates relative files and names errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, InputError> {
        let name = path.display().to_string();
        let file: SceneFile =
            toml::from_str(text).map_err(|e| toml_error(&e, text, &name, "scene"))?;
        validate::validate(&file, text, &name)?;
        let mut file = file;
        if let Some(p) = file.fidelity.preset {
            file.apply_preset(p);
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let gpath = base.join(&file.specimen.grading_file);
        let grading = Grading::read(&gpath).map_err(|mut e| {
            if e.line.is_none() {
                e.file = format!("{name} → {}", e.file);
                e.line = find_line(text, "specimen", "grading_file");
                e.field = "specimen.grading_file".into();
            }
            e
        })?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            grading,
        })
    }

    /// The scene at a fidelity preset, in place of the one the file names (if any). A preset
    /// sets numerical settings outright and scales the roller speed as written, so presets
    /// never compound.
    pub fn with_preset(mut self, p: Preset) -> Self {
        self.file.fidelity.preset = Some(p);
        self.file.apply_preset(p);
        self
    }

    /// The factor the fidelity preset puts on the scene's roller speed (1 without one).
    pub fn roller_speed_multiplier(&self) -> f64 {
        self.file
            .fidelity
            .preset
            .map_or(1.0, |p| p.settings().roller_speed_multiplier)
    }

    /// Overrides the packing seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.file.specimen.seed = seed;
        self
    }

    /// Packing specification in SI.
    pub fn packing_spec(&self) -> PackingSpec {
        let s = &self.file.specimen;
        PackingSpec {
            length: s.length_mm * 1e-3,
            depth: s.depth_mm * 1e-3,
            grading: self.grading.clone(),
            max_diameter: s.max_diameter_mm * 1e-3,
            filler_diameter: s.filler_diameter_mm * 1e-3,
            porosity: s.porosity,
            overlap_tolerance: s.overlap_tolerance,
            seed: s.seed,
        }
    }

    /// Bond parameters in SI, or an input error naming the material rule a scene edited after
    /// loading (a calibration point, `twin --set`) breaks.
    pub fn cohesive_params(&self) -> Result<CohesiveParams, InputError> {
        material_params(&self.file.material).map_err(|why| InputError {
            file: self.path.display().to_string(),
            line: None,
            field: "material".into(),
            value: "as set".into(),
            allowed: why,
        })
    }
}

/// Converts a material section to SI bond parameters.
pub fn material_params(m: &MaterialSection) -> Result<CohesiveParams, String> {
    CohesiveParams::new(
        m.contact_modulus_gpa * 1e9,
        m.stiffness_ratio,
        m.tensile_strength_kpa * 1e3,
        m.cohesion_kpa * 1e3,
        m.friction_angle_deg.to_radians(),
        m.dilation_angle_deg.to_radians(),
        m.softening_normal_mm * 1e-3,
        m.softening_shear_mm * 1e-3,
    )
}
