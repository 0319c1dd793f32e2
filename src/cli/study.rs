//! `cemdem study <knob> <scene.toml> --out <dir>`: error against run time of a fidelity knob
//! ([`crate::study`]), written by [`crate::output::study`].

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::args;
use crate::error::{Error, InputError};
use crate::output::study::{ReferenceCache, write_cycle_jump_study, write_monotonic_study};
use crate::scene::{Scene, TestSection};
use crate::study::cycle_jump::{cycle_jump_study, reference_run};
use crate::study::{MonotonicKnob, monotonic_study, outcome};

/// Fidelity knobs that can be studied.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Knob {
    /// Damage increment per cycle jump (cyclic scenes).
    CycleJump,
    /// Time-step safety factor (monotonic scenes).
    TimeStep,
    /// Roller speed, as a multiple of the scene's (monotonic scenes).
    LoadingRate,
    /// Local damping coefficient (monotonic scenes).
    Damping,
    /// Smallest disc (filler) diameter in mm, by ensembles (monotonic scenes).
    Resolution,
    /// Selective mass scaling: discs below this diameter (mm) get its mass (monotonic scenes).
    MassFloor,
    /// Stress scale λ: E0, σt0 and C0 times λ at the same dimensionless loading rate
    /// (roller speed × √λ, ramp ÷ √λ), stresses compared divided by λ (monotonic scenes;
    /// the invariance stage-1 calibrations rely on).
    StressScale,
    /// Stress scale λ at the scene's roller speed and ramp (monotonic scenes).
    StressScaleFixedSpeed,
    /// Every `[material]` field one at a time: its effect on the curve's peak, strain at
    /// peak, pre-peak non-linearity and post-peak slope (monotonic scenes; `--samples`
    /// packings per setting).
    Sensitivity,
}

/// Arguments of `cemdem study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// The knob.
    pub knob: Knob,
    /// Cyclic scene file.
    pub scene: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Let cemdem write into an existing folder it did not write: files of the names it
    /// writes are replaced, nothing else in the folder is touched. The working directory,
    /// its ancestors, the home directory and a filesystem root stay refused.
    #[arg(long)]
    pub overwrite: bool,
    /// Jump tolerances to compare with the ΔN = 1 reference.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.05,0.02,0.01")]
    pub tolerances: Vec<f64>,
    /// Settings of a monotonic knob (default: the knob's own list).
    #[arg(long, value_delimiter = ',')]
    pub settings: Vec<f64>,
    /// Reference setting of a monotonic knob (default: the knob's finest).
    #[arg(long)]
    pub reference: Option<f64>,
    /// Members per level of the resolution study.
    #[arg(long, default_value_t = 4)]
    pub samples: usize,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Executes `cemdem study`.
pub fn execute(a: &StudyArgs) -> Result<(), Error> {
    args::threads("--threads", a.threads)?;
    args::count("--samples", a.samples as u64, 1, 1000)?;
    let knob = match a.knob {
        Knob::CycleJump => return cycle_jump(a),
        Knob::TimeStep => MonotonicKnob::TimeStep,
        Knob::LoadingRate => MonotonicKnob::LoadingRate,
        Knob::Damping => MonotonicKnob::Damping,
        Knob::Resolution => MonotonicKnob::Resolution,
        Knob::MassFloor => MonotonicKnob::MassFloor,
        Knob::StressScale => MonotonicKnob::StressScale,
        Knob::StressScaleFixedSpeed => MonotonicKnob::StressScaleFixedSpeed,
        Knob::Sensitivity => return sensitivity(a),
    };
    monotonic(a, knob)
}

fn scene_text(a: &StudyArgs) -> String {
    std::fs::read_to_string(&a.scene).unwrap_or_default()
}

