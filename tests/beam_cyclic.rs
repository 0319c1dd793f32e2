//! Integration tests of the virtual cyclic (fatigue) four-point-bending test on a tiny beam.

use std::path::Path;

use cemdem::error::SimFailure;
use cemdem::lab::CyclicEnd;
use cemdem::lab::{CyclicRun, run_cyclic_scene};
use cemdem::scene::{Scene, SnapSolver, SolverChoice, TestSection};

fn scene(edit: impl FnOnce(&mut Scene)) -> Scene {
    let mut s = Scene::load(Path::new("tests/data/tiny_cyclic.toml")).expect("scene loads");
    edit(&mut s);
    s
}

fn test_mut(s: &mut Scene) -> &mut cemdem::scene::CyclicSection {
    match &mut s.file.test {
        TestSection::Cyclic(t) => t,
        _ => unreachable!(),
    }
}

fn run(s: &Scene) -> CyclicRun {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| run_cyclic_scene(s, &mut |_| {}))
        .expect("run completes")
}

#[test]
fn without_the_fatigue_extension_the_modulus_does_not_degrade() {
    // Seed paper: the original damage-plasticity model keeps a constant modulus under cycles.
    let s = scene(|s| {
        s.file.fatigue.as_mut().unwrap().enabled = false;
        let t = test_mut(s);
        t.max_cycles = 8.0;
        t.jump_damage = 0.0;
    });
    let r = run(&s);
    assert_eq!(r.result.end, CyclicEnd::Runout);
    assert_eq!(
        r.result.cycles.len(),
        8,
        "no fatigue → no jumps, every cycle explicit"
    );
    let b = &r.summary.behaviour;
    assert!(!b.fails_within_1e6);
    // The warm-up cycles settle the beam by a few per cent (as the ratios below allow from
    // cycle 3 on); after that no stage loses modulus.
    let st = b.stages.expect("a stage fit");
    assert!(!st.three_stages && st.losses[2].abs() < 0.03, "{st:?}");
    for c in &r.result.cycles[3..] {
        let ratio = c.modulus / r.result.initial_modulus;
        assert!(
            (ratio - 1.0).abs() < 0.03,
            "modulus ratio {ratio} at cycle {}",
            c.cycle
        );
    }
}

#[test]
fn with_fatigue_the_modulus_degrades_and_life_falls_with_the_stress_ratio() {
    // High stress ratios, so that both runs fail quickly: with jumps that resolve the fatigue
    // criterion this beam needs 632 explicit cycles at SR 0.90 (N_f 3 156), collapses in the
    // first cycle at SR 0.97 and shakes down at SR 0.6 (the shake-down test below).
    let mut lives = Vec::new();
    for sr in [0.93, 0.95] {
        let s = scene(|s| {
            let t = test_mut(s);
            t.stress_ratio = sr;
            t.jump_damage = 0.05;
        });
        let r = run(&s);
        assert_ne!(r.result.end, CyclicEnd::Runout, "SR {sr} did not fail");
        let n = r.result.cycles_to_failure;
        assert!(
            (r.result.cycles.len() as f64) < n,
            "SR {sr}: {} explicit cycles for N_f = {n}: no cycle was jumped",
            r.result.cycles.len()
        );
        // The modulus falls monotonically on the whole (allowing small cycle-to-cycle noise).
        let ratios: Vec<f64> = r
            .result
            .cycles
            .iter()
            .map(|c| c.modulus / r.result.initial_modulus)
            .collect();
        let mid = ratios[ratios.len() / 2];
        assert!(
            mid < 0.98 && *ratios.last().unwrap() < mid,
            "SR {sr}: ratios {ratios:?}"
        );
        // The measured behaviours: a failure within 10⁶ cycles, a stage fit whose ends lie
        // in the life, and crack counts that never fall from one stage end to the next.
        let b = &r.summary.behaviour;
        assert!(b.fails_within_1e6);
        let st = b.stages.expect("a stage fit");
        assert!(0.0 < st.boundaries[0] && st.boundaries[0] < st.boundaries[1]);
        assert!(st.boundary_cycles[1] < n);
        assert_eq!(b.cracks.len(), 3);
        assert!(b.cracks.windows(2).all(|w| w[0].cracked <= w[1].cracked
            && w[0].broken <= w[1].broken
            && w[0].step <= w[1].step));
        assert_eq!(b.cracks[2].broken, r.summary.broken_bonds);
        lives.push(n);
    }
    assert!(lives[1] < lives[0], "N_f should fall with SR: {lives:?}");
}

