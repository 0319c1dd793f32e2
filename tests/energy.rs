//! Energy balance with independently tracked terms: external work = kinetic + elastic +
//! plastic + damage + friction + damping. On the quick monotonic scene it closes within 0.1 %
//! through the peak into the post-peak stage and costs no accuracy; a bond law whose stress
//! update does not derive from the energy it stores leaves a residual above it.

use std::path::Path;

use cemdem::lab::run_monotonic_scene;
use cemdem::lab::{self, run_monotonic};
use cemdem::scene::Scene;
use cemdem::solver::cohesive::{BondState, Stress, update_bond};
use cemdem::solver::energy::EnergyBalance;
use cemdem::solver::{BondLaw, CohesiveParams, DamagePlastic};

fn two_threads<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn the_energy_balance_closes_within_one_percent_and_costs_no_accuracy() {
    let base = Scene::load(Path::new("data/scenes/quick_monotonic.toml")).unwrap();
    let mut tracked = base.clone();
    tracked.file.numerics.energy_balance = true;
    let (a, b) = two_threads(|| {
        (
            run_monotonic_scene(&base, &mut |_| {}).unwrap(),
            run_monotonic_scene(&tracked, &mut |_| {}).unwrap(),
        )
    });
    assert!(a.summary.energy_balance.is_none());
    let e = b.summary.energy_balance.expect("balance reported");
    // The bound is 1 %; the correct law closes far below it (9e-6 measured), and
    // the tighter bound keeps the check sensitive to small law errors.
    assert!(e.relative_residual.abs() < 1e-3, "{e:?}");
    // The test ran into the post-peak stage: bonds yielded and softened, so plastic work and
    // damage dissipation are a real share of the external work, as is local damping.
    let r = &b.result;
    assert!(r.peak_index + 5 < r.curve.len(), "stopped at the peak");
    assert!(e.plastic_j > 0.1 * e.external_work_j, "{e:?}");
    assert!(e.damage_j > 0.0 && e.damping_j > 0.0, "{e:?}");
    // The discs move slowly in a quasi-static test: some kinetic energy, a small share of the
    // work (a sign or a factor error in it would break one bound or the other).
    assert!(e.elastic_j > 0.0, "{e:?}");
    assert!(
        e.kinetic_j > 0.0 && e.kinetic_j < 0.05 * e.external_work_j,
        "{e:?}"
    );
    // The pair work from the integration agrees with the pairs' own account of it.
    assert!(e.law_residual.abs() < 1e-3, "{e:?}");
    assert_eq!(
        a.summary.flexural_strength_mpa, b.summary.flexural_strength_mpa,
        "tracking changed the result"
    );
    assert_eq!(a.summary.steps, b.summary.steps);
}

/// Deliberately wrong bond laws: the damage–plasticity law with a stress 10 % too high in
/// one branch, while the state (and so the stored energy and dissipation) is the correct
/// law's.
#[derive(Debug, Clone, Copy)]
enum Wrong {
    /// The stress after a plastic return (softening bonds, where the work goes).
    PlasticBranch(CohesiveParams),
    /// The normal stress of a bond in tension below the largest elastic opening it has had:
    /// an unloading (and reloading) stiffness 10 % too high, continuous at that opening.
    Unloading(CohesiveParams),
    /// The normal stress of every bond in tension (a smooth error: no jump anywhere).
    Tension(CohesiveParams),
}

impl BondLaw for Wrong {
    type Extra = f64;

    fn params(&self) -> &CohesiveParams {
        match self {
            Self::PlasticBranch(p) | Self::Unloading(p) | Self::Tension(p) => p,
        }
    }

    fn update(&self, kn: f64, u_n: f64, u_s: f64, st: &mut BondState, max: &mut f64) -> Stress {
        let mut s = update_bond(self.params(), kn, u_n, u_s, st);
        let e_n = u_n - st.plastic_normal;
        match self {
            Self::PlasticBranch(_) if s.plastic => {
                s.sigma *= 1.1;
                s.tau *= 1.1;
            }
            Self::Unloading(_) if e_n > 0.0 && e_n < *max => {
                // σ = k e − 0.1 k (e_max − e), k the secant stiffness σ/e of the correct law.
                s.sigma -= 0.1 * s.sigma / e_n * (*max - e_n);
            }
            Self::Tension(_) if e_n > 0.0 => s.sigma *= 1.1,
            _ => {}
        }
        *max = max.max(e_n);
        s
    }
}

fn balance_with<L: BondLaw + Send>(scene: &Scene, law: L) -> EnergyBalance {
    let mut prep = lab::prepare(scene, law).unwrap();
    prep.solver.energy = Some(Default::default());
    let prog = lab::monotonic_program(scene);
    two_threads(|| {
        run_monotonic(
            &mut prep.solver,
            &prep.rig,
            &prep.gauges,
            &prog,
            &mut |_| {},
        )
    })
    .unwrap();
    prep.solver.energy_balance().unwrap()
}

#[test]
fn a_bond_law_with_a_wrong_stress_update_breaks_the_balance() {
    let scene = Scene::load(Path::new("data/scenes/quick_monotonic.toml")).unwrap();
    let params = scene.cohesive_params().unwrap();
    let right = balance_with(&scene, DamagePlastic { params });
    let plastic = balance_with(&scene, Wrong::PlasticBranch(params));
    let tension = balance_with(&scene, Wrong::Tension(params));
    let unloading = balance_with(&scene, Wrong::Unloading(params));
    // Measured: right 9e-6; plastic branch 6.4 %, tension 7.0 %, unloading 0.20 %
    // (docs: little of the beam unloads before this test stops, so an unloading error
    // shows only 200 times above the correct law's residual, not above 1 %).
    assert!(right.relative_residual.abs() < 1e-3, "{right:?}");
    assert!(plastic.relative_residual.abs() > 0.01, "{plastic:?}");
    assert!(tension.relative_residual.abs() > 0.01, "{tension:?}");
    assert!(unloading.relative_residual.abs() > 1e-3, "{unloading:?}");
    // The laws' share of the residual names the culprit: the pairs.
    for w in [&plastic, &tension] {
        assert!(w.law_residual.abs() > 0.01, "{w:?}");
    }
}
