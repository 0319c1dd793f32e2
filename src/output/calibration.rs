//! Files of a calibration: `calibrated.toml` (a scene `cemdem run` accepts, with its
//! grading beside it), `calibrated_cyclic.toml` (stage 2), `summary.json`, and the SVG
//! figures. Each file is written whole or not at all.

use std::path::{Path, PathBuf};

use super::files::write_file_atomic;
use crate::calibrate::campaign::Campaign;
use crate::calibrate::database::Evaluation;
use crate::calibrate::direct::DirectOutcome;
use crate::calibrate::params::{self, Parameter};
use crate::calibrate::pivot::{ParisPivot, paris_indices};
use crate::calibrate::stage::SearchOutcome;
use crate::calibrate::{CalibrationRun, StageRun};
use crate::error::{Error, Result};
use crate::report::calibration_svg::Series;
use crate::scene::Scene;
use crate::study::sensitivity::Sensitivity;

/// Writes a rendered figure whole or not at all.
fn svg_atomic(path: &Path, svg: &str) -> Result<()> {
    write_file_atomic(path, svg.as_bytes())
}

/// The original scene (before the campaign's preset) with `values` set, its grading copied
/// beside it and the preset its stage ran at named (`preset`: none keeps the scene's own),
/// as TOML text.
fn calibrated_scene_text(
    original: &Path,
    out: &Path,
    sets: &[(&[Parameter], &[f64])],
    fatigue: Option<&crate::scene::FatigueSection>,
    preset: Option<crate::scene::preset::Preset>,
    header: &str,
) -> Result<String> {
    let scene = Scene::load(original)?;
    let mut file = scene.file.clone();
    for (ps, u) in sets {
        params::apply(&mut file, ps, u);
    }
    if let Some(f) = fatigue
        && file.fatigue.is_some()
    {
        file.fatigue = Some(f.clone());
    }
    let grading_src = original
        .parent()
        .unwrap_or(Path::new("."))
        .join(&file.specimen.grading_file);
    let grading_dst = out.join("grading.csv");
    std::fs::copy(&grading_src, &grading_dst).map_err(|e| Error::io(&grading_src, e))?;
    file.specimen.grading_file = PathBuf::from("grading.csv");
    if preset.is_some() {
        file.fidelity.preset = preset;
    }
    let body = toml::to_string(&file)?;
    Ok(format!("{header}{body}"))
}

fn header(c: &Campaign, what: &str) -> String {
    format!(
        "# {what} calibrated by `cemdem calibrate {}` (campaign `{}`, seed {}).\n\
         # The material values are the calibrated point (summary.json: `choice`, ranges).\n\n",
        c.path.display(),
        c.file.name,
        c.file.seed
    )
}

/// Writes every output of a calibration into `out`; returns the files written.
pub fn write_outputs(run: &CalibrationRun, c: &Campaign, out: &Path) -> Result<Vec<PathBuf>> {
    let mut files = scene_files(run, c, out)?;
    files.extend(monotonic_figures(run, c, out)?);
    files.extend(fatigue_figures(run, c, out)?);
    Ok(files)
}

/// Adds a sensitivity study at the calibrated point to the run's summary
/// (`monotonic.sensitivity`) and rewrites `<out>/summary.json`.
pub fn attach_sensitivity(run: &mut CalibrationRun, out: &Path, study: &Sensitivity) -> Result<()> {
    run.summary.monotonic.sensitivity = Some(serde_json::to_value(study)?);
    run.summary.sensitivity_runs = study.runs;
    run.summary.sensitivity_wall_s = study.wall_s;
    run.summary.dem_evaluations += study.runs;
    run.summary.wall_s += study.wall_s;
    write_summary(run, out).map(|_| ())
}

/// `summary.json`.
fn write_summary(run: &CalibrationRun, out: &Path) -> Result<PathBuf> {
    let json = serde_json::to_string_pretty(&run.summary)?;
    let p = out.join("summary.json");
    write_file_atomic(&p, json.as_bytes())?;
    Ok(p)
}