#[test]
fn a_beam_that_shakes_down_ends_as_a_runout_without_simulating_the_rest() {
    // At SR 0.6 the few bonds above ω tire, relax below it and stop; then nothing changes and
    // the test jumps to max_cycles.
    let s = scene(|s| test_mut(s).stress_ratio = 0.6);
    let r = run(&s);
    assert_eq!(r.result.end, CyclicEnd::Runout);
    let n = r.result.shakedown_cycle.expect("shook down");
    assert!(n > 10.0 && n < 1e4, "shake-down at cycle {n}");
    assert_eq!(r.result.cycles_to_failure, 1e5);
    assert!(
        r.result.cycles.len() < 200,
        "{} explicit cycles",
        r.result.cycles.len()
    );
    // Some damage happened before the shake-down, none after: the modulus of the last
    // explicit cycles is below the initial one and constant.
    let last: Vec<f64> = r.result.cycles[r.result.cycles.len() - 4..]
        .iter()
        .map(|c| c.modulus)
        .collect();
    assert!(last[3] < 0.99 * r.result.initial_modulus);
    assert!(
        (last[0] / last[3] - 1.0).abs() < 1e-3,
        "modulus still moving: {last:?}"
    );
}

#[test]
fn extreme_fatigue_parameters_and_loads_finish_cleanly() {
    // C × 1e6: fails within the first explicit cycles.
    let s = scene(|s| s.file.fatigue.as_mut().unwrap().paris_c *= 1e6);
    let r = run(&s);
    assert_ne!(r.result.end, CyclicEnd::Runout);
    assert!(
        r.result.cycles.len() <= 6,
        "{} explicit cycles",
        r.result.cycles.len()
    );
    assert!(r.result.cycles_to_failure.is_finite());
    // C × 1e-6: a runout, reached in a handful of explicit cycles.
    let s = scene(|s| {
        s.file.fatigue.as_mut().unwrap().paris_c *= 1e-6;
        test_mut(s).max_cycles = 1e5;
    });
    let r = run(&s);
    assert_eq!(r.result.end, CyclicEnd::Runout);
    assert!(r.summary.runout && !r.summary.failed);
    assert!(r.result.cycles.iter().all(|c| c.modulus.is_finite()));
    // SR above 1: the servo cannot reach the peak load, the beam fails in the first cycle.
    let s = scene(|s| test_mut(s).stress_ratio = 1.1);
    let r = run(&s);
    assert_eq!(r.result.end, CyclicEnd::Collapse);
    assert_eq!(r.result.cycles_to_failure, 1.0);
    assert!(r.summary.initial_modulus_mpa.is_finite());
}

