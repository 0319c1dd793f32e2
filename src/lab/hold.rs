//! The retry loop shared by the explicit holds of the quasi-static test drivers: where the
//! static solver finds no equilibrium, explicit dynamics run in chunks (the driver says what a
//! chunk does), and after each chunk the static solver tries again from the dynamic state,
//! without cut-backs or relaxation; optionally, a last try with the full relaxation budget.

use crate::solver::{BondLaw, Control, NoEquilibrium, QuasiStatic, Solver, StaticSettings};

/// Runs up to `chunks` chunks of explicit dynamics (`chunk` runs one and returns false to
/// stop before it), the static solver solving `control` after each; with `last_resort`, one
/// more try with cut-backs and the default relaxation budget if none converged. Returns
/// `first` if nothing converged (or the last resort's error), and leaves the settings of
/// `qs` as it found them.
pub(super) fn hold_and_retry<L: BondLaw>(
    s: &mut Solver<L>,
    qs: &mut QuasiStatic<L>,
    control: Control,
    chunks: u32,
    last_resort: bool,
    first: NoEquilibrium,
    chunk: &mut dyn FnMut(&mut Solver<L>) -> bool,
) -> Result<(), NoEquilibrium> {
    let main = *qs.settings();
    qs.set_settings(StaticSettings {
        max_cutbacks: 0,
        relaxation_steps: 0,
        ..main
    });
    let finite = |s: &Solver<L>| s.particles.y.iter().all(|v| v.is_finite());
    let mut outcome = Err(first);
    for _ in 0..chunks {
        if !chunk(s) || !finite(s) {
            break;
        }
        if qs.solve(s, control).is_ok() {
            outcome = Ok(());
            break;
        }
    }
    if last_resort && outcome.is_err() && finite(s) {
        qs.set_settings(StaticSettings {
            relaxation_steps: StaticSettings::default().relaxation_steps,
            ..main
        });
        outcome = qs.solve(s, control).map(|_| ());
    }
    qs.set_settings(main);
    outcome
}
