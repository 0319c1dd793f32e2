//! `cemdem bench`: cost of the solver step on a bonded beam under load, at several beam sizes
//! and thread counts, with the memory per disc.
//!
//! Each (size, threads) case runs in a child process of its own (`cemdem bench --child …`), so
//! the peak resident set size it reports (`VmHWM` of `/proc/self/status`) belongs to that case
//! alone: packing, bonding and stepping one beam.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use clap::Args;
use serde::{Deserialize, Serialize};

use crate::error::{Error, InputError};
use crate::lab::four_point::install_rollers;
use crate::lab::{self, Rig};
use crate::output::write_file;
use crate::scene::Scene;
use crate::solver::grid::pairs_within;
use crate::solver::{
    BondLaw, DamagePlastic, DamagePlasticFatigue, FatigueParams, Particles, Solver,
};
use crate::specimen::packing::spatial_order;

/// Arguments of `cemdem bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scene whose specimen is stepped.
    #[arg(default_value = "data/scenes/four_point_monotonic.toml")]
    pub scene: PathBuf,
    /// Timed steps per measurement.
    #[arg(long, default_value_t = 3000)]
    pub steps: u64,
    /// Repetitions (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Thread counts to measure, comma separated (0 = all cores).
    #[arg(long, default_value = "1,0", value_delimiter = ',')]
    pub threads: Vec<usize>,
    /// Approximate disc counts of scaled beams (length, depth and spans scaled together, the
    /// grading kept), comma separated; without it the scene's own beam is measured.
    #[arg(long, value_delimiter = ',')]
    pub discs: Vec<usize>,
    /// Step the discs of this file (`x y r` in metres per line, `#` comments) instead of a
    /// packed specimen, bonded where the centre distance is below `--bond-factor` × (r1 + r2),
    /// in a 4PB rig of span 180 mm and loading span 60 mm: the set-up of the YADE peer script.
    #[arg(long)]
    pub disc_file: Option<PathBuf>,
    /// Bond rule of `--disc-file`.
    #[arg(long, default_value_t = 1.05)]
    pub bond_factor: f64,
    /// Also write the table as CSV to this file (an existing file is replaced only if it is
    /// a table this benchmark wrote, or with `--overwrite`).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Replace a `--csv` file that cemdem did not write.
    #[arg(long)]
    pub overwrite: bool,
    /// Step with the fatigue extension of the bond law (seed-paper Paris parameters), as a
    /// cyclic test does, instead of the plain damage–plasticity law of a monotonic test
    #[arg(long)]
    pub fatigue: bool,
    /// Measure the quasi-static solver instead of the explicit step: per disc count, the
    /// cost of one factorisation of the tangent and of one Newton iteration (a residual
    /// evaluation and a solve with the kept factor), the factor's entries and its memory per
    /// disc, and the growth exponents against disc count.
    #[arg(long = "static")]
    pub quasi_static: bool,
    /// Internal: measure one case in this process and print it as one JSON line.
    #[arg(long, hide = true)]
    pub child: bool,
}

/// One measured case.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Case {
    threads: usize,
    discs: usize,
    bonds: usize,
    contacts: usize,
    ns_per_bond_step: f64,
    ns_per_particle_step: f64,
    /// Bytes held by the solver's arrays.
    solver_bytes: usize,
    /// Peak resident set size of the whole process (bytes), 0 if unknown.
    peak_rss_bytes: usize,
    /// Time to pack, bond and install the beam (s).
    setup_s: f64,
}

/// One measured case of the quasi-static solver.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StaticCase {
    discs: usize,
    bonds: usize,
    unknowns: usize,
    factor_entries: usize,
    /// Median time of one factorisation, assembly included (s).
    factorisation_s: f64,
    /// Median time of one Newton iteration with the kept factor (s).
    iteration_s: f64,
    /// Factor values and row indices (8 bytes each) per disc.
    factor_bytes_per_disc: f64,
    peak_rss_bytes: usize,
    setup_s: f64,
}