#[test]
fn a_thousand_times_stiffer_beam_is_stable_with_the_automatic_time_step() {
    // E0 × 1000 shrinks the critical time step by √1000, and the beam's vibration period by
    // the same factor, so the load period is shortened by √1000 to stay as quasi-static. The
    // stiff beam gets the peak load of the base beam (given, not measured: with σt0 and u_c
    // unchanged it is a very ductile material whose own monotonic test is long), so both stay
    // nearly elastic and the modulus must scale with E0.
    let base = scene(|s| {
        let t = test_mut(s);
        t.max_cycles = 5.0;
        t.jump_damage = 0.0;
    });
    let rb = run(&base);
    let stiff = scene(|s| {
        s.file.material.contact_modulus_gpa *= 1000.0;
        let t = test_mut(s);
        t.max_cycles = 5.0;
        t.jump_damage = 0.0;
        t.period_ms /= 1000f64.sqrt();
        t.ultimate_load_n = Some(rb.summary.ultimate_load_n);
    });
    let rs = run(&stiff);
    assert!(
        rs.summary.time_step_s < rb.summary.time_step_s / 25.0,
        "time step not reduced"
    );
    assert_eq!(
        rs.result.cycles.len(),
        5,
        "{:?} {:?}",
        rs.result.end,
        rs.result.cycles
    );
    for c in &rs.result.cycles {
        assert!(c.modulus.is_finite() && c.modulus > 0.0, "cycle {c:?}");
        assert!(c.max_deflection.is_finite() && c.peak_load.is_finite());
    }
    let ratio = rs.result.initial_modulus / rb.result.initial_modulus;
    assert!(
        (700.0..1300.0).contains(&ratio),
        "modulus ratio {ratio} for a 1000× stiffer contact"
    );
}

