//! `cemdem study <knob> <scene.toml> --out <dir>`: error against run time of a fidelity knob.
//!
//! `cycle-jump` runs the cyclic test with every cycle explicit (ΔN = 1, the reference) and
//! with each jump tolerance (damage increment per jump), on the same packing. The monotonic
//! knobs (`time-step`, `loading-rate`, `damping`, `resolution`) are in [`crate::study`]. Each
//! writes `error_vs_runtime.csv` and `error_vs_runtime.svg`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use plotters::prelude::*;

use crate::error::Error;
use crate::lab::CycleRecord;
use crate::lab::run_cyclic_scene;
use crate::output::{OutputDir, write_file};
use crate::report::error_svg::error_chart;
use crate::report::plot_err;
use crate::scene::TestSection;
use crate::study::MonotonicKnob;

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

/// The cached ΔN = 1 reference run.
#[derive(serde::Serialize, serde::Deserialize)]
struct Reference {
    key: String,
    cycles_to_failure: f64,
    wall_s: f64,
    explicit_cycles: usize,
    initial_modulus: f64,
    cycles: Vec<CycleRecord>,
}

struct Row {
    setting: f64,
    wall_s: f64,
    n_f: f64,
    explicit: usize,
    err_nf: f64,
    err_curve: f64,
    /// `limit:count;…` of the run's explicit cycles (empty for the reference).
    limits: String,
}

/// Modulus ratio of the reference at cycle `n` (linear interpolation).
fn ratio_at(reference: &[CycleRecord], e0: f64, n: f64) -> f64 {
    let k = reference.partition_point(|c| c.cycle < n);
    if k == 0 {
        return reference[0].modulus / e0;
    }
    if k >= reference.len() {
        return reference[reference.len() - 1].modulus / e0;
    }
    let (a, b) = (&reference[k - 1], &reference[k]);
    let t = (n - a.cycle) / (b.cycle - a.cycle);
    (a.modulus + t * (b.modulus - a.modulus)) / e0
}

/// Executes `cemdem study`.
pub fn execute(a: &StudyArgs) -> Result<(), Error> {
    super::args::threads("--threads", a.threads)?;
    super::args::count("--samples", a.samples as u64, 1, 1000)?;
    let knob = match a.knob {
        Knob::CycleJump => return cycle_jump(a),
        Knob::TimeStep => MonotonicKnob::TimeStep,
        Knob::LoadingRate => MonotonicKnob::LoadingRate,
        Knob::Damping => MonotonicKnob::Damping,
        Knob::Resolution => MonotonicKnob::Resolution,
        Knob::MassFloor => MonotonicKnob::MassFloor,
    };
    super::study_monotonic::execute(a, knob)
}

