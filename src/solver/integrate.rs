//! Leapfrog update (seed eqs 5–8) with Cundall local damping, over the structure-of-arrays
//! disc state: parallel over chunks of discs, two discs per SSE2 instruction on x86-64.
//!
//! The vector path performs, for each disc, the same IEEE operations in the same order as
//! the scalar path (no fused multiply–add, no reassociation), so the two give the same
//! bits: the scalar path serves the odd last disc of a chunk, the energy-tracking variant
//! (whose sums are accumulated in disc order) and other architectures.

use rayon::prelude::*;

use super::particles::Particles;

/// Discs per rayon task; each task is a plain loop over contiguous slices. The chunking does
/// not change any disc's update, so its size is free to choose (only the order in which the
/// energy sums of the chunks are added depends on it).
const CHUNK: usize = 1024;

/// Chunks (parallel tasks) of the integration of `n` discs.
pub(super) fn chunks(n: usize) -> usize {
    n.div_ceil(CHUNK)
}

/// The arrays of one chunk of discs, all of one length.
struct Chunk<'a> {
    x: &'a mut [f64],
    y: &'a mut [f64],
    th: &'a mut [f64],
    vx: &'a mut [f64],
    vy: &'a mut [f64],
    w: &'a mut [f64],
    f: &'a mut [[f64; 3]],
    im: &'a [f64],
    ii: &'a [f64],
    ey: &'a [f64],
}

/// Local damping force −α |f| sign(v), with sign(0) = 0, for α ≥ 0. Branch-free (a select,
/// not a compare-and-convert chain), and bit-identical to the product form: multiplying by
/// ±1 is exact, and ±0 added to a force leaves the velocity update unchanged.
#[inline(always)]
fn damping_force(alpha: f64, f: f64, v: f64) -> f64 {
    let d = (alpha * f.abs()).copysign(-v);
    if v == 0.0 { 0.0 } else { d }
}

