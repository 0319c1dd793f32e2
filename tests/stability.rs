//! Numerical stability suite: stiff, soft, brittle, ductile, badly graded and extreme-load
//! cases. Each states its outcome — finite outputs, or one specific classified simulation
//! error — and must give exactly that: never a NaN in an output, never a panic, and never a
//! silent change from one outcome to another (`reports/stability.md` gives the reasons).

use std::path::Path;

use cemdem::error::{Error, SimFailure};
use cemdem::lab::{run_cyclic_scene, run_monotonic_scene};
use cemdem::scene::{Scene, TestSection};

fn scene(file: &str, edit: impl FnOnce(&mut Scene)) -> Scene {
    let mut s = Scene::load(Path::new(file)).expect("scene loads");
    edit(&mut s);
    s
}

fn one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(f)
}

/// What a case must give: finite outputs, or a stop with one classified failure. A case
/// whose outcome changes must change its expectation here, with the reason in
/// `reports/stability.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    Finite,
    Fails(SimFailure),
    /// Refused before the run, as an input error naming this field.
    Refused(&'static str),
}
use Expect::{Fails, Finite, Refused};

/// Asserts that the case gave exactly its expected outcome (and, if finite, that every
/// listed output is finite).
fn outcome<T>(
    name: &str,
    expect: Expect,
    r: Result<T, Error>,
    finite: impl Fn(&T) -> Vec<(&'static str, f64)>,
) {
    let got = match r {
        Ok(v) => {
            for (field, x) in finite(&v) {
                assert!(x.is_finite(), "{name}: {field} = {x}");
            }
            eprintln!("{name}: finished, finite outputs");
            Finite
        }
        Err(Error::Simulation { kind, message }) => {
            eprintln!("{name}: stopped with {kind}: {message}");
            Fails(kind)
        }
        Err(Error::Input(e)) => {
            eprintln!("{name}: refused: {e}");
            match expect {
                Refused(field) if e.field == field => expect,
                _ => panic!("{name}: refused as input: {e}"),
            }
        }
        Err(e) => panic!("{name}: unclassified error {e}"),
    };
    assert_eq!(got, expect, "{name}: outcome changed");
}

fn monotonic(name: &str, expect: Expect, edit: impl FnOnce(&mut Scene)) {
    let s = scene("tests/data/tiny_monotonic.toml", edit);
    let r = one_thread(|| run_monotonic_scene(&s, &mut |_| {}));
    outcome(name, expect, r, |r| {
        let s = &r.summary;
        vec![
            ("flexural_strength_mpa", s.flexural_strength_mpa),
            ("flexural_modulus_mpa", s.flexural_modulus_mpa),
            ("strain_at_peak", s.strain_at_peak),
            ("peak_load_n", s.peak_load_n),
            ("deflection_at_peak_mm", s.deflection_at_peak_mm),
            (
                "kinetic_to_strain_energy_at_peak",
                s.kinetic_to_strain_energy_at_peak,
            ),
        ]
    });
}

fn cyclic(name: &str, expect: Expect, edit: impl FnOnce(&mut Scene)) {
    let s = scene("tests/data/tiny_cyclic.toml", |s| {
        if let TestSection::Cyclic(t) = &mut s.file.test {
            // Given P_ult (about the tiny beam's measured peak) keeps each case short.
            t.ultimate_load_n = Some(23.0);
            t.max_cycles = 2.0e4;
        }
        edit(s)
    });
    let r = one_thread(|| run_cyclic_scene(&s, &mut |_| {}));
    outcome(name, expect, r, |r| {
        let mut v = vec![
            ("cycles_to_failure", r.summary.cycles_to_failure),
            ("initial_modulus_mpa", r.summary.initial_modulus_mpa),
        ];
        for c in &r.result.cycles {
            v.push(("cycle modulus", c.modulus));
            v.push(("cycle deflection", c.max_deflection));
        }
        v
    });
}

fn cyclic_test(s: &mut Scene) -> &mut cemdem::scene::CyclicSection {
    match &mut s.file.test {
        TestSection::Cyclic(t) => t,
        _ => unreachable!(),
    }
}

#[test]
fn stiff_and_soft_contacts() {
    monotonic("E0 × 1e3", Finite, |s| {
        s.file.material.contact_modulus_gpa *= 1e3
    });
    monotonic("E0 × 1e-3", Refused("numerics.record_every"), |s| {
        s.file.material.contact_modulus_gpa *= 1e-3
    });
}

#[test]
fn weak_strong_brittle_and_ductile_bonds() {
    monotonic("σt0 and c0 × 1e-3", Finite, |s| {
        s.file.material.tensile_strength_kpa *= 1e-3;
        s.file.material.cohesion_kpa *= 1e-3;
    });
    monotonic("σt0 and c0 × 1e3", Finite, |s| {
        s.file.material.tensile_strength_kpa *= 1e3;
        s.file.material.cohesion_kpa *= 1e3;
    });
    monotonic("u_c × 1e-3 (brittle)", Finite, |s| {
        s.file.material.softening_normal_mm *= 1e-3;
        s.file.material.softening_shear_mm *= 1e-3;
    });
    monotonic("u_c × 1e3 (ductile)", Finite, |s| {
        s.file.material.softening_normal_mm *= 1e3;
        s.file.material.softening_shear_mm *= 1e3;
    });
}

#[test]
fn extreme_packings_and_time_steps() {
    monotonic("grading 1:50 (0.19–9.5 mm)", Finite, |s| {
        s.file.specimen.filler_diameter_mm = 0.19
    });
    monotonic(
        "porosity 0.13, near the packable limit",
        Fails(SimFailure::PackingFailed),
        |s| s.file.specimen.porosity = 0.13,
    );
    monotonic(
        "time-step factor 1.5",
        Fails(SimFailure::EnergyBlowUp),
        |s| s.file.numerics.time_step_factor = 1.5,
    );
    monotonic("time-step factor 4", Fails(SimFailure::EnergyBlowUp), |s| {
        s.file.numerics.time_step_factor = 4.0
    });
}

#[test]
fn paris_parameters_at_the_ends_of_their_range() {
    cyclic("C = 1e-14", Finite, |s| {
        s.file.fatigue.as_mut().unwrap().paris_c = 1e-14
    });
    cyclic("C = 1e-8", Finite, |s| {
        s.file.fatigue.as_mut().unwrap().paris_c = 1e-8
    });
    cyclic("m = 0.5", Finite, |s| {
        s.file.fatigue.as_mut().unwrap().paris_m = 0.5
    });
    cyclic("m = 4", Finite, |s| {
        s.file.fatigue.as_mut().unwrap().paris_m = 4.0
    });
}

#[test]
fn stress_ratios_near_the_fatigue_criterion_and_near_one() {
    cyclic("SR 0.84 = ω", Finite, |s| {
        cyclic_test(s).stress_ratio = 0.84
    });
    cyclic("SR 0.99", Finite, |s| cyclic_test(s).stress_ratio = 0.99);
}
