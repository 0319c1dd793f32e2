//! One leapfrog step: pair forces, deterministic reduction, rollers, integration.

use rayon::prelude::*;

use super::bonds::{Bond, BondStatus, Incidence, PairForce};
use super::cohesive::update_friction;
use super::kinematics::{pair_force, pair_kinematics};
use super::law::BondLaw;
use super::particles::Particles;
use super::{Solver, bond_area};

/// Minimum pairs or discs per rayon task; below this splitting costs more than it saves.
const MIN_LEN: usize = 1024;

impl<L: BondLaw> Solver<L> {
    /// Advances the assembly by one time step.
    pub fn step(&mut self) {
        let dt = self.numerics.dt;
        let step = self.step_count.min(u32::MAX as u64 - 1) as u32;
        let law = &self.law;
        let p = &self.particles;

        // 1. Bond forces, one slot per bond.
        self.bonds
            .par_iter_mut()
            .zip(self.extras.par_iter_mut())
            .zip(self.bond_forces.par_iter_mut())
            .with_min_len(MIN_LEN)
            .for_each(|((b, e), f)| *f = bond_force(law, p, b, e, dt, step));

        // 2. Frictional contacts of unbonded pairs.
        if self.step_count % 10 == 0 && self.contacts.needs_rebuild(p) {
            self.contacts.rebuild(p, &self.bond_pairs);
        }
        let prm = *law.params();
        let numerics = self.numerics;
        let c = &mut self.contacts;
        c.pairs
            .par_iter()
            .zip(c.shear.par_iter_mut())
            .zip(c.slip.par_iter_mut())
            .zip(c.forces.par_iter_mut())
            .with_min_len(MIN_LEN)
            .for_each(|(((&(i, j), shear), slip), f)| {
                let (i, j) = (i as usize, j as usize);
                let k = pair_kinematics(p, i, j, dt);
                *shear += k.du_s;
                let (ri, rj) = (p.radius[i], p.radius[j]);
                let kn = prm.normal_stiffness(ri, rj);
                let e_n = k.length - ri - rj;
                let (s, t) = update_friction(
                    kn,
                    kn / prm.stiffness_ratio,
                    prm.friction_coefficient,
                    e_n,
                    *shear,
                    slip,
                );
                *f = pair_force(&k, bond_area(ri, rj, numerics), s, t);
            });

        // 3. Per-disc reduction in incidence order (deterministic).
        let (bi, bf) = (&self.bond_incidence, &self.bond_forces);
        let (ci, cf) = (&self.contacts.incidence, &self.contacts.forces);
        self.fx
            .par_iter_mut()
            .zip(self.fy.par_iter_mut())
            .zip(self.torque.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(k, ((fx, fy), tq))| {
                let (mut sx, mut sy, mut sm) = gather(bi, bf, k);
                if !ci.entries.is_empty() {
                    let (cx, cy, cm) = gather(ci, cf, k);
                    sx += cx;
                    sy += cy;
                    sm += cm;
                }
                *fx = sx;
                *fy = sy;
                *tq = sm;
            });

        // 4. Rollers (serial; a handful of discs each).
        for r in &mut self.rollers {
            r.apply(&self.particles, &mut self.fx, &mut self.fy);
        }

        // 5. Integration with Cundall local damping.
        integrate(&mut self.particles, &self.fx, &self.fy, &self.torque, dt, self.numerics.damping);
        for r in &mut self.rollers {
            r.advance(dt);
        }
        self.step_count += 1;
    }
}

#[inline(always)]
fn gather(inc: &Incidence, forces: &[PairForce], k: usize) -> (f64, f64, f64) {
    let (mut sx, mut sy, mut sm) = (0.0, 0.0, 0.0);
    for &e in inc.of(k) {
        let f = &forces[(e >> 1) as usize];
        if e & 1 == 0 {
            sx += f.fx;
            sy += f.fy;
            sm += f.mi;
        } else {
            sx -= f.fx;
            sy -= f.fy;
            sm += f.mj;
        }
    }
    (sx, sy, sm)
}

#[inline(always)]
fn bond_force<L: BondLaw>(
    law: &L,
    p: &Particles,
    b: &mut Bond,
    extra: &mut L::Extra,
    dt: f64,
    step: u32,
) -> PairForce {
    let k = pair_kinematics(p, b.i as usize, b.j as usize, dt);
    b.shear += k.du_s;
    let u_n = k.length - b.rest_length;
    let prm = law.params();
    let (sigma, tau) = if b.is_intact() {
        let s = law.update(b.kn, u_n, b.shear, &mut b.state, extra);
        if b.state.damage >= prm.break_damage {
            break_bond(b, step);
        }
        (s.sigma, s.tau)
    } else {
        update_friction(
            b.kn,
            b.kn / prm.stiffness_ratio,
            prm.friction_coefficient,
            u_n - b.state.plastic_normal,
            b.shear,
            &mut b.state.plastic_shear,
        )
    };
    pair_force(&k, b.area, sigma, tau)
}

/// Turns a bond into a frictional contact. The closure reference is the plastic opening
/// reached, and the frictional slip is set so the shear stress is continuous at the break
/// (a change from contact_model.md §3.8, which restarts the shear spring from zero).
#[cold]
fn break_bond(b: &mut Bond, step: u32) {
    let s = &mut b.state;
    let e_s = b.shear - s.plastic_shear;
    s.plastic_shear = b.shear - (1.0 - s.damage) * e_s;
    b.status = if s.kappa_normal >= 0.5 * s.kappa {
        BondStatus::BrokenTension
    } else {
        BondStatus::BrokenShear
    };
    b.broken_step = step;
}

#[inline(always)]
fn sign(v: f64) -> f64 {
    ((v > 0.0) as i32 - (v < 0.0) as i32) as f64
}

/// Leapfrog update (seed eqs 5–8) with local damping F_d = α |F| sign(v) per component.
fn integrate(p: &mut Particles, fx: &[f64], fy: &[f64], tq: &[f64], dt: f64, alpha: f64) {
    const CHUNK: usize = 1024;
    let Particles {
        x,
        y,
        vx,
        vy,
        omega,
        theta,
        mass,
        inertia,
        ..
    } = p;
    x.par_chunks_mut(CHUNK)
        .zip(y.par_chunks_mut(CHUNK))
        .zip(vx.par_chunks_mut(CHUNK))
        .zip(vy.par_chunks_mut(CHUNK))
        .zip(omega.par_chunks_mut(CHUNK))
        .zip(theta.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, (((((x, y), vx), vy), w), th))| {
            let o = c * CHUNK;
            let n = x.len();
            let (fx, fy, tq) = (&fx[o..o + n], &fy[o..o + n], &tq[o..o + n]);
            let (mass, inertia) = (&mass[o..o + n], &inertia[o..o + n]);
            for k in 0..n {
                let f1 = fx[k] - alpha * fx[k].abs() * sign(vx[k]);
                let f2 = fy[k] - alpha * fy[k].abs() * sign(vy[k]);
                let m = tq[k] - alpha * tq[k].abs() * sign(w[k]);
                let inv_m = 1.0 / mass[k];
                vx[k] += f1 * inv_m * dt;
                vy[k] += f2 * inv_m * dt;
                w[k] += m / inertia[k] * dt;
                x[k] += vx[k] * dt;
                y[k] += vy[k] * dt;
                th[k] += w[k] * dt;
            }
        });
}
