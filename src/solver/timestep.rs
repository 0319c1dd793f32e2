//! Critical time step of the explicit scheme.
//!
//! For each disc k an upper estimate of the highest angular frequency is taken as
//! `ω_k² = Σ_pairs (K_n + 3 K_s)(1/m_k + 1/m_j) + Σ_rollers K_r / m_k`, where the factor 3 is
//! the translational plus rotational compliance of a shear spring on a disc (1/m + l²/I with
//! I = m r²/2), and K = k A the force stiffnesses; bending springs add k_b (1/I_i + 1/I_j). For a chain of equal discs this is exactly
//! the highest mode of the chain (4K/m). The leapfrog scheme is stable for Δt < 2/ω_max; the
//! solver uses `Δt = factor × 2/ω_max`.

use super::law::BondLaw;
use super::{Solver, bond_area};

impl<L: BondLaw> Solver<L> {
    /// The critical time step 2/ω_max (s) of the current bonds, contacts and rollers.
    pub fn critical_time_step(&self) -> f64 {
        let p = &self.particles;
        let prm = self.law.params();
        let n = p.len();
        let mut w2 = vec![0.0f64; n];
        let mut add = |i: usize, j: usize, kn_force: f64| {
            let kt = kn_force * (1.0 + 3.0 / prm.stiffness_ratio);
            w2[i] += kt * (1.0 / p.mass[i] + 1.0 / p.mass[j]);
            w2[j] += kt * (1.0 / p.mass[i] + 1.0 / p.mass[j]);
        };
        for b in &self.bonds {
            add(b.i as usize, b.j as usize, b.kn * b.area);
        }
        for &(i, j) in &self.contacts.pairs {
            let (i, j) = (i as usize, j as usize);
            let (ri, rj) = (p.radius[i], p.radius[j]);
            add(
                i,
                j,
                prm.normal_stiffness(ri, rj) * bond_area(ri, rj, self.numerics),
            );
        }
        if self.numerics.bond_bending {
            for b in &self.bonds {
                let (i, j) = (b.i as usize, b.j as usize);
                let c = b.bending * (1.0 / p.inertia[i] + 1.0 / p.inertia[j]);
                w2[i] += c;
                w2[j] += c;
            }
        }
        // Every disc may touch something: at least one contact with an equal disc.
        for k in 0..n {
            let r = p.radius[k];
            let kf = prm.normal_stiffness(r, r) * bond_area(r, r, self.numerics);
            let own = kf * (1.0 + 3.0 / prm.stiffness_ratio) * 2.0 / p.mass[k];
            w2[k] = w2[k].max(own);
        }
        for r in &self.rollers {
            for k in 0..n {
                if (p.x[k] - r.x).abs() <= r.radius {
                    w2[k] += r.stiffness / p.mass[k];
                }
            }
        }
        let w_max = w2.iter().cloned().fold(0.0, f64::max).sqrt();
        2.0 / w_max
    }
}
