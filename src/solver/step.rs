//! One leapfrog step: pair forces scattered slab by slab, rollers, integration.

use rayon::prelude::*;

use super::bonds::{Bond, CRACK_DAMAGE, PairForce};
use super::cohesive::update_friction;
use super::kinematics::{pair_force, pair_kinematics};
use super::law::BondLaw;
use super::particles::Particles;
use super::slabs::{Slabs, pieces};
use super::{Solver, bond_area};

/// Pairs or discs per rayon task; each task is a plain loop over contiguous slices.
const CHUNK: usize = 2048;

impl<L: BondLaw> Solver<L> {
    /// Advances the assembly by one time step.
    pub fn step(&mut self) {
        let dt = self.numerics.dt;
        let step = self.step_count.min(u32::MAX as u64 - 1) as u32;
        if self.step_count.is_multiple_of(10) && self.contacts.needs_rebuild(&self.particles) {
            self.contacts.rebuild(&self.particles, &self.bond_pairs);
            self.slabs = Slabs::build(self.particles.len(), &self.bond_pairs, &self.contacts.pairs);
        }
        let ctx = PairContext {
            law: &self.law,
            p: &self.particles,
            dt,
            bending: self.numerics.bond_bending,
            numerics: self.numerics,
        };

        // 1–2. Bond and contact forces, scattered straight onto the discs: even slabs in
        //      parallel, then odd slabs (see `slabs.rs` for why this is deterministic).
        let sl = &self.slabs;
        let ns = sl.len();
        for parity in 0..2 {
            let bonds = pieces(&mut self.bonds, (1..ns).map(|s| sl.bonds[s]));
            let extras = pieces(&mut self.extras, (1..ns).map(|s| sl.bonds[s]));
            let c = &mut self.contacts;
            let cpairs = (0..ns).map(|s| &c.pairs[sl.contacts[s]..sl.contacts[s + 1]]);
            let cshear = pieces(&mut c.shear, (1..ns).map(|s| sl.contacts[s]));
            let cslip = pieces(&mut c.slip, (1..ns).map(|s| sl.contacts[s]));
            // Force windows [start[s], start[s + 2]) for the slabs of this parity.
            let cuts = || {
                (1..ns)
                    .filter(move |s| s % 2 == parity)
                    .map(|s| sl.start[s])
            };
            let wx = pieces(&mut self.fx, cuts());
            let wy = pieces(&mut self.fy, cuts());
            let wm = pieces(&mut self.torque, cuts());
            let windows = wx.into_iter().zip(wy).zip(wm).skip(parity);
            let work: Vec<_> = bonds
                .into_iter()
                .zip(extras)
                .zip(cpairs)
                .zip(cshear)
                .zip(cslip)
                .enumerate()
                .filter(|(s, _)| s % 2 == parity)
                .zip(windows)
                .map(|((s, ((((b, e), cp), csh), csl)), ((fx, fy), fm))| {
                    (
                        Window {
                            off: sl.start[s],
                            fx,
                            fy,
                            fm,
                        },
                        b,
                        e,
                        cp,
                        csh,
                        csl,
                    )
                })
                .collect();
            work.into_par_iter()
                .for_each(|(mut acc, b, e, cp, csh, csl)| {
                    for k in 0..b.len() {
                        let f =
                            bond_force(ctx.law, ctx.p, &mut b[k], &mut e[k], dt, step, ctx.bending);
                        acc.add(b[k].i, b[k].j, &f);
                    }
                    for k in 0..cp.len() {
                        let f = contact_force(&ctx, cp[k], &mut csh[k], &mut csl[k]);
                        acc.add(cp[k].0, cp[k].1, &f);
                    }
                });
        }

        // 3. Rollers (serial; a handful of discs each) into the external-force array.
        for r in self.rollers.iter() {
            r.clear(&mut self.ext_fy);
        }
        for r in self.rollers.iter_mut() {
            r.apply(&self.particles, &mut self.ext_fy);
        }

        // 4. Leapfrog update with Cundall local damping; resets the accumulators.
        let sums = integrate(
            &mut self.particles,
            [&mut self.fx, &mut self.fy, &mut self.torque],
            &self.ext_fy,
            dt,
            self.numerics.damping,
            self.energy.is_some(),
            &mut self.chunk_sums,
        );
        if let Some(e) = &mut self.energy {
            e.pair_work += sums[0];
            e.damping += sums[1];
            e.roller_work += self
                .rollers
                .iter()
                .map(|r| -r.reaction_y * r.vy * dt)
                .sum::<f64>();
        }
        for r in &mut self.rollers {
            r.advance(dt);
        }
        self.step_count += 1;
    }
}

/// Read-only inputs of the pair passes.
struct PairContext<'a, L> {
    law: &'a L,
    p: &'a Particles,
    dt: f64,
    bending: bool,
    numerics: super::Numerics,
}

/// The force accumulators of discs `off..off + len` (two slabs).
struct Window<'a> {
    off: usize,
    fx: &'a mut [f64],
    fy: &'a mut [f64],
    fm: &'a mut [f64],
}

