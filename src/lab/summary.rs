//! `summary.json` of a run: the scalar results with units in their names.

use serde::Serialize;

use super::{CyclicEnd, JumpLimit, StopReason};
use crate::solver::energy::EnergyBalance;
use crate::solver::{NoEquilibrium, StaticStats};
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
    pub stop_reason: StopReason,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock time (s).
    pub wall_s: f64,
    /// Energy balance at the end of the test, if `numerics.energy_balance` asked for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_balance: Option<EnergyBalance>,
    /// `explicit` or `quasi_static` (`[numerics] solver`).
    pub solver: &'static str,
    /// How the quasi-static driver went (absent for explicit tests).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quasi_static: Option<MonotonicStaticReport>,
}

/// The quasi-static driver's part of a monotonic `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MonotonicStaticReport {
    /// Loading-roller displacement per static step (mm).
    pub step_mm: f64,
    /// Residual tolerance (relative to the load).
    pub tolerance: f64,
    /// Displacement steps solved as static equilibria.
    pub solved_steps: u64,
    /// Steps held by explicit dynamics through a snap before the static solver settled them.
    pub explicit_holds: u64,
    /// Explicit time steps of those holds.
    pub explicit_hold_steps: u64,
    /// Where the test went on by explicit dynamics to its end: `null` when it stayed static.
    pub handover: Option<HandoverReport>,
    /// The static solver's work counters.
    pub stats: StaticStats,
}

/// Where a quasi-static monotonic test handed over to explicit dynamics.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct HandoverReport {
    /// Mid-span deflection at the handover (mm).
    pub deflection_mm: f64,
    /// Load at the last static state (N).
    pub load_n: f64,
    /// The load at the handover as a fraction of the peak so far.
    pub load_to_peak: f64,
    /// What the static solver reported.
    pub reason: NoEquilibrium,
}

/// Where a quasi-static cyclic test handed its remaining cycles to explicit dynamics
/// ([`super::cyclic::CyclicHandover`]).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CyclicHandoverReport {
    /// Cycle count N of the cycle the static solver could not finish.
    pub cycle: f64,
    /// The load step it found no equilibrium at (N).
    pub load_n: f64,
    /// The largest mid-span deflection by then, over the first cycle's peak deflection
    /// (`null` for a handover at seating, cycle 0).
    pub deflection_ratio: f64,
    /// What the static solver reported after the hold.
    pub reason: NoEquilibrium,
}

/// `summary.json` of a cyclic run (units in the names).
#[derive(Debug, Clone, Serialize)]
pub struct CyclicSummary {
    /// Scene file.
    pub scene: String,
    /// Packing seed.
    pub seed: u64,
    /// Cycles to failure (first of modulus drop and collapse), or the count at runout.
    pub cycles_to_failure: f64,
    /// True if the beam failed before `max_cycles`.
    pub failed: bool,
    /// True if it did not.
    pub runout: bool,
    /// `modulus_drop`, `collapse` or `runout`.
    pub failure_mode: CyclicEnd,
    /// Cycle at which the modulus reached the failure fraction, if it did.
    pub cycles_to_modulus_drop: Option<f64>,
    /// Cycle at which the beam collapsed, if it did.
    pub cycles_to_collapse: Option<f64>,
    /// Flexural modulus of the first explicit cycle after warm-up (MPa).
    pub initial_modulus_mpa: f64,
    /// Cycle from which no bond tired or yielded any more, if the beam shook down; the test
    /// then ends as a runout without simulating the identical remaining cycles.
    pub shakedown_cycle: Option<f64>,
    /// SR = P_max / P_ult.
    pub stress_ratio: f64,
    /// P_ult (N) and where it came from.
    pub ultimate_load_n: f64,
    /// `measured_same_packing` or `given`.
    pub ultimate_load_source: &'static str,
    /// P_max (N).
    pub peak_load_n: f64,
    /// Explicit (simulated) cycles.
    pub explicit_cycles: usize,
    /// How many explicit cycles each cap ended (what set the jump after them; `settling`
    /// and `none` are ΔN = 1): where the cost of a jumping run goes.
    pub jump_limits: std::collections::BTreeMap<JumpLimit, usize>,
    /// True if the fatigue extension was on.
    pub fatigue_enabled: bool,
    /// Discs.
    pub particles: usize,
    /// Bonds.
    pub bonds: usize,
    /// Bonds broken at the end.
    pub broken_bonds: usize,
    /// Steps of the cyclic test.
    pub steps: u64,
    /// Time step (s).
    pub time_step_s: f64,
    /// Mass added by selective mass scaling (`mass_floor_diameter_mm`), as a fraction of the
    /// beam's mass (0 = none).
    pub added_mass_fraction: f64,
    /// Worker threads.
    pub threads: usize,
    /// The solver of the load cycles: `explicit` or `quasi_static`.
    pub solver: &'static str,
    /// The model form of the fatigue law.
    pub fatigue_form: crate::solver::FatigueForm,
    /// The Paris coefficient C of the run (ΔK in Pa·√m, rate per cycle; 0 with the
    /// extension off).
    pub paris_c: f64,
    /// The Paris exponent m.
    pub paris_m: f64,
    /// The fatigue criterion ω.
    pub omega: f64,
    /// The seed's fatigue behaviours measured on this test: failure, stages, cracks.
    pub behaviour: super::FatigueBehaviour,
    /// Settings and work of the quasi-static solver, when it solved the cycles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quasi_static: Option<StaticReport>,
    /// Wall-clock time including the P_ult test (s).
    pub wall_s: f64,
}

/// The quasi-static solver's part of a cyclic `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct StaticReport {
    /// Load steps on each half of a cycle.
    pub increments_per_half_cycle: u32,
    /// Residual tolerance (fraction of the load).
    pub tolerance: f64,
    /// Work counters (increments, iterations, factorisations, ...).
    pub stats: StaticStats,
    /// Why no equilibrium was found at some load step, if that happened.
    pub no_equilibrium: Option<NoEquilibrium>,
    /// Where the test went on by explicit cycles: `null` when it stayed static.
    pub handover: Option<CyclicHandoverReport>,
    /// Load steps the static solver could not solve alone, settled by an explicit hold.
    pub explicit_holds: u64,
    /// Explicit time steps of those holds.
    pub explicit_hold_steps: u64,
}
