//! Scene files (TOML): specimen, material, test, numerics, outputs.
//!
//! Unknown keys are rejected; every numeric field is range-checked after parsing, and errors
//! name the file, the line, the field, its value and the allowed range. Names at this edge carry
//! their units (`span_mm`, `tensile_strength_kpa`); [`Scene`] converts to SI for the solver.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::solver::CohesiveParams;
use crate::specimen::{Grading, PackingSpec};

/// The specimen section.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenSection {
    /// Beam length (mm).
    pub length_mm: f64,
    /// Beam depth H (mm).
    pub depth_mm: f64,
    /// Out-of-plane thickness = beam width W (mm).
    pub thickness_mm: f64,
    /// Grading file, relative to the scene file.
    pub grading_file: PathBuf,
    /// Largest disc diameter (mm).
    pub max_diameter_mm: f64,
    /// Filler disc diameter (mm).
    pub filler_diameter_mm: f64,
    /// Target 2D porosity.
    pub porosity: f64,
    /// Largest overlap after relaxation, fraction of the smaller radius.
    #[serde(default = "default_overlap")]
    pub overlap_tolerance: f64,
    /// Bonding gap as a fraction of the smaller radius.
    #[serde(default = "default_bond_gap")]
    pub bond_gap_ratio: f64,
    /// Packing seed.
    pub seed: u64,
}

fn default_overlap() -> f64 {
    0.01
}
fn default_bond_gap() -> f64 {
    0.05
}

/// The material section (contact parameters, seed paper §3.1 names).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    /// Contact modulus E0 (GPa).
    pub contact_modulus_gpa: f64,
    /// kn/ks.
    pub stiffness_ratio: f64,
    /// Bond tensile strength σt0 (kPa).
    pub tensile_strength_kpa: f64,
    /// Bond cohesion C0 (kPa).
    pub cohesion_kpa: f64,
    /// Mode-I softening displacement u_n^c (mm).
    pub softening_normal_mm: f64,
    /// Mode-II softening displacement u_s^c (mm).
    pub softening_shear_mm: f64,
    /// Friction angle φ (degrees).
    pub friction_angle_deg: f64,
    /// Dilation angle ψ (degrees).
    pub dilation_angle_deg: f64,
    /// Bulk density of the beam (kg/m³); discs get ρ_bulk / (1 − n).
    #[serde(default = "default_density")]
    pub bulk_density_kg_m3: f64,
    /// Bond half-width ratio λ̄ (R̄ = λ̄ min R).
    #[serde(default = "one")]
    pub bond_width_ratio: f64,
    /// Bonds carry an elastic bending moment degraded by (1 − D) (contact_model.md §3.7).
    #[serde(default = "yes")]
    pub bond_bending: bool,
}

fn default_density() -> f64 {
    2300.0
}
fn one() -> f64 {
    1.0
}

/// Monotonic four-point bending (displacement-controlled loading rollers).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonotonicSection {
    /// Support span L (mm).
    pub span_mm: f64,
    /// Distance between the loading rollers (mm).
    pub loading_span_mm: f64,
    /// Roller radius (mm).
    pub roller_radius_mm: f64,
    /// Loading-roller speed (mm/s).
    pub roller_speed_mm_s: f64,
    /// Time over which the roller speed ramps up from zero (ms).
    #[serde(default = "default_ramp")]
    pub ramp_ms: f64,
    /// Stop once the load has fallen below this fraction of the peak after the peak.
    #[serde(default = "default_stop")]
    pub stop_load_ratio: f64,
    /// Stop at this mid-span deflection in any case (mm).
    pub max_deflection_mm: f64,
}

fn default_ramp() -> f64 {
    1.0
}
fn default_stop() -> f64 {
    0.4
}

