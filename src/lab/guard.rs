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