impl Window<'_> {
    #[inline(always)]
    fn add(&mut self, i: u32, j: u32, f: &PairForce) {
        let (i, j) = (i as usize - self.off, j as usize - self.off);
        self.fx[i] += f.fx;
        self.fy[i] += f.fy;
        self.fm[i] += f.m[0];
        self.fx[j] -= f.fx;
        self.fy[j] -= f.fy;
        self.fm[j] += f.m[1];
    }
}

#[inline(always)]
fn contact_force<L: BondLaw>(
    c: &PairContext<L>,
    pair: (u32, u32),
    shear: &mut f64,
    slip: &mut f64,
) -> PairForce {
    let (i, j) = (pair.0 as usize, pair.1 as usize);
    let p = c.p;
    let prm = c.law.params();
    let kin = pair_kinematics(p, i, j, c.dt);
    *shear += kin.du_s;
    let (ri, rj) = (p.radius[i], p.radius[j]);
    let e_n = kin.length - ri - rj;
    if e_n >= 0.0 {
        *slip = *shear;
        return PairForce::default();
    }
    let kn = prm.normal_stiffness(ri, rj);
    let (sg, t) = update_friction(
        kn,
        kn * prm.shear_to_normal,
        prm.friction_coefficient,
        e_n,
        *shear,
        slip,
    );
    pair_force(&kin, bond_area(ri, rj, c.numerics), sg, t)
}

#[inline(always)]
fn bond_force<L: BondLaw>(
    law: &L,
    p: &Particles,
    b: &mut Bond,
    extra: &mut L::Extra,
    dt: f64,
    step: u32,
    bending: bool,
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
                b.break_now(step);
            }
        }
        (s.sigma, s.tau)
    } else {
        update_friction(
            b.kn,
            b.kn * prm.shear_to_normal,
            prm.friction_coefficient,
            u_n - b.state.plastic_normal,
            b.shear,
            &mut b.state.plastic_shear,
        )
    };
    let mut f = pair_force(&k, b.area, sigma, tau);
    if bending && b.is_intact() {
        b.rotation += k.dtheta;
        let m = (1.0 - b.state.damage) * b.bending * b.rotation;
        f.m[0] += m;
        f.m[1] -= m;
    }
    f
}

#[inline(always)]
fn sign(v: f64) -> f64 {
    ((v > 0.0) as i32 - (v < 0.0) as i32) as f64
}

/// Leapfrog update (seed eqs 5–8) with local damping F_d = α |F| sign(v) per component; the
/// force accumulators are read and zeroed for the next step. With `track`, returns the work
/// of the pair forces and moments over the step's displacement and the energy removed by
/// damping (summed per chunk, then over chunks in order: deterministic); else zeros.
fn integrate(
    p: &mut Particles,
    acc: [&mut Vec<f64>; 3],
    ext_fy: &[f64],
    dt: f64,
    alpha: f64,
    track: bool,
    chunk_sums: &mut Vec<[f64; 2]>,
) -> [f64; 2] {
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
    let [fx, fy, tq] = acc;
    // One slot per chunk, kept by the solver: no allocation inside the step.
    chunk_sums.resize(x.len().div_ceil(CHUNK), [0.0; 2]);
    x.par_chunks_mut(CHUNK)
        .zip(y.par_chunks_mut(CHUNK))
        .zip(vx.par_chunks_mut(CHUNK))
        .zip(vy.par_chunks_mut(CHUNK))
        .zip(omega.par_chunks_mut(CHUNK))
        .zip(theta.par_chunks_mut(CHUNK))
        .zip(fx.par_chunks_mut(CHUNK))
        .zip(fy.par_chunks_mut(CHUNK))
        .zip(tq.par_chunks_mut(CHUNK))
        .zip(chunk_sums.par_iter_mut())
        .enumerate()
        .for_each(
            |(c, (((((((((x, y), vx), vy), w), th), fx), fy), tq), slot))| {
                let o = c * CHUNK;
                let n = x.len();
                let (im, ii, ey) = (
                    &inv_mass[o..o + n],
                    &inv_inertia[o..o + n],
                    &ext_fy[o..o + n],
                );
                let mut sums = [0.0f64; 2];
                for k in 0..n {
                    let (p1, p2, pm) = (fx[k], fy[k], tq[k]);
                    let (f1, f2, m) = (p1, p2 + ey[k], pm);
                    fx[k] = 0.0;
                    fy[k] = 0.0;
                    tq[k] = 0.0;
                    let d1 = -alpha * f1.abs() * sign(vx[k]);
                    let d2 = -alpha * f2.abs() * sign(vy[k]);
                    let dm = -alpha * m.abs() * sign(w[k]);
                    vx[k] += (f1 + d1) * im[k] * dt;
                    vy[k] += (f2 + d2) * im[k] * dt;
                    w[k] += (m + dm) * ii[k] * dt;
                    let (sx, sy, st) = (vx[k] * dt, vy[k] * dt, w[k] * dt);
                    x[k] += sx;
                    y[k] += sy;
                    th[k] += st;
                    if track {
                        sums[0] += p1 * sx + p2 * sy + pm * st;
                        sums[1] -= d1 * sx + d2 * sy + dm * st;
                    }
                }
                *slot = sums;
            },
        );
    chunk_sums
        .iter()
        .fold([0.0; 2], |a, b| [a[0] + b[0], a[1] + b[1]])
}