/// `calibrated.toml`, `calibrated_cyclic.toml` (stage 2) and `summary.json`.
fn scene_files(run: &CalibrationRun, c: &Campaign, out: &Path) -> Result<Vec<PathBuf>> {
    let base = c.path.parent().unwrap_or(Path::new("."));
    let mut files = Vec::new();
    let m = &c.file.monotonic;
    let fat_section = run
        .calibrated_cyclic
        .as_ref()
        .and_then(|s| s.file.fatigue.clone());
    let text = calibrated_scene_text(
        &base.join(&m.scene),
        out,
        &[(&m.parameters, &run.monotonic.calibrated_unit)],
        fat_section.as_ref(),
        c.file.fidelity,
        &header(c, "Monotonic scene"),
    )?;
    let p = out.join("calibrated.toml");
    write_file_atomic(&p, text.as_bytes())?;
    files.push(p);
    if let (Some(f), Some(StageRun { search: s2, .. })) = (&c.fatigue, &run.fatigue) {
        let text = calibrated_scene_text(
            &base.join(&f.stage.scene),
            out,
            &[
                (&m.parameters, &run.monotonic.calibrated_unit),
                (&f.stage.parameters, &s2.optimum),
            ],
            None,
            // Stage 2 runs at its own preset if it names one (as `Campaign::load` does).
            f.stage.fidelity.or(c.file.fidelity),
            &header(c, "Cyclic scene"),
        )?;
        let p = out.join("calibrated_cyclic.toml");
        write_file_atomic(&p, text.as_bytes())?;
        files.push(p);
    }
    files.push(write_summary(run, out)?);
    Ok(files)
}

/// Stage 1's figures: the lab curves against the calibrated model, convergence and traces.
///
/// Long because the lab beams, their mean and the model curves are assembled as series.
fn monotonic_figures(run: &CalibrationRun, c: &Campaign, out: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    // Stage 1: data against the calibrated model.
    let mut series: Vec<Series> = c
        .curves
        .iter()
        .enumerate()
        .map(|(k, cv)| Series {
            label: if k == 0 {
                "lab beams".into()
            } else {
                String::new()
            },
            points: cv
                .strain
                .iter()
                .zip(&cv.stress)
                .map(|(e, s)| (e * 1e6, s * 1e-6))
                .collect(),
            colour: 0,
            line: true,
            hollow: false,
        })
        .collect();
    let grid = &run.target.grid;
    series.push(Series {
        label: "lab mean".into(),
        points: grid
            .iter()
            .zip(&run.target.mean)
            .map(|(e, s)| (e * 1e6, s * 1e-6))
            .collect(),
        colour: 1,
        line: true,
        hollow: false,
    });
    let model = |e: &Evaluation| -> Vec<(f64, f64)> {
        e.scaled_curve()
            .iter()
            .map(|(x, y)| (x * 1e6, y * 1e-6))
            .collect()
    };
    if let Some(opt) = run
        .monotonic
        .search
        .evaluations
        .iter()
        .rev()
        .find(|e| e.purpose == crate::calibrate::database::Purpose::Optimum)
    {
        series.push(Series {
            label: format!(
                "model, calibration packings (misfit {:.3})",
                opt.misfit.unwrap_or(f64::NAN)
            ),
            points: model(opt),
            colour: 2,
            line: true,
            hollow: false,
        });
    }
    series.push(Series {
        label: format!(
            "model, {} fresh packings (misfit {:.3})",
            run.monotonic.confirm.seeds.len(),
            run.monotonic.confirm.misfit.unwrap_or(f64::NAN)
        ),
        points: model(&run.monotonic.confirm),
        colour: 3,
        line: true,
        hollow: false,
    });
    // Where the curves differ: both peaks marked, the verdict and its numbers in the title.
    let mut title = format!(
        "{}: flexural curves, lab data against the calibrated model",
        c.file.name
    );
    if let Some(v) = &run.summary.monotonic.model_form {
        let differences = format!(
            "model peak: peak {:+.0} %, strain at peak {:+.0} %, pre-peak non-linearity {:+.2}, post-peak slope {:+.2}",
            100.0 * v.peak_error,
            100.0 * v.strain_at_peak_error,
            v.pre_peak_nonlinearity_difference,
            v.post_peak_slope_difference
        );
        for (label, shape, colour) in [
            ("lab peak".to_string(), &v.data, 1),
            (differences, &v.model, 3),
        ] {
            series.push(Series {
                label,
                points: vec![(shape.strain_at_peak * 1e6, shape.peak * 1e-6)],
                colour,
                line: false,
                hollow: false,
            });
        }
        title = format!(
            "{}: lab data against the calibrated model — {} (fresh misfit {:.1}× the scatter's)",
            c.file.name, v.verdict, v.misfit_ratio
        );
    }
    let p = out.join("fit_monotonic.svg");
    svg_atomic(
        &p,
        &crate::report::calibration_svg::xy_svg(
            &title,
            ("flexural strain (µε)", "flexural stress (MPa)"),
            (false, false),
            &series,
        )?,
    )?;
    files.push(p);
    files.extend(stage_figures(
        out,
        "monotonic",
        &run.monotonic.search,
        &run.monotonic.searched,
        run.summary.monotonic.target_misfit,
    )?);
    Ok(files)
}

