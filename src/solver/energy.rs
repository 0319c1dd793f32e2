//! Energy bookkeeping, tracked only on request (`Solver::energy = Some(..)`).
//!
//! Two sides are accumulated independently. The rollers give the external work, as their
//! reaction times their own travel. The discs give the work of the pair forces and moments
//! over each step's displacement, and the work of the local-damping forces. The balance
//!
//! `W_ext = KE + E_elastic + E_dissipated + W_damping`
//!
//! then closes only if every force is accounted for with its sign. Here E_elastic is the
//! bond, contact and roller-spring energy of the current state, and E_dissipated = −W_pairs −
//! E_elastic(bonds and contacts) is what the bonds turned into damage, plasticity and
//! friction. The residual is of the order of the time step.

use serde::Serialize;

/// Running sums (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyLedger {
    /// Work of the rollers on the beam: −reaction × roller travel, summed over steps.
    pub roller_work: f64,
    /// Work of the pair forces and moments on the discs.
    pub pair_work: f64,
    /// Energy taken out by local damping (≥ 0).
    pub damping: f64,
}

/// The balance at one instant (J), as `summary.json` reports it.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct EnergyBalance {
    /// External work of the rollers.
    pub external_work_j: f64,
    /// Kinetic energy.
    pub kinetic_j: f64,
    /// Elastic energy of bonds, contacts and roller contacts.
    pub elastic_j: f64,
    /// Dissipated by damage, plasticity and friction in bonds and contacts.
    pub dissipated_j: f64,
    /// Dissipated by local damping.
    pub damping_j: f64,
    /// (external − kinetic − elastic − dissipated − damping) / external.
    pub relative_residual: f64,
}

impl EnergyLedger {
    /// The balance, given the current kinetic energy and the elastic energies of the pairs
    /// and of the roller contacts.
    pub fn balance(&self, kinetic: f64, pair_elastic: f64, roller_elastic: f64) -> EnergyBalance {
        let dissipated = -self.pair_work - pair_elastic;
        let elastic = pair_elastic + roller_elastic;
        let residual = self.roller_work - kinetic - elastic - dissipated - self.damping;
        EnergyBalance {
            external_work_j: self.roller_work,
            kinetic_j: kinetic,
            elastic_j: elastic,
            dissipated_j: dissipated,
            damping_j: self.damping,
            relative_residual: if self.roller_work != 0.0 {
                residual / self.roller_work
            } else {
                0.0
            },
        }
    }
}