impl Chunk<'_> {
    fn len(&self) -> usize {
        self.x.len()
    }

    /// Updates disc `k`; returns the work of its pair forces over the step's displacement
    /// and the energy removed by damping.
    #[inline(always)]
    fn update(&mut self, k: usize, alpha: f64, dt: f64) -> [f64; 2] {
        let [p1, p2, pm] = std::mem::take(&mut self.f[k]);
        let (f1, f2, m) = (p1, p2 + self.ey[k], pm);
        let d1 = damping_force(alpha, f1, self.vx[k]);
        let d2 = damping_force(alpha, f2, self.vy[k]);
        let dm = damping_force(alpha, m, self.w[k]);
        self.vx[k] += (f1 + d1) * self.im[k] * dt;
        self.vy[k] += (f2 + d2) * self.im[k] * dt;
        self.w[k] += (m + dm) * self.ii[k] * dt;
        let (sx, sy, st) = (self.vx[k] * dt, self.vy[k] * dt, self.w[k] * dt);
        self.x[k] += sx;
        self.y[k] += sy;
        self.th[k] += st;
        [p1 * sx + p2 * sy + pm * st, -(d1 * sx + d2 * sy + dm * st)]
    }

    /// Updates the discs in order; with `TRACK` sums the work and damping terms in disc
    /// order.
    fn update_all<const TRACK: bool>(&mut self, alpha: f64, dt: f64) -> [f64; 2] {
        let mut sums = [0.0f64; 2];
        let start = if TRACK {
            0
        } else {
            // SAFETY: SSE2 is part of the x86-64 baseline (the only target with this path).
            unsafe { self.update_pairs(alpha, dt) }
        };
        for k in start..self.len() {
            let [a, b] = self.update(k, alpha, dt);
            if TRACK {
                sums[0] += a;
                sums[1] += b;
            }
        }
        sums
    }

    /// Updates discs two at a time with SSE2 (part of the x86-64 baseline); returns the
    /// number of discs done (the chunk's length rounded down to even).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    fn update_pairs(&mut self, alpha: f64, dt: f64) -> usize {
        use std::arch::x86_64::*;
        let n = self.len() & !1;
        let (av, hv, zero) = (_mm_set1_pd(alpha), _mm_set1_pd(dt), _mm_setzero_pd());
        let sign = _mm_set1_pd(-0.0);
        // −α|f| sign(v), 0 where v = ±0: the lanes of `damping_force`.
        let damp = |f: __m128d, v: __m128d| {
            // α ≥ 0 and |f| ≥ 0: the magnitude's sign bit is clear, so or-ing in the sign of
            // −v is copysign.
            let mag = _mm_mul_pd(av, _mm_andnot_pd(sign, f));
            let d = _mm_or_pd(mag, _mm_and_pd(_mm_xor_pd(v, sign), sign));
            _mm_andnot_pd(_mm_cmpeq_pd(v, zero), d)
        };
        let mut k = 0;
        while k < n {
            // SAFETY: k + 1 < n ≤ the common length of all the chunk's arrays; the force
            // slots of discs k and k + 1 are six contiguous f64.
            unsafe {
                let fp = self.f.as_mut_ptr().add(k) as *mut f64;
                let (a, b, c) = (
                    _mm_loadu_pd(fp),
                    _mm_loadu_pd(fp.add(2)),
                    _mm_loadu_pd(fp.add(4)),
                );
                _mm_storeu_pd(fp, zero);
                _mm_storeu_pd(fp.add(2), zero);
                _mm_storeu_pd(fp.add(4), zero);
                // [fx0 fy0] [m0 fx1] [fy1 m1] → [fx0 fx1] [fy0 fy1] [m0 m1].
                let f1 = _mm_shuffle_pd::<0b10>(a, b);
                let f2 = _mm_add_pd(
                    _mm_shuffle_pd::<0b01>(a, c),
                    _mm_loadu_pd(self.ey.as_ptr().add(k)),
                );
                let m = _mm_shuffle_pd::<0b10>(b, c);
                let ld = |s: &[f64]| _mm_loadu_pd(s.as_ptr().add(k));
                let (vx, vy, w) = (ld(self.vx), ld(self.vy), ld(self.w));
                let (im, ii) = (ld(self.im), ld(self.ii));
                let step = |v: __m128d, f: __m128d, inv: __m128d| {
                    let fd = _mm_add_pd(f, damp(f, v));
                    _mm_add_pd(v, _mm_mul_pd(_mm_mul_pd(fd, inv), hv))
                };
                let (vx, vy, w) = (step(vx, f1, im), step(vy, f2, im), step(w, m, ii));
                let st = |s: &mut [f64], v: __m128d| _mm_storeu_pd(s.as_mut_ptr().add(k), v);
                st(self.vx, vx);
                st(self.vy, vy);
                st(self.w, w);
                let adv = |s: &mut [f64], v: __m128d| {
                    let p = s.as_mut_ptr().add(k);
                    _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), _mm_mul_pd(v, hv)));
                };
                adv(self.x, vx);
                adv(self.y, vy);
                adv(self.th, w);
            }
            k += 2;
        }
        n
    }

    /// No vector path off x86-64: every disc goes through the scalar update.
    #[cfg(not(target_arch = "x86_64"))]
    unsafe fn update_pairs(&mut self, _alpha: f64, _dt: f64) -> usize {
        0
    }
}