/// Executes `cemdem bench`.
///
/// Long because it validates every argument, runs each case in a child process and prints the table.
pub fn execute(a: &BenchArgs) -> Result<(), Error> {
    use super::args;
    args::count("--steps", a.steps, 1, 10_000_000)?;
    args::count("--repeats", a.repeats as u64, 1, 100)?;
    for &t in &a.threads {
        args::threads("--threads", t)?;
    }
    for &n in &a.discs {
        args::count("--discs", n as u64, 100, 2_000_000)?;
    }
    args::number("--bond-factor", a.bond_factor, 1.0, 2.0, true)?;
    let scene = Scene::load(&a.scene)?;
    if let Some(f) = &a.disc_file {
        peer_discs(f, a.bond_factor)?;
    }
    if let Some(path) = &a.csv
        && !a.child
    {
        // A table this benchmark wrote starts with one of its two headers.
        crate::output::folder::check_file(path, a.overwrite, &|t: &str| {
            t.starts_with("threads,discs,bonds,") || t.starts_with("discs,bonds,unknowns,")
        })?;
    }
    if a.child && a.quasi_static {
        let target = a.discs.first().copied();
        let case = super::with_threads(1, || {
            let params = scene.cohesive_params()?;
            let t_setup = Instant::now();
            let solver = match &a.disc_file {
                Some(f) => peer_beam(&scene, f, a.bond_factor, DamagePlastic { params })?,
                None => scaled_beam(&scene, target, DamagePlastic { params })?,
            };
            measure_static(solver, t_setup, a.repeats)
        })??;
        println!("{}", serde_json::to_string(&case)?);
        return Ok(());
    }
    if a.quasi_static {
        return execute_static(a);
    }
    if a.child {
        let t = a.threads.first().copied().unwrap_or(1);
        let target = a.discs.first().copied();
        let case = super::with_threads(t, || {
            let params = scene.cohesive_params()?;
            if a.fatigue {
                let fatigue = FatigueParams::seed_paper();
                child_case_with(
                    a,
                    &scene,
                    DamagePlasticFatigue { params, fatigue },
                    target,
                    t,
                )
            } else {
                child_case_with(a, &scene, DamagePlastic { params }, target, t)
            }
        })??;
        println!("{}", serde_json::to_string(&case)?);
        return Ok(());
    }
    println!(
        "scene {}{}; {} steps × {} repeats, median; one process per case",
        a.scene.display(),
        if a.fatigue { ", fatigue law" } else { "" },
        a.steps,
        a.repeats
    );
    println!(
        "threads | discs | bonds | ns/bond-step | ns/particle-step | speed-up | solver B/disc | peak RSS B/disc"
    );
    let sizes = sizes(a);
    let mut csv = String::from(
        "threads,discs,bonds,contacts,ns_per_bond_step,ns_per_particle_step,speedup,\
         solver_bytes_per_disc,peak_rss_bytes_per_disc,setup_s\n",
    );
    for size in sizes {
        let mut single = None;
        for &t in &a.threads {
            let c = child_case(a, size, t)?;
            let base = *single.get_or_insert(c.ns_per_particle_step);
            let speedup = base / c.ns_per_particle_step;
            let per_disc = |b: usize| b as f64 / c.discs as f64;
            println!(
                "{:>7} | {:>5} | {:>5} | {:>12.2} | {:>16.2} | {:>8.2} | {:>13.0} | {:>15.0}",
                c.threads,
                c.discs,
                c.bonds,
                c.ns_per_bond_step,
                c.ns_per_particle_step,
                speedup,
                per_disc(c.solver_bytes),
                per_disc(c.peak_rss_bytes)
            );
            csv.push_str(&format!(
                "{},{},{},{},{:.3},{:.3},{:.3},{:.1},{:.1},{:.2}\n",
                c.threads,
                c.discs,
                c.bonds,
                c.contacts,
                c.ns_per_bond_step,
                c.ns_per_particle_step,
                speedup,
                per_disc(c.solver_bytes),
                per_disc(c.peak_rss_bytes),
                c.setup_s
            ));
        }
    }
    if let Some(path) = &a.csv {
        write_file(path, csv.as_bytes())?;
    }
    Ok(())
}

/// Builds the child's beam (a peer disc file, or the scene's beam scaled to `target` discs)
/// with `law` and times its step.
fn child_case_with<L: BondLaw>(
    a: &BenchArgs,
    scene: &Scene,
    law: L,
    target: Option<usize>,
    threads: usize,
) -> Result<Case, Error> {
    let t_setup = Instant::now();
    let solver = match &a.disc_file {
        Some(f) => peer_beam(scene, f, a.bond_factor, law)?,
        None => scaled_beam(scene, target, law)?,
    };
    measure(solver, t_setup, a.steps, a.repeats, threads)
}