/// Cyclic (fatigue) four-point bending under load control (haversine).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CyclicSection {
    /// Support span L (mm).
    pub span_mm: f64,
    /// Distance between the loading rollers (mm).
    pub loading_span_mm: f64,
    /// Roller radius (mm).
    pub roller_radius_mm: f64,
    /// Stress ratio SR: P_max = SR × P_ult.
    pub stress_ratio: f64,
    /// P_ult (N); if absent, measured by a monotonic test on the same packing.
    #[serde(default)]
    pub ultimate_load_n: Option<f64>,
    /// Roller speed of that monotonic test (mm/s).
    #[serde(default = "one")]
    pub ultimate_roller_speed_mm_s: f64,
    /// P_min / P_max.
    #[serde(default = "default_min_ratio")]
    pub min_load_ratio: f64,
    /// Load period (ms).
    pub period_ms: f64,
    /// Explicit cycles with ΔN = 1 before jumping.
    #[serde(default = "default_warmup")]
    pub warmup_cycles: u32,
    /// Runout limit (cycles).
    pub max_cycles: f64,
    /// Damage increment per cycle jump; 0 runs every cycle explicitly.
    #[serde(default = "default_jump_damage")]
    pub jump_damage: f64,
    /// Largest jump (cycles).
    #[serde(default = "default_max_jump")]
    pub max_jump: f64,
    /// End each jump before a tiring bond's falling loading level reaches the fatigue
    /// criterion ω (true, the default), instead of extrapolating its Paris rate past it.
    #[serde(default = "default_true")]
    pub jump_resolve_omega: bool,
    /// Failure when the modulus falls to this fraction of the initial modulus.
    #[serde(default = "default_failure_ratio")]
    pub failure_modulus_ratio: f64,
    /// Collapse when the peak deflection exceeds this multiple of the initial one.
    #[serde(default = "default_collapse")]
    pub collapse_deflection_factor: f64,
}

fn default_min_ratio() -> f64 {
    0.1
}
fn default_warmup() -> u32 {
    3
}
fn default_jump_damage() -> f64 {
    0.02
}
fn default_max_jump() -> f64 {
    1e4
}
fn default_true() -> bool {
    true
}
fn default_failure_ratio() -> f64 {
    0.5
}
fn default_collapse() -> f64 {
    5.0
}

/// The fatigue extension's parameters (cyclic scenes).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueSection {
    /// Use the fatigue extension; false runs the plain damage–plasticity law under cycles.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Paris coefficient C (ΔK in Pa·√m, length in m, per cycle).
    pub paris_c: f64,
    /// Paris exponent m.
    pub paris_m: f64,
    /// Fatigue criterion ω.
    pub omega: f64,
}

/// The test section, tagged by `kind`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TestSection {
    /// Monotonic four-point bending.
    Monotonic(MonotonicSection),
    /// Cyclic four-point bending.
    Cyclic(CyclicSection),
}

impl TestSection {
    /// Scales the spans by `factor` (the roller radius stays).
    pub fn scale_spans(&mut self, factor: f64) {
        match self {
            TestSection::Monotonic(t) => {
                t.span_mm *= factor;
                t.loading_span_mm *= factor;
            }
            TestSection::Cyclic(t) => {
                t.span_mm *= factor;
                t.loading_span_mm *= factor;
            }
        }
    }

    /// Support span, loading span and roller radius (mm).
    pub fn rig_mm(&self) -> (f64, f64, f64) {
        match self {
            TestSection::Monotonic(t) => (t.span_mm, t.loading_span_mm, t.roller_radius_mm),
            TestSection::Cyclic(t) => (t.span_mm, t.loading_span_mm, t.roller_radius_mm),
        }
    }
}

/// Numerical settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsSection {
    /// Time step as a fraction of the critical step 2/ω_max.
    #[serde(default = "default_dt_factor")]
    pub time_step_factor: f64,
    /// Cundall local damping coefficient.
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// Uniform density scaling factor (1 = none), reported in the summary.
    #[serde(default = "one")]
    pub density_scale: f64,
    /// Selective mass scaling (0 = none): discs smaller than this diameter get the mass of a
    /// disc of this diameter, which lifts the time step the filler discs set. The added mass
    /// is reported in the summary.
    #[serde(default)]
    pub mass_floor_diameter_mm: f64,
    /// Threads (0 = all cores).
    #[serde(default)]
    pub threads: usize,
    /// Record the load–deflection curve every this many steps.
    #[serde(default = "default_record")]
    pub record_every: u64,
    /// Track the energy balance and report it in `summary.json` (costs a little per step).
    #[serde(default)]
    pub energy_balance: bool,
}

fn default_dt_factor() -> f64 {
    0.5
}
fn default_damping() -> f64 {
    0.7
}
fn default_record() -> u64 {
    100
}