/// Leapfrog update with local damping F_d = α |F| sign(v) per component; the force
/// accumulators are read and zeroed for the next step. With `TRACK`, returns the work of the
/// pair forces and moments over the step's displacement and the energy removed by damping
/// (summed per chunk, then over chunks in order: deterministic); else zeros.
pub(super) fn integrate<const TRACK: bool>(
    p: &mut Particles,
    force: &mut [[f64; 3]],
    ext_fy: &[f64],
    dt: f64,
    alpha: f64,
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
    // The damping magnitude does not depend on the sign of α.
    let alpha = alpha.abs();
    // One slot per chunk, kept by the solver: no allocation inside the step.
    chunk_sums.resize(chunks(x.len()), [0.0; 2]);
    x.par_chunks_mut(CHUNK)
        .zip(y.par_chunks_mut(CHUNK))
        .zip(vx.par_chunks_mut(CHUNK))
        .zip(vy.par_chunks_mut(CHUNK))
        .zip(omega.par_chunks_mut(CHUNK))
        .zip(theta.par_chunks_mut(CHUNK))
        .zip(force.par_chunks_mut(CHUNK))
        .zip(chunk_sums.par_iter_mut())
        .enumerate()
        .for_each(|(c, (((((((x, y), vx), vy), w), th), f), slot))| {
            let o = c * CHUNK;
            let n = x.len();
            // Re-sliced to one length so the loops carry no bounds checks.
            let mut chunk = Chunk {
                x,
                y: &mut y[..n],
                th: &mut th[..n],
                vx: &mut vx[..n],
                vy: &mut vy[..n],
                w: &mut w[..n],
                f: &mut f[..n],
                im: &inv_mass[o..o + n],
                ii: &inv_inertia[o..o + n],
                ey: &ext_fy[o..o + n],
            };
            *slot = chunk.update_all::<TRACK>(alpha, dt);
        });
    chunk_sums
        .iter()
        .fold([0.0; 2], |a, b| [a[0] + b[0], a[1] + b[1]])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Discs with mixed-sign forces and velocities, exact zeros of both signs among them, and
    /// an odd count (so the vector path's scalar tail runs too).
    fn state(n: usize) -> (Particles, Vec<[f64; 3]>, Vec<f64>) {
        let v = |k: usize, s: f64| match k % 5 {
            0 => 0.0,
            1 => -0.0,
            _ => s * ((k * 37 % 11) as f64 - 5.0),
        };
        let x: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let r = vec![0.004; n];
        let mut p = Particles::from_discs(&x, &vec![0.0; n], &r, 2400.0, 0.1);
        for k in 0..n {
            p.vx[k] = v(k, 1e-3);
            p.vy[k] = v(k + 1, -2e-3);
            p.omega[k] = v(k + 2, 0.3);
        }
        let force = (0..n)
            .map(|k| [v(k + 3, 1.5), v(k + 4, -0.7), v(k, 1e-3)])
            .collect();
        let ey = (0..n).map(|k| v(k + 2, 0.2)).collect();
        (p, force, ey)
    }

    #[test]
    fn vector_and_scalar_paths_give_the_same_bits() {
        let n = 2 * CHUNK + 7;
        let (mut a, mut fa, ey) = state(n);
        let (mut b, mut fb) = (a.clone(), fa.clone());
        let mut sums = Vec::new();
        // TRACK = true runs every disc through the scalar update.
        integrate::<false>(&mut a, &mut fa, &ey, 1e-6, 0.7, &mut sums);
        integrate::<true>(&mut b, &mut fb, &ey, 1e-6, 0.7, &mut sums);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (u, w) in [
            (&a.x, &b.x),
            (&a.y, &b.y),
            (&a.theta, &b.theta),
            (&a.vx, &b.vx),
            (&a.vy, &b.vy),
            (&a.omega, &b.omega),
        ] {
            assert_eq!(bits(u), bits(w));
        }
        assert!(fa.iter().chain(&fb).all(|f| *f == [0.0; 3]));
        // The update did something: damping and forces moved the discs.
        assert!(a.vx.iter().zip(state(n).0.vx).any(|(u, w)| *u != w));
    }

    #[test]
    fn damping_opposes_motion_and_vanishes_at_rest() {
        assert_eq!(damping_force(0.7, -2.0, 1.0), -1.4);
        assert_eq!(damping_force(0.7, 2.0, -1.0), 1.4);
        assert_eq!(damping_force(0.7, 2.0, 0.0), 0.0);
        assert_eq!(damping_force(0.7, 2.0, -0.0), 0.0);
    }
}