/// The cycle-jump study.
fn cycle_jump(a: &StudyArgs) -> Result<(), Error> {
    let scene = super::load_cyclic(&a.scene, "the cycle-jump study")?;
    for &tol in &a.tolerances {
        let mut sc = scene.clone();
        if let TestSection::Cyclic(t) = &mut sc.file.test {
            t.jump_damage = tol;
        }
        super::args::scene_rules("--tolerances", tol, &sc)?;
        if tol <= 0.0 {
            return Err(super::args::bad(
                "--tolerances",
                tol,
                "a damage increment per jump in (0, 1) (the ΔN = 1 reference always runs)",
            ));
        }
    }
    let dir = OutputDir::create(&a.out)?;
    let run_with = |tol: f64| {
        let mut sc = scene.clone();
        if let TestSection::Cyclic(t) = &mut sc.file.test {
            t.jump_damage = tol;
        }
        super::with_threads(a.threads, || run_cyclic_scene(&sc, &mut |_| {}))?
    };
    // The ΔN = 1 reference is expensive: cache it beside the output, keyed by the scene text
    // and the code and model versions.
    let cache = a.out.with_extension("reference.json");
    let key = format!(
        "{}\n{}\n{}",
        env!("CARGO_PKG_VERSION"),
        crate::solver::model_revision_tag(),
        std::fs::read_to_string(&a.scene).unwrap_or_default()
    );
    let cached: Option<Reference> = std::fs::read_to_string(&cache)
        .ok()
        .and_then(|t| serde_json::from_str::<Reference>(&t).ok())
        .filter(|r| r.key == key);
    let reference = match cached {
        Some(r) => {
            eprintln!("reference (ΔN = 1) from {}", cache.display());
            r
        }
        None => {
            eprintln!("reference: every cycle explicit (ΔN = 1) …");
            let run = run_with(0.0)?;
            let r = Reference {
                key: key.clone(),
                cycles_to_failure: run.summary.cycles_to_failure,
                wall_s: run.summary.wall_s,
                explicit_cycles: run.summary.explicit_cycles,
                initial_modulus: run.result.initial_modulus,
                cycles: run.result.cycles.clone(),
            };
            let text = serde_json::to_string(&r)?;
            write_file(&cache, text.as_bytes())?;
            r
        }
    };
    eprintln!(
        "  N_f = {:.0}, {:.1} s",
        reference.cycles_to_failure, reference.wall_s
    );
    let s_ref = &reference;
    let mut rows = vec![Row {
        setting: 0.0,
        wall_s: s_ref.wall_s,
        n_f: s_ref.cycles_to_failure,
        explicit: s_ref.explicit_cycles,
        err_nf: 0.0,
        err_curve: 0.0,
        limits: String::new(),
    }];
    for &tol in &a.tolerances {
        let run = run_with(tol)?;
        let (r, s) = (&run.result, &run.summary);
        let e0 = r.initial_modulus;
        let sq: f64 = r
            .cycles
            .iter()
            .map(|c| {
                (c.modulus / e0 - ratio_at(&reference.cycles, reference.initial_modulus, c.cycle))
                    .powi(2)
            })
            .sum();
        let row = Row {
            setting: tol,
            wall_s: s.wall_s,
            n_f: s.cycles_to_failure,
            explicit: s.explicit_cycles,
            err_nf: (s.cycles_to_failure / s_ref.cycles_to_failure - 1.0).abs(),
            err_curve: (sq / r.cycles.len().max(1) as f64).sqrt(),
            limits: s
                .jump_limits
                .iter()
                .map(|(l, n)| format!("{}:{n}", l.name()))
                .collect::<Vec<_>>()
                .join(";"),
        };
        eprintln!(
            "  tolerance {tol}: N_f = {:.0} (error {:.2} %), curve RMS {:.4}, {} explicit cycles, {:.1} s ({:.1}× faster)",
            row.n_f,
            row.err_nf * 100.0,
            row.err_curve,
            row.explicit,
            row.wall_s,
            s_ref.wall_s / row.wall_s
        );
        rows.push(row);
    }
    let mut csv = String::from(
        "jump_damage,wall_s,speedup,cycles_to_failure,explicit_cycles,rel_error_cycles_to_failure,rms_error_modulus_ratio,pareto,jump_limits\n",
    );
    // Pareto front of (wall time, worst error) over the jump settings (the reference is
    // the yardstick, not a candidate).
    let front = crate::study::pareto(
        &rows[1..]
            .iter()
            .map(|r| (r.wall_s, r.err_nf.max(r.err_curve)))
            .collect::<Vec<_>>(),
    );
    for (k, r) in rows.iter().enumerate() {
        csv.push_str(&format!(
            "{},{:.3},{:.2},{},{},{:.5},{:.5},{},{}\n",
            r.setting,
            r.wall_s,
            s_ref.wall_s / r.wall_s,
            r.n_f,
            r.explicit,
            r.err_nf,
            r.err_curve,
            k > 0 && front[k - 1],
            r.limits
        ));
    }
    write_file(&dir.file("error_vs_runtime.csv"), csv.as_bytes())?;
    plot(
        &dir.file("error_vs_runtime.svg"),
        &rows[1..],
        &a.scene.display().to_string(),
    )?;
    dir.commit()?;
    crate::output::bundle::write_index(&a.out, "cemdem study — figures")?;
    Ok(())
}

fn plot(path: &std::path::Path, rows: &[Row], scene: &str) -> Result<(), Error> {
    let floor = 1e-4;
    let wmin = rows.iter().map(|r| r.wall_s).fold(f64::INFINITY, f64::min) / 2.0;
    let wmax = rows.iter().map(|r| r.wall_s).fold(0.0, f64::max) * 2.0;
    let emax = rows
        .iter()
        .map(|r| r.err_nf.max(r.err_curve))
        .fold(0.01, f64::max)
        * 2.0;
    let root = SVGBackend::new(path, (800, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = error_chart(
        &root,
        &format!("Cycle jumping: error against wall time — {scene}"),
        (wmin, wmax),
        (floor, emax),
        "wall time (s, log)",
        "error against ΔN = 1 (–, log)",
    )?;
    let nf: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.wall_s, r.err_nf.max(floor)))
        .collect();
    let cv: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.wall_s, r.err_curve.max(floor)))
        .collect();
    chart
        .draw_series(nf.iter().map(|&p| Circle::new(p, 6, BLUE.filled())))
        .map_err(plot_err)?
        .label("relative error of N_f")
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.filled()));
    chart
        .draw_series(cv.iter().map(|&p| TriangleMarker::new(p, 7, RED.filled())))
        .map_err(plot_err)?
        .label("RMS error of the modulus-ratio curve")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, RED.filled()));
    for r in rows {
        chart
            .draw_series(std::iter::once(Text::new(
                format!("tol {}", r.setting),
                (r.wall_s, r.err_nf.max(floor) * 1.3),
                ("sans-serif", 12),
            )))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
