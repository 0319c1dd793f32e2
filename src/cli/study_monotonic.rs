//! `cemdem study time-step|loading-rate|damping|resolution <monotonic scene> --out <dir>`.

use std::path::Path;

use plotters::prelude::*;

use super::study::StudyArgs;
use crate::error::{Error, InputError};
use crate::output::{OutputDir, write_file};
use crate::report::error_svg::error_chart;
use crate::report::plot_err;
use crate::scene::{Scene, TestSection};
use crate::study::{MonotonicKnob, Outcome, errors, outcome, pareto};

/// The cached reference.
#[derive(serde::Serialize, serde::Deserialize)]
struct Cached {
    key: String,
    outcome: Outcome,
}

/// Checks one setting of a knob: a finite number in the knob's range, and a scene the scene
/// loader's rules accept once the setting is applied.
fn check_setting(knob: MonotonicKnob, scene: &Scene, arg: &str, v: f64) -> Result<(), Error> {
    use super::args;
    match knob {
        // Beyond twice the estimated critical step the leapfrog scheme diverges.
        MonotonicKnob::TimeStep => args::number(arg, v, 0.0, 2.0, true)?,
        MonotonicKnob::LoadingRate => args::number(arg, v, 0.0, 100.0, true)?,
        _ if !v.is_finite() => return Err(args::bad(arg, v, "a finite number")),
        _ => {}
    }
    args::scene_rules(arg, v, &knob.apply(scene, v))
}

/// Executes a monotonic fidelity study.
pub fn execute(a: &StudyArgs, knob: MonotonicKnob) -> Result<(), Error> {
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
    let (default_settings, default_ref) = knob.defaults();
    let settings = if a.settings.is_empty() {
        default_settings
    } else {
        a.settings.clone()
    };
    for &v in &settings {
        check_setting(knob, &scene, "--settings", v)?;
    }
    if let Some(r) = a.reference {
        check_setting(knob, &scene, "--reference", r)?;
    }
    let reference = a.reference.unwrap_or(default_ref);
    let dir = OutputDir::create(&a.out)?;
    let run = |v: f64| super::with_threads(a.threads, || outcome(knob, &scene, v, a.samples))?;
    let cache = a
        .out
        .with_extension(format!("reference-{}.json", knob.setting_name()));
    let key = format!(
        "{}\n{}\n{}\n{reference}\n{}\n{}",
        env!("CARGO_PKG_VERSION"),
        crate::solver::model_revision_tag(),
        knob.setting_name(),
        a.samples,
        std::fs::read_to_string(&a.scene).unwrap_or_default()
    );
    let cached = std::fs::read_to_string(&cache)
        .ok()
        .and_then(|t| serde_json::from_str::<Cached>(&t).ok())
        .filter(|c| c.key == key);
    let r = match cached {
        Some(c) => {
            eprintln!("reference from {}", cache.display());
            c.outcome
        }
        None => {
            eprintln!("reference: {} = {reference} …", knob.setting_name());
            let o = run(reference)?;
            let text = serde_json::to_string(&Cached {
                key: key.clone(),
                outcome: o.clone(),
            })?;
            write_file(&cache, text.as_bytes())?;
            o
        }
    };
    let mut rows = Vec::new();
    for &v in &settings {
        let o = run(v)?;
        let e = errors(&o, &r);
        eprintln!(
            "  {} = {v}: strength {:.4} MPa (error {:.2} %), modulus error {:.2} %, curve {:.3}, {:.1} s",
            knob.setting_name(),
            o.strength.0,
            100.0 * e.rel[0],
            100.0 * e.rel[1],
            e.curve,
            o.wall_s
        );
        rows.push((o, e));
    }
    let worst: Vec<(f64, f64)> = rows
        .iter()
        .map(|(o, e)| (o.wall_s, e.rel.iter().cloned().fold(e.curve, f64::max)))
        .collect();
    let front = pareto(&worst);
    let mut csv = format!(
        "{},wall_s,discs,flexural_strength_mpa,rel_error_strength,se_strength,rel_error_modulus,\
         se_modulus,rel_error_strain_at_peak,se_strain_at_peak,rel_error_cycles_to_failure,\
         rel_error_curve,pareto\n",
        knob.setting_name()
    );
    let line = |o: &Outcome, e: Option<&crate::study::Errors>, p: bool| {
        let (rel, se, c) = e.map_or(([0.0; 3], [0.0; 3], 0.0), |e| (e.rel, e.se, e.curve));
        format!(
            "{},{:.3},{:.0},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},,{:.5},{}\n",
            if o.setting.is_nan() {
                "reference".to_string()
            } else {
                o.setting.to_string()
            },
            o.wall_s,
            o.discs,
            o.strength.0,
            rel[0],
            se[0],
            rel[1],
            se[1],
            rel[2],
            se[2],
            c,
            p
        )
    };
    csv.push_str(&line(&r, None, false));
    for ((o, e), p) in rows.iter().zip(&front) {
        csv.push_str(&line(o, Some(e), *p));
    }
    write_file(&dir.file("error_vs_runtime.csv"), csv.as_bytes())?;
    plot(
        &dir.file("error_vs_runtime.svg"),
        knob,
        &rows,
        &front,
        r.wall_s,
    )?;
    dir.commit()?;
    crate::output::bundle::write_index(&a.out, "cemdem study — figures")?;
    Ok(())
}

