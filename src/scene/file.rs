//! The scene file's sections as written (TOML, scene-file units: `span_mm`,
//! `tensile_strength_kpa`, …), with their defaults. Unknown keys are rejected.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::preset::Preset;
use crate::solver::{
    FatigueCriterion, FatigueDisplacement, FatigueForm, StressIntensity, YieldCycles,
};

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
    /// Damage, as a fraction of `jump_damage`, that a tiring bond may accumulate past a
    /// crossing of its yield surface or of ω extrapolated from its measured level trend
    /// before that crossing ends a jump (0 ≤ slack < 10; default 1e-5).
    #[serde(default = "default_crossing_slack")]
    pub jump_crossing_slack: f64,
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
/// The default `jump_crossing_slack` (see the cyclic driver's jump policy).
pub const DEFAULT_CROSSING_SLACK: f64 = 1e-5;

fn default_crossing_slack() -> f64 {
    DEFAULT_CROSSING_SLACK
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
    /// How the stress-intensity range is formed: `nominal`, `effective` (ligament stress),
    /// `crack_length` or `transition` (nominal, then effective past `transition_damage`;
    /// docs/fatigue_law.md).
    #[serde(default)]
    pub stress_intensity: StressIntensity,
    /// What fatigue damage does to a bond's displacements: `flow`, `damage_only` or
    /// `force_preserving`.
    #[serde(default)]
    pub displacement: FatigueDisplacement,
    /// Where the fatigue criterion lies: `fixed` (r ≥ ω) or `evolving` (r ≥ ω (1 − D_f)).
    #[serde(default)]
    pub criterion: FatigueCriterion,
    /// What a cycle that reaches the yield surface does: `plastic` (the seed's shift factor:
    /// plastic damage only) or `plastic_and_fatigue` (the Paris increment as well).
    #[serde(default)]
    pub yield_cycles: YieldCycles,
    /// Initial crack length as a fraction of the bond width, for `crack_length` (0–1).
    #[serde(default = "default_initial_crack")]
    pub initial_crack: f64,
    /// Damage at which `transition` turns from the nominal to the effective ΔK (0–1).
    #[serde(default = "default_transition_damage")]
    pub transition_damage: f64,
}

fn default_initial_crack() -> f64 {
    FatigueForm::default().initial_crack
}

fn default_transition_damage() -> f64 {
    FatigueForm::default().transition_damage
}

impl FatigueSection {
    /// The model form of the fatigue law this section selects.
    pub fn form(&self) -> FatigueForm {
        FatigueForm {
            stress_intensity: self.stress_intensity,
            displacement: self.displacement,
            criterion: self.criterion,
            yield_cycles: self.yield_cycles,
            initial_crack: self.initial_crack,
            transition_damage: self.transition_damage,
        }
    }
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
    /// How tests are solved: `explicit` dynamics (the default) or `quasi_static` equilibrium
    /// at load steps (cyclic tests) and displacement steps (monotonic scenes; the P_ult test
    /// of a cyclic scene stays explicit, which is faster there).
    #[serde(default)]
    pub solver: SolverChoice,
    /// With `solver = "quasi_static"`: load steps on each half of a load cycle.
    #[serde(default = "default_static_increments")]
    pub static_increments: u32,
    /// With `solver = "quasi_static"`: equilibrium when the residual force norm falls to
    /// this fraction of the load.
    #[serde(default = "default_static_tolerance")]
    pub static_tolerance: f64,
    /// With `solver = "quasi_static"` in a monotonic scene: equilibrium when the residual
    /// force norm falls to this fraction of the load.
    #[serde(default = "default_static_monotonic_tolerance")]
    pub static_monotonic_tolerance: f64,
    /// With `solver = "quasi_static"`: how a load step without a static equilibrium next to
    /// the last one (a snap) is gone through: `implicit` dynamics on the static solver's own
    /// factor (the default), with the explicit hold as the fallback, or the `explicit` hold
    /// alone.
    #[serde(default)]
    pub static_snaps: SnapSolver,
}

/// How the quasi-static solver goes through a snap.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SnapSolver {
    /// Implicit (Newmark) dynamics with lumped masses on the sparse Cholesky factor; the
    /// explicit hold where they do not settle.
    #[default]
    Implicit,
    /// Explicit dynamics under the load servo (the hold), then static retries.
    Explicit,
}

/// The solver of a scene's tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverChoice {
    /// Explicit dynamics with local damping, the load over one period.
    #[default]
    Explicit,
    /// Static equilibrium at each load step (implicit, sparse Cholesky).
    QuasiStatic,
}

fn default_static_increments() -> u32 {
    4
}
fn default_static_tolerance() -> f64 {
    1e-5
}
fn default_static_monotonic_tolerance() -> f64 {
    1e-3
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
            solver: SolverChoice::default(),
            static_increments: default_static_increments(),
            static_tolerance: default_static_tolerance(),
            static_monotonic_tolerance: default_static_monotonic_tolerance(),
            static_snaps: SnapSolver::default(),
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
    /// Fidelity preset, applied after validation (see [`super::preset`]).
    #[serde(default)]
    pub fidelity: FidelitySection,
}

/// The optional `[fidelity]` section of a scene.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FidelitySection {
    /// A preset that overrides `numerics.time_step_factor`, `numerics.damping`, the roller
    /// speed (as a multiplier of the scene's) and the cyclic `jump_damage`.
    #[serde(default)]
    pub preset: Option<Preset>,
}

impl SceneFile {
    /// Overwrites the scene's numerical settings with a preset's. The roller speed stays
    /// as written: the lab multiplies it by [`super::preset::PresetSettings::roller_speed_multiplier`] of the
    /// scene's preset when it builds the loading programme.
    pub fn apply_preset(&mut self, preset: Preset) {
        let f = self;
        let p = preset.settings();
        f.numerics.time_step_factor = p.time_step_factor;
        f.numerics.damping = p.damping;
        if let TestSection::Cyclic(t) = &mut f.test {
            t.jump_damage = p.jump_damage;
        }
    }
}