/// Stage 2's figures: S–N and degradation against the calibrated model, convergence,
/// traces and the Paris ridge.
///
/// Long because one figure after another (S–N, degradation, convergence, traces, ridge), each a short block of series.
fn fatigue_figures(run: &CalibrationRun, c: &Campaign, out: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    if let (
        Some(f),
        Some(StageRun {
            search: s2,
            confirm,
            ..
        }),
    ) = (&c.fatigue, &run.fatigue)
    {
        let mut series = vec![];
        let (fail, runout): (Vec<&crate::scene::lab_data::SnPoint>, Vec<_>) =
            f.sn.iter().partition(|p| !p.runout);
        series.push(Series {
            label: "lab failures".into(),
            points: fail.iter().map(|p| (p.cycles, p.stress_ratio)).collect(),
            colour: 1,
            line: false,
            hollow: false,
        });
        if !runout.is_empty() {
            series.push(Series {
                label: "lab runouts".into(),
                points: runout.iter().map(|p| (p.cycles, p.stress_ratio)).collect(),
                colour: 1,
                line: false,
                hollow: true,
            });
        }
        for (e, label, colour) in [
            (
                s2.evaluations
                    .iter()
                    .rev()
                    .find(|e| e.purpose == crate::calibrate::database::Purpose::Optimum),
                "model, calibration packings",
                2,
            ),
            (Some(confirm), "model, fresh packings", 3),
        ] {
            if let Some(e) = e {
                series.push(Series {
                    label: label.into(),
                    points: e
                        .lives
                        .iter()
                        .map(|l| (l.life.cycles, l.life.stress_ratio))
                        .collect(),
                    colour,
                    line: false,
                    hollow: false,
                });
            }
        }
        let p = out.join("fit_sn.svg");
        svg_atomic(
            &p,
            &crate::report::calibration_svg::xy_svg(
                &format!(
                    "{}: S–N, lab data against the calibrated model",
                    c.file.name
                ),
                ("cycles to failure (log)", "stress ratio"),
                (true, false),
                &series,
            )?,
        )?;
        files.push(p);
        if !f.degradation.is_empty() {
            let mut series = vec![];
            for (k, (sr, d)) in f.degradation.iter().enumerate() {
                series.push(Series {
                    label: if k == 0 { "lab".into() } else { String::new() },
                    points: d
                        .cycle
                        .iter()
                        .zip(&d.ratio)
                        .map(|(a, b)| (*a, *b))
                        .collect(),
                    colour: 1,
                    line: false,
                    hollow: false,
                });
                for (j, l) in confirm
                    .lives
                    .iter()
                    .filter(|l| (l.life.stress_ratio - sr).abs() < 1e-9)
                    .enumerate()
                {
                    series.push(Series {
                        label: if k == 0 && j == 0 {
                            "model, fresh packings".into()
                        } else {
                            String::new()
                        },
                        points: l
                            .degradation
                            .iter()
                            .filter(|p| p.0 >= 1.0)
                            .copied()
                            .collect(),
                        colour: 3,
                        line: true,
                        hollow: false,
                    });
                }
            }
            let p = out.join("fit_degradation.svg");
            svg_atomic(
                &p,
                &crate::report::calibration_svg::xy_svg(
                    &format!(
                        "{}: modulus degradation, lab data against the calibrated model",
                        c.file.name
                    ),
                    ("cycle (log)", "modulus ratio E_N / E_1"),
                    (true, false),
                    &series,
                )?,
            )?;
            files.push(p);
        }
        let target = run
            .summary
            .fatigue
            .as_ref()
            .map_or(0.1, |s| s.target_misfit);
        files.extend(stage_figures(
            out,
            "fatigue",
            s2,
            &f.stage.parameters,
            target,
        )?);
        if let Some(v) = run
            .summary
            .fatigue
            .as_ref()
            .and_then(|s| s.paris_pivot.as_ref())
        {
            files.push(ridge_figure(out, s2, &f.stage.parameters, v)?);
        }
    }
    Ok(files)
}

