//! The test pipelines as single library calls: scene → specimen → rig → test → result (the
//! summary, the series and what the scene's `[outputs]` ask to keep). Nothing here writes a
//! file; `crate::output` does.

use std::time::Instant;

use super::{
    self as lab, CycleDriver, CyclicEnd, CyclicProgram, CyclicSummary, MonotonicSummary, Prepared,
    StaticReport, cracks, run_cyclic, run_monotonic,
};
use super::{BeamPicture, Crack, CrackRecord, CyclicResult, MonotonicResult, Snapshot};
use super::{CyclicHandoverReport, HandoverReport, MonotonicStaticReport};
use crate::error::{Error, Result};
use crate::scene::lab_data::SnPoint;
use crate::scene::{NumericsSection, Scene, SnapSolver, SolverChoice, TestSection};
use crate::solver::{
    DamagePlastic, DamagePlasticFatigue, FatigueParams, ParallelTasks, StaticSettings,
};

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
    pub parallel_tasks: ParallelTasks,
    /// The beam at the end of the test with its cracks, if the scene asked for the picture.
    pub picture: Option<BeamPicture>,
}

/// Runs a monotonic scene on the current rayon pool. `progress` gets the fraction done.
pub fn run_monotonic_scene(scene: &Scene, progress: &mut dyn FnMut(f64)) -> Result<MonotonicRun> {
    let start = Instant::now();
    let law = DamagePlastic {
        params: scene.cohesive_params()?,
    };
    let Prepared {
        mut solver,
        rig,
        gauges,
        stats,
        critical_time_step,
        added_mass_fraction,
    } = lab::prepare(scene, law)?;
    super::preflight::check_beam(scene, solver.numerics.dt, &rig)?;
    let program = lab::monotonic_program(scene);
    if scene.file.numerics.energy_balance {
        solver.energy = Some(Default::default());
    }
    let result = run_monotonic(&mut solver, &rig, &gauges, &program, progress)?;
    let want_cracks = scene.file.outputs.cracks_svg;
    let crack_list = want_cracks.then(|| cracks(&solver));
    let picture = crack_list
        .as_ref()
        .map(|c| BeamPicture::of(&solver, &rig, c.clone()));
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
        solver: if result.static_path.is_some() {
            "quasi_static"
        } else {
            "explicit"
        },
        quasi_static: result.static_path.map(|p| MonotonicStaticReport {
            step_mm: p.step * 1e3,
            tolerance: scene.file.numerics.static_monotonic_tolerance,
            solved_steps: p.solved_steps,
            explicit_holds: p.explicit_holds,
            explicit_hold_steps: p.explicit_hold_steps,
            handover: p.handover.map(|h| HandoverReport {
                deflection_mm: h.deflection * 1e3,
                load_n: h.load,
                load_to_peak: if result.peak_load > 0.0 {
                    h.load / result.peak_load
                } else {
                    0.0
                },
                reason: h.reason,
            }),
            stats: p.stats,
        }),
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

/// Everything a cyclic run produced.
#[derive(Debug)]
pub struct CyclicRun {
    /// Scalar summary.
    pub summary: CyclicSummary,
    /// The test result with its per-cycle records.
    pub result: CyclicResult,
    /// Rig geometry.
    pub rig: lab::Rig,
    /// The beam at the end of the test with its cracks, if the scene asked for the picture.
    pub picture: Option<BeamPicture>,
    /// The beam at the end of the test, if the scene asked for VTK output.
    pub snapshot: Option<Snapshot>,
    /// The parallel decomposition of the solver's step at the end of the test.
    pub parallel_tasks: ParallelTasks,
}

/// The static solver's settings of a cyclic scene's quasi-static cycles: the scene's
/// tolerance, few relaxation steps (each a factorisation: where they do not settle a load
/// step, the cyclic driver's explicit hold does, at a fraction of the cost), the rest the
/// defaults.
pub fn cyclic_static_settings(n: &NumericsSection) -> StaticSettings {
    // Cut-backs and a few relaxation steps settle the small stalls of a load step cheaply;
    // what they do not settle goes to the snap solver (implicit dynamics, or the explicit
    // hold). Going to the dynamics at once took three times as long on the full-size beam at
    // SR 0.77 (94 s against 30 s: every small stall became a snap), docs/quasi_static.md.
    StaticSettings {
        tolerance: n.static_tolerance,
        relaxation_steps: 30,
        ..StaticSettings::default()
    }
}

/// Runs a cyclic scene on the current rayon pool.
pub fn run_cyclic_scene(scene: &Scene, progress: &mut dyn FnMut(f64)) -> Result<CyclicRun> {
    let settings = cyclic_static_settings(&scene.file.numerics);
    run_cyclic_scene_with(scene, settings, progress)
}

/// Runs a cyclic scene on the current rayon pool, its quasi-static cycles (if the scene
/// chooses them) solved with `settings` instead of [`cyclic_static_settings`].
///
/// Long because it builds the cyclic programme from the scene and fills the summary field by field.
pub fn run_cyclic_scene_with(
    scene: &Scene,
    settings: StaticSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<CyclicRun> {
    let start = Instant::now();
    let TestSection::Cyclic(t) = &scene.file.test else {
        return Err(Error::internal("run_cyclic_scene needs a cyclic scene"));
    };
    let fs = scene
        .file
        .fatigue
        .as_ref()
        .ok_or_else(|| Error::internal("a cyclic scene without [fatigue] passed validation"))?;
    let params = scene.cohesive_params()?;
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
        form: fs.form(),
    };
    let Prepared {
        mut solver,
        rig,
        gauges,
        stats,
        added_mass_fraction,
        ..
    } = lab::prepare(scene, DamagePlasticFatigue { params, fatigue })?;
    super::preflight::check_beam(scene, solver.numerics.dt, &rig)?;
    // Load / roller-travel stiffness: the monotonic chord if measured, else beam theory
    // with E = 0.35 E0 (what the default packing gives); the servo re-measures it each cycle.
    let guess = chord.unwrap_or_else(|| {
        rig.dims()
            .beam_theory_stiffness(0.35, params.contact_modulus)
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
        crossing_slack: t.jump_crossing_slack,
        failure_modulus_ratio: t.failure_modulus_ratio,
        collapse_deflection_factor: t.collapse_deflection_factor,
        stiffness_guess: guess,
        driver: match scene.file.numerics.solver {
            SolverChoice::Explicit => CycleDriver::Explicit,
            SolverChoice::QuasiStatic => CycleDriver::QuasiStatic {
                increments: scene.file.numerics.static_increments,
                settings,
                snaps: match scene.file.numerics.static_snaps {
                    SnapSolver::Implicit => Some(super::hold::snap_dynamics(
                        solver.particles.mass.iter().sum(),
                        guess,
                        scene.file.numerics.damping,
                        0.0,
                    )),
                    SnapSolver::Explicit => None,
                },
            },
        },
    };
    let result = run_cyclic(&mut solver, &rig, &gauges, &prog, progress)?;
    let pic = scene
        .file
        .outputs
        .cracks_svg
        .then(|| BeamPicture::of(&solver, &rig, cracks(&solver)));
    let behaviour = super::stages::behaviour(
        &result.cycles,
        result.initial_modulus,
        result.cycles_to_failure,
        result.end != CyclicEnd::Runout,
        &CrackRecord::of(&solver, &rig),
    );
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
        solver: match prog.driver {
            CycleDriver::Explicit => "explicit",
            CycleDriver::QuasiStatic { .. } => "quasi_static",
        },
        fatigue_form: fatigue.form,
        paris_c: fatigue.paris_c,
        paris_m: fatigue.paris_m,
        omega: fatigue.omega,
        behaviour,
        quasi_static: match (prog.driver, result.static_stats) {
            (
                CycleDriver::QuasiStatic {
                    increments,
                    settings,
                    ..
                },
                Some(stats),
            ) => Some(StaticReport {
                increments_per_half_cycle: increments,
                tolerance: settings.tolerance,
                stats,
                no_equilibrium: result.no_equilibrium,
                handover: result.handover.map(|h| CyclicHandoverReport {
                    cycle: h.cycle,
                    load_n: h.load,
                    deflection_ratio: h.deflection_ratio,
                    reason: h.reason,
                }),
                explicit_holds: result.explicit_holds,
                explicit_hold_steps: result.explicit_hold_steps,
            }),
            _ => None,
        },
        wall_s: start.elapsed().as_secs_f64(),
    };
    Ok(CyclicRun {
        parallel_tasks: solver.parallel_tasks(),
        summary,
        result,
        rig,
        picture: pic,
        snapshot: scene.file.outputs.vtk.then(|| Snapshot::capture(&solver)),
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
    let params = scene.cohesive_params()?;
    let Prepared {
        mut solver,
        rig,
        gauges,
        ..
    } = lab::prepare(scene, DamagePlastic { params })?;
    super::preflight::check_beam(scene, solver.numerics.dt, &rig)?;
    let r = run_monotonic(
        &mut solver,
        &rig,
        &gauges,
        &lab::monotonic_program(scene),
        &mut |_| {},
    )?;
    Ok((
        r.peak_load,
        rig.dims().stiffness_of_modulus(r.flexural_modulus),
    ))
}

/// S–N points of a cyclic scene: one test per stress ratio, in order, on the scene's packing.
/// `each` is told of every finished test.
pub fn run_sn(
    scene: &Scene,
    ratios: &[f64],
    each: &mut dyn FnMut(f64, &CyclicSummary),
) -> Result<Vec<SnPoint>> {
    let mut points = Vec::with_capacity(ratios.len());
    for &sr in ratios {
        let mut sc = scene.clone();
        if let TestSection::Cyclic(t) = &mut sc.file.test {
            t.stress_ratio = sr;
        }
        let run = run_cyclic_scene(&sc, &mut |_| {})?;
        each(sr, &run.summary);
        points.push(SnPoint {
            stress_ratio: sr,
            cycles: run.summary.cycles_to_failure,
            runout: run.summary.runout,
        });
    }
    Ok(points)
}
