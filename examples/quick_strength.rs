//! A quick monotonic four-point-bending test through the library: load the shipped quick
//! scene, run it on a packing of your choice, print the strength and the modulus.
//!
//! `cargo run --release --example quick_strength [seed]` (about 5 s on one core).

use std::path::Path;

use cemdem::lab::run_monotonic_scene;
use cemdem::scene::Scene;

fn main() -> Result<(), cemdem::error::Error> {
    let seed = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let scene = Scene::load(Path::new("data/scenes/quick_monotonic.toml"))?.with_seed(seed);
    let mut last = 0;
    let run = run_monotonic_scene(&scene, &mut |fraction| {
        let pct = (100.0 * fraction) as u32;
        if pct >= last + 25 {
            last = pct;
            eprintln!("{pct} % of the deflection budget");
        }
    })?;
    let s = &run.summary;
    println!(
        "seed {seed}: flexural strength {:.4} MPa, modulus {:.0} MPa, strain at peak {:.0} µε \
         ({} discs, {} bonds)",
        s.flexural_strength_mpa,
        s.flexural_modulus_mpa,
        s.strain_at_peak * 1e6,
        s.particles,
        s.bonds
    );
    Ok(())
}
