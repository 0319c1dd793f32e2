//! The cyclic (fatigue) pipeline.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::monotonic::picture;
use crate::error::{Error, Result};
use crate::io::output::{OutputDir, write_file, write_json};
use crate::io::scene::{Scene, TestSection};
use crate::lab::{
    self, CyclicEnd, CyclicProgram, CyclicResult, Prepared, cracks, run_cyclic, run_monotonic,
};
use crate::report::cracks_svg::BeamPicture;
use crate::report::{write_cracks_svg, write_degradation_svg};
use crate::solver::{DamagePlastic, DamagePlasticFatigue, FatigueParams};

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
    pub jump_limits: std::collections::BTreeMap<lab::JumpLimit, usize>,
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
    /// Wall-clock time including the P_ult test (s).
    pub wall_s: f64,
}

/// Everything a cyclic run produced.
#[derive(Debug)]
pub struct CyclicRun {
    /// Scalar summary.
    pub summary: CyclicSummary,
    /// The test result with its per-cycle records.
    pub result: CyclicResult,
    /// Rig geometry.
    pub rig: lab::Rig,
    picture: Option<BeamPicture>,
    /// The beam at the end of the test, if the scene asked for VTK output.
    pub snapshot: Option<crate::io::vtk::Snapshot>,
    /// The parallel decomposition of the solver's step at the end of the test.
    pub parallel_tasks: crate::solver::ParallelTasks,
}

/// Runs a cyclic scene on the current rayon pool.
pub fn run_cyclic_scene(scene: &Scene, progress: &mut dyn FnMut(f64)) -> Result<CyclicRun> {
    let start = Instant::now();
    let TestSection::Cyclic(t) = &scene.file.test else {
        return Err(Error::Other("run_cyclic_scene needs a cyclic scene".into()));
    };
    let fs = scene
        .file
        .fatigue
        .as_ref()
        .ok_or_else(|| Error::Other("cyclic scene without [fatigue]".into()))?;
    let params = scene.cohesive_params();
    // P_ult: given, or the peak of a monotonic test on the same packing (a virtual twin).
    let (p_ult, source, chord) = match t.ultimate_load_n {
        Some(p) => (p, "given", None),
        None => {
            let (p, k) = ultimate_load(scene)?;
            (p, "measured_same_packing", Some(k))
        }
    };
    let fatigue = FatigueParams {
        paris_c: if fs.enabled { fs.paris_c } else { 0.0 },
        paris_m: fs.paris_m,
        omega: fs.omega,
    };
    let Prepared {
        mut solver,
        rig,
        gauges,
        stats,
        added_mass_fraction,
        ..
    } = lab::prepare(scene, DamagePlasticFatigue { params, fatigue })?;
    // Load / roller-travel stiffness: the monotonic chord if measured, else beam theory
    // with E = 0.35 E0 (what the default packing gives); the servo re-measures it each cycle.
    let guess = chord.unwrap_or_else(|| {
        let i = rig.width * rig.depth.powi(3) / 12.0;
        1296.0 * 0.35 * params.contact_modulus * i / (23.0 * rig.span.powi(3))
    });
    let p_max = t.stress_ratio * p_ult;
    let prog = CyclicProgram {
        p_max,
        p_min: t.min_load_ratio * p_max,
        period: t.period_ms * 1e-3,
        warmup_cycles: t.warmup_cycles,
        max_cycles: t.max_cycles,
        jump_damage: t.jump_damage,
        max_jump: t.max_jump,
        resolve_omega: t.jump_resolve_omega,
        failure_modulus_ratio: t.failure_modulus_ratio,
        collapse_deflection_factor: t.collapse_deflection_factor,
        stiffness_guess: guess,
    };
    let result = run_cyclic(&mut solver, &rig, &gauges, &prog, progress)?;
    let pic = scene
        .file
        .outputs
        .cracks_svg
        .then(|| picture(&solver, &rig, cracks(&solver)));
    let summary = CyclicSummary {
        scene: scene.path.display().to_string(),
        seed: scene.file.specimen.seed,
        cycles_to_failure: result.cycles_to_failure,
        failed: result.end != CyclicEnd::Runout,
        runout: result.end == CyclicEnd::Runout,
        failure_mode: result.end,
        cycles_to_modulus_drop: result.cycles_to_modulus_drop,
        cycles_to_collapse: result.cycles_to_collapse,
        initial_modulus_mpa: result.initial_modulus * 1e-6,
        shakedown_cycle: result.shakedown_cycle,
        stress_ratio: t.stress_ratio,
        ultimate_load_n: p_ult,
        ultimate_load_source: source,
        peak_load_n: p_max,
        explicit_cycles: result.cycles.len(),
        jump_limits: result
            .cycles
            .iter()
            .fold(std::collections::BTreeMap::new(), |mut m, c| {
                *m.entry(c.limit).or_insert(0) += 1;
                m
            }),
        fatigue_enabled: fs.enabled,
        particles: stats.particles,
        bonds: stats.bonds,
        broken_bonds: solver.broken_bonds(),
        steps: result.steps,
        time_step_s: solver.numerics.dt,
        added_mass_fraction,
        threads: rayon::current_num_threads(),
        wall_s: start.elapsed().as_secs_f64(),
    };
    Ok(CyclicRun {
        parallel_tasks: solver.parallel_tasks(),
        summary,
        result,
        rig,
        picture: pic,
        snapshot: scene
            .file
            .outputs
            .vtk
            .then(|| crate::io::vtk::Snapshot::capture(&solver)),
    })
}