fn plot(
    path: &Path,
    knob: MonotonicKnob,
    rows: &[(Outcome, crate::study::Errors)],
    front: &[bool],
    ref_wall: f64,
) -> Result<(), Error> {
    let floor = 1e-4;
    let pts: Vec<(f64, [f64; 4])> = rows
        .iter()
        .map(|(o, e)| {
            (
                o.wall_s,
                [e.rel[0], e.rel[1], e.rel[2], e.curve].map(|v| v.max(floor)),
            )
        })
        .collect();
    let wmin = pts.iter().map(|p| p.0).fold(ref_wall, f64::min) / 2.0;
    let wmax = pts.iter().map(|p| p.0).fold(ref_wall, f64::max) * 2.0;
    let emax = pts
        .iter()
        .flat_map(|p| p.1)
        .filter(|v| v.is_finite())
        .fold(0.01, f64::max)
        * 2.0;
    let root = SVGBackend::new(path, (820, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = error_chart(
        &root,
        &format!("{}: error against wall time", knob.setting_name()),
        (wmin, wmax),
        (floor, emax),
        "wall time per run (s, log)",
        "relative error against the reference (–, log)",
    )?;
    let series = [
        ("flexural strength", BLUE),
        ("flexural modulus", RED),
        ("strain at peak", GREEN),
        ("stress–strain curve (RMS / strength)", BLACK),
    ];
    for (k, (label, colour)) in series.into_iter().enumerate() {
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.1[k].is_finite())
                    .map(|p| Circle::new((p.0, p.1[k]), 5, colour.filled())),
            )
            .map_err(plot_err)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
    }
    // Pareto front of (wall time, worst error).
    let mut f: Vec<(f64, f64)> = pts
        .iter()
        .zip(front)
        .filter(|(_, p)| **p)
        .map(|(p, _)| (p.0, p.1.iter().cloned().fold(floor, f64::max)))
        .collect();
    f.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(f, BLACK.mix(0.5).stroke_width(2)))
        .map_err(plot_err)?
        .label("Pareto front (worst error)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.5)));
    for (o, _) in rows {
        let worst = pts
            .iter()
            .find(|p| p.0 == o.wall_s)
            .map_or(floor, |p| p.1.iter().cloned().fold(floor, f64::max));
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{}", o.setting),
                (o.wall_s, worst * 1.4),
                ("sans-serif", 12),
            )))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
