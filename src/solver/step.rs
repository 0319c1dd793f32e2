//! One leapfrog step: pair forces, deterministic reduction, rollers, integration.

use rayon::prelude::*;

use super::bonds::{Bond, BondStatus, CRACK_DAMAGE, Incidence, PairForce};
use super::cohesive::update_friction;
use super::kinematics::{pair_force, pair_kinematics};
use super::law::BondLaw;
use super::particles::Particles;
use super::{Solver, bond_area, bond_inertia};

/// Pairs or discs per rayon task; each task is a plain loop over contiguous slices.
const CHUNK: usize = 2048;

impl<L: BondLaw> Solver<L> {
    /// Advances the assembly by one time step.
    pub fn step(&mut self) {
        let dt = self.numerics.dt;
        let step = self.step_count.min(u32::MAX as u64 - 1) as u32;
        let law = &self.law;
        let p = &self.particles;
        let bending = self
            .numerics
            .bond_bending
            .then_some(self.numerics.thickness);

        // 1. Bond forces, one slot per bond; rayon hands out chunks, each a plain loop.
        self.bonds
            .par_chunks_mut(CHUNK)
            .zip(self.extras.par_chunks_mut(CHUNK))
            .zip(self.bond_forces.par_chunks_mut(CHUNK))
            .for_each(|((b, e), f)| {
                for k in 0..b.len() {
                    f[k] = bond_force(law, p, &mut b[k], &mut e[k], dt, step, bending);
                }
            });

        // 2. Frictional contacts of unbonded pairs.
        if self.step_count.is_multiple_of(10) && self.contacts.needs_rebuild(p) {
            self.contacts.rebuild(p, &self.bond_pairs);
        }
        let prm = *law.params();
        let numerics = self.numerics;
        let c = &mut self.contacts;
        c.pairs
            .par_chunks(CHUNK)
            .zip(c.shear.par_chunks_mut(CHUNK))
            .zip(c.slip.par_chunks_mut(CHUNK))
            .zip(c.forces.par_chunks_mut(CHUNK))
            .for_each(|(((pairs, shear), slip), f)| {
                for k in 0..pairs.len() {
                    let (i, j) = (pairs[k].0 as usize, pairs[k].1 as usize);
                    let kin = pair_kinematics(p, i, j, dt);
                    shear[k] += kin.du_s;
                    let (ri, rj) = (p.radius[i], p.radius[j]);
                    let kn = prm.normal_stiffness(ri, rj);
                    let (sg, t) = update_friction(
                        kn,
                        kn / prm.stiffness_ratio,
                        prm.friction_coefficient,
                        kin.length - ri - rj,
                        shear[k],
                        &mut slip[k],
                    );
                    f[k] = pair_force(&kin, bond_area(ri, rj, numerics), sg, t);
                }
            });

        // 3. Rollers (serial; a handful of discs each) into the external-force arrays.
        for r in self.rollers.iter() {
            r.clear(&mut self.ext_fy);
        }
        for r in self.rollers.iter_mut() {
            r.apply(&self.particles, &mut self.ext_fy);
        }

        // 4. Per-disc reduction in incidence order (deterministic) fused with the leapfrog
        //    update and Cundall local damping.
        let forces = Forces {
            bonds: (&self.bond_incidence, &self.bond_forces),
            contacts: (&self.contacts.incidence, &self.contacts.forces),
            ext_fy: &self.ext_fy,
        };
        integrate(&mut self.particles, &forces, dt, self.numerics.damping);
        for r in &mut self.rollers {
            r.advance(dt);
        }
        self.step_count += 1;
    }
}

#[inline(always)]
fn gather(inc: &Incidence, forces: &[PairForce], k: usize) -> (f64, f64, f64) {
    let (mut sx, mut sy, mut sm) = (0.0, 0.0, 0.0);
    // Branch-free: disc i takes +F, disc j takes −F; the side bit also picks the moment.
    for &e in inc.of(k) {
        let f = &forces[(e >> 1) as usize];
        let side = (e & 1) as usize;
        let sgn = 1.0 - 2.0 * side as f64;
        sx += sgn * f.fx;
        sy += sgn * f.fy;
        sm += f.m[side];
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
    bending: Option<f64>,
) -> PairForce {
    let (i, j) = (b.i as usize, b.j as usize);
    let k = pair_kinematics(p, i, j, dt);
    b.shear += k.du_s;
    let u_n = k.length - b.rest_length;
    let prm = law.params();
    let (sigma, tau) = if b.is_intact() {
        let s = law.update(b.kn, u_n, b.shear, &mut b.state, extra);
        if s.plastic {
            if b.cracked_step == u32::MAX && b.state.damage >= CRACK_DAMAGE {
                b.cracked_step = step;
            }
            if b.state.damage >= prm.break_damage {
                break_bond(b, step);
            }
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
    let mut f = pair_force(&k, b.area, sigma, tau);
    if let Some(thickness) = bending
        && b.is_intact()
    {
        b.rotation += (p.omega[j] - p.omega[i]) * dt;
        let m = (1.0 - b.state.damage) * b.kn * bond_inertia(b.area, thickness) * b.rotation;
        f.m[0] += m;
        f.m[1] -= m;
    }
    f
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

/// Read-only force sources of the reduction.
struct Forces<'a> {
    bonds: (&'a Incidence, &'a [PairForce]),
    contacts: (&'a Incidence, &'a [PairForce]),
    ext_fy: &'a [f64],
}

/// Sums the forces on each disc in a fixed order and applies the leapfrog update (seed eqs
/// 5–8) with local damping F_d = α |F| sign(v) per component.
fn integrate(p: &mut Particles, f: &Forces, dt: f64, alpha: f64) {
    let Particles {
        x,
        y,
        vx,
        vy,
        omega,
        theta,
        inv_mass,
        inv_inertia,
        ..
    } = p;
    let with_contacts = !f.contacts.0.entries.is_empty();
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
            let (im, ii) = (&inv_mass[o..o + n], &inv_inertia[o..o + n]);
            let ey = &f.ext_fy[o..o + n];
            for k in 0..n {
                let (mut f1, mut f2, mut m) = gather(f.bonds.0, f.bonds.1, o + k);
                if with_contacts {
                    let (cx, cy, cm) = gather(f.contacts.0, f.contacts.1, o + k);
                    f1 += cx;
                    f2 += cy;
                    m += cm;
                }
                f2 += ey[k];
                let f1 = f1 - alpha * f1.abs() * sign(vx[k]);
                let f2 = f2 - alpha * f2.abs() * sign(vy[k]);
                let m = m - alpha * m.abs() * sign(w[k]);
                vx[k] += f1 * im[k] * dt;
                vy[k] += f2 * im[k] * dt;
                w[k] += m * ii[k] * dt;
                x[k] += vx[k] * dt;
                y[k] += vy[k] * dt;
                th[k] += w[k] * dt;
            }
        });
}