#[test]
fn an_unstable_time_step_in_a_cyclic_test_is_a_classified_error_not_nan() {
    // Twice the critical step and more: the leapfrog scheme diverges; the runtime guard of the
    // cyclic driver must stop it with a classified error before any NaN reaches an output.
    let s = scene(|s| {
        s.file.numerics.time_step_factor = 2.5;
        let t = test_mut(s);
        t.ultimate_load_n = Some(20.0);
        t.max_cycles = 3.0;
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let r = pool.install(|| run_cyclic_scene(&s, &mut |_| {}));
    match r {
        Err(cemdem::error::Error::Simulation { kind, message }) => {
            eprintln!("{kind}: {message}");
            assert_eq!(kind, SimFailure::EnergyBlowUp, "{message}")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(r) => panic!("finished: {:?}", r.result.cycles),
    }
}

fn run_on(s: &Scene, threads: usize) -> CyclicRun {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run_cyclic_scene(s, &mut |_| {}))
        .expect("run completes")
}

#[test]
fn quasi_static_cycles_give_the_explicit_modulus_at_a_moderate_load() {
    // At SR 0.5 without fatigue both drivers see a nearly elastic beam: the static modulus
    // must match the explicit cycle's (which carries a little dynamic response from its
    // 4 ms period) within 3 %; measured 1.7 % on the quick beam.
    let make = |solver: SolverChoice| {
        scene(|s| {
            s.file.fatigue.as_mut().unwrap().enabled = false;
            s.file.numerics.solver = solver;
            let t = test_mut(s);
            t.stress_ratio = 0.5;
            t.max_cycles = 4.0;
            t.jump_damage = 0.0;
        })
    };
    let ex = run(&make(SolverChoice::Explicit));
    let qs = run(&make(SolverChoice::QuasiStatic));
    assert_eq!(qs.result.end, CyclicEnd::Runout);
    assert_eq!(qs.summary.solver, "quasi_static");
    let rel = qs.result.initial_modulus / ex.result.initial_modulus - 1.0;
    println!(
        "initial modulus: explicit {:.1} MPa, quasi-static {:.1} MPa ({:+.2} %)",
        ex.result.initial_modulus * 1e-6,
        qs.result.initial_modulus * 1e-6,
        100.0 * rel
    );
    assert!(rel.abs() < 0.03, "{rel}");
    let stats = qs.result.static_stats.expect("static stats");
    // Seating plus 4 cycles of 2 × 4 load steps, each one committed increment.
    assert!(stats.increments >= 33, "{stats:?}");
    assert!(
        stats.factorisations < stats.iterations,
        "the factor is reused: {stats:?}"
    );
    assert!(qs.result.no_equilibrium.is_none());
}

#[test]
fn quasi_static_cycles_give_the_same_bits_on_one_and_two_threads() {
    let s = scene(|s| {
        s.file.numerics.solver = SolverChoice::QuasiStatic;
        let t = test_mut(s);
        t.stress_ratio = 0.5;
        t.max_cycles = 200.0;
    });
    let a = run_on(&s, 1);
    let b = run_on(&s, 2);
    let bits = |r: &CyclicRun| {
        r.result
            .cycles
            .iter()
            .map(|c| (c.cycle.to_bits(), c.modulus.to_bits(), c.jump.to_bits()))
            .collect::<Vec<_>>()
    };
    assert!(a.result.cycles.len() > 4);
    assert_eq!(bits(&a), bits(&b));
}

/// Loaded beyond its strength, the quasi-static beam collapses in its first cycle: the
/// implicit dynamics of the load step that has no equilibrium watch the deflection run away
/// (with `static_snaps = "explicit"`, the explicit hold does), and the run ends with a
/// verdict, not with `no_static_equilibrium`.
#[test]
fn an_overloaded_quasi_static_beam_collapses_in_its_first_cycle() {
    for snaps in [SnapSolver::Implicit, SnapSolver::Explicit] {
        let s = scene(|s| {
            s.file.numerics.solver = SolverChoice::QuasiStatic;
            s.file.numerics.static_snaps = snaps;
            test_mut(s).stress_ratio = 1.2;
        });
        let r = run(&s);
        assert_eq!(r.summary.failure_mode, CyclicEnd::Collapse, "{snaps:?}");
        assert_eq!(r.summary.cycles_to_failure, 1.0, "{snaps:?}");
        let qs = r.summary.quasi_static.as_ref().expect("a static report");
        assert!(
            qs.no_equilibrium.is_some() && qs.handover.is_none(),
            "{snaps:?}"
        );
        match snaps {
            SnapSolver::Implicit => assert!(
                qs.stats.dynamic_failures >= 1 && qs.explicit_holds == 0,
                "{:?}",
                qs.stats
            ),
            SnapSolver::Explicit => assert!(qs.explicit_holds >= 1 && qs.stats.dynamic_steps == 0),
        }
    }
}

#[test]
fn the_packed_full_size_beam_finds_its_static_equilibrium_at_a_seating_load() {
    // The full-size packing has strips of equal filler discs under each roller, of which
    // some lift off as the beam bends, and bond forces whose round-off exceeds a relative
    // tolerance at small loads: the static solver must find the seated state anyway.
    use cemdem::lab::four_point::LOADING_ROLLERS;
    use cemdem::lab::prepare;
    use cemdem::solver::{Control, QuasiStatic, StaticSettings};
    let scene = Scene::load(Path::new("data/scenes/four_point_cyclic.toml")).expect("scene loads");
    let params = scene.cohesive_params().expect("parameters");
    let law = cemdem::solver::DamagePlastic { params };
    let mut prep = prepare(&scene, law).expect("specimen");
    let s = &mut prep.solver;
    let mut qs = QuasiStatic::new(s, &LOADING_ROLLERS, StaticSettings::default());
    for p in [0.5, 3.0] {
        let eq = qs.solve(s, Control::Load(p));
        println!(
            "P {p} N: {eq:?}, residual history {:?}",
            qs.residual_history()
        );
        assert!(eq.is_ok(), "{eq:?}");
        let load = qs.driven_load(s);
        assert!((load - p).abs() < 1e-6 * p, "{load} against {p}");
    }
    assert!(s.bonds.iter().all(|b| b.is_intact()));
}

#[test]
fn the_full_size_beam_at_sr_077_gets_through_its_first_static_cycle_near_the_explicit_modulus() {
    // The full-size beam at its shipped stress ratio: on the first loading a loading roller
    // hovers nanometres above the beam and some load steps snap, which the static solver
    // alone does not get through (the roller's weak gap spring and the explicit hold do).
    // The first cycle's modulus must be within 3 % of the shipped explicit reference run's
    // initial modulus, at the same P_ult (measured: +1.3 %).
    let shipped: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("reports/four_point_cyclic_explicit/summary.json")
            .expect("report"),
    )
    .expect("json");
    let num = |k: &str| shipped[k].as_f64().expect(k);
    let mut s = Scene::load(Path::new("data/scenes/four_point_cyclic.toml")).expect("scene");
    s.file.numerics.solver = SolverChoice::QuasiStatic;
    let t = test_mut(&mut s);
    t.ultimate_load_n = Some(num("ultimate_load_n"));
    t.max_cycles = 1.0;
    let r = run(&s);
    let e = r.result.initial_modulus * 1e-6;
    let rel = e / num("initial_modulus_mpa") - 1.0;
    let q = r.summary.quasi_static.as_ref().expect("static report");
    println!(
        "first-cycle modulus {e:.1} MPa ({:+.2} % against explicit); {} explicit holds, {} steps; {:?}",
        100.0 * rel,
        q.explicit_holds,
        q.explicit_hold_steps,
        q.stats
    );
    assert!(rel.abs() < 0.03, "{rel}");
    assert!(r.result.no_equilibrium.is_none());
    assert_eq!(r.result.cycles.len(), 1);
}

/// The stress-scale invariance of a cyclic test, on which a stage-2 calibration at the
/// reference stiffness rests: E0, σt0, C0 and P_ult times λ = 4 with the Paris C times
/// λ^−m (the same rate at the λ-times larger ΔK), and the period halved, give the same
/// cycles with every load and modulus times 4, to the last bit, while tiring bonds
/// accumulate fatigue damage. (P_ult is given: its monotonic test has a fixed 1 ms ramp,
/// which does not scale.)
#[test]
fn a_cyclic_test_scales_with_the_material_and_the_paris_coefficient() {
    let lambda: f64 = 4.0;
    let base = scene(|s| {
        let t = test_mut(s);
        t.max_cycles = 6.0;
        t.jump_damage = 0.0;
        t.ultimate_load_n = Some(16.0);
    });
    let scaled = scene(|s| {
        let m = &mut s.file.material;
        m.contact_modulus_gpa *= lambda;
        m.tensile_strength_kpa *= lambda;
        m.cohesion_kpa *= lambda;
        let f = s.file.fatigue.as_mut().unwrap();
        f.paris_c *= lambda.powf(-f.paris_m);
        let t = test_mut(s);
        t.max_cycles = 6.0;
        t.jump_damage = 0.0;
        t.period_ms /= lambda.sqrt();
        t.ultimate_load_n = Some(16.0 * lambda);
    });
    let (a, b) = (run(&base), run(&scaled));
    assert_eq!(a.result.cycles.len(), b.result.cycles.len());
    assert!(a.result.cycles.len() >= 6);
    for (p, q) in a.result.cycles.iter().zip(&b.result.cycles) {
        assert_eq!(p.cycle, q.cycle);
        assert_eq!(p.max_deflection, q.max_deflection, "cycle {}", p.cycle);
        assert_eq!(lambda * p.peak_load, q.peak_load, "cycle {}", p.cycle);
        assert_eq!(lambda * p.modulus, q.modulus, "cycle {}", p.cycle);
    }
    // The fatigue law acted: the modulus fell over the cycles.
    let (first, last) = (&a.result.cycles[0], a.result.cycles.last().unwrap());
    assert!(
        last.modulus < first.modulus,
        "{} → {}",
        first.modulus,
        last.modulus
    );
}

/// Where the static solver cannot even seat the beam, the quasi-static test is explicit from
/// the start: the same cycles, to the last bit, as the explicit driver's.
#[test]
fn a_static_solver_that_never_converges_hands_the_whole_test_to_the_explicit_driver() {
    use cemdem::lab::{cyclic_static_settings, run_cyclic_scene_with};
    let make = |solver: SolverChoice| {
        scene(|s| {
            s.file.numerics.solver = solver;
            let t = test_mut(s);
            t.stress_ratio = 0.3;
            t.max_cycles = 2000.0;
        })
    };
    let ex = run(&make(SolverChoice::Explicit));
    let s = make(SolverChoice::QuasiStatic);
    let never = cemdem::solver::StaticSettings {
        max_iterations: 0,
        max_cutbacks: 0,
        relaxation_steps: 0,
        ..cyclic_static_settings(&s.file.numerics)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let qs = pool
        .install(|| run_cyclic_scene_with(&s, never, &mut |_| {}))
        .expect("a verdict");
    let h = qs.result.handover.expect("a handover");
    assert_eq!(h.cycle, 0.0);
    assert!(qs.summary.quasi_static.as_ref().unwrap().handover.is_some());
    let bits = |r: &CyclicRun| {
        r.result
            .cycles
            .iter()
            .map(|c| (c.cycle.to_bits(), c.modulus.to_bits(), c.jump.to_bits()))
            .collect::<Vec<_>>()
    };
    assert!(ex.result.cycles.len() > 3);
    assert_eq!(bits(&ex), bits(&qs));
    assert_eq!(ex.result.end, qs.result.end);
}

/// A quick beam run on towards its collapse (modulus criterion 0.05). With the explicit hold
/// alone (`static_snaps = "explicit"`), a load step of cycle 1932 has no static equilibrium
/// the solver or its hold can reach, with the deflection 3.2× the first cycle's: the cycles
/// from there on are explicit, and the test ends with a verdict (measured: collapse at 1959
/// after a drop of the modulus ratio from 0.53 to 0.31 through the snap).
#[test]
fn a_load_step_without_static_equilibrium_hands_the_rest_of_the_test_to_explicit_cycles() {
    let mut s = Scene::load(Path::new("tests/data/quick_handover.toml")).expect("scene loads");
    s.file.numerics.static_snaps = SnapSolver::Explicit;
    let r = run(&s);
    let h = r.result.handover.expect("a handover");
    println!(
        "{h:?}; {:?} at {}",
        r.result.end, r.result.cycles_to_failure
    );
    assert!(h.cycle > 3.0 && h.deflection_ratio < 5.0, "{h:?}");
    assert_ne!(r.result.end, CyclicEnd::Runout);
    let (before, after): (Vec<&cemdem::lab::CycleRecord>, Vec<_>) =
        r.result.cycles.iter().partition(|c| c.cycle < h.cycle);
    assert!(!before.is_empty() && after.len() >= 2, "{}", after.len());
    assert!(r.result.cycles_to_failure >= h.cycle);
    // The modulus goes on falling through the explicit cycles to the failure.
    let first = after[0].modulus;
    let last = after[after.len() - 1].modulus;
    assert!(last < first, "{first} → {last}");
    let svg = cemdem::report::degradation_svg(&r.result, None, "handover").expect("figure");
    assert!(svg.contains("explicit cycles from here"));
}

/// The same quick beam with the implicit dynamics through snaps (the default): every snap is
/// gone through inside the static solver, no cycle is handed to the explicit driver and no
/// explicit hold is needed, and the test ends in a collapse with the beam's modulus falling
/// on the way. (Its life against the explicit driver's every-cycle run is measured in
/// docs/quasi_static.md: that run takes three minutes.)
#[test]
fn the_quick_handover_case_goes_through_its_snaps_without_a_handover() {
    let s = Scene::load(Path::new("tests/data/quick_handover.toml")).expect("scene loads");
    let r = run(&s);
    let q = r.summary.quasi_static.as_ref().expect("a static report");
    println!(
        "{:?} at {}; {:?}",
        r.result.end, r.result.cycles_to_failure, q.stats
    );
    assert!(r.result.handover.is_none(), "{:?}", r.result.handover);
    assert_eq!(q.explicit_holds, 0);
    assert!(q.stats.dynamic_settlements >= 10, "{:?}", q.stats);
    assert_eq!(r.result.end, CyclicEnd::Collapse);
    let first = r.result.cycles[0].modulus;
    let last = r.result.cycles[r.result.cycles.len() - 1].modulus;
    assert!(last < 0.6 * first, "{first} → {last}");
}
