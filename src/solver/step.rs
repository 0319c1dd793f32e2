//! One leapfrog step: pair forces scattered slab by slab, rollers, integration.

use super::bonds::{Bond, CRACK_DAMAGE, PairForce};
use super::cohesive::{update_dissipation, update_friction};
use super::energy::Dissipation;
use super::integrate::integrate;
use super::kinematics::{PairKinematics, pair_force, pair_kinematics};
use super::law::BondLaw;
use super::particles::Particles;
use super::slabs::Slabs;
use super::{Solver, bond_area};

/// Bonds whose kinematics are computed together before their laws run.
const BLOCK: usize = 16;

impl<L: BondLaw> Solver<L> {
    /// Advances the assembly by one time step.
    pub fn step(&mut self) {
        if self.energy.is_some() {
            self.step_with::<true>();
        } else {
            self.step_with::<false>();
        }
    }

    /// The step; with `TRACK`, the pair passes also return what they dissipated.
    ///
    /// Long because the three passes of a step and their parallel decomposition read in order.
    fn step_with<const TRACK: bool>(&mut self) {
        let dt = self.numerics.dt;
        let step = self.step_count.min(u32::MAX as u64 - 1) as u32;
        if self.step_count.is_multiple_of(10) && self.contacts.needs_rebuild(&self.particles) {
            self.contacts.rebuild(&self.particles, &self.bond_pairs);
            self.slabs = Slabs::build(self.particles.len(), &self.bond_pairs, &self.contacts.pairs);
        }
        let ctx = PairContext {
            work: &self.work,
            law: &self.law,
            p: &self.particles,
            step,
            dt,
            bending: self.numerics.bond_bending,
            numerics: self.numerics,
        };

        // 1–2. Bond and contact forces, scattered straight onto the discs: even slabs in
        //      parallel, then odd slabs (see `slabs.rs` for why this is deterministic).
        let sl = &self.slabs;
        let ns = sl.len();
        let c = &mut self.contacts;
        let mut dissipated = Dissipation::default();
        for parity in 0..2 {
            if parity >= ns {
                break;
            }
            // The slabs of this parity, as "units" u = 0.. (slab s = parity + 2u), each with
            // its force window [start[s], start[s + 2]): contiguous and disjoint, so split
            // recursively with `split_at_mut` and `rayon::join` (no allocation in the step).
            let pass = SlabPass {
                ctx: &ctx,
                sl,
                parity,
            };
            // The first slab of this parity is slab `parity`.
            dissipated = dissipated
                + pass.run::<TRACK>(
                    0,
                    (ns - parity).div_ceil(2),
                    Pieces {
                        bonds: &mut self.bonds[sl.bonds[parity]..],
                        extras: &mut self.extras[sl.bonds[parity]..],
                        cpairs: &c.pairs[sl.contacts[parity]..],
                        cshear: &mut c.shear[sl.contacts[parity]..],
                        cslip: &mut c.slip[sl.contacts[parity]..],
                        force: &mut self.force[sl.start[parity]..],
                    },
                );
        }

        // 3. Rollers (serial; a handful of discs each) into the external-force array.
        for r in self.rollers.iter() {
            r.clear(&mut self.ext_fy);
        }
        for r in self.rollers.iter_mut() {
            r.apply(&self.particles, &mut self.ext_fy);
        }

        // 4. Leapfrog update with Cundall local damping; resets the accumulators.
        let (p, f, ey, alpha, cs) = (
            &mut self.particles,
            &mut self.force,
            &self.ext_fy,
            self.numerics.damping,
            &mut self.chunk_sums,
        );
        let sums = integrate::<TRACK>(p, f, ey, dt, alpha, cs);
        if let Some(e) = &mut self.energy {
            e.pair_work += sums[0];
            e.damping += sums[1];
            e.dissipation = e.dissipation + dissipated;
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
    work: &'a super::WorkTally,
    law: &'a L,
    p: &'a Particles,
    /// Step index, for the crack and break records of bonds.
    step: u32,
    dt: f64,
    bending: bool,
    numerics: super::Numerics,
}

/// One parity's slab pass over the pair lists.
struct SlabPass<'a, L> {
    ctx: &'a PairContext<'a, L>,
    sl: &'a Slabs,
    parity: usize,
}

/// The arrays from the first slab of a unit range on (bond, contact and disc indices of
/// that slab at index 0).
struct Pieces<'a, E> {
    bonds: &'a mut [Bond],
    extras: &'a mut [E],
    cpairs: &'a [(u32, u32)],
    cshear: &'a mut [f64],
    cslip: &'a mut [f64],
    force: &'a mut [[f64; 3]],
}

