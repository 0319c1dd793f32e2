//! The contact-law trait the solver is generic over.
//!
//! A law owns the constitutive update of an intact bond. Laws that need more per-bond state
//! than [`BondState`] (the fatigue extension) declare it as [`BondLaw::Extra`]; the plain
//! damage–plasticity law uses `()`, so a monotonic run stores and computes nothing extra
//! (a `Vec<()>` occupies no memory and the compiler removes the unit arguments).

use super::cohesive::{BondState, Stress, update_bond};
use super::material::CohesiveParams;

/// Constitutive update of an intact bond, monomorphised into the solver's hot loop.
pub trait BondLaw: Sync {
    /// Extra per-bond state of this law (`()` if none).
    type Extra: Copy + Default + Send + Sync + std::fmt::Debug;

    /// The shared damage–plasticity parameters.
    fn params(&self) -> &CohesiveParams;

    /// Updates the bond for total displacements `u_n`, `u_s` (m) with stiffness per area `kn`
    /// (Pa/m) and returns the stresses.
    fn update(
        &self,
        kn: f64,
        u_n: f64,
        u_s: f64,
        state: &mut BondState,
        extra: &mut Self::Extra,
    ) -> Stress;
}

/// The 2017 damage–plasticity cohesive law with no fatigue (no extra state).
#[derive(Debug, Clone, Copy)]
pub struct DamagePlastic {
    /// Bond parameters.
    pub params: CohesiveParams,
}

impl BondLaw for DamagePlastic {
    type Extra = ();

    #[inline]
    fn params(&self) -> &CohesiveParams {
        &self.params
    }

    #[inline]
    fn update(&self, kn: f64, u_n: f64, u_s: f64, state: &mut BondState, _: &mut ()) -> Stress {
        update_bond(&self.params, kn, u_n, u_s, state)
    }
}
