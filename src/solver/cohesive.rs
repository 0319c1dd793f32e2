//! The damage–plasticity cohesive bond law (Nguyen, Bui, Nguyen & Kodikara 2017, as specified
//! in contact_model.md §4) and the frictional law of broken bonds and new contacts (§3.8).
//!
//! Everything here is a pure function of one contact's state and its current total
//! displacements, so it can be unit-tested against closed forms and called from any thread.
//! Stresses are per unit bond area, tension and opening positive.

use super::material::CohesiveParams;

/// Irreversible state of one bonded contact (per unit area quantities).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BondState {
    /// Plastic normal displacement u_n^p (m).
    pub plastic_normal: f64,
    /// Plastic shear displacement u_s^p (m).
    pub plastic_shear: f64,
    /// Damage driving variable κ, D = 1 − exp(−κ) (–).
    pub kappa: f64,
    /// Part of κ contributed by plastic opening (mode I); the rest is slip (mode II).
    pub kappa_normal: f64,
    /// Scalar damage D in [0, 1) (–), cached from κ.
    pub damage: f64,
}

/// Stresses after an update, and whether the return mapping was active.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stress {
    /// Normal stress σ (Pa), tension positive.
    pub sigma: f64,
    /// Shear stress τ (Pa).
    pub tau: f64,
    /// True if the trial state was outside the yield surface (plastic step).
    pub plastic: bool,
}

/// Relative tolerance on the yield function, as a fraction of σt0.
const YIELD_TOL: f64 = 1e-12;

/// Stress law of §4.2: `σ = kn e_n − D kn ⟨e_n⟩`, `τ = (1 − D) ks e_s`.
#[inline]
pub fn elastic_stress(kn: f64, ks: f64, e_n: f64, e_s: f64, damage: f64) -> (f64, f64) {
    // Branch-free form: tension and compression bonds interleave at random.
    let sigma = kn * (e_n - damage * e_n.max(0.0));
    (sigma, (1.0 - damage) * ks * e_s)
}

/// Updates a bonded contact for the total displacements `u_n`, `u_s` (m) and returns its
/// stresses. `kn` is the normal stiffness per area (Pa/m); ks = kn / kn_ks.
///
/// Return mapping of §4.7: elastic trial with D frozen; if outside the surface, a
/// cutting-plane return along the normalised plastic-potential direction, solved exactly
/// (safeguarded Newton) for the plastic multiplier, with the damage law of §4.5.
#[inline]
pub fn update_bond(p: &CohesiveParams, kn: f64, u_n: f64, u_s: f64, st: &mut BondState) -> Stress {
    let ks = kn * p.shear_to_normal;
    let e_n = u_n - st.plastic_normal;
    let e_s = u_s - st.plastic_shear;
    let (sigma, tau) = elastic_stress(kn, ks, e_n, e_s, st.damage);
    // F ≤ 0 ⇔ rhs = C(D) − σ tanφ ≥ 0 and τ² + a(D)² ≤ rhs² (no square root on the
    // elastic path, which is almost every bond in almost every step).
    let s = 1.0 - st.damage;
    let rhs = s * p.cohesion - sigma * p.tan_friction;
    let a = s * p.a0;
    if rhs > 0.0 && tau * tau + a * a <= rhs * rhs {
        return Stress {
            sigma,
            tau,
            plastic: false,
        };
    }
    if p.yield_function(sigma, tau, st.damage) <= YIELD_TOL * p.tensile_strength {
        return Stress {
            sigma,
            tau,
            plastic: false,
        };
    }
    plastic_return(p, kn, ks, e_n, e_s, st)
}

/// Elastic energy per unit area stored at elastic displacements (e_n, e_s) and damage D
/// (closure is undamaged, like the stress law): ψ = ½ kn (1 − D H(e_n)) e_n² + ½ (1 − D) ks
/// e_s², of which [`elastic_stress`] is the derivative.
#[inline]
pub fn stored_energy(kn: f64, ks: f64, e_n: f64, e_s: f64, damage: f64) -> f64 {
    let dn = if e_n > 0.0 { 1.0 - damage } else { 1.0 };
    0.5 * kn * dn * e_n * e_n + 0.5 * (1.0 - damage) * ks * e_s * e_s
}