/// `ridge_fatigue.svg`: the evaluated (m, C) points by misfit tercile, the line of constant
/// Paris rate at ΔK* through the calibrated point, the calibrated point and the truth.
///
/// Long because the ridge figure's terciles, pivot line, points and truth are assembled as series.
fn ridge_figure(
    out: &Path,
    s: &SearchOutcome,
    params: &[Parameter],
    v: &ParisPivot,
) -> Result<PathBuf> {
    let Some((ic, im)) = paris_indices(params) else {
        return Err(Error::internal("ridge figure without paris_c and paris_m"));
    };
    let (pc, pm) = (&params[ic], &params[im]);
    let cm = |u: &[f64]| (pm.value(u[im]), pc.value(u[ic]));
    let mut done: Vec<(f64, (f64, f64))> = s
        .evaluations
        .iter()
        .filter_map(|e| Some((e.misfit?, cm(&e.unit))))
        .collect();
    done.sort_by(|a, b| a.0.total_cmp(&b.0));
    let third = done.len().div_ceil(3);
    let tercile = |k: usize, label: &str, colour: usize| Series {
        label: label.into(),
        points: done
            .iter()
            .skip(k * third)
            .take(third)
            .map(|d| d.1)
            .collect(),
        colour,
        line: false,
        hollow: false,
    };
    let ln_dk = v.reference_dk_pa_sqrt_m.ln();
    let line: Vec<(f64, f64)> = (0..=40)
        .map(|i| pm.value(i as f64 / 40.0))
        .map(|m| (m, v.rate * (-m * ln_dk).exp()))
        .filter(|&(_, c)| c >= pc.lower && c <= pc.upper)
        .collect();
    let mut series = vec![
        tercile(2, "evaluated: worst third of misfits", 0),
        tercile(1, "evaluated: middle third", 2),
        tercile(0, "evaluated: best third", 3),
        Series {
            label: format!(
                "constant rate at ΔK* = {:.0} Pa·√m through the calibrated point",
                v.reference_dk_pa_sqrt_m
            ),
            points: line,
            colour: 1,
            line: true,
            hollow: false,
        },
        Series {
            label: "calibrated".into(),
            points: vec![cm(&s.optimum)],
            colour: 1,
            line: false,
            hollow: false,
        },
    ];
    if let (Some(c), Some(m)) = (pc.truth, pm.truth) {
        series.push(Series {
            label: "true (twin data)".into(),
            points: vec![(m, c)],
            colour: 4,
            line: false,
            hollow: true,
        });
    }
    let p = out.join("ridge_fatigue.svg");
    svg_atomic(
        &p,
        &crate::report::calibration_svg::xy_svg(
            &format!(
                "Stage fatigue: Paris C against m (R² of the rate alone {:.2})",
                v.misfit_r2
            ),
            ("Paris m", "Paris C (log)"),
            (false, true),
            &series,
        )?,
    )?;
    Ok(p)
}

fn short(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.2e}")
    } else {
        format!("{v}")
    }
}

/// Convergence and parameter-trace figures of one stage.
fn stage_figures(
    out: &Path,
    stage: &str,
    s: &SearchOutcome,
    params: &[Parameter],
    target: f64,
) -> Result<Vec<PathBuf>> {
    let mut runs = 0.0;
    let misfits: Vec<(f64, Option<f64>)> = s
        .evaluations
        .iter()
        .map(|e| {
            runs += e.dem_runs as f64;
            (runs, e.misfit)
        })
        .collect();
    let p1 = out.join(format!("convergence_{stage}.svg"));
    svg_atomic(
        &p1,
        &crate::report::calibration_svg::convergence_svg(
            &format!("Stage {stage}: misfit against DEM runs"),
            &misfits,
            target,
            &[],
        )?,
    )?;
    let series: Vec<Series> = params
        .iter()
        .enumerate()
        .map(|(k, p)| Series {
            label: format!(
                "{} ({}–{}, {:?})",
                p.name,
                short(p.lower),
                short(p.upper),
                p.scale
            )
            .to_lowercase(),
            points: s
                .evaluations
                .iter()
                .enumerate()
                .map(|(i, e)| (i as f64 + 1.0, e.unit[k]))
                .collect(),
            colour: 2 + k,
            line: true,
            hollow: false,
        })
        .collect();
    let p2 = out.join(format!("traces_{stage}.svg"));
    svg_atomic(
        &p2,
        &crate::report::calibration_svg::xy_svg(
            &format!("Stage {stage}: parameter traces (position within the bounds)"),
            ("evaluated point", "position within bounds (0–1)"),
            (false, false),
            &series,
        )?,
    )?;
    Ok(vec![p1, p2])
}

/// Writes `direct_nelder_mead.json`: the benchmark baseline's starts beside the surrogate
/// search's DEM runs to the target (`benches/calibration_vs_nm.sh` takes the medians).
pub fn write_direct_report(
    out: &Path,
    budget: usize,
    target: f64,
    surrogate_runs_to_target: Option<usize>,
    starts: &[DirectOutcome],
) -> Result<PathBuf> {
    let report = serde_json::json!({
        "budget_points": budget,
        "target_misfit": target,
        "surrogate_dem_runs_to_target": surrogate_runs_to_target,
        "starts": starts,
    });
    let p = out.join("direct_nelder_mead.json");
    write_file_atomic(&p, serde_json::to_string_pretty(&report)?.as_bytes())?;
    Ok(p)
}
