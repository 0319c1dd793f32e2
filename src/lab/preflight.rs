//! The checks of a scene that need its beam: the time step (set by the packing's stiffest,
//! lightest disc) turns the scene's record interval, load period and VTK interval into step
//! counts, and the rig turns a given P_ult into a stress. [`preflight`] packs the scene's
//! specimen once and refuses, as an input error naming the field, what would give a test
//! with too few records, an unresolved load cycle, unbounded snapshots or a load far outside
//! the material's strength: before any run starts or any output folder is made.

use super::{Prepared, Rig, monotonic_program, prepare};
use crate::error::{InputError, Result};
use crate::scene::text::find_line;
use crate::scene::{Scene, TestSection};
use crate::solver::DamagePlastic;

/// Fewest curve records a monotonic test (or the P_ult test of a cyclic scene) must have up
/// to its largest deflection: the modulus needs two between 10 and 40 % of the peak.
pub const MIN_RECORDS: f64 = 20.0;

/// Fewest time steps an explicit load cycle may have (the load servo acts over a twentieth
/// of the period).
pub const MIN_STEPS_PER_CYCLE: f64 = 20.0;

/// Most VTK snapshots a test may write (`outputs.vtk_every_steps`).
pub const MAX_SNAPSHOTS: f64 = 1000.0;

/// The range of the flexural stress at a given `ultimate_load_n`, as a multiple of the
/// contact tensile strength σt0: a beam's strength is of the order of σt0 (the seed paper's
/// beam: 0.074 MPa at σt0 = 74 kPa), so a P_ult whose stress is a thousandth of it, or a
/// thousand times it, is a unit slip.
pub const ULTIMATE_STRESS_RANGE: (f64, f64) = (1e-3, 1e3);

/// Packs the scene's specimen and checks the fields whose limits depend on the beam's time
/// step and rig; the error names the scene file, the line, the field, its value and the range
/// allowed for this beam.
pub fn preflight(scene: &Scene) -> Result<()> {
    let params = scene.cohesive_params()?;
    let Prepared { solver, rig, .. } = prepare(scene, DamagePlastic { params })?;
    check_beam(scene, solver.numerics.dt, &rig)
}

/// The checks of [`preflight`] on a beam already prepared: its time step `dt` and rig.
pub fn check_beam(scene: &Scene, dt: f64, rig: &Rig) -> Result<()> {
    let params = scene.cohesive_params()?;
    let text = std::fs::read_to_string(&scene.path).unwrap_or_default();
    let file = scene.path.display().to_string();
    let err = |section: &str, key: &str, value: String, allowed: String| -> crate::error::Error {
        InputError {
            file: file.clone(),
            line: find_line(&text, section, key),
            field: format!("{section}.{key}"),
            value,
            allowed,
        }
        .into()
    };
    let f = &scene.file;
    let prog = monotonic_program(scene);
    let needs_ult_test = match &f.test {
        TestSection::Monotonic(_) => true,
        TestSection::Cyclic(t) => t.ultimate_load_n.is_none(),
    };
    if needs_ult_test {
        let travel = prog.roller_speed * dt;
        let records = prog.max_deflection / (travel * f.numerics.record_every as f64);
        let most = (prog.max_deflection / (travel * MIN_RECORDS)).floor();
        if most.is_nan() || most < 1.0 {
            // Too fast even recording every step.
            return Err(err(
                "test",
                if matches!(f.test, TestSection::Monotonic(_)) {
                    "roller_speed_mm_s"
                } else {
                    "ultimate_roller_speed_mm_s"
                },
                format!("{:?}", prog.roller_speed * 1e3),
                format!(
                    "at most {:.4e} mm/s for this beam: at least {MIN_RECORDS:.0} records (one \
                     per step at most) up to the largest deflection ({:.4} mm) at a time step \
                     of {dt:.3e} s",
                    prog.max_deflection / (dt * MIN_RECORDS) * 1e3,
                    prog.max_deflection * 1e3
                ),
            ));
        }
        if records.is_nan() || records < MIN_RECORDS {
            return Err(err(
                "numerics",
                "record_every",
                f.numerics.record_every.to_string(),
                format!(
                    "1 to {most:.0} for this beam: at least {MIN_RECORDS:.0} records up to the \
                     largest deflection ({:.4} mm) at a time step of {dt:.3e} s",
                    prog.max_deflection * 1e3
                ),
            ));
        }
        super::guard::step_budget(
            3.0 * (prog.max_deflection / prog.roller_speed + prog.ramp),
            dt,
            "monotonic test",
        )
        .map_err(|_| {
            err(
                "test",
                if matches!(f.test, TestSection::Monotonic(_)) {
                    "roller_speed_mm_s"
                } else {
                    "ultimate_roller_speed_mm_s"
                },
                format!("{:.4e}", prog.roller_speed * 1e3),
                format!(
                    "a speed at which the test takes at most {:.0e} time steps of {dt:.3e} s (the contact stiffness sets the step)",
                    super::guard::MAX_STEPS
                ),
            )
        })?;
        if f.outputs.vtk && f.outputs.vtk_every_steps > 0 {
            let steps = (prog.max_deflection / prog.roller_speed + prog.ramp) / dt;
            if steps / f.outputs.vtk_every_steps as f64 > MAX_SNAPSHOTS {
                return Err(err(
                    "outputs",
                    "vtk_every_steps",
                    f.outputs.vtk_every_steps.to_string(),
                    format!(
                        "0 or at least {:.0} for this beam (at most {MAX_SNAPSHOTS:.0} \
                         snapshots over about {steps:.0} steps)",
                        (steps / MAX_SNAPSHOTS).ceil()
                    ),
                ));
            }
        }
    }
    if let TestSection::Cyclic(t) = &f.test {
        let per_cycle = t.period_ms * 1e-3 / dt;
        if per_cycle.is_nan() || per_cycle < MIN_STEPS_PER_CYCLE {
            return Err(err(
                "test",
                "period_ms",
                format!("{:?}", t.period_ms),
                format!(
                    "at least {:.4e} ms for this beam: {MIN_STEPS_PER_CYCLE:.0} time steps of \
                     {dt:.3e} s",
                    MIN_STEPS_PER_CYCLE * dt * 1e3
                ),
            ));
        }
        super::guard::step_budget(t.period_ms * 1e-3, dt, "load cycle").map_err(|_| {
            err(
                "test",
                "period_ms",
                format!("{:?}", t.period_ms),
                format!(
                    "a period of at most {:.0e} time steps of {dt:.3e} s",
                    super::guard::MAX_STEPS
                ),
            )
        })?;
        if let Some(p) = t.ultimate_load_n {
            let ratio = rig.dims().flexural_stress(p) / params.tensile_strength;
            let (lo, hi) = ULTIMATE_STRESS_RANGE;
            if !(lo..=hi).contains(&ratio) {
                return Err(err(
                    "test",
                    "ultimate_load_n",
                    format!("{p:?}"),
                    format!(
                        "{:.4e} to {:.4e} N for this beam: a flexural stress of {lo:e} to \
                         {hi:e} × the tensile strength ({:.4} kPa)",
                        p * lo / ratio,
                        p * hi / ratio,
                        params.tensile_strength * 1e-3
                    ),
                ));
            }
        }
    }
    Ok(())
}