/// Energy per unit area dissipated by the update of a bond from `before` to `after` at the
/// total displacements `u_n`, `u_s` (m): the plastic work σ·Δu^p and the damage dissipation
/// Y·ΔD, with the stresses σ = ∂ψ/∂e and the energy release rate Y = −∂ψ/∂D = ½ kn ⟨e_n⟩² +
/// ½ ks e_s² of the stored energy [`stored_energy`] at the elastic displacements after the
/// return (backward Euler, as the return mapping). Returns (plastic, damage) (J/m²). Both
/// come from the state alone, not from the stress the law returned, so the energy balance
/// checks that stress against them.
pub fn update_dissipation(
    kn: f64,
    ks: f64,
    u_n: f64,
    u_s: f64,
    before: &BondState,
    after: &BondState,
) -> (f64, f64) {
    let e_n = u_n - after.plastic_normal;
    let e_s = u_s - after.plastic_shear;
    let (sigma, tau) = elastic_stress(kn, ks, e_n, e_s, after.damage);
    let plastic = sigma * (after.plastic_normal - before.plastic_normal)
        + tau * (after.plastic_shear - before.plastic_shear);
    let open = e_n.max(0.0);
    let release = 0.5 * kn * open * open + 0.5 * ks * e_s * e_s;
    (plastic, release * (after.damage - before.damage))
}

/// Long because the return mapping's open and closed branches and the apex return share their flow direction.
#[cold]
#[inline(never)]
fn plastic_return(
    p: &CohesiveParams,
    kn: f64,
    ks: f64,
    e_n: f64,
    e_s: f64,
    st: &mut BondState,
) -> Stress {
    // Flow direction of the potential G at the trial state, in effective-stress form
    // (invariant under the common (1 − D) scaling, so no floor on a(D) is needed).
    let tau_eff = ks * e_s;
    let m_tau = tau_eff / (tau_eff * tau_eff + p.a0 * p.a0).sqrt();
    let m_sigma = p.tan_dilation;
    let norm = (m_sigma * m_sigma + m_tau * m_tau).sqrt();
    let (ms, mt) = (m_sigma / norm, m_tau / norm);
    let c_kappa_n = ms.max(0.0) / p.softening_normal;
    let c_kappa = c_kappa_n + mt.abs() / p.softening_shear;

    // Along the flow line the shear stress falls to zero at l_flip and then grows with the
    // opposite sign, so the yield function decreases only up to there. The bracket search
    // must not pass it: beyond, the shear stress of the "root" has flipped sign and grown,
    // and (closed, with dilation) the normal spring is pressed ever harder, which creates
    // energy. Found with strengths ≪ the contact stresses (reports/stability.md).
    let l_flip = if mt != 0.0 && e_s / mt > 0.0 {
        e_s / mt
    } else {
        f64::INFINITY
    };
    let mut lambda = None;
    if e_n > 0.0 {
        // Open: F = (1 − D) F̄(σ̄, τ̄), the intact surface in effective stresses; D drops out.
        let r = |l: f64| {
            let sb = kn * (e_n - l * ms);
            let tb = ks * (e_s - l * mt);
            let root = (tb * tb + p.a0 * p.a0).sqrt();
            let val = root - (p.cohesion - sb * p.tan_friction);
            let der = -kn * ms * p.tan_friction - ks * mt * tb / root;
            (val, der)
        };
        // Along the flow line the shear stress falls to zero at l_flip and then grows with the
        // opposite sign: F is decreasing only up to there (see l_flip below). If the trial is so far out that F is
        // still positive at zero shear (near the apex of the surface, where a0 is small), no
        // return along this line exists: return to the apex instead (shear released, then
        // normal flow to the tension cut-off). Unbounded, the bracket search would run off to
        // an astronomically large multiplier and create energy.
        if l_flip.is_finite()
            && r(l_flip).0 > 0.0
            && let Some(st_new) = apex_return(p, kn, ks, e_n, e_s, st)
        {
            return st_new;
        }
        let l = solve_decreasing_below(r, p.softening_normal.min(p.softening_shear), l_flip);
        if e_n - l * ms >= 0.0 {
            lambda = Some(l);
        }
    }
    let lambda = lambda.unwrap_or_else(|| {
        // Closed (or closing during the return): σ is not degraded, D enters explicitly.
        let kappa0 = st.kappa;
        let r = |l: f64| {
            let s = (-(kappa0 + l * c_kappa)).exp();
            let sigma = kn * (e_n - l * ms);
            let tb = ks * (e_s - l * mt);
            let root = (tb * tb + p.a0 * p.a0).sqrt();
            let val = s * (root - p.cohesion) + sigma * p.tan_friction;
            let der = -c_kappa * s * (root - p.cohesion)
                - s * ks * mt * tb / root
                - kn * ms * p.tan_friction;
            (val, der)
        };
        // Closed with σ ≤ 0 at zero shear, F(l_flip) ≤ 0: the root lies before l_flip.
        let cap = if l_flip.is_finite() && r(l_flip).0 <= 0.0 {
            l_flip
        } else {
            f64::INFINITY
        };
        solve_decreasing_below(r, p.softening_normal.min(p.softening_shear), cap)
    });

    st.plastic_normal += lambda * ms;
    st.plastic_shear += lambda * mt;
    st.kappa += lambda * c_kappa;
    st.kappa_normal += lambda * c_kappa_n;
    st.damage = 1.0 - (-st.kappa).exp();
    let (sigma, tau) = elastic_stress(kn, ks, e_n - lambda * ms, e_s - lambda * mt, st.damage);
    Stress {
        sigma,
        tau,
        plastic: true,
    }
}

