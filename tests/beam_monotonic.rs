//! Integration tests of the virtual monotonic four-point-bending test.

use std::path::Path;

use cemdem::lab::{BeamDims, MonotonicResult};
use cemdem::lab::{MonotonicRun, run_monotonic_scene};
use cemdem::scene::Scene;

fn run(scene: &str, threads: usize) -> MonotonicRun {
    let scene = Scene::load(Path::new(scene)).expect("scene loads");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run_monotonic_scene(&scene, &mut |_| {}))
        .expect("run completes")
}

/// Tangent stiffness dP/dδ by least squares over the points with load in [lo, hi] × peak on
/// the rising branch.
fn tangent(r: &MonotonicResult, lo: f64, hi: f64) -> f64 {
    let pts: Vec<_> = r.curve[..=r.peak_index]
        .iter()
        .filter(|c| c.load >= lo * r.peak_load && c.load <= hi * r.peak_load)
        .collect();
    assert!(pts.len() >= 4, "too few points in [{lo}, {hi}] of the peak");
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|c| c.deflection).sum::<f64>() / n,
        pts.iter().map(|c| c.load).sum::<f64>() / n,
    );
    let sxy: f64 = pts
        .iter()
        .map(|c| (c.deflection - mx) * (c.load - my))
        .sum();
    let sxx: f64 = pts.iter().map(|c| (c.deflection - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn quick_beam_has_three_stages_and_cracks_start_at_the_bottom_between_the_loading_rollers() {
    let run = run("data/scenes/quick_monotonic.toml", 2);
    let r = &run.result;
    let s = &run.summary;
    assert!(s.flexural_strength_mpa > 0.0 && s.flexural_modulus_mpa > 0.0);
    // Linear stage: the tangent at 10–40 % of the peak agrees with the chord modulus, and the
    // stress/strain ratio there matches eq. 16.
    let k_lin = tangent(r, 0.1, 0.4);
    let dims: BeamDims = run.rig.dims();
    let e_lin = dims.flexural_modulus(k_lin, 1.0);
    assert!(
        (e_lin / r.flexural_modulus - 1.0).abs() < 0.25,
        "linear stage: {e_lin} vs {}",
        r.flexural_modulus
    );
    // Non-linear pre-peak stage: the tangent at 80–97 % of the peak is much softer.
    let k_pre = tangent(r, 0.8, 0.97);
    assert!(
        k_pre < 0.6 * k_lin,
        "no hardening stage: tangent {k_pre} vs linear {k_lin}"
    );
    // Post-peak stage: the load falls below the stop ratio after the peak.
    let last = r.curve.last().unwrap();
    assert!(
        r.peak_index + 5 < r.curve.len(),
        "the test stopped at the peak"
    );
    assert!(last.deflection > r.curve[r.peak_index].deflection);
    assert!(
        last.load < 0.5 * r.peak_load,
        "no post-peak drop: {} vs peak {}",
        last.load,
        r.peak_load
    );
    // Quasi-static at the peak.
    assert!(s.kinetic_to_strain_energy_at_peak < 0.01);
    // First cracks: bottom third of the depth, between the loading rollers.
    let cracks = run.cracks.as_ref().expect("crack output requested");
    assert!(cracks.len() >= 3, "only {} cracked bonds", cracks.len());
    let (_, load_x) = run.rig.roller_x();
    for c in cracks.iter().take(3) {
        assert!(c.y < run.rig.depth / 3.0, "first crack at y = {} m", c.y);
        assert!(
            c.x > load_x[0] && c.x < load_x[1],
            "first crack at x = {} m",
            c.x
        );
    }
}

/// Bit-identity across thread counts is tested in `tests/determinism.rs`, on a specimen that
/// splits the step into several tasks; here only that the seed matters.
#[test]
fn a_different_seed_gives_a_different_specimen() {
    let a = run("tests/data/tiny_monotonic.toml", 1);
    let scene = Scene::load(Path::new("tests/data/tiny_monotonic.toml"))
        .unwrap()
        .with_seed(4);
    let c = run_monotonic_scene(&scene, &mut |_| {}).unwrap();
    assert_ne!(
        c.summary.flexural_strength_mpa,
        a.summary.flexural_strength_mpa
    );
}