impl<'a, E> Pieces<'a, E> {
    /// Splits at the first bond, contact and disc of slab `s`, counted from slab `s0`.
    fn split(self, sl: &Slabs, s0: usize, s: usize) -> (Self, Self) {
        let at = |v: &[usize]| v[s.min(sl.len())] - v[s0];
        let (b0, b1) = self.bonds.split_at_mut(at(&sl.bonds));
        let (e0, e1) = self.extras.split_at_mut(at(&sl.bonds));
        let (p0, p1) = self.cpairs.split_at(at(&sl.contacts));
        let (h0, h1) = self.cshear.split_at_mut(at(&sl.contacts));
        let (l0, l1) = self.cslip.split_at_mut(at(&sl.contacts));
        let (f0, f1) = self.force.split_at_mut(at(&sl.start));
        (
            Pieces {
                bonds: b0,
                extras: e0,
                cpairs: p0,
                cshear: h0,
                cslip: l0,
                force: f0,
            },
            Pieces {
                bonds: b1,
                extras: e1,
                cpairs: p1,
                cshear: h1,
                cslip: l1,
                force: f1,
            },
        )
    }
}

impl<L: BondLaw> SlabPass<'_, L> {
    /// Processes units `u0..u1`; `pc` starts at the first slab of unit `u0`. With `TRACK`,
    /// returns the energy the pairs dissipated, summed over the recursion tree (which depends
    /// on the slab count only, so the sum is the same for any thread count).
    fn run<const TRACK: bool>(
        &self,
        u0: usize,
        u1: usize,
        pc: Pieces<'_, L::Extra>,
    ) -> Dissipation {
        let slab = |u: usize| self.parity + 2 * u;
        match u1 - u0 {
            0 => Dissipation::default(),
            1 => self.slab::<TRACK>(slab(u0), pc),
            _ => {
                let um = (u0 + u1) / 2;
                let (left, right) = pc.split(self.sl, slab(u0), slab(um));
                let (a, b) = rayon::join(
                    || self.run::<TRACK>(u0, um, left),
                    || self.run::<TRACK>(um, u1, right),
                );
                a + b
            }
        }
    }

    /// The pairs of slab `s`, scattered into its force window.
    fn slab<const TRACK: bool>(&self, s: usize, pc: Pieces<'_, L::Extra>) -> Dissipation {
        let (sl, ctx, step, dt) = (self.sl, self.ctx, self.ctx.step, self.ctx.dt);
        let nb = sl.bonds[s + 1] - sl.bonds[s];
        let nc = sl.contacts[s + 1] - sl.contacts[s];
        let nd = sl.start[(s + 2).min(sl.len())] - sl.start[s];
        ctx.work.add(nb + nc);
        let (b, e) = (&mut pc.bonds[..nb], &mut pc.extras[..nb]);
        let (cp, csh, csl) = (&pc.cpairs[..nc], &mut pc.cshear[..nc], &mut pc.cslip[..nc]);
        let off = sl.start[s];
        // Every disc index used below is checked against this window once, in the kinematics
        // loop; the window itself lies inside the disc arrays.
        assert!(off + nd <= ctx.p.len());
        let mut acc = Window {
            off,
            f: &mut pc.force[..nd],
        };
        // Blocks: first the kinematics of BLOCK bonds (independent square roots and divisions
        // the core can overlap), then their laws and the scatter in list order.
        let mut kin = [PairKinematics::default(); BLOCK];
        let mut diss = Dissipation::default();
        for (bb, eb) in b.chunks_mut(BLOCK).zip(e.chunks_mut(BLOCK)) {
            // Index loops over slices cut to one length: no bounds checks, and less loop
            // overhead than a three-way zip.
            let n = bb.len();
            let (kin, eb) = (&mut kin[..n], &mut eb[..n]);
            for k in 0..n {
                let (i, j) = (bb[k].i as usize, bb[k].j as usize);
                acc.check(i, j);
                // SAFETY: i and j lie in the window (checked above), inside the disc arrays.
                kin[k] = unsafe { pair_kinematics(ctx.p, i, j, dt) };
            }
            for k in 0..n {
                let bond = &mut bb[k];
                let f = bond_force::<L, TRACK>(
                    ctx.law,
                    bond,
                    &mut eb[k],
                    &kin[k],
                    step,
                    ctx.bending,
                    &mut diss,
                );
                // SAFETY: the pair was checked against the window in the kinematics loop.
                unsafe { acc.add(bond.i as usize, bond.j as usize, &f) };
            }
        }
        for k in 0..cp.len() {
            let (i, j) = (cp[k].0 as usize, cp[k].1 as usize);
            acc.check(i, j);
            // SAFETY: i and j lie in the window (checked above), inside the disc arrays.
            unsafe {
                let f = contact_force::<L, TRACK>(ctx, i, j, &mut csh[k], &mut csl[k], &mut diss);
                acc.add(i, j, &f);
            }
        }
        diss
    }
}

