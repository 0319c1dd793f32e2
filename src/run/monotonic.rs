//! The monotonic pipeline.

use std::path::Path;
use std::time::Instant;

use crate::error::Result;
use crate::io::output::{MonotonicSummary, OutputDir, write_curve, write_json};
use crate::io::scene::Scene;
use crate::lab::{self, Crack, MonotonicResult, Prepared, cracks, run_monotonic};
use crate::report::cracks_svg::BeamPicture;
use crate::report::{write_cracks_svg, write_stress_strain_svg};
use crate::solver::{DamagePlastic, Solver};

/// Everything a monotonic run produced.
#[derive(Debug)]
pub struct MonotonicRun {
    /// Scalar summary (what `summary.json` holds).
    pub summary: MonotonicSummary,
    /// The test result with its curve.
    pub result: MonotonicResult,
    /// Broken bonds, only if the scene asked for the crack picture.
    pub cracks: Option<Vec<Crack>>,
    /// Rig geometry.
    pub rig: lab::Rig,
    /// The parallel decomposition of the solver's step at the end of the test.
    pub parallel_tasks: crate::solver::ParallelTasks,
    picture: Option<BeamPicture>,
}

/// Runs a monotonic scene on the current rayon pool. `progress` gets the fraction done.
pub fn run_monotonic_scene(scene: &Scene, progress: &mut dyn FnMut(f64)) -> Result<MonotonicRun> {
    let start = Instant::now();
    let law = DamagePlastic {
        params: scene.cohesive_params(),
    };
    let Prepared {
        mut solver,
        rig,
        gauges,
        stats,
        critical_time_step,
        added_mass_fraction,
    } = lab::prepare(scene, law)?;
    let program = lab::monotonic_program(scene);
    if scene.file.numerics.energy_balance {
        solver.energy = Some(Default::default());
    }
    let result = run_monotonic(&mut solver, &rig, &gauges, &program, progress)?;
    let want_cracks = scene.file.outputs.cracks_svg;
    let crack_list = want_cracks.then(|| cracks(&solver));
    let picture = crack_list
        .as_ref()
        .map(|c| picture(&solver, &rig, c.clone()));
    let peak = result.curve.get(result.peak_index);
    let summary = MonotonicSummary {
        scene: scene.path.display().to_string(),
        seed: scene.file.specimen.seed,
        flexural_strength_mpa: result.flexural_strength * 1e-6,
        flexural_modulus_mpa: result.flexural_modulus * 1e-6,
        strain_at_peak: result.strain_at_peak,
        peak_load_n: result.peak_load,
        deflection_at_peak_mm: peak.map_or(0.0, |p| p.deflection * 1e3),
        particles: stats.particles,
        bonds: stats.bonds,
        broken_bonds: solver.broken_bonds(),
        porosity: stats.porosity,
        coordination_number: stats.coordination,
        removed_discs: stats.removed_discs,
        max_overlap_ratio: stats.max_overlap_ratio,
        size_classes: stats.classes.clone(),
        steps: result.steps,
        time_step_s: solver.numerics.dt,
        critical_time_step_s: critical_time_step,
        density_scale: scene.file.numerics.density_scale,
        added_mass_fraction,
        kinetic_to_strain_energy_at_peak: result.kinetic_to_strain_at_peak,
        stop_reason: result.stop_reason,
        threads: rayon::current_num_threads(),
        wall_s: start.elapsed().as_secs_f64(),
        energy_balance: solver.energy_balance(),
    };
    Ok(MonotonicRun {
        parallel_tasks: solver.parallel_tasks(),
        summary,
        result,
        cracks: crack_list,
        rig,
        picture,
    })
}

pub(crate) fn picture<L: crate::solver::BondLaw>(
    s: &Solver<L>,
    rig: &lab::Rig,
    cracks: Vec<Crack>,
) -> BeamPicture {
    let p = &s.particles;
    BeamPicture {
        discs: (0..p.len())
            .map(|k| (p.x[k], p.y[k], p.radius[k]))
            .collect(),
        rollers: s.rollers.iter().map(|r| (r.x, r.y, r.radius)).collect(),
        cracks,
        length: rig.length,
        depth: rig.depth,
    }
}

/// Writes the run's files into `out` (atomically: all or nothing).
pub fn write_monotonic_outputs(run: &MonotonicRun, scene: &Scene, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    let dims = run.rig.dims();
    let o = &scene.file.outputs;
    write_json(&dir.file("summary.json"), &run.summary)?;
    if o.curve {
        write_curve(&dir.file("curve.csv"), &run.result.curve, &dims)?;
    }
    let name = scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if o.report_svg {
        let title = format!(
            "Monotonic four-point bending — {name}, seed {}",
            run.summary.seed
        );
        write_stress_strain_svg(&dir.file("report.svg"), &run.result, &dims, &title)?;
    }
    if o.vtk {
        crate::io::vtk::write_snapshots(dir.path(), &run.result.snapshots)?;
    }
    if let Some(pic) = &run.picture {
        let title = format!(
            "Cracks at the end of the test — {name}, seed {}: {} cracked, {} broken bonds",
            run.summary.seed,
            pic.cracks.len(),
            run.summary.broken_bonds
        );
        write_cracks_svg(&dir.file("cracks.svg"), pic, &title)?;
    }
    dir.commit()?;
    Ok(())
}
