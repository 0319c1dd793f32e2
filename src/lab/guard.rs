//! Runtime energy guard shared by the test drivers, cheap enough to stay on.

use crate::error::{Error, Result, SimFailure};

/// Fails with `energy_blow_up` when the kinetic energy `ke` exceeds twice the work the rollers
/// have put in (J) at `step`. `too_fast` names the driver's loading cause of such a blow-up;
/// the other cause is an unstable time step.
pub fn energy_guard(ke: f64, work: f64, step: u64, too_fast: &str) -> Result<()> {
    if ke > 2.0 * work + 1e-12 {
        return Err(Error::sim(
            SimFailure::EnergyBlowUp,
            format!(
                "kinetic energy {ke:.3e} J exceeds twice the work input {work:.3e} J at step \
                 {step}: either {too_fast} or the time step is unstable (lower \
                 numerics.time_step_factor)"
            ),
        ));
    }
    Ok(())
}

/// Most time steps one test (or one load cycle of a cyclic test) may take: about a day of
/// stepping for the full-size beam on one core. A scene that needs more (a contact stiffness
/// many decades above the beam's, at the scene's loading rate) is refused before it runs.
pub const MAX_STEPS: f64 = 2.0e9;

/// The step count `duration / dt` of `what` (unrounded), or an input error if it exceeds
/// [`MAX_STEPS`] (or is not a number).
pub fn step_budget(duration: f64, dt: f64, what: &str) -> Result<f64> {
    let steps = duration / dt;
    if steps.is_finite() && (0.0..=MAX_STEPS).contains(&steps) {
        return Ok(steps);
    }
    Err(crate::error::InputError {
        file: "scene".into(),
        line: None,
        field: what.into(),
        value: format!("{steps:.3e} time steps of {dt:.3e} s"),
        allowed: format!(
            "at most {MAX_STEPS:.0e} steps: the contact stiffness sets the time step; lower \
             material.contact_modulus_gpa or shorten the test"
        ),
    }
    .into())
}
