//! Relative kinematics of two discs (contact_model.md §3.1, §3.3) and the force/moment
//! assembly of §3.6, shared by bonds and frictional contacts.

use super::bonds::PairForce;
use super::particles::Particles;

/// Geometry and relative motion of a pair at the current step.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairKinematics {
    /// Centre distance L (m).
    pub length: f64,
    /// Unit normal from i to j.
    pub nx: f64,
    /// Unit normal from i to j.
    pub ny: f64,
    /// Lever arm of i, R_i + g/2 (m).
    pub li: f64,
    /// Lever arm of j, R_j + g/2 (m).
    pub lj: f64,
    /// Shear displacement increment over the last step (m).
    pub du_s: f64,
    /// Relative rotation increment (ω_j − ω_i) Δt over the last step (rad).
    pub dtheta: f64,
}

/// Computes the pair kinematics; the shear increment uses the half-step velocities, i.e. the
/// displacement of the last position update: `du_s = ((v_j − v_i)·t − (ω_i l_i + ω_j l_j)) Δt`.
///
/// # Safety
/// `i` and `j` must be less than `p.len()` (all arrays of `Particles` have that length): the
/// step checks each pair once against its slab's window instead of twelve checks here.
#[inline(always)]
pub unsafe fn pair_kinematics(p: &Particles, i: usize, j: usize, dt: f64) -> PairKinematics {
    debug_assert!(i.max(j) < p.len());
    // SAFETY: the caller's contract.
    let g = |v: &Vec<f64>, k: usize| unsafe { *v.get_unchecked(k) };
    let dx = g(&p.x, j) - g(&p.x, i);
    let dy = g(&p.y, j) - g(&p.y, i);
    let length = (dx * dx + dy * dy).sqrt();
    let inv = 1.0 / length;
    let (nx, ny) = (dx * inv, dy * inv);
    let (ri, rj) = (g(&p.radius, i), g(&p.radius, j));
    let half_gap = 0.5 * (length - ri - rj);
    let li = ri + half_gap;
    let lj = rj + half_gap;
    // Tangent t = (−n_y, n_x).
    let dvt = -(g(&p.vx, j) - g(&p.vx, i)) * ny + (g(&p.vy, j) - g(&p.vy, i)) * nx;
    let (wi, wj) = (g(&p.omega, i), g(&p.omega, j));
    let du_s = (dvt - (wi * li + wj * lj)) * dt;
    PairKinematics {
        length,
        nx,
        ny,
        li,
        lj,
        du_s,
        dtheta: (wj - wi) * dt,
    }
}

/// Pair kinematics from the positions in `p` and prescribed increments of the two discs'
/// displacements and rotations since the last committed state, `[dx, dy, dθ]` (m, m, rad):
/// the quasi-static solver's counterpart of [`pair_kinematics`], whose velocities × Δt are
/// such increments. `p` holds the trial positions; the shear increment is
/// `du_s = (Δu_j − Δu_i)·t − (Δθ_i l_i + Δθ_j l_j)`.
#[inline]
pub fn pair_kinematics_increment(
    p: &Particles,
    i: usize,
    j: usize,
    di: [f64; 3],
    dj: [f64; 3],
) -> PairKinematics {
    let dx = p.x[j] - p.x[i];
    let dy = p.y[j] - p.y[i];
    let length = (dx * dx + dy * dy).sqrt();
    let inv = 1.0 / length;
    let (nx, ny) = (dx * inv, dy * inv);
    let half_gap = 0.5 * (length - p.radius[i] - p.radius[j]);
    let li = p.radius[i] + half_gap;
    let lj = p.radius[j] + half_gap;
    let dut = -(dj[0] - di[0]) * ny + (dj[1] - di[1]) * nx;
    PairKinematics {
        length,
        nx,
        ny,
        li,
        lj,
        du_s: dut - (di[2] * li + dj[2] * lj),
        dtheta: dj[2] - di[2],
    }
}

/// Force on disc i and moments on both discs for stresses σ, τ over area A (§3.6):
/// `F_i = A (σ n + τ t)`, `M_i = l_i A τ`, `M_j = l_j A τ`.
#[inline(always)]
pub fn pair_force(k: &PairKinematics, area: f64, sigma: f64, tau: f64) -> PairForce {
    let fs = area * sigma;
    let ft = area * tau;
    PairForce {
        fx: fs * k.nx - ft * k.ny,
        fy: fs * k.ny + ft * k.nx,
        m: [k.li * ft, k.lj * ft],
    }
}