/// Runs a cyclic scene at every (stress ratio, packing seed) pair in parallel, in that
/// order; `ultimate` gives a known P_ult per seed (else each run measures its own), `caps` a
/// cycle cap per stress ratio (below the scene's `max_cycles`; a run that reaches it is a
/// runout). Failed runs come back as errors, in place.
pub fn run_grid(
    scene: &Scene,
    ratios: &[f64],
    seeds: &[u64],
    ultimate: Option<&[(u64, f64)]>,
    caps: Option<&[(f64, f64)]>,
) -> Vec<(f64, u64, Result<CyclicRun>)> {
    use rayon::prelude::*;
    let jobs: Vec<(f64, u64)> = ratios
        .iter()
        .flat_map(|&r| seeds.iter().map(move |&s| (r, s)))
        .collect();
    jobs.par_iter()
        .map(|&(sr, s)| {
            let mut sc = scene.clone().with_seed(s);
            if let TestSection::Cyclic(t) = &mut sc.file.test {
                t.stress_ratio = sr;
                if let Some(u) = ultimate {
                    t.ultimate_load_n = u.iter().find(|u| u.0 == s).map(|u| u.1);
                }
                if let Some(&(_, cap)) =
                    caps.into_iter().flatten().find(|c| (c.0 - sr).abs() < 1e-9)
                {
                    t.max_cycles = t.max_cycles.min(cap);
                }
            }
            (sr, s, run_cyclic_scene(&sc, &mut |_| {}))
        })
        .collect()
}

/// P_ult of a cyclic scene's packing: the peak of a monotonic test on the same packing (a
/// virtual twin), with its load/deflection chord stiffness (N/m). A calibration of fatigue
/// parameters calls this once per packing and passes the value as `ultimate_load_n`.
pub fn ultimate_load(scene: &Scene) -> Result<(f64, f64)> {
    let params = scene.cohesive_params();
    let Prepared {
        mut solver,
        rig,
        gauges,
        ..
    } = lab::prepare(scene, DamagePlastic { params })?;
    let r = run_monotonic(
        &mut solver,
        &rig,
        &gauges,
        &lab::monotonic_program(scene),
        &mut |_| {},
    )?;
    let k = r.flexural_modulus * 108.0 * rig.width * rig.depth.powi(3) / (23.0 * rig.span.powi(3));
    Ok((r.peak_load, k))
}

/// Writes `summary.json`, `degradation.csv`, `report.svg` and `cracks.svg` (all or nothing).
pub fn write_cyclic_outputs(run: &CyclicRun, scene: &Scene, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    write_json(&dir.file("summary.json"), &run.summary)?;
    let e0 = run.result.initial_modulus;
    // The schema's four columns, then the jump after each explicit cycle and what set it.
    let mut csv = String::from(
        "cycle,flexural_modulus_mpa,modulus_ratio,max_deflection_mm,jump,jump_limit\n",
    );
    for c in &run.result.cycles {
        csv.push_str(&format!(
            "{},{:.6e},{:.6e},{:.6e},{},{}\n",
            c.cycle,
            c.modulus * 1e-6,
            c.modulus / e0,
            c.max_deflection * 1e3,
            c.jump,
            c.limit.name()
        ));
    }
    write_file(&dir.file("degradation.csv"), csv.as_bytes())?;
    let name = scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if scene.file.outputs.report_svg {
        let title = format!(
            "Cyclic four-point bending — {name}, seed {}, SR {:.2}",
            run.summary.seed, run.summary.stress_ratio
        );
        write_degradation_svg(&dir.file("report.svg"), &run.result, &title)?;
    }
    if let Some(pic) = &run.picture {
        let title = format!(
            "Cracks at the end of the cyclic test — {name}, seed {}, N = {:.0}",
            run.summary.seed, run.summary.cycles_to_failure
        );
        write_cracks_svg(&dir.file("cracks.svg"), pic, &title)?;
    }
    if let Some(snap) = &run.snapshot {
        crate::io::vtk::write_snapshots(dir.path(), std::slice::from_ref(snap))?;
    }
    dir.commit()?;
    Ok(())
}
