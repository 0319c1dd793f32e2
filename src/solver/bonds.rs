//! Bonded contacts (cement bridges) stored contiguously, sorted by disc.

use super::cohesive::BondState;

/// Damage at which a bond counts as a micro-crack in crack outputs (half its stiffness lost).
/// With the seed paper's ductile softening (u_c ≫ elastic opening) bonds approach D = 1 only
/// slowly, so the crack pattern shows cracked (D ≥ 0.5) as well as broken (D ≥ 0.99) bonds.
pub const CRACK_DAMAGE: f64 = 0.5;

/// What a bond currently is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BondStatus {
    /// Cohesive bond governed by the damage–plasticity law.
    Intact,
    /// Broken with mode I (plastic opening) dominating κ; now a frictional contact.
    BrokenTension,
    /// Broken with mode II (slip) dominating κ; now a frictional contact.
    BrokenShear,
}

/// One bond between discs `i` and `j` (i < j), with its geometry cached at bonding.
#[derive(Debug, Clone, Copy)]
pub struct Bond {
    /// First disc.
    pub i: u32,
    /// Second disc.
    pub j: u32,
    /// Step at which the bond broke (`u32::MAX` while intact).
    pub broken_step: u32,
    /// Step at which the damage first reached [`CRACK_DAMAGE`] (`u32::MAX` before).
    pub cracked_step: u32,
    /// Current status.
    pub status: BondStatus,
    /// Centre distance at bonding L0 (m); the bond is stress-free there.
    pub rest_length: f64,
    /// Normal stiffness per area kn0 = E0 / (Ri + Rj) (Pa/m).
    pub kn: f64,
    /// Bond area A = 2 R̄ t_z (m²).
    pub area: f64,
    /// Intact bending stiffness kn0 I (N m / rad), 0 without bond bending.
    pub bending: f64,
    /// Total shear displacement u_s, integrated incrementally (m).
    pub shear: f64,
    /// Relative rotation θ_j − θ_i since bonding (rad), for the optional bending spring.
    pub rotation: f64,
    /// Irreversible state of the cohesive law; after breaking, `plastic_normal` is the closure
    /// reference and `plastic_shear` the frictional slip.
    pub state: BondState,
}

impl Bond {
    /// True while the bond is cohesive.
    #[inline]
    pub fn is_intact(&self) -> bool {
        self.status == BondStatus::Intact
    }

    /// Elastic energy stored in the bond at the normal displacement `u_n` = L − L0 (m) (J), as
    /// [normal and shear springs, bending spring]: the cohesive law's ψ over the bond area and
    /// the bending spring ½ (1 − D) k_b θ² while intact; the frictional contact's
    /// ½ A (kn e_n² + ks e_s²) in closure once broken (an open broken bond stores nothing).
    /// `ks_ratio` is kn/ks and `thickness` the model thickness t_z (m), for the bending
    /// stiffness.
    #[inline]
    pub fn stored_energy(&self, ks_ratio: f64, u_n: f64, thickness: f64) -> [f64; 2] {
        let st = &self.state;
        let e_n = u_n - st.plastic_normal;
        let e_s = self.shear - st.plastic_shear;
        let ks = self.kn / ks_ratio;
        let (kn_eff, ks_eff) = if self.is_intact() {
            let s = 1.0 - st.damage;
            (if e_n > 0.0 { s * self.kn } else { self.kn }, s * ks)
        } else if e_n > 0.0 {
            (0.0, 0.0)
        } else {
            (self.kn, ks)
        };
        let springs = 0.5 * self.area * (kn_eff * e_n * e_n + ks_eff * e_s * e_s);
        let bending = if self.bending > 0.0 && self.is_intact() {
            let kb = (1.0 - st.damage) * self.kn * super::bond_inertia(self.area, thickness);
            0.5 * kb * self.rotation * self.rotation
        } else {
            0.0
        };
        [springs, bending]
    }

    /// Turns the bond into a frictional contact at `step`. The closure reference is the
    /// plastic opening reached, and the frictional slip is set so the shear stress is
    /// continuous at the break (a change from contact_model.md §3.8, which restarts the shear
    /// spring from zero).
    #[cold]
    pub fn break_now(&mut self, step: u32) {
        let s = &mut self.state;
        let e_s = self.shear - s.plastic_shear;
        s.plastic_shear = self.shear - (1.0 - s.damage) * e_s;
        self.status = if s.kappa_normal >= 0.5 * s.kappa {
            BondStatus::BrokenTension
        } else {
            BondStatus::BrokenShear
        };
        self.broken_step = step;
        if self.cracked_step == u32::MAX {
            self.cracked_step = step;
        }
    }
}

/// Force of a pair on its first disc (fx, fy; disc j receives the opposite) and the moments
/// on both discs.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairForce {
    /// Force on disc i, x (N); disc j receives the opposite.
    pub fx: f64,
    /// Force on disc i, y (N).
    pub fy: f64,
    /// Moments on disc i and on disc j (N m).
    pub m: [f64; 2],
}