/// The quasi-static table: one child process per size, one thread, then the growth
/// exponents of the factorisation and iteration costs (least squares of log cost on log
/// discs).
fn execute_static(a: &BenchArgs) -> Result<(), Error> {
    println!(
        "scene {}; quasi-static solver, one thread, {} repeats, median; one process per case",
        a.scene.display(),
        a.repeats
    );
    println!(
        "discs | bonds | unknowns | factor entries | factorisation ms | iteration ms | factor B/disc | peak RSS B/disc"
    );
    let sizes = sizes(a);
    let mut csv = String::from(
        "discs,bonds,unknowns,factor_entries,factorisation_ms,iteration_ms,\
         factor_bytes_per_disc,peak_rss_bytes_per_disc,setup_s\n",
    );
    let mut cases = Vec::new();
    for size in sizes {
        let out = child_output(a, size, 1)?;
        let c: StaticCase = serde_json::from_str(&out)
            .map_err(|e| Error::Bench(format!("unreadable benchmark result {out:?}: {e}")))?;
        let rss = c.peak_rss_bytes as f64 / c.discs as f64;
        println!(
            "{:>5} | {:>5} | {:>8} | {:>14} | {:>16.2} | {:>12.3} | {:>13.0} | {:>15.0}",
            c.discs,
            c.bonds,
            c.unknowns,
            c.factor_entries,
            c.factorisation_s * 1e3,
            c.iteration_s * 1e3,
            c.factor_bytes_per_disc,
            rss
        );
        csv.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.1},{:.1},{:.2}\n",
            c.discs,
            c.bonds,
            c.unknowns,
            c.factor_entries,
            c.factorisation_s * 1e3,
            c.iteration_s * 1e3,
            c.factor_bytes_per_disc,
            rss,
            c.setup_s
        ));
        cases.push(c);
    }
    if cases.len() >= 2 {
        let slope = |f: &dyn Fn(&StaticCase) -> f64| {
            let pts: Vec<(f64, f64)> = cases
                .iter()
                .map(|c| ((c.discs as f64).ln(), f(c).ln()))
                .collect();
            let n = pts.len() as f64;
            let (mx, my) = (
                pts.iter().map(|p| p.0).sum::<f64>() / n,
                pts.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
            sxy / sxx
        };
        println!(
            "growth with disc count: factorisation n^{:.2}, iteration n^{:.2}, factor entries n^{:.2}",
            slope(&|c| c.factorisation_s),
            slope(&|c| c.iteration_s),
            slope(&|c| c.factor_entries as f64)
        );
    }
    if let Some(path) = &a.csv {
        write_file(path, csv.as_bytes())?;
    }
    Ok(())
}

/// Seats the beam at a small load (elastic), then times factorisations and
/// iterations at that state under load control.
fn measure_static<L: BondLaw>(
    mut solver: Solver<L>,
    t_setup: Instant,
    repeats: usize,
) -> Result<StaticCase, Error> {
    use crate::lab::four_point::LOADING_ROLLERS;
    use crate::solver::{Control, QuasiStatic, StaticSettings};
    let setup_s = t_setup.elapsed().as_secs_f64();
    let mut qs = QuasiStatic::new(&solver, &LOADING_ROLLERS, StaticSettings::default());
    let fail = |e| Error::Bench(format!("the static solver found no equilibrium: {e:?}"));
    let depth = solver.particles.y.iter().cloned().fold(f64::MIN, f64::max)
        - solver.particles.y.iter().cloned().fold(f64::MAX, f64::min);
    // A load of 1 % of σt times the beam's section (about 1.6 % of the full-size beam's
    // strength), reached in two steps as a cyclic test seats: elastic.
    let load = 0.01 * solver.law.params().tensile_strength * solver.numerics.thickness * depth;
    for p in [0.1 * load, load] {
        qs.solve(&mut solver, Control::Load(p)).map_err(fail)?;
    }
    let median = |mut t: Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let reps = repeats.max(3);
    let mut tf = Vec::new();
    for _ in 0..reps {
        let t0 = Instant::now();
        qs.factorise_committed(&solver, true).map_err(fail)?;
        tf.push(t0.elapsed().as_secs_f64());
    }
    let mut ti = Vec::new();
    for _ in 0..reps {
        let t0 = Instant::now();
        std::hint::black_box(qs.iterate_committed(&solver, true));
        ti.push(t0.elapsed().as_secs_f64());
    }
    let n = solver.particles.len();
    let entries = qs.stats.factor_entries as usize;
    Ok(StaticCase {
        discs: n,
        bonds: solver.bonds.len(),
        unknowns: 3 * n + 1,
        factor_entries: entries,
        factorisation_s: median(tf),
        iteration_s: median(ti),
        factor_bytes_per_disc: (16 * entries) as f64 / n as f64,
        peak_rss_bytes: peak_rss_bytes(),
        setup_s,
    })
}