/// The cycle-jump study.
fn cycle_jump(a: &StudyArgs) -> Result<(), Error> {
    let scene = super::load_cyclic(&a.scene, "the cycle-jump study")?;
    for (k, &tol) in a.tolerances.iter().enumerate() {
        if a.tolerances[..k].contains(&tol) {
            return Err(args::bad(
                "--tolerances",
                tol,
                "each tolerance once (this one is given twice)",
            ));
        }
        let mut sc = scene.clone();
        if let TestSection::Cyclic(t) = &mut sc.file.test {
            t.jump_damage = tol;
        }
        args::scene_rules("--tolerances", tol, &sc)?;
        if tol <= 0.0 {
            return Err(args::bad(
                "--tolerances",
                tol,
                "a damage increment per jump in (0, 1) (the ΔN = 1 reference always runs)",
            ));
        }
    }
    if a.tolerances.len() > 64 {
        return Err(args::bad(
            "--tolerances",
            format!("{} values", a.tolerances.len()),
            "at most 64 tolerances",
        ));
    }
    crate::lab::preflight(&scene)?;
    let cache = ReferenceCache::cycle_jump(&a.out, &scene_text(a));
    crate::output::folder::check_staged(&a.out, a.overwrite)?;
    cache.check(a.overwrite)?;
    let study = super::with_threads(a.threads, || {
        let reference = match cache.load_jump_reference() {
            Some(r) => {
                eprintln!("reference (ΔN = 1) from {}", cache.path().display());
                r
            }
            None => {
                eprintln!("reference: every cycle solved (ΔN = 1) …");
                let r = reference_run(&scene)?;
                cache.store_jump_reference(&r)?;
                r
            }
        };
        eprintln!(
            "  N_f = {:.0}, {:.1} s",
            reference.cycles_to_failure, reference.wall_s
        );
        let ref_wall = reference.wall_s;
        cycle_jump_study(&scene, &a.tolerances, reference, &mut |r| {
            eprintln!(
                "  tolerance {}: N_f = {:.0} (error {:.2} %), curve RMS {:.4}, {} solved cycles, {:.1} s ({:.1}× faster)",
                r.tolerance,
                r.cycles_to_failure,
                r.error_cycles_to_failure * 100.0,
                r.error_curve,
                r.explicit_cycles,
                r.wall_s,
                ref_wall / r.wall_s
            )
        })
    })??;
    crate::output::folder::adopt(&a.out, a.overwrite)?;
    write_cycle_jump_study(&study, &a.scene.display().to_string(), &a.out)
}

/// The sensitivity study.
fn sensitivity(a: &StudyArgs) -> Result<(), Error> {
    let scene = Scene::load(&a.scene)?;
    if !matches!(scene.file.test, TestSection::Monotonic(_)) {
        return Err(InputError {
            file: a.scene.display().to_string(),
            line: None,
            field: "test.kind".into(),
            value: "cyclic".into(),
            allowed: "the sensitivity study needs a monotonic scene".into(),
        }
        .into());
    }
    crate::lab::preflight(&scene)?;
    crate::output::folder::check_staged(&a.out, a.overwrite)?;
    let study = super::with_threads(a.threads, || sensitivity_told(&scene, a.samples))??;
    crate::output::folder::adopt(&a.out, a.overwrite)?;
    crate::output::study::write_sensitivity(&study, &a.scene.display().to_string(), &a.out)
}

/// Runs the sensitivity study of `scene`, telling each finished row on stderr (also used by
/// `cemdem calibrate` at the calibrated point).
pub(super) fn sensitivity_told(
    scene: &Scene,
    samples: usize,
) -> Result<crate::study::sensitivity::Sensitivity, Error> {
    crate::study::sensitivity::sensitivity(scene, samples, &mut |r| match &r.setting {
        None => eprintln!(
            "scene: peak {:.4} MPa, strain at peak {:.3e}, pre-peak non-linearity {:.3}, post-peak slope {:.3}",
            r.shape.peak * 1e-6,
            r.shape.strain_at_peak,
            r.shape.pre_peak_nonlinearity,
            r.shape.post_peak_slope
        ),
        Some(s) => eprintln!(
            "  {} {}: peak {:+.1} %, strain at peak {:+.1} %, non-linearity {:+.3}, post-peak slope {:+.3}",
            s.field,
            s.change,
            100.0 * r.peak_change,
            100.0 * r.strain_at_peak_change,
            r.nonlinearity_change,
            r.post_peak_slope_change
        ),
    })
}