/// Return to the apex of the (open) yield surface: all trial shear strain becomes plastic
/// slip, and plastic opening brings the effective normal stress to the tension cut-off
/// σ̄ = (C0 − a0)/tanφ = σt0. Damage grows with both increments (§4.5 weights). `None` when
/// there is no apex (tanφ = 0) or the trial is not beyond it.
#[cold]
fn apex_return(
    p: &CohesiveParams,
    kn: f64,
    ks: f64,
    e_n: f64,
    e_s: f64,
    st: &mut BondState,
) -> Option<Stress> {
    if p.tan_friction <= 0.0 {
        return None;
    }
    let sigma_apex = (p.cohesion - p.a0) / p.tan_friction;
    let dn = e_n - sigma_apex / kn;
    if dn < 0.0 {
        return None;
    }
    let ds = e_s;
    st.plastic_normal += dn;
    st.plastic_shear += ds;
    st.kappa += dn / p.softening_normal + ds.abs() / p.softening_shear;
    st.kappa_normal += dn / p.softening_normal;
    st.damage = 1.0 - (-st.kappa).exp();
    let (sigma, tau) = elastic_stress(kn, ks, e_n - dn, 0.0, st.damage);
    Some(Stress {
        sigma,
        tau,
        plastic: true,
    })
}