/// Runs one case in a child process and parses its JSON line.
fn child_case(a: &BenchArgs, size: Option<usize>, threads: usize) -> Result<Case, Error> {
    let line = child_output(a, size, threads)?;
    serde_json::from_str(&line)
        .map_err(|e| Error::Bench(format!("unreadable benchmark result {line:?}: {e}")))
}

/// Runs one case in a child process and returns its last output line.
fn child_output(a: &BenchArgs, size: Option<usize>, threads: usize) -> Result<String, Error> {
    let exe = std::env::current_exe().map_err(|e| Error::io("the cemdem executable", e))?;
    let mut cmd = Command::new(exe);
    cmd.arg("bench")
        .arg(&a.scene)
        .arg("--child")
        .arg(format!("--steps={}", a.steps))
        .arg(format!("--repeats={}", a.repeats))
        .arg(format!("--threads={}", rayon_threads(threads)))
        .arg(format!("--bond-factor={}", a.bond_factor));
    if a.fatigue {
        cmd.arg("--fatigue");
    }
    if a.quasi_static {
        cmd.arg("--static");
    }
    if let Some(f) = &a.disc_file {
        cmd.arg("--disc-file").arg(f);
    }
    if let Some(n) = size {
        cmd.arg(format!("--discs={n}"));
    }
    let out = cmd
        .output()
        .map_err(|e| Error::Bench(format!("cannot start the benchmark child: {e}")))?;
    if !out.status.success() {
        return Err(Error::Bench(format!(
            "benchmark case (threads {threads}, discs {size:?}) failed: {}",
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(text.lines().last().unwrap_or_default().to_string())
}

/// The beam sizes of `--discs` (none: the scene's own beam).
fn sizes(a: &BenchArgs) -> Vec<Option<usize>> {
    if a.discs.is_empty() {
        vec![None]
    } else {
        a.discs.iter().map(|&n| Some(n)).collect()
    }
}

fn rayon_threads(t: usize) -> usize {
    if t == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        t
    }
}

/// Peak resident set size of this process (bytes), from `/proc/self/status`; 0 elsewhere.
fn peak_rss_bytes() -> usize {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else {
        return 0;
    };
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<usize>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// Discs of the scene's beam per unit of geometric scale², found by packing it once.
fn scale_for(scene: &Scene, target: usize) -> Result<f64, Error> {
    let spec = scene.packing_spec();
    let base = crate::specimen::generate(&spec, scene.file.specimen.bond_gap_ratio)?;
    let n0 = base.packing.r.len().max(1);
    Ok((target as f64 / n0 as f64).sqrt())
}

/// Packs and installs the scene's beam, scaled to about `target` discs.
fn scaled_beam<L: BondLaw>(
    scene: &Scene,
    target: Option<usize>,
    law: L,
) -> Result<Solver<L>, Error> {
    let mut scene = scene.clone();
    if let Some(n) = target {
        let s = scale_for(&scene, n)?;
        scene.file.specimen.length_mm *= s;
        scene.file.specimen.depth_mm *= s;
        scene.file.test.scale_spans(s);
    }
    Ok(lab::prepare(&scene, law)?.solver)
}

/// Disc centres x, y and radii (m).
type Discs = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Reads a peer-benchmark disc file: `x y r` (m) per line, `#` comments.
fn read_discs(path: &Path) -> Result<Discs, Error> {
    let name = path.display().to_string();
    let bad = |line: Option<usize>, value: String, allowed: &str| InputError {
        file: name.clone(),
        line,
        field: "x y r".into(),
        value,
        allowed: allowed.into(),
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(None, e.to_string(), "a readable text file"))?;
    let (mut x, mut y, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(str::parse)
            .collect::<Result<Vec<f64>, _>>()
            .ok()
            .filter(|v| v.len() == 3 && v[2] > 0.0 && v.iter().all(|c| c.is_finite()))
            .ok_or_else(|| {
                bad(
                    Some(k + 1),
                    line.to_string(),
                    "three finite numbers in metres, r > 0",
                )
            })?;
        x.push(v[0]);
        y.push(v[1]);
        r.push(v[2]);
    }
    if x.is_empty() {
        return Err(bad(None, "no discs".into(), "at least one `x y r` line").into());
    }
    let most = crate::scene::MAX_DISCS as usize;
    if x.len() > most {
        return Err(bad(
            None,
            format!("{} discs", x.len()),
            &format!("at most {most} discs"),
        )
        .into());
    }
    Ok((x, y, r))
}

/// The discs of a peer-benchmark file in a spatial order, and the pairs the peer's rule bonds
/// (centre distance below `factor` × (r1 + r2)); refused when no pair is bonded.
fn peer_discs(path: &Path, factor: f64) -> Result<(Discs, Vec<(u32, u32)>), Error> {
    let (x, y, r) = read_discs(path)?;
    let r_max = r.iter().cloned().fold(0.0, f64::max);
    let (x, y, r) = spatial_order(&x, &y, &r, 4.0 * r_max);
    let pairs: Vec<(u32, u32)> = pairs_within(&x, &y, &r, 2.0 * (factor - 1.0) * r_max)
        .into_iter()
        .filter(|&(i, j)| {
            let (i, j) = (i as usize, j as usize);
            (x[j] - x[i]).hypot(y[j] - y[i]) < factor * (r[i] + r[j])
        })
        .collect();
    if pairs.is_empty() {
        return Err(InputError {
            file: path.display().to_string(),
            line: None,
            field: "x y r".into(),
            value: format!(
                "{} discs, no two within --bond-factor {factor} × (r1 + r2)",
                x.len()
            ),
            allowed: "discs of a beam, at least two of them bonded (the benchmark times bonds)"
                .into(),
        }
        .into());
    }
    Ok(((x, y, r), pairs))
}

/// The discs of a peer-benchmark file, bonded by the peer's rule, in the peer's rig, with the
/// scene's material (the cost of a step does not depend on the parameter values).
fn peer_beam<L: BondLaw>(
    scene: &Scene,
    path: &Path,
    factor: f64,
    law: L,
) -> Result<Solver<L>, Error> {
    let ((x, y, r), pairs) = peer_discs(path, factor)?;
    let f = &scene.file;
    let thickness = f.specimen.thickness_mm * 1e-3;
    let particles = Particles::from_discs(&x, &y, &r, 2500.0, thickness);
    let numerics = lab::scene_numerics(scene);
    let mut solver = Solver::new(law, particles, &pairs, numerics);
    let extent = |c: &[f64]| {
        let hi = c
            .iter()
            .zip(&r)
            .map(|(v, q)| v + q)
            .fold(f64::MIN, f64::max);
        let lo = c
            .iter()
            .zip(&r)
            .map(|(v, q)| v - q)
            .fold(f64::MAX, f64::min);
        hi - lo
    };
    let rig = Rig {
        length: extent(&x),
        depth: extent(&y),
        width: thickness,
        span: 0.180,
        loading_span: 0.060,
        roller_radius: 0.005,
    };
    install_rollers(&mut solver, &rig);
    solver.numerics.dt = f.numerics.time_step_factor * solver.critical_time_step();
    Ok(solver)
}

/// Loads the beam a little and times the step.
fn measure<L: BondLaw>(
    mut solver: Solver<L>,
    t_setup: Instant,
    steps: u64,
    repeats: usize,
    threads: usize,
) -> Result<Case, Error> {
    let setup_s = t_setup.elapsed().as_secs_f64();
    // Load the beam a little so bonds are strained, as in a test.
    let speed = 5e-4;
    crate::lab::four_point::drive_loading_rollers(&mut solver, -speed);
    for _ in 0..500 {
        solver.step();
    }
    let mut times = Vec::new();
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        for _ in 0..steps {
            solver.step();
        }
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let t = times[times.len() / 2];
    let (n, b) = (solver.particles.len(), solver.bonds.len());
    Ok(Case {
        threads,
        discs: n,
        bonds: b,
        contacts: solver.contacts.pairs.len(),
        ns_per_bond_step: t * 1e9 / (steps as f64 * b as f64),
        ns_per_particle_step: t * 1e9 / (steps as f64 * n as f64),
        solver_bytes: solver.heap_bytes(),
        peak_rss_bytes: peak_rss_bytes(),
        setup_s,
    })
}