/// Checks one setting of a knob: a finite number in the knob's range, and a scene the scene
/// loader's rules accept once the setting is applied.
fn check_setting(knob: MonotonicKnob, scene: &Scene, arg: &str, v: f64) -> Result<(), Error> {
    match knob {
        // Beyond the estimated critical step the leapfrog scheme may diverge.
        MonotonicKnob::TimeStep => args::number(arg, v, 0.0, 1.0, true)?,
        MonotonicKnob::LoadingRate => args::number(arg, v, 0.0, 100.0, true)?,
        MonotonicKnob::StressScale | MonotonicKnob::StressScaleFixedSpeed => {
            args::number(arg, v, 1e-3, 1e3, true)?
        }
        _ if !v.is_finite() => return Err(args::bad(arg, v, "a finite number")),
        _ => {}
    }
    let scene = knob.apply(scene, v);
    args::scene_rules(arg, v, &scene)?;
    // The limits that depend on the beam (records, step budget) at this setting.
    crate::lab::preflight(&scene).map_err(|e| match e {
        Error::Input(e) => args::bad(
            arg,
            v,
            &format!("it makes {} = {}, which {}", e.field, e.value, e.allowed),
        ),
        e => e,
    })
}

/// A monotonic study.
fn monotonic(a: &StudyArgs, knob: MonotonicKnob) -> Result<(), Error> {
    let scene = Scene::load(&a.scene)?;
    if !matches!(scene.file.test, TestSection::Monotonic(_)) {
        return Err(InputError {
            file: a.scene.display().to_string(),
            line: None,
            field: "test.kind".into(),
            value: "cyclic".into(),
            allowed: format!("the {} study needs a monotonic scene", knob.setting_name()),
        }
        .into());
    }
    // The scene's own limits first (an error names the scene's field), then each setting's.
    crate::lab::preflight(&scene)?;
    let (default_settings, default_ref) = knob.defaults();
    let settings = if a.settings.is_empty() {
        default_settings
    } else {
        a.settings.clone()
    };
    if settings.len() > 64 {
        return Err(args::bad(
            "--settings",
            format!("{} values", settings.len()),
            "at most 64 settings",
        ));
    }
    for (k, &v) in settings.iter().enumerate() {
        if settings[..k].contains(&v) {
            return Err(args::bad(
                "--settings",
                v,
                "each setting once (this one is given twice)",
            ));
        }
        check_setting(knob, &scene, "--settings", v)?;
    }
    if let Some(r) = a.reference {
        check_setting(knob, &scene, "--reference", r)?;
    }
    let reference = a.reference.unwrap_or(default_ref);
    let cache = ReferenceCache::monotonic(&a.out, knob, reference, a.samples, &scene_text(a));
    crate::output::folder::check_staged(&a.out, a.overwrite)?;
    cache.check(a.overwrite)?;
    let name = knob.setting_name();
    let warn = |o: &crate::study::Outcome| {
        for e in &o.left_out {
            eprintln!(
                "  warning: a member at {} failed and is left out: {e}",
                o.setting
            );
        }
    };
    let study = super::with_threads(a.threads, || {
        let r = match cache.load_outcome() {
            Some(o) => {
                eprintln!("reference from {}", cache.path().display());
                o
            }
            None => {
                eprintln!("reference: {name} = {reference} …");
                let o = outcome(knob, &scene, reference, a.samples)?;
                cache.store_outcome(&o)?;
                o
            }
        };
        warn(&r);
        monotonic_study(knob, &scene, &settings, a.samples, r, &mut |o, e| {
            warn(o);
            eprintln!(
                "  {name} = {}: strength {:.4} MPa (error {:.2} %), modulus error {:.2} %, curve {:.3}, {:.1} s",
                o.setting,
                o.strength.0,
                100.0 * e.rel[0],
                100.0 * e.rel[1],
                e.curve,
                o.wall_s
            )
        })
    })??;
    crate::output::folder::adopt(&a.out, a.overwrite)?;
    write_monotonic_study(&study, &a.scene.display().to_string(), &a.out)
}