/// The force accumulators of discs `off..off + len` (two slabs).
struct Window<'a> {
    off: usize,
    f: &'a mut [[f64; 3]],
}

impl Window<'_> {
    /// Panics unless discs `i` and `j` both lie in the window (one comparison for the two:
    /// an index below the window wraps to a huge offset).
    #[inline(always)]
    fn check(&self, i: usize, j: usize) {
        let (a, b) = (i.wrapping_sub(self.off), j.wrapping_sub(self.off));
        assert!(
            a.max(b) < self.f.len(),
            "pair outside its slab's force window"
        );
    }

    /// Adds the pair force to disc i and its reaction to disc j.
    ///
    /// # Safety
    /// `i` and `j` must have passed [`Window::check`].
    #[inline(always)]
    unsafe fn add(&mut self, i: usize, j: usize, f: &PairForce) {
        let (i, j) = (i - self.off, j - self.off);
        // SAFETY: both indices are in the window (the caller's contract).
        let a = unsafe { self.f.get_unchecked_mut(i) };
        a[0] += f.fx;
        a[1] += f.fy;
        a[2] += f.m[0];
        let c = unsafe { self.f.get_unchecked_mut(j) };
        c[0] -= f.fx;
        c[1] -= f.fy;
        c[2] += f.m[1];
    }
}

#[inline(always)]
/// # Safety
/// `i` and `j` must be disc indices of `c.p`.
unsafe fn contact_force<L: BondLaw, const TRACK: bool>(
    c: &PairContext<L>,
    i: usize,
    j: usize,
    shear: &mut f64,
    slip: &mut f64,
    diss: &mut Dissipation,
) -> PairForce {
    let p = c.p;
    // SAFETY: the caller's contract.
    let kin = unsafe { pair_kinematics(p, i, j, c.dt) };
    contact_force_of::<TRACK>(
        c.law.params(),
        c.numerics,
        [p.radius[i], p.radius[j]],
        &kin,
        shear,
        slip,
        diss,
    )
}

/// Force of a frictional contact between unbonded discs of radii `radii` moving by `kin`,
/// updating its shear history: the law both drivers share.
#[inline(always)]
pub(super) fn contact_force_of<const TRACK: bool>(
    prm: &super::material::CohesiveParams,
    numerics: super::Numerics,
    radii: [f64; 2],
    kin: &PairKinematics,
    shear: &mut f64,
    slip: &mut f64,
    diss: &mut Dissipation,
) -> PairForce {
    *shear += kin.du_s;
    let [ri, rj] = radii;
    let e_n = kin.length - ri - rj;
    if e_n >= 0.0 {
        *slip = *shear;
        return PairForce::default();
    }
    let kn = prm.normal_stiffness(ri, rj);
    let slip_before = *slip;
    let (sg, t) = update_friction(
        kn,
        kn * prm.shear_to_normal,
        prm.friction_coefficient,
        e_n,
        *shear,
        slip,
    );
    let area = bond_area(ri, rj, numerics);
    if TRACK {
        diss.friction += area * t * (*slip - slip_before);
    }
    pair_force(kin, area, sg, t)
}

