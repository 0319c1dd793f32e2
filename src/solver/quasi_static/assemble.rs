//! Assembly and factorisation of the quasi-static driver's tangent: the secant stiffness of
//! bonds and contacts, the roller active set and the regularisation.

use super::super::sparse::FactorError;
use super::super::{Solver, bond_area};
use super::tangent::{element, yield_tangent};
use super::{NoEquilibrium, QuasiStatic};
use crate::solver::BondLaw;
use crate::solver::kinematics::pair_kinematics_increment;

/// The tangent's spring, as a fraction of the roller stiffness, for the disc closest to a
/// roller that touches none while another roller of its group carries load: enough to keep
/// a roller that has just lost contact from leaving a free mode, small enough that Newton's
/// step does not count on a contact force the residual does not have (a roller hovering
/// nanometres above the beam otherwise makes the iteration creep at a few per cent a step).
const GAP_STIFFNESS: f64 = 1e-3;

impl<L: BondLaw> QuasiStatic<L> {
    /// Assembles the secant tangent at the current trial state, with its diagonal raised by
    /// the fraction `shift` (0 for Newton), and factorises it.
    pub(super) fn refactor(
        &mut self,
        s: &Solver<L>,
        travel: bool,
        shift: f64,
    ) -> Result<(), NoEquilibrium> {
        let sys = self.system.as_mut().ok_or(NoEquilibrium::Singular)?;
        let values = &mut sys.values;
        values.fill(0.0);
        let prm = s.law.params();
        let ks_ratio = prm.shear_to_normal;
        let du = &self.du;
        for (q, b) in self.bonds.iter().enumerate() {
            let (i, j) = (b.i as usize, b.j as usize);
            let kin = pair_kinematics_increment(&self.trial, i, j, [0.0; 3], [0.0; 3]);
            let e_n = kin.length - b.rest_length - b.state.plastic_normal;
            let committed = &s.bonds[q];
            let (stiff, kb) = if b.is_intact() && b.state != committed.state {
                // Yielding in this increment: the algorithmic tangent of the return mapping.
                let d = yield_tangent(&s.law, committed, &s.extras[q], kin.length, b.shear);
                (d, (1.0 - b.state.damage) * b.bending)
            } else if b.is_intact() {
                let d = 1.0 - b.state.damage;
                let kn = if e_n > 0.0 { d * b.kn } else { b.kn };
                ([kn, 0.0, d * b.kn * ks_ratio], d * b.bending)
            } else if e_n < 0.0 {
                ([b.kn, 0.0, b.kn * ks_ratio], 0.0)
            } else {
                ([0.0; 3], 0.0)
            };
            // Only the tensile part of the geometric term: a compressed pair's negative one
            // could make the tangent indefinite, which the Cholesky factor cannot take.
            let geometric = (b.area * stiff[0] * e_n / kin.length).max(0.0);
            let a = b.area;
            let ke = element(
                &kin,
                [a * stiff[0], a * stiff[1], a * stiff[2]],
                kb,
                geometric,
            );
            sys.pattern.add_pair(values, q, i, j, &ke);
        }
        let nb = self.bonds.len();
        let p = &s.particles;
        for (q, &(i, j)) in s.contacts.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let kin = pair_kinematics_increment(&self.trial, i, j, [0.0; 3], [0.0; 3]);
            let e_n = kin.length - p.radius[i] - p.radius[j];
            if e_n < 0.0 {
                let kn = prm.normal_stiffness(p.radius[i], p.radius[j]);
                let a = bond_area(p.radius[i], p.radius[j], s.numerics);
                // Sliding in the trial state (its slip moved): no shear stiffness.
                let sliding = self.slip[q] != s.contacts.slip[q];
                let ks = if sliding { 0.0 } else { kn * ks_ratio };
                let ke = element(&kin, [a * kn, 0.0, a * ks], 0.0, 0.0);
                sys.pattern.add_pair(values, nb + q, i, j, &ke);
            }
        }
        let n = p.len();
        let lift = if travel { du[3 * n] } else { 0.0 };
        // Whether a driven roller, and whether a support, carries load in the trial state (the
        // reactions of the last evaluation, which is at the current trial state).
        let carried = |driven: bool| {
            (0..s.rollers.len())
                .any(|q| self.driven.contains(&q) == driven && self.reactions[q] != 0.0)
        };
        let (driven_carry, support_carry) = (carried(true), carried(false));
        for (q, roller) in s.rollers.iter().enumerate() {
            let driven = self.driven.contains(&q);
            let surface = roller.surface() + if driven { lift } else { 0.0 };
            // The active set: the discs pressing on the strip in the trial state, or, if none
            // does, the one closest to it: with a weak spring ([`GAP_STIFFNESS`]) when another
            // roller of its group carries load (the supports; the driven rollers under load
            // control, which share one travel), else with the full spring, so that rollers
            // just touching hold the beam. A wider band would keep lifting discs in the
            // tangent as tension springs the residual does not have, and Newton would stall.
            let gap_spring = if (driven && travel && driven_carry) || (!driven && support_carry) {
                GAP_STIFFNESS
            } else {
                1.0
            };
            let overlap = |k: u32| {
                let ku = k as usize;
                roller.side * (surface - self.trial.y[ku]) + p.radius[ku]
            };
            let closest = roller
                .candidates()
                .iter()
                .copied()
                .max_by(|&a, &b| overlap(a).total_cmp(&overlap(b)));
            for &k in roller.candidates() {
                let stiffness = if overlap(k) > 0.0 {
                    roller.stiffness
                } else if Some(k) == closest {
                    gap_spring * roller.stiffness
                } else {
                    continue;
                };
                if driven && travel {
                    sys.pattern.add_travel_spring(values, k, stiffness);
                } else {
                    sys.pattern
                        .add_diagonal(values, 3 * k as usize + 1, stiffness);
                }
            }
        }
        if let Some(pin) = self.pin {
            sys.pattern
                .add_diagonal(values, 3 * pin, self.pin_stiffness);
        }
        let eps = self.regularisation;
        let eps_rot = eps * self.r_mean * self.r_mean;
        for k in 0..n {
            sys.pattern.add_diagonal(values, 3 * k, eps);
            sys.pattern.add_diagonal(values, 3 * k + 1, eps);
            sys.pattern.add_diagonal(values, 3 * k + 2, eps_rot);
        }
        if travel {
            sys.pattern.add_diagonal(values, 3 * n, eps);
        }
        // The inertia of a time step: the effective stiffness of the Newmark rule.
        if let Some(m) = &self.motion {
            for k in 0..3 * n {
                sys.pattern.add_diagonal(values, k, m.diagonal(k));
            }
            if travel {
                sys.pattern
                    .add_diagonal(values, 3 * n, m.settings.servo / m.dt);
            }
        }
        if shift > 0.0 {
            sys.pattern.scale_diagonal(values, 1.0 + shift);
        }
        for &(k, _) in &self.grips {
            for q in 0..3 {
                sys.pattern.constrain(values, 3 * k + q, self.pin_stiffness);
            }
        }
        match sys.factor.factorise(&sys.pattern, values) {
            Ok(()) => {
                self.stats.factorisations += 1;
                self.stale = false;
                Ok(())
            }
            Err(FactorError::NotPositiveDefinite | FactorError::Analysis(_)) => {
                Err(NoEquilibrium::Singular)
            }
        }
    }
}
