//! Virtual laboratory tests: the four-point-bending rig, data reduction and the test drivers.

pub mod census;
pub mod crack_path;
pub mod cracks;
pub mod cyclic;
pub mod four_point;
pub mod guard;
pub mod hold;
pub mod jump;
pub mod monotonic;
pub mod picture;
pub mod pipeline;
pub mod preflight;
pub mod reduction;
pub mod snapshot;
pub mod stages;
pub mod summary;

pub use census::BondCensus;
pub use cracks::{Crack, CrackMode, cracks};
pub use cyclic::{
    CycleDriver, CycleRecord, CyclicEnd, CyclicHandover, CyclicProgram, CyclicResult, JumpLimit,
    run_cyclic,
};
pub use four_point::{Gauges, Rig};
pub use monotonic::{
    CurvePoint, Handover, MonotonicDriver, MonotonicProgram, MonotonicResult, StaticPath,
    StopReason, run_monotonic,
};
pub use picture::BeamPicture;
pub use pipeline::{
    CyclicRun, MonotonicRun, cyclic_static_settings, run_cyclic_scene, run_cyclic_scene_with,
    run_grid, run_monotonic_scene, run_sn, ultimate_load,
};
pub use preflight::preflight;
pub use reduction::BeamDims;
pub use snapshot::Snapshot;
pub use stages::{CrackRecord, CrackState, FatigueBehaviour, StageFit};
pub use summary::{
    CyclicHandoverReport, CyclicSummary, HandoverReport, MonotonicStaticReport, MonotonicSummary,
    StaticReport,
};

use crate::error::{Error, Result, SimFailure};
use crate::scene::{Scene, SolverChoice, TestSection};
use crate::solver::{BondLaw, Numerics, Particles, Solver, StaticSettings};
use crate::specimen::{SpecimenStats, generate};

/// A specimen installed in the rig, ready to test.
#[derive(Debug)]
pub struct Prepared<L: BondLaw> {
    /// The solver with discs, bonds and rollers.
    pub solver: Solver<L>,
    /// Rig geometry.
    pub rig: Rig,
    /// Deflection gauges.
    pub gauges: Gauges,
    /// Specimen statistics.
    pub stats: SpecimenStats,
    /// Critical time step 2/ω_max (s) before the safety factor.
    pub critical_time_step: f64,
    /// Mass added by selective mass scaling, as a fraction of the beam's mass (0 = none).
    pub added_mass_fraction: f64,
}

/// Packs and bonds the scene's specimen, installs it in the four-point rig and sets the time
/// step to `time_step_factor × critical`.
pub fn prepare<L: BondLaw>(scene: &Scene, law: L) -> Result<Prepared<L>> {
    let f = &scene.file;
    let spec = scene.packing_spec();
    let specimen = generate(&spec, f.specimen.bond_gap_ratio)?;
    let thickness = f.specimen.thickness_mm * 1e-3;
    let density =
        f.material.bulk_density_kg_m3 / (1.0 - specimen.stats.porosity) * f.numerics.density_scale;
    let pk = &specimen.packing;
    let mut particles = Particles::from_discs(&pk.x, &pk.y, &pk.r, density, thickness);
    let added_mass = particles.floor_mass(0.5e-3 * f.numerics.mass_floor_diameter_mm);
    let numerics = scene_numerics(scene);
    let mut solver = Solver::new(law, particles, &specimen.bonds, numerics);
    let (span, loading_span, roller_radius) = f.test.rig_mm();
    let rig = Rig {
        length: f.specimen.length_mm * 1e-3,
        depth: f.specimen.depth_mm * 1e-3,
        width: thickness,
        span: span * 1e-3,
        loading_span: loading_span * 1e-3,
        roller_radius: roller_radius * 1e-3,
    };
    four_point::install_rollers(&mut solver, &rig);
    let critical = solver.critical_time_step();
    solver.numerics.dt = f.numerics.time_step_factor * critical;
    let gauges = Gauges::new(&solver.particles, &rig);
    if !gauges.is_complete() {
        return Err(Error::sim(
            SimFailure::NoContactNetwork,
            "no discs near mid-depth at mid-span or above a support to measure the deflection",
        ));
    }
    Ok(Prepared {
        solver,
        rig,
        gauges,
        stats: specimen.stats,
        critical_time_step: critical,
        added_mass_fraction: added_mass,
    })
}

/// The solver settings a scene gives (the time step is set later, from the critical one).
pub fn scene_numerics(scene: &Scene) -> Numerics {
    let f = &scene.file;
    Numerics {
        damping: f.numerics.damping,
        dt: 0.0,
        thickness: f.specimen.thickness_mm * 1e-3,
        bond_width_ratio: f.material.bond_width_ratio,
        bond_bending: f.material.bond_bending,
    }
}

/// The loading programme of a monotonic scene, in SI. For a cyclic scene, the monotonic test
/// that measures P_ult: it only needs the peak, so it stops at 90 % of the peak after it.
pub fn monotonic_program(scene: &Scene) -> MonotonicProgram {
    match &scene.file.test {
        TestSection::Monotonic(t) => MonotonicProgram {
            roller_speed: t.roller_speed_mm_s * scene.roller_speed_multiplier() * 1e-3,
            ramp: t.ramp_ms * 1e-3,
            stop_load_ratio: t.stop_load_ratio,
            max_deflection: t.max_deflection_mm * 1e-3,
            record_every: scene.file.numerics.record_every,
            snapshot_every: if scene.file.outputs.vtk {
                scene.file.outputs.vtk_every_steps
            } else {
                0
            },
            snapshot_last: scene.file.outputs.vtk,
            driver: monotonic_driver(scene),
        },
        TestSection::Cyclic(t) => MonotonicProgram {
            roller_speed: t.ultimate_roller_speed_mm_s * scene.roller_speed_multiplier() * 1e-3,
            ramp: 1e-3,
            stop_load_ratio: 0.9,
            max_deflection: 0.2 * scene.file.specimen.depth_mm * 1e-3,
            record_every: scene.file.numerics.record_every,
            snapshot_every: 0,
            snapshot_last: false,
            driver: monotonic_driver(scene),
        },
    }
}

/// The monotonic driver of a monotonic scene, as its `[numerics] solver` chooses. The P_ult
/// test of a cyclic scene stays explicit: on the full-size beam it takes 88 s explicit and
/// 233 s quasi-static (`docs/quasi_static.md`).
fn monotonic_driver(scene: &Scene) -> MonotonicDriver {
    let n = &scene.file.numerics;
    let implicit = n.static_snaps == crate::scene::SnapSolver::Implicit;
    match (&scene.file.test, n.solver) {
        (TestSection::Monotonic(_), SolverChoice::QuasiStatic) => MonotonicDriver::QuasiStatic {
            settings: StaticSettings {
                tolerance: n.static_monotonic_tolerance,
                // Where a few relaxation steps do not settle a step, the explicit hold does.
                // With the implicit dynamics, a step that does not converge goes to them at
                // once; else a few relaxation steps, then the explicit hold.
                relaxation_steps: if implicit { 0 } else { 30 },
                max_cutbacks: 2,
                ..StaticSettings::default()
            },
            implicit_snaps: implicit,
        },
        _ => MonotonicDriver::Explicit,
    }
}