/// Root of a function that is positive at 0 and decreasing towards its first root, by Newton's
/// method safeguarded with a bracket (found by doubling from `scale`, never past `cap`, where
/// `f` is known to be ≤ 0 when `cap` is finite) and bisection.
fn solve_decreasing_below(f: impl Fn(f64) -> (f64, f64), scale: f64, cap: f64) -> f64 {
    let (f0, _) = f(0.0);
    if f0 <= 0.0 {
        return 0.0;
    }
    // Bracket [lo, hi] with f(lo) > 0 >= f(hi).
    let mut lo = 0.0;
    let mut hi = (scale.max(f64::MIN_POSITIVE) * 1e-6).min(cap);
    let mut guard = 0;
    while f(hi).0 > 0.0 {
        lo = hi;
        hi = (hi * 2.0).min(cap);
        guard += 1;
        if guard > 200 || lo == cap {
            return hi;
        }
    }
    let mut x = lo;
    for _ in 0..100 {
        let (v, d) = f(x);
        if v > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        if v.abs() <= 1e-14 * scale.max(1e-300) * d.abs().max(1.0) || hi - lo <= 1e-16 * hi {
            break;
        }
        let newton = if d < 0.0 { x - v / d } else { f64::NAN };
        x = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    x
}

/// Frictional, compression-only Coulomb law for broken bonds and new contacts (§3.8).
///
/// `e_n` is the normal displacement measured from closure (negative = pressed together);
/// `u_s` the total shear displacement and `slip` the accumulated sliding (updated).
/// Returns (σ, τ) with σ ≤ 0 and |τ| ≤ μ|σ|.
#[inline]
pub fn update_friction(
    kn: f64,
    ks: f64,
    mu: f64,
    e_n: f64,
    u_s: f64,
    slip: &mut f64,
) -> (f64, f64) {
    if e_n >= 0.0 {
        *slip = u_s;
        return (0.0, 0.0);
    }
    let sigma = kn * e_n;
    let limit = -mu * sigma;
    let mut tau = ks * (u_s - *slip);
    if tau.abs() > limit {
        tau = limit.copysign(tau);
        *slip = u_s - tau / ks;
    }
    (sigma, tau)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> CohesiveParams {
        CohesiveParams::seed_paper()
    }
    const KN: f64 = 1.55e11; // E0 / (2 × 5 mm), Pa/m

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn t1_mode_one_softening_matches_closed_form() {
        let p = params();
        let uy = p.tensile_strength / KN;
        let mut st = BondState::default();
        let mut peak: f64 = 0.0;
        // Coarse steps on purpose: the mode-I return is exact for any increment.
        for k in 1..=400 {
            let u = k as f64 * 0.5e-6;
            let s = update_bond(&p, KN, u, 0.0, &mut st);
            peak = peak.max(s.sigma);
            let expect = if u <= uy {
                KN * u
            } else {
                p.tensile_strength * (-(u - uy) / p.softening_normal).exp()
            };
            assert!(
                rel(s.sigma, expect) <= 1e-6,
                "u={u} σ={} expected {expect}",
                s.sigma
            );
            if u > uy {
                assert!(rel(st.plastic_normal, u - uy) <= 1e-6);
                let d = 1.0 - (-(u - uy) / p.softening_normal).exp();
                assert!((st.damage - d).abs() <= 1e-6 * d.max(1e-3));
            }
            assert_eq!(s.tau, 0.0);
        }
        // The stress never exceeds the strength, and the peak is the closed form's at the
        // first step past the elastic limit (the curve is checked point by point above).
        assert!(peak <= p.tensile_strength * (1.0 + 1e-12), "peak {peak}");
        let u1 = (uy / 0.5e-6).floor() * 0.5e-6 + 0.5e-6;
        let first = p.tensile_strength * (-(u1 - uy) / p.softening_normal).exp();
        assert!(
            rel(peak, first.max(KN * (u1 - 0.5e-6))) <= 1e-6,
            "peak {peak}"
        );
    }

    #[test]
    fn t1_mode_one_fracture_energy() {
        // Dissipated work σ du^p + Y dD integrated with small steps → σt0 u_n^c.
        let p = params();
        let uy = p.tensile_strength / KN;
        let mut st = BondState::default();
        let (mut w_ext, mut w_diss) = (0.0, 0.0);
        let (mut u_old, mut s_old) = (0.0, 0.0);
        let n = 200_000;
        let u_end = uy + 30.0 * p.softening_normal;
        for k in 1..=n {
            let u = u_end * k as f64 / n as f64;
            let before = st;
            let s = update_bond(&p, KN, u, 0.0, &mut st);
            w_ext += 0.5 * (s.sigma + s_old) * (u - u_old);
            let e_mid = 0.5 * ((u_old - before.plastic_normal) + (u - st.plastic_normal));
            let sig_mid = 0.5 * (s.sigma + s_old);
            w_diss += sig_mid * (st.plastic_normal - before.plastic_normal)
                + 0.5 * KN * e_mid * e_mid * (st.damage - before.damage);
            u_old = u;
            s_old = s.sigma;
        }
        let stored = 0.5 * s_old * (u_old - st.plastic_normal);
        // Plastic work σt0 u_n^c plus the elastic energy at the peak, released by damage.
        let g_i = (p.tensile_strength * p.softening_normal + 0.5 * p.tensile_strength * uy)
            * (1.0 - (-30.0f64).exp());
        assert!(rel(w_diss, g_i) <= 1e-6, "dissipated {w_diss} vs {g_i}");
        // T6: energy balance external = stored + dissipated.
        assert!(
            rel(w_ext, stored + w_diss) <= 1e-6,
            "{w_ext} vs {}",
            stored + w_diss
        );
    }

    #[test]
    fn t2_unload_reload_from_softened_state() {
        let p = params();
        let mut st = BondState::default();
        let u1 = p.tensile_strength / KN + 0.5 * p.softening_normal;
        update_bond(&p, KN, u1, 0.0, &mut st);
        let d = st.damage;
        let up = st.plastic_normal;
        let s1 = update_bond(&p, KN, u1, 0.0, &mut st).sigma;
        // Unload linearly with slope (1 − D) kn to zero stress at u = u^p.
        for k in 0..=10 {
            let u = up + (u1 - up) * k as f64 / 10.0;
            let s = update_bond(&p, KN, u, 0.0, &mut st);
            assert!(!s.plastic);
            assert!(((s.sigma - (1.0 - d) * KN * (u - up)).abs()) <= 1e-6 * p.tensile_strength);
        }
        assert!(update_bond(&p, KN, up, 0.0, &mut st).sigma.abs() <= 1e-6 * p.tensile_strength);
        // Reload to the shrunk strength (1 − D) σt0 without new damage.
        let s = update_bond(&p, KN, u1, 0.0, &mut st);
        assert!(rel(s.sigma, (1.0 - d) * p.tensile_strength) <= 1e-6);
        assert!(rel(s.sigma, s1) <= 1e-9);
        assert_eq!(st.damage, d);
    }

    #[test]
    fn t3_closure_has_intact_stiffness() {
        let p = params();
        let mut st = BondState::default();
        // Open to D = 0.5: u^p = u_c ln 2.
        let u1 = p.tensile_strength / KN + p.softening_normal * 2f64.ln();
        update_bond(&p, KN, u1, 0.0, &mut st);
        assert!((st.damage - 0.5).abs() < 1e-9);
        let up = st.plastic_normal;
        for k in 1..=5 {
            let u = up - k as f64 * 1e-7;
            let s = update_bond(&p, KN, u, 0.0, &mut st);
            assert!(rel(s.sigma, KN * (u - up)) <= 1e-9);
            assert!(!s.plastic);
        }
    }

    #[test]
    fn t4_shear_under_constant_compression() {
        let p = params();
        let ks = KN / p.stiffness_ratio;
        let sigma_n = -50e3;
        let tau_peak = ((p.cohesion - sigma_n * p.tan_friction).powi(2) - p.a0 * p.a0).sqrt();
        let mut st = BondState::default();
        // One elastic step to just below yield, then small steps.
        let mut u_s = 0.999_999 * tau_peak / ks;
        let mut peak: f64 = 0.0;
        let mut last = None;
        let mut broke_at = None;
        for k in 0..2_000_000 {
            // Mixed control: find the normal displacement that keeps σ = σ_N exactly.
            let before = st;
            // Secant iteration on u_n.
            let eval = |u_n: f64| {
                let mut t = before;
                let s = update_bond(&p, KN, u_n, u_s, &mut t);
                (s, t)
            };
            let mut a = before.plastic_normal + sigma_n / KN;
            let mut b = a + 1e-9;
            let (mut sa, _) = eval(a);
            let (mut s, mut t) = eval(b);
            for _ in 0..60 {
                if rel(s.sigma, sigma_n) <= 1e-13 || s.sigma == sa.sigma {
                    break;
                }
                let next = b - (s.sigma - sigma_n) * (b - a) / (s.sigma - sa.sigma);
                (a, sa) = (b, s);
                b = next;
                (s, t) = eval(b);
            }
            st = t;
            assert!(rel(s.sigma, sigma_n) <= 1e-9, "σ {} vs {sigma_n}", s.sigma);
            peak = peak.max(s.tau);
            if s.plastic {
                let dn = st.plastic_normal - before.plastic_normal;
                let ds = st.plastic_shear - before.plastic_shear;
                let tb = ks * (u_s - before.plastic_shear);
                let m_tau = tb / (tb * tb + p.a0 * p.a0).sqrt();
                assert!(rel(dn / ds, p.tan_dilation / m_tau) <= 1e-6);
            }
            if st.damage >= p.break_damage {
                broke_at = Some(k);
                last = Some(s.tau);
                break;
            }
            u_s += if k < 1000 { 1e-12 } else { 2e-9 };
        }
        assert!(broke_at.is_some(), "bond never reached D_break");
        assert!(rel(peak, tau_peak) <= 1e-6, "peak {peak} vs {tau_peak}");
        // At break, τ has decayed towards the friction value.
        let friction = -sigma_n * p.tan_friction;
        let tau_break = last.unwrap();
        assert!(tau_break > friction && tau_break < friction + 0.02 * (tau_peak - friction));
        // The frictional contact then holds μ|σ_N| while sliding.
        let mut slip = u_s - tau_break / ks;
        let e_n = sigma_n / KN;
        let (s2, t2) = update_friction(KN, ks, p.friction_coefficient, e_n, u_s + 1e-5, &mut slip);
        assert!(rel(s2, sigma_n) <= 1e-12);
        assert!(rel(t2, friction) <= 1e-12);
    }

    #[test]
    fn t5_yield_surface_samples() {
        let p = params();
        for d in [0.0, 0.3, 0.9] {
            let s = 1.0 - d;
            assert!(
                p.yield_function(s * p.tensile_strength, 0.0, d).abs() <= 1e-6 * p.tensile_strength
            );
            let tau0 = s * p.shear_strength_at_zero_normal();
            assert!(p.yield_function(0.0, tau0, d).abs() <= 1e-6 * p.tensile_strength);
            // Asymptotic slope tanφ, from points on the surface that the yield function
            // itself gives (bisection in τ at two deep compressions).
            let on_surface = |sg: f64| {
                let (mut lo, mut hi) = (0.0, 1e12);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if p.yield_function(sg, mid, d) > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                0.5 * (lo + hi)
            };
            let (s1, s2) = (-1e9, -2e9);
            let slope = (on_surface(s2) - on_surface(s1)) / (s1 - s2);
            assert!(rel(slope, p.tan_friction) <= 1e-6, "slope {slope}");
        }
        // Seed values (contact_model.md §4.3): a0 = 47.07 kPa, τ0 = 57.10 kPa.
        assert!((p.a0 - 47.07e3).abs() < 10.0);
        assert!((p.shear_strength_at_zero_normal() - 57.10e3).abs() < 10.0);
    }

    #[test]
    fn t6_energy_balance_mixed_mode_path() {
        // Opening and sliding together, then unloading: W_ext = Ψ + W_plastic + W_damage.
        let p = params();
        let ks = KN / p.stiffness_ratio;
        let mut st = BondState::default();
        let (mut w_ext, mut w_diss) = (0.0, 0.0);
        let (mut un0, mut us0, mut s0, mut t0) = (0.0, 0.0, 0.0, 0.0);
        let n = 400_000;
        for k in 1..=n {
            let x = k as f64 / n as f64;
            let path = if x < 0.8 {
                x / 0.8
            } else {
                1.0 - (x - 0.8) / 0.2 * 0.9
            };
            let (un, us) = (path * 6e-6, path * 8e-6);
            let b = st;
            let s = update_bond(&p, KN, un, us, &mut st);
            w_ext += 0.5 * (s.sigma + s0) * (un - un0) + 0.5 * (s.tau + t0) * (us - us0);
            let (sm, tm) = (0.5 * (s.sigma + s0), 0.5 * (s.tau + t0));
            let en_mid = 0.5 * ((un0 - b.plastic_normal) + (un - st.plastic_normal));
            let es_mid = 0.5 * ((us0 - b.plastic_shear) + (us - st.plastic_shear));
            let y = 0.5 * KN * en_mid.max(0.0).powi(2) + 0.5 * ks * es_mid * es_mid;
            w_diss += sm * (st.plastic_normal - b.plastic_normal)
                + tm * (st.plastic_shear - b.plastic_shear)
                + y * (st.damage - b.damage);
            (un0, us0, s0, t0) = (un, us, s.sigma, s.tau);
        }
        assert!(
            st.damage > 0.1,
            "path should damage the bond, D = {}",
            st.damage
        );
        let (en, es) = (un0 - st.plastic_normal, us0 - st.plastic_shear);
        let dd = 1.0 - st.damage;
        let stored = if en > 0.0 {
            0.5 * dd * KN * en * en
        } else {
            0.5 * KN * en * en
        } + 0.5 * dd * ks * es * es;
        assert!(
            rel(w_ext, stored + w_diss) <= 1e-6,
            "{w_ext} vs {}",
            stored + w_diss
        );
    }

    #[test]
    fn near_the_apex_the_return_stays_bounded_and_creates_no_energy() {
        // C0 barely above σt0·tanφ: a0 ≈ 0, the surface is a cone with its apex at σt0, and
        // the flow direction is almost pure shear for any shear. A trial far out in tension
        // with a little shear has no return along the flow line (F > 0 where the shear
        // stress reaches zero): the return goes to the apex.
        let (e0, st0, phi) = (2.0e9, 1.0e5, 20f64.to_radians());
        let p = CohesiveParams::new(
            e0,
            2.4,
            st0,
            st0 * phi.tan() * 1.001,
            phi,
            10f64.to_radians(),
            2e-5,
            2e-5,
        )
        .expect("valid");
        let kn = 1e12;
        let ks = kn * p.shear_to_normal;
        let u_n = 3.0 * st0 / kn;
        let u_s = 0.05 * st0 / ks;
        let mut st = BondState::default();
        let trial_energy = 0.5 * kn * u_n * u_n + 0.5 * ks * u_s * u_s;
        let out = update_bond(&p, kn, u_n, u_s, &mut st);
        assert!(out.plastic);
        assert!(
            st.plastic_normal.is_finite() && st.plastic_normal <= u_n,
            "{st:?}"
        );
        assert!(
            st.plastic_shear.abs() <= u_s.abs() * (1.0 + 1e-12),
            "{st:?}"
        );
        assert!(p.yield_function(out.sigma, out.tau, st.damage) <= 1e-9 * st0);
        let e_n = u_n - st.plastic_normal;
        let e_s = u_s - st.plastic_shear;
        let after =
            0.5 * kn * (1.0 - st.damage) * e_n * e_n + 0.5 * ks * (1.0 - st.damage) * e_s * e_s;
        assert!(
            after <= trial_energy,
            "stored energy grew: {after} > {trial_energy}"
        );
        // The returned state is at the cut-off: σ = (1 − D) σt0, no shear.
        assert!((out.sigma / ((1.0 - st.damage) * st0) - 1.0).abs() < 1e-9);
        assert_eq!(out.tau, 0.0);
    }

    #[test]
    fn a_return_under_compression_never_creates_stored_energy() {
        // Strength ≪ contact stress (σt0 × 10⁻³ of the seed paper): the trial is far outside
        // the surface, closed in compression with a large shear. With dilation, the one-shot
        // return would press the closed normal spring harder than the shear spring relaxes.
        let s = params();
        let p = CohesiveParams::new(
            s.contact_modulus,
            2.4,
            s.tensile_strength * 1e-3,
            s.cohesion * 1e-3,
            20f64.to_radians(),
            10f64.to_radians(),
            s.softening_normal,
            s.softening_shear,
        )
        .expect("valid");
        let ks = KN * p.shear_to_normal;
        // Without the bracket cap these returns stored 6.8, 6.0 and 5.9 J/m² against trial
        // energies of 0.11, 0.38 and 0.43 J/m².
        for (u_n, u_s) in [(-2e-7, 1.8e-6), (-2e-7, 3.4e-6), (-4e-7, 3.6e-6)] {
            let mut st = BondState::default();
            let trial = stored_energy(KN, ks, u_n, u_s, 0.0);
            let out = update_bond(&p, KN, u_n, u_s, &mut st);
            assert!(out.plastic);
            let after = stored_energy(
                KN,
                ks,
                u_n - st.plastic_normal,
                u_s - st.plastic_shear,
                st.damage,
            );
            assert!(
                after <= trial,
                "({u_n}, {u_s}): stored energy {after} > trial {trial}"
            );
            assert!(
                p.yield_function(out.sigma, out.tau, st.damage)
                    <= 1e-9 * p.tensile_strength.max(1.0)
            );
        }
    }

    #[test]
    fn friction_is_compression_only() {
        let mut slip = 0.0;
        assert_eq!(
            update_friction(KN, KN / 2.4, 0.36, 1e-6, 3e-6, &mut slip),
            (0.0, 0.0)
        );
        assert_eq!(slip, 3e-6);
    }
}
