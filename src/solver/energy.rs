//! Energy bookkeeping, tracked only on request (`Solver::energy = Some(..)`).
//!
//! Every term is accumulated where it arises, independently of the others:
//!
//! - the external work of the rollers, as their reaction times their own travel;
//! - the energy taken out by local damping, from the damping forces in the integration;
//! - the plastic work σ·Δu^p and the damage dissipation Y·ΔD of every plastic bond update,
//!   and the energy a bond loses when it breaks, computed at the bond from its state before
//!   and after the update (with Y = ½ kn ⟨e_n⟩² + ½ ks e_s² + ½ k_b θ², the energy release
//!   rate of the stress law);
//! - the friction work τ·Δs of broken bonds and frictional contacts, at each pair;
//! - the kinetic energy and the elastic energy stored in bonds, contacts and roller strips,
//!   computed from the current state.
//!
//! The balance `W_ext = KE + E_elastic + W_plastic + W_damage + W_friction + W_damping` is
//! then a real check of both the integration and the bond law: a stress update that does not
//! derive from the stored energy it is paired with (a wrong unloading stiffness, a return
//! mapping that creates energy) leaves a residual. The residual of a correct law is of the
//! order of the load increment per step.
//!
//! The work of the pair forces on the discs over each step is kept too. For a consistent law
//! it equals minus the pairs' elastic energy and dissipation, so the residual splits into the
//! laws' share (`law_residual`) and the integration's.

use serde::Serialize;

/// Energy a pair pass dissipated (J): plastic work, damage (including the energy released
/// when a bond breaks) and friction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dissipation {
    /// Plastic work σ·Δu^p + τ·Δu_s^p of bond updates.
    pub plastic: f64,
    /// Damage dissipation Y·ΔD of bond updates, and the elastic energy lost at breaking.
    pub damage: f64,
    /// Friction work τ·Δs of broken bonds and frictional contacts.
    pub friction: f64,
}

impl std::ops::Add for Dissipation {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            plastic: self.plastic + o.plastic,
            damage: self.damage + o.damage,
            friction: self.friction + o.friction,
        }
    }
}

/// Running sums (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyLedger {
    /// Work of the rollers on the beam: −reaction × roller travel, summed over steps.
    pub roller_work: f64,
    /// Work of the pair forces and moments on the discs (diagnostic).
    pub pair_work: f64,
    /// Energy taken out by local damping (≥ 0).
    pub damping: f64,
    /// Dissipation in bonds and contacts, accumulated at the pairs.
    pub dissipation: Dissipation,
}

/// The balance at one instant (J), as `summary.json` reports it.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct EnergyBalance {
    /// External work of the rollers.
    pub external_work_j: f64,
    /// Kinetic energy.
    pub kinetic_j: f64,
    /// Elastic energy of bonds, contacts and roller contacts, from the current state.
    pub elastic_j: f64,
    /// Plastic work in the bonds.
    pub plastic_j: f64,
    /// Damage dissipation in the bonds (including the energy released at breaking).
    pub damage_j: f64,
    /// Friction work of broken bonds and frictional contacts.
    pub friction_j: f64,
    /// Dissipated by local damping.
    pub damping_j: f64,
    /// Work of the pair forces on the discs, from the integration.
    pub pair_work_j: f64,
    /// (external − kinetic − elastic − plastic − damage − friction − damping) / external.
    pub relative_residual: f64,
    /// The pairs' share of the residual, (−pair work − pair elastic − plastic − damage −
    /// friction) / external: what the bond and contact laws account for wrongly, apart from
    /// the integration's error.
    pub law_residual: f64,
}

impl EnergyLedger {
    /// The balance, given the current kinetic energy and the elastic energies of the pairs
    /// and of the roller contacts.
    pub fn balance(&self, kinetic: f64, pair_elastic: f64, roller_elastic: f64) -> EnergyBalance {
        let d = self.dissipation;
        let elastic = pair_elastic + roller_elastic;
        let residual =
            self.roller_work - kinetic - elastic - d.plastic - d.damage - d.friction - self.damping;
        let law = -self.pair_work - pair_elastic - d.plastic - d.damage - d.friction;
        let relative = |x: f64| {
            if self.roller_work != 0.0 {
                x / self.roller_work
            } else {
                0.0
            }
        };
        EnergyBalance {
            external_work_j: self.roller_work,
            kinetic_j: kinetic,
            elastic_j: elastic,
            plastic_j: d.plastic,
            damage_j: d.damage,
            friction_j: d.friction,
            damping_j: self.damping,
            pair_work_j: self.pair_work,
            relative_residual: relative(residual),
            law_residual: relative(law),
        }
    }
}