/// Force of a bond moving by `k`, updating its state through the law: the path both drivers
/// (explicit steps and quasi-static increments) share.
#[inline(always)]
pub(super) fn bond_force<L: BondLaw, const TRACK: bool>(
    law: &L,
    b: &mut Bond,
    extra: &mut L::Extra,
    k: &PairKinematics,
    step: u32,
    bending: bool,
    diss: &mut Dissipation,
) -> PairForce {
    b.shear += k.du_s;
    let u_n = k.length - b.rest_length;
    if !b.is_intact() {
        return broken_bond_force::<TRACK>(law.params(), b, k, u_n, diss);
    }
    let before = b.state;
    let s = law.update(b.kn, u_n, b.shear, &mut b.state, extra);
    // Only a plastic step can break the bond; a bond that broke in this step carries no
    // moment any more.
    let still_intact = if s.plastic {
        if TRACK {
            plastic_dissipation(law.params(), b, &before, u_n, diss);
        }
        record_damage(law.params(), b, step, TRACK.then_some((u_n, diss)))
    } else {
        true
    };
    let mut f = pair_force(k, b.area, s.sigma, s.tau);
    if bending && still_intact {
        b.rotation += k.dtheta;
        let m = (1.0 - b.state.damage) * b.bending * b.rotation;
        f.m[0] += m;
        f.m[1] -= m;
    }
    f
}

/// Plastic work and damage dissipation of a plastic update of an intact bond (energy
/// tracking only), including the bending spring's share of the damage: ½ k_b θ² ΔD.
#[cold]
#[inline(never)]
fn plastic_dissipation(
    prm: &super::material::CohesiveParams,
    b: &Bond,
    before: &super::cohesive::BondState,
    u_n: f64,
    diss: &mut Dissipation,
) {
    let (plastic, damage) = update_dissipation(
        b.kn,
        b.kn * prm.shear_to_normal,
        u_n,
        b.shear,
        before,
        &b.state,
    );
    diss.plastic += b.area * plastic;
    diss.damage += b.area * damage
        + 0.5 * b.bending * b.rotation * b.rotation * (b.state.damage - before.damage);
}

/// Crack and break bookkeeping after a plastic step of an intact bond; true if the bond is
/// still intact. With `track` (the bond's normal displacement and the dissipation sums), the
/// elastic energy a breaking bond loses (intact stored energy less that of the frictional
/// contact it becomes) counts as damage dissipation.
#[cold]
#[inline(never)]
fn record_damage(
    prm: &super::material::CohesiveParams,
    b: &mut Bond,
    step: u32,
    track: Option<(f64, &mut Dissipation)>,
) -> bool {
    if b.cracked_step == u32::MAX && b.state.damage >= CRACK_DAMAGE {
        b.cracked_step = step;
    }
    if b.state.damage >= prm.break_damage {
        // The thickness only enters the bending term, which reads `b.bending` instead.
        let stored = |b: &Bond, u_n: f64| {
            let [springs, _] = b.stored_energy(prm.stiffness_ratio, u_n, 1.0);
            springs + 0.5 * (1.0 - b.state.damage) * b.bending * b.rotation * b.rotation
        };
        let intact = track.as_ref().map(|&(u_n, _)| stored(b, u_n));
        b.break_now(step);
        if let (Some(before), Some((u_n, diss))) = (intact, track) {
            diss.damage += before - stored(b, u_n);
        }
    }
    b.is_intact()
}

/// Force of a broken bond: a frictional contact closing onto its plastic opening.
#[inline(always)]
fn broken_bond_force<const TRACK: bool>(
    prm: &super::material::CohesiveParams,
    b: &mut Bond,
    k: &PairKinematics,
    u_n: f64,
    diss: &mut Dissipation,
) -> PairForce {
    let slip_before = b.state.plastic_shear;
    let (sigma, tau) = update_friction(
        b.kn,
        b.kn * prm.shear_to_normal,
        prm.friction_coefficient,
        u_n - b.state.plastic_normal,
        b.shear,
        &mut b.state.plastic_shear,
    );
    if TRACK {
        diss.friction += b.area * tau * (b.state.plastic_shear - slip_before);
    }
    pair_force(k, b.area, sigma, tau)
}
