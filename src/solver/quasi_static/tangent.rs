//! Element stiffness of a disc pair for the quasi-static tangent: the spring matrices of
//! bonds and contacts, and the algorithmic tangent of a yielding bond.

use super::super::bonds::Bond;
use super::super::kinematics::PairKinematics;
use super::super::law::BondLaw;

/// The 6 × 6 stiffness of a pair with the stiffness `[k_nn, k_ns, k_ss]` (N/m) of its
/// normal and shear springs, bending `kb` (N m/rad) and geometric term `g`:
/// `k_nn b_nᵀ b_n + k_ns (b_nᵀ b_s + b_sᵀ b_n) + k_ss b_sᵀ b_s + kb b_rᵀ b_r + g b_gᵀ b_g`,
/// where b maps the pair's unknowns (x, y, θ of i, then of j) to the normal opening, the
/// shear displacement and the relative rotation (the derivatives of the explicit step's
/// kinematics), and the last term is the geometric stiffness of the normal force F_n
/// (`g = F_n / L`, tension positive): the normal force turning with the pair's axis. The
/// callers pass tensile forces only, and the shear force's geometric term (unsymmetric) is
/// left out.
pub(super) fn element(k: &PairKinematics, stiff: [f64; 3], kb: f64, g: f64) -> [[f64; 6]; 6] {
    let (nx, ny) = (k.nx, k.ny);
    let bn = [-nx, -ny, 0.0, nx, ny, 0.0];
    let bs = [ny, -nx, -k.li, -ny, nx, -k.lj];
    let br = [0.0, 0.0, -1.0, 0.0, 0.0, 1.0];
    let bg = [ny, -nx, 0.0, -ny, nx, 0.0];
    let [knn, kns, kss] = stiff;
    let mut ke = [[0.0; 6]; 6];
    for a in 0..6 {
        for b in 0..6 {
            ke[a][b] = knn * bn[a] * bn[b]
                + kns * (bn[a] * bs[b] + bs[a] * bn[b])
                + kss * bs[a] * bs[b]
                + kb * br[a] * br[b]
                + g * bg[a] * bg[b];
        }
    }
    ke
}

/// The algorithmic tangent `[∂σ/∂u_n, sym, ∂τ/∂u_s]` (Pa/m) of a bond yielding in the
/// current increment, by central differences of the law's own update from the committed
/// state at the trial displacements (the bond's length `length` and total shear `shear`).
/// The off-diagonal terms (unequal under non-associated flow) are averaged, and the result
/// is kept positive definite: a softening bond gets a small positive stiffness instead of its
/// negative one, which a Cholesky factor cannot take; the line search and the lagged-factor
/// rule absorb the difference.
pub(super) fn yield_tangent<L: BondLaw>(
    law: &L,
    committed: &Bond,
    extra: &L::Extra,
    length: f64,
    shear: f64,
) -> [f64; 3] {
    let prm = law.params();
    let kn = committed.kn;
    let ks = kn * prm.shear_to_normal;
    let u_n = length - committed.rest_length;
    let h = 1e-3 * prm.tensile_strength / kn;
    let stress = |dn: f64, ds: f64| {
        let (mut st, mut ex) = (committed.state, *extra);
        let s = law.update(kn, u_n + dn, shear + ds, &mut st, &mut ex);
        (s.sigma, s.tau)
    };
    let (sp, tp) = stress(h, 0.0);
    let (sm, tm) = stress(-h, 0.0);
    let (sq, tq) = stress(0.0, h);
    let (sr, tr) = stress(0.0, -h);
    let inv = 0.5 / h;
    let (dnn, dtn, dns, dss) = (
        (sp - sm) * inv,
        (tp - tm) * inv,
        (sq - sr) * inv,
        (tq - tr) * inv,
    );
    let floor = 1e-3;
    let knn = dnn.max(floor * kn);
    let kss = dss.max(floor * ks);
    let cross = 0.5 * (dtn + dns);
    let bound = 0.9 * (knn * kss).sqrt();
    [knn, cross.clamp(-bound, bound), kss]
}
