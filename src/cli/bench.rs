//! `cemdem bench`: cost of the solver step on a bonded beam under load.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use crate::error::Error;
use crate::io::scene::Scene;
use crate::lab::{self, Prepared};
use crate::solver::DamagePlastic;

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
}

/// Executes `cemdem bench`.
pub fn execute(a: &BenchArgs) -> Result<(), Error> {
    let scene = Scene::load(&a.scene)?;
    println!(
        "scene {}; {} steps × {} repeats, median",
        a.scene.display(),
        a.steps,
        a.repeats
    );
    println!("threads | discs | bonds | ns/bond-step | ns/particle-step | steps/s");
    for &t in &a.threads {
        let row = super::with_threads(t, || measure(&scene, a.steps, a.repeats))
            .map_err(Error::Other)??;
        println!(
            "{:>7} | {:>5} | {:>5} | {:>12.2} | {:>16.2} | {:>7.0}",
            rayon_threads(t),
            row.0,
            row.1,
            row.2,
            row.3,
            1e9 / (row.3 * row.0 as f64)
        );
    }
    Ok(())
}

fn rayon_threads(t: usize) -> usize {
    if t == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        t
    }
}

/// (discs, bonds, ns per bond-step, ns per particle-step).
fn measure(scene: &Scene, steps: u64, repeats: usize) -> Result<(usize, usize, f64, f64), Error> {
    let law = DamagePlastic {
        params: scene.cohesive_params(),
    };
    let Prepared { mut solver, .. } = lab::prepare(scene, law)?;
    // Load the beam a little so bonds are strained, as in a test.
    let speed = 5e-4;
    solver.rollers[2].vy = -speed;
    solver.rollers[3].vy = -speed;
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
    eprintln!(
        "  ({} unbonded contact candidates in the Verlet list)",
        solver.contacts.pairs.len()
    );
    Ok((
        n,
        b,
        t * 1e9 / (steps as f64 * b as f64),
        t * 1e9 / (steps as f64 * n as f64),
    ))
}