impl Default for NumericsSection {
    fn default() -> Self {
        Self {
            time_step_factor: default_dt_factor(),
            damping: default_damping(),
            density_scale: 1.0,
            mass_floor_diameter_mm: 0.0,
            threads: 0,
            record_every: default_record(),
            energy_balance: false,
        }
    }
}

/// Which outputs to produce; a run computes only what they need.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsSection {
    /// `curve.csv`.
    #[serde(default = "yes")]
    pub curve: bool,
    /// `report.svg` (flexural stress–strain curve).
    #[serde(default = "yes")]
    pub report_svg: bool,
    /// `cracks.svg` (beam with broken bonds).
    #[serde(default = "yes")]
    pub cracks_svg: bool,
    /// VTK files of the beam (`beam_<step>.vtk`: discs with radius, velocity and damage,
    /// bonds with D and failure mode), readable by ParaView. Cyclic tests write the last
    /// state only.
    #[serde(default)]
    pub vtk: bool,
    /// With `vtk`: also every this many steps (0: only the last step).
    #[serde(default)]
    pub vtk_every_steps: u64,
}

fn yes() -> bool {
    true
}

impl Default for OutputsSection {
    fn default() -> Self {
        Self {
            curve: true,
            report_svg: true,
            cracks_svg: true,
            vtk: false,
            vtk_every_steps: 0,
        }
    }
}

/// The scene file as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Specimen.
    pub specimen: SpecimenSection,
    /// Material.
    pub material: MaterialSection,
    /// Test.
    pub test: TestSection,
    /// Fatigue extension (cyclic scenes).
    #[serde(default)]
    pub fatigue: Option<FatigueSection>,
    /// Numerics.
    #[serde(default)]
    pub numerics: NumericsSection,
    /// Outputs.
    #[serde(default)]
    pub outputs: OutputsSection,
    /// Fidelity preset, applied after validation (see [`super::fidelity`]).
    #[serde(default)]
    pub fidelity: super::fidelity::FidelitySection,
}

/// A TOML parse error as an input error: the file, the line of the offending span, the key
/// written there (or `what` if none) and the parser's message.
pub fn toml_error(e: &toml::de::Error, text: &str, file: &str, what: &str) -> InputError {
    let line = e
        .span()
        .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    let key = e
        .span()
        .map(|s| text[s].trim().to_string())
        .unwrap_or_default();
    InputError {
        file: file.into(),
        line,
        field: if key.is_empty() { what.into() } else { key },
        value: "as written".into(),
        allowed: e.message().trim().to_string(),
    }
}

/// A validated scene with the grading loaded.
#[derive(Debug, Clone)]
pub struct Scene {
    /// What the file said.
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
        validate(&file, text, &name)?;
        let mut file = file;
        if let Some(p) = file.fidelity.preset {
            p.apply(&mut file);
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

    /// Applies a fidelity preset (over the scene's settings, and over its own preset).
    pub fn with_preset(mut self, p: super::fidelity::Preset) -> Self {
        // Undo the roller-speed multiplier of a preset the file already applied.
        if let Some(old) = self.file.fidelity.preset {
            let k = 1.0 / old.settings().roller_speed_multiplier;
            match &mut self.file.test {
                TestSection::Monotonic(t) => t.roller_speed_mm_s *= k,
                TestSection::Cyclic(t) => t.ultimate_roller_speed_mm_s *= k,
            }
        }
        self.file.fidelity.preset = Some(p);
        p.apply(&mut self.file);
        self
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

    /// Bond parameters in SI (validated at load, so this cannot fail).
    pub fn cohesive_params(&self) -> CohesiveParams {
        material_params(&self.file.material).expect("validated at load")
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

/// Line of `key =` inside `[section]` (or a dotted section such as `test`).
fn find_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            current = line
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            continue;
        }
        if current == section
            && let Some((lhs, _)) = line.split_once('=')
            && lhs.trim() == key
        {
            return Some(k + 1);
        }
    }
    None
}

struct Checker<'a> {
    text: &'a str,
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, section: &str, key: &str, value: String, allowed: &str) -> InputError {
        InputError {
            file: self.file.to_string(),
            line: find_line(self.text, section, key),
            field: format!("{section}.{key}"),
            value,
            allowed: allowed.to_string(),
        }
    }

    /// Open interval (lo, hi); `hi = INFINITY` for "> lo".
    fn open(&self, section: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), InputError> {
        if v.is_finite() && v > lo && v < hi {
            return Ok(());
        }
        let allowed = if hi.is_infinite() {
            format!("must be > {lo}")
        } else {
            format!("must be in ({lo}, {hi})")
        };
        Err(self.err(section, key, format!("{v:?}"), &allowed))
    }

    /// Half-open interval [lo, hi).
    fn from(&self, section: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), InputError> {
        if v.is_finite() && v >= lo && v < hi {
            return Ok(());
        }
        Err(self.err(
            section,
            key,
            format!("{v:?}"),
            &format!("must be in [{lo}, {hi})"),
        ))
    }
}

