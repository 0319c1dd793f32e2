//! Integration tests of the virtual monotonic four-point-bending test.

use std::path::Path;

use cemdem::lab::{BeamDims, MonotonicResult};
use cemdem::lab::{MonotonicRun, run_monotonic_scene};
use cemdem::scene::{Preset, Scene, SolverChoice};

fn run(scene: &str, threads: usize) -> MonotonicRun {
    run_scene(
        &Scene::load(Path::new(scene)).expect("scene loads"),
        threads,
    )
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

/// The scene with `[numerics] solver = "quasi_static"`.
fn quasi_static(path: &str) -> Scene {
    let mut scene = Scene::load(Path::new(path)).expect("scene loads");
    scene.file.numerics.solver = SolverChoice::QuasiStatic;
    scene
}

fn run_scene(scene: &Scene, threads: usize) -> MonotonicRun {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run_monotonic_scene(scene, &mut |_| {}))
        .expect("run completes")
}

/// RMS of the load difference of `test` from `reference` on the reference's rising branch
/// (the test curve interpolated at the reference's deflections), over the reference peak.
fn rms_to_peak(reference: &MonotonicResult, test: &MonotonicResult) -> f64 {
    let branch = &test.curve[..=test.peak_index];
    let at = |x: f64| {
        let k = branch.partition_point(|c| c.deflection < x).max(1);
        let (a, b) = (branch[k - 1], branch[k.min(branch.len() - 1)]);
        let t = if b.deflection > a.deflection {
            ((x - a.deflection) / (b.deflection - a.deflection)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        a.load + t * (b.load - a.load)
    };
    let top = branch.last().map_or(0.0, |c| c.deflection);
    let diffs: Vec<f64> = reference.curve[..=reference.peak_index]
        .iter()
        .filter(|c| c.deflection <= top)
        .map(|c| at(c.deflection) - c.load)
        .collect();
    assert!(diffs.len() > 50, "{} common points", diffs.len());
    (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt() / reference.peak_load
}

/// The quasi-static monotonic test against the slow explicit one (`reference` preset, a
/// quarter of the scene's roller speed) on the same packing. Measured: strength −0.6 %,
/// modulus −0.6 %, curve RMS 0.7 % of the peak.
#[test]
fn the_quasi_static_monotonic_test_matches_the_slow_explicit_test_and_ignores_threads() {
    let path = "tests/data/tiny_monotonic.toml";
    let reference = run_scene(
        &Scene::load(Path::new(path))
            .unwrap()
            .with_preset(Preset::Reference),
        1,
    );
    let scene = quasi_static(path);
    let one = run_scene(&scene, 1);
    let two = run_scene(&scene, 2);
    let (r, q) = (&reference.summary, &one.summary);
    assert_eq!(q.solver, "quasi_static");
    let report = q.quasi_static.as_ref().expect("a static report");
    assert!(report.solved_steps > 100, "{} steps", report.solved_steps);
    for (what, a, b) in [
        ("strength", r.flexural_strength_mpa, q.flexural_strength_mpa),
        ("modulus", r.flexural_modulus_mpa, q.flexural_modulus_mpa),
    ] {
        assert!((b / a - 1.0).abs() < 0.02, "{what}: {b} against {a}");
    }
    let rms = rms_to_peak(&reference.result, &one.result);
    assert!(rms < 0.03, "curve RMS {rms}");
    let bits = |m: &MonotonicRun| -> Vec<u64> {
        m.result
            .curve
            .iter()
            .flat_map(|c| [c.deflection.to_bits(), c.load.to_bits()])
            .collect()
    };
    assert_eq!(bits(&one), bits(&two), "1 and 2 threads");
}

/// Where the static solver hands over to explicit dynamics past the peak, the dynamics start
/// with the velocities of the static path: the load goes on from the last static state
/// instead of jumping as a beam set moving from rest does.
#[test]
fn a_handover_to_explicit_dynamics_continues_the_curve() {
    let run = run_scene(&quasi_static("data/scenes/quick_monotonic.toml"), 2);
    let report = run.summary.quasi_static.as_ref().expect("a static report");
    let handover = report
        .handover
        .expect("the quick beam hands over past the peak");
    let curve = &run.result.curve;
    let k = report.solved_steps as usize;
    assert!(k + 10 < curve.len() && k > run.result.peak_index / 2);
    let last_static = curve[k - 1].load;
    assert!((last_static - handover.load_n).abs() < 1e-9 * run.result.peak_load);
    let jump = curve[k..k + 10]
        .iter()
        .map(|c| (c.load - last_static).abs())
        .fold(0.0, f64::max);
    assert!(
        jump < 0.02 * run.result.peak_load,
        "load moved by {jump} N within ten records of the handover (peak {} N)",
        run.result.peak_load
    );
}

/// The stress-scale invariance the calibration's closed-form λ relies on: E0, σt0 and C0
/// times λ = 4, the roller speed times 2 and the ramp halved (all exact in binary) give the
/// same steps and deflections with every load times 4, to the last bit, explicit and
/// quasi-static. At the scene's roller speed the same material scaling is a faster test
/// relative to the waves, and the curve moves.
#[test]
fn stresses_scale_with_the_material_at_the_same_dimensionless_loading_rate() {
    use cemdem::study::MonotonicKnob;
    for (scene, explicit) in [
        (
            Scene::load(Path::new("data/scenes/small_monotonic.toml")).expect("scene loads"),
            true,
        ),
        (quasi_static("data/scenes/small_monotonic.toml"), false),
    ] {
        let a = run_scene(&scene, 1).result;
        let b = run_scene(&MonotonicKnob::StressScale.apply(&scene, 4.0), 1).result;
        assert_eq!(a.curve.len(), b.curve.len());
        for (p, q) in a.curve.iter().zip(&b.curve) {
            assert_eq!((p.step, p.deflection), (q.step, q.deflection));
            assert_eq!(4.0 * p.load, q.load, "step {}", p.step);
        }
        if !explicit {
            continue;
        }
        let c = run_scene(&MonotonicKnob::StressScaleFixedSpeed.apply(&scene, 0.25), 1).result;
        assert!(
            (c.peak_load * 4.0 / a.peak_load - 1.0).abs() > 0.01,
            "fixed speed: peak {} against {}",
            c.peak_load * 4.0,
            a.peak_load
        );
    }
}
