//! Energy balance on the quick monotonic scene: external work = kinetic + elastic +
//! dissipated + damping within 1 %, and tracking it leaves the results unchanged.

use std::path::Path;

use cemdem::io::scene::Scene;
use cemdem::run::run_monotonic_scene;

#[test]
fn the_energy_balance_closes_within_one_percent_and_costs_no_accuracy() {
    let base = Scene::load(Path::new("data/scenes/quick_monotonic.toml")).unwrap();
    let mut tracked = base.clone();
    tracked.file.numerics.energy_balance = true;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let (a, b) = pool.install(|| {
        (
            run_monotonic_scene(&base, &mut |_| {}).unwrap(),
            run_monotonic_scene(&tracked, &mut |_| {}).unwrap(),
        )
    });
    assert!(a.summary.energy_balance.is_none());
    let e = b.summary.energy_balance.expect("balance reported");
    assert!(e.relative_residual.abs() < 0.01, "{e:?}");
    assert!(e.external_work_j > 0.0 && e.kinetic_j >= 0.0 && e.elastic_j > 0.0);
    // The test runs past the peak: bonds soften, so most of the work is dissipated in them,
    // and local damping takes a share too.
    assert!(e.dissipated_j > 0.1 * e.external_work_j, "{e:?}");
    assert!(e.damping_j > 0.0, "{e:?}");
    assert_eq!(
        a.summary.flexural_strength_mpa, b.summary.flexural_strength_mpa,
        "tracking changed the result"
    );
    assert_eq!(a.summary.steps, b.summary.steps);
}