/// Most discs a specimen may have: an upper estimate beyond this (a filler far finer than
/// the beam) is refused at load rather than left to exhaust memory while packing.
pub const MAX_DISCS: f64 = 2.0e6;

/// Checks a scene that was built or edited in memory against the loader's rules (errors name
/// the field, without a line).
pub fn validate_file(f: &SceneFile, file: &str) -> Result<(), InputError> {
    validate(f, "", file)
}

fn validate(f: &SceneFile, text: &str, file: &str) -> Result<(), InputError> {
    let c = Checker { text, file };
    let s = &f.specimen;
    let inf = f64::INFINITY;
    c.open("specimen", "length_mm", s.length_mm, 0.0, inf)?;
    c.open("specimen", "depth_mm", s.depth_mm, 0.0, inf)?;
    c.open("specimen", "thickness_mm", s.thickness_mm, 0.0, inf)?;
    c.open(
        "specimen",
        "filler_diameter_mm",
        s.filler_diameter_mm,
        0.0,
        inf,
    )?;
    c.open("specimen", "max_diameter_mm", s.max_diameter_mm, 0.0, inf)?;
    if s.max_diameter_mm < s.filler_diameter_mm {
        return Err(c.err(
            "specimen",
            "max_diameter_mm",
            format!("{}", s.max_diameter_mm),
            &format!("must be ≥ filler_diameter_mm = {}", s.filler_diameter_mm),
        ));
    }
    if s.max_diameter_mm > 0.5 * s.depth_mm.min(s.length_mm) {
        return Err(c.err(
            "specimen",
            "max_diameter_mm",
            format!("{}", s.max_diameter_mm),
            &format!("must be ≤ half the beam depth ({} mm)", 0.5 * s.depth_mm),
        ));
    }
    c.open("specimen", "porosity", s.porosity, 0.0, 0.5)?;
    // Every disc is at least the filler: the solid area over a filler disc's bounds the count.
    let discs = (1.0 - s.porosity) * s.length_mm * s.depth_mm
        / (0.25 * std::f64::consts::PI * s.filler_diameter_mm.powi(2));
    if discs > MAX_DISCS {
        return Err(c.err(
            "specimen",
            "filler_diameter_mm",
            format!("{}", s.filler_diameter_mm),
            &format!(
                "gives up to {discs:.2e} discs in this beam; at most {MAX_DISCS:.0e} are \
                 allowed (a filler diameter ≥ {:.3} mm)",
                ((1.0 - s.porosity) * s.length_mm * s.depth_mm
                    / (0.25 * std::f64::consts::PI * MAX_DISCS))
                    .sqrt()
            ),
        ));
    }
    c.open(
        "specimen",
        "overlap_tolerance",
        s.overlap_tolerance,
        0.0,
        0.2,
    )?;
    c.open("specimen", "bond_gap_ratio", s.bond_gap_ratio, 0.0, 1.0)?;

    let m = &f.material;
    c.open(
        "material",
        "contact_modulus_gpa",
        m.contact_modulus_gpa,
        0.0,
        inf,
    )?;
    c.open("material", "stiffness_ratio", m.stiffness_ratio, 0.0, inf)?;
    c.open(
        "material",
        "tensile_strength_kpa",
        m.tensile_strength_kpa,
        0.0,
        inf,
    )?;
    c.open("material", "cohesion_kpa", m.cohesion_kpa, 0.0, inf)?;
    c.open(
        "material",
        "softening_normal_mm",
        m.softening_normal_mm,
        0.0,
        inf,
    )?;
    c.open(
        "material",
        "softening_shear_mm",
        m.softening_shear_mm,
        0.0,
        inf,
    )?;
    c.from(
        "material",
        "friction_angle_deg",
        m.friction_angle_deg,
        0.0,
        90.0,
    )?;
    c.open(
        "material",
        "dilation_angle_deg",
        m.dilation_angle_deg,
        0.0,
        90.0,
    )?;
    c.open(
        "material",
        "bulk_density_kg_m3",
        m.bulk_density_kg_m3,
        0.0,
        inf,
    )?;
    c.open("material", "bond_width_ratio", m.bond_width_ratio, 0.0, inf)?;
    let limit = m.tensile_strength_kpa * m.friction_angle_deg.to_radians().tan();
    if m.cohesion_kpa <= limit {
        return Err(c.err(
            "material",
            "cohesion_kpa",
            format!("{}", m.cohesion_kpa),
            &format!("must exceed tensile_strength_kpa × tan(friction_angle_deg) = {limit:.4}"),
        ));
    }

    match &f.test {
        TestSection::Cyclic(t) => {
            let sec = "test";
            c.open(sec, "span_mm", t.span_mm, 0.0, s.length_mm)?;
            c.open(sec, "loading_span_mm", t.loading_span_mm, 0.0, t.span_mm)?;
            c.open(sec, "roller_radius_mm", t.roller_radius_mm, 0.0, inf)?;
            c.open(sec, "stress_ratio", t.stress_ratio, 0.0, 1.2 + 1e-12)?;
            if let Some(p) = t.ultimate_load_n {
                c.open(sec, "ultimate_load_n", p, 0.0, inf)?;
            }
            c.open(
                sec,
                "ultimate_roller_speed_mm_s",
                t.ultimate_roller_speed_mm_s,
                0.0,
                inf,
            )?;
            c.from(sec, "min_load_ratio", t.min_load_ratio, 0.0, 1.0)?;
            c.open(sec, "period_ms", t.period_ms, 0.0, inf)?;
            c.open(sec, "max_cycles", t.max_cycles, 0.0, inf)?;
            c.from(sec, "jump_damage", t.jump_damage, 0.0, 1.0)?;
            c.from(sec, "max_jump", t.max_jump, 1.0, inf)?;
            c.open(
                sec,
                "failure_modulus_ratio",
                t.failure_modulus_ratio,
                0.0,
                1.0,
            )?;
            c.open(
                sec,
                "collapse_deflection_factor",
                t.collapse_deflection_factor,
                1.0,
                inf,
            )?;
            match &f.fatigue {
                None => {
                    return Err(InputError {
                        file: file.to_string(),
                        line: None,
                        field: "fatigue".into(),
                        value: "missing".into(),
                        allowed:
                            "a cyclic scene needs a [fatigue] section (paris_c, paris_m, omega)"
                                .into(),
                    });
                }
                Some(fs) => {
                    c.from("fatigue", "paris_c", fs.paris_c, 0.0, inf)?;
                    c.open("fatigue", "paris_m", fs.paris_m, 0.0, inf)?;
                    c.open("fatigue", "omega", fs.omega, 0.0, 1.0)?;
                }
            }
        }
        TestSection::Monotonic(t) => {
            let sec = "test";
            c.open(sec, "span_mm", t.span_mm, 0.0, s.length_mm)?;
            c.open(sec, "loading_span_mm", t.loading_span_mm, 0.0, t.span_mm)?;
            c.open(sec, "roller_radius_mm", t.roller_radius_mm, 0.0, inf)?;
            c.open(sec, "roller_speed_mm_s", t.roller_speed_mm_s, 0.0, inf)?;
            c.from(sec, "ramp_ms", t.ramp_ms, 0.0, inf)?;
            c.open(sec, "stop_load_ratio", t.stop_load_ratio, 0.0, 1.0)?;
            c.open(sec, "max_deflection_mm", t.max_deflection_mm, 0.0, inf)?;
        }
    }

    let n = &f.numerics;
    c.open("numerics", "time_step_factor", n.time_step_factor, 0.0, inf)?;
    c.from("numerics", "damping", n.damping, 0.0, 1.0)?;
    c.open("numerics", "density_scale", n.density_scale, 0.0, inf)?;
    c.from(
        "numerics",
        "mass_floor_diameter_mm",
        n.mass_floor_diameter_mm,
        0.0,
        s.max_diameter_mm,
    )?;
    if n.record_every == 0 {
        return Err(c.err("numerics", "record_every", "0".into(), "must be ≥ 1"));
    }
    Ok(())
}
