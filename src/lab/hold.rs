//! How the quasi-static test drivers go through a snap (a load or displacement step with no
//! static equilibrium next to the last one): the settings of the implicit dynamics on the
//! static solver's own factor ([`snap_dynamics`]), and the fallback, the explicit hold's
//! retry loop, where explicit dynamics run in chunks (the driver says what a chunk does) and
//! after each chunk the static solver tries again from the dynamic state, without cut-backs
//! or relaxation; optionally, a last try with the full relaxation budget.

use crate::solver::{
    BondLaw, Control, DynamicSettings, NoEquilibrium, QuasiStatic, Solver, StaticSettings,
};

/// A snap's implicit dynamics stop as a collapse once the deflection passes this multiple of
/// the collapse deflection.
pub const SNAP_RUNAWAY: f64 = 4.0;

/// The implicit dynamics through snaps for a beam of mass `mass` (kg) whose load / roller
/// travel stiffness is `stiffness` (N/m), with the scene's local damping `alpha`: the time
/// step a twentieth of the first flexural period, estimated as 2π √(m_eff / k) with the
/// modal mass m_eff = M / 2 of a simply supported beam; mass-proportional damping with the
/// critical ratio ξ = α / π at that mode (the equivalence of Cundall local damping and
/// viscous damping for one mode, Itasca PFC documentation); a little numerical damping
/// (α_N = 0.05) for the modes the step does not resolve.
pub fn snap_dynamics(mass: f64, stiffness: f64, alpha: f64, servo: f64) -> DynamicSettings {
    let omega = (stiffness / (0.5 * mass)).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    DynamicSettings {
        dt: period / 20.0,
        damping: 2.0 * (alpha / std::f64::consts::PI) * omega,
        alpha: 0.05,
        max_steps: 2000,
        servo,
        polish_below: 1e-3,
    }
}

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
