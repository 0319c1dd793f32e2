//! The fatigue extension of the bond law (Nguyen et al. 2019, as specified in
//! contact_model.md §5): loading level, fatigue criterion, Paris-law fatigue damage, fatigue
//! displacement, and the end-of-cycle update that cycle jumping builds on. The model forms the
//! seed leaves open (ΔK, fatigue displacement, criterion) are scene options ([`FatigueForm`]).
//!
//! It is a second [`BondLaw`] implementation: the per-step update is the damage–plasticity law
//! plus the tracking of the cycle's extremes in [`FatigueState`]. That state exists only in
//! solvers built with [`DamagePlasticFatigue`], so monotonic runs carry none of it.

use super::cohesive::{BondState, Stress, update_bond};
use super::law::BondLaw;
use super::material::CohesiveParams;

mod form;

pub use form::{FatigueCriterion, FatigueDisplacement, FatigueForm, StressIntensity, YieldCycles};

/// Paris-law and fatigue-criterion parameters (contact_model.md §5.2–5.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FatigueParams {
    /// Paris coefficient C; ΔK in Pa·√m, d in m, rate per cycle.
    pub paris_c: f64,
    /// Paris exponent m.
    pub paris_m: f64,
    /// Fatigue criterion ω: fatigue damage only in cycles whose peak loading level r ≥ ω
    /// (or ω (1 − D_f) with [`FatigueCriterion::Evolving`]).
    pub omega: f64,
    /// The model form: ΔK, fatigue displacement and criterion.
    pub form: FatigueForm,
}

impl FatigueParams {
    /// Seed paper values: m = 1.2, C = 1.8e-11, ω = 0.84.
    pub fn seed_paper() -> Self {
        Self {
            paris_c: 1.8e-11,
            paris_m: 1.2,
            omega: 0.84,
            form: FatigueForm::default(),
        }
    }
}

/// Per-bond fatigue state: the running extremes of the current cycle and the accumulated
/// fatigue variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FatigueState {
    /// Largest loading level r = r0 / (1 − D) reached in the current cycle.
    pub r_max: f64,
    /// Largest mode-I-equivalent stress σ_eq = r0 σt0 in the cycle (Pa).
    pub seq_max: f64,
    /// Smallest σ_eq in the cycle (Pa).
    pub seq_min: f64,
    /// Normal and shear stress at the cycle's peak loading level (Pa).
    pub peak: (f64, f64),
    /// The return mapping was active in this cycle (shift factor f_i = 0).
    pub yielded: bool,
    /// Accumulated Paris fatigue damage D_f.
    pub fatigue_damage: f64,
    /// Accumulated fatigue displacement (normal, shear) (m), for output.
    pub fatigue_displacement: (f64, f64),
    /// Irreversible state at the start of the cycle (κ, κ_normal, u_n^p, u_s^p), so that the
    /// plastic increment of a cycle that yielded can be extrapolated over a jump.
    pub start: [f64; 4],
    /// Plastic κ increment of the previous explicit cycle and the jump that followed it, to
    /// measure how fast ratcheting decays (0 if that cycle did not yield).
    pub previous_ratchet: (f64, f64),
    /// Peak loading level r_max of the previous explicit cycle and the cycles from it to the
    /// current one (0 before the first), so that a jump can extrapolate how the level moves.
    pub previous_level: (f64, f64),
}

impl Default for FatigueState {
    fn default() -> Self {
        Self {
            r_max: 0.0,
            seq_max: 0.0,
            seq_min: f64::INFINITY,
            peak: (0.0, 0.0),
            yielded: false,
            fatigue_damage: 0.0,
            fatigue_displacement: (0.0, 0.0),
            start: [0.0; 4],
            previous_ratchet: (0.0, 1.0),
            previous_level: (0.0, 1.0),
        }
    }
}

impl FatigueState {
    /// Forgets the extremes of the finished cycle and records the state the next one starts
    /// from.
    pub fn reset_cycle(&mut self, st: &BondState) {
        self.start = [
            st.kappa,
            st.kappa_normal,
            st.plastic_normal,
            st.plastic_shear,
        ];
        self.r_max = 0.0;
        self.seq_max = 0.0;
        self.seq_min = f64::INFINITY;
        self.peak = (0.0, 0.0);
        self.yielded = false;
    }
}

/// Loading level of the intact surface, r0(σ, τ) ≥ 0 (contact_model.md §5.2):
/// `r0 = [C0 σ tanφ + sqrt(a0² σ² tan²φ + τ0² τ²)] / τ0²`, clipped at 0 (compression with
/// little shear drives no fatigue). r0 = σ/σt0 in pure tension, |τ|/τ0 in pure shear at σ = 0.
#[inline]
pub fn loading_level(p: &CohesiveParams, sigma: f64, tau: f64) -> f64 {
    let t = p.tan_friction;
    let tau0_sq = p.cohesion * p.cohesion - p.a0 * p.a0;
    let st = sigma * t;
    let r0 = (p.cohesion * st + (p.a0 * p.a0 * st * st + tau0_sq * tau * tau).sqrt()) / tau0_sq;
    r0.max(0.0)
}

/// Change per cycle of a bond's peak loading level between the previous explicit cycle and
/// this one, or `None` before the second explicit cycle.
#[inline]
fn level_slope(f: &FatigueState) -> Option<f64> {
    let (r_prev, gap) = f.previous_level;
    (r_prev > 0.0).then(|| (f.r_max - r_prev) / gap.max(1.0))
}

/// The damage–plasticity law with the fatigue extension.
#[derive(Debug, Clone, Copy)]
pub struct DamagePlasticFatigue {
    /// Bond parameters.
    pub params: CohesiveParams,
    /// Fatigue parameters.
    pub fatigue: FatigueParams,
}

impl BondLaw for DamagePlasticFatigue {
    type Extra = FatigueState;

    #[inline]
    fn params(&self) -> &CohesiveParams {
        &self.params
    }

    #[inline]
    fn update(
        &self,
        kn: f64,
        u_n: f64,
        u_s: f64,
        st: &mut BondState,
        f: &mut FatigueState,
    ) -> Stress {
        let s = update_bond(&self.params, kn, u_n, u_s, st);
        let r0 = loading_level(&self.params, s.sigma, s.tau);
        let seq = r0 * self.params.tensile_strength;
        // r = r0 / (1 − D) is needed only when it may beat the cycle's peak: a division
        // skipped in most steps. The pre-check errs towards dividing (its margin is far above
        // rounding), so the peak is the same, to the bit, as dividing in every step.
        let intact = 1.0 - st.damage;
        if r0 >= f.r_max * intact * (1.0 - 1e-9) {
            let r = r0 / intact;
            if r > f.r_max {
                f.r_max = r;
                f.peak = (s.sigma, s.tau);
            }
        }
        // Compare-and-select (one instruction each) instead of f64::max/min, whose NaN rules
        // cost a few more; the same values for the finite stresses of a running bond.
        if seq > f.seq_max {
            f.seq_max = seq;
        }
        if seq < f.seq_min {
            f.seq_min = seq;
        }
        f.yielded |= s.plastic;
        s
    }
}

/// What the end-of-cycle pass did to one bond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRate {
    /// Paris rate dD_f/dN of the finished cycle (0 if it was not a fatigue cycle).
    pub rate: f64,
    /// The nominal Paris rate ρ₀ = C (Δσ_eq √(π d))^m / d of that cycle, which the ΔK form
    /// scales to `rate` (0 if it was not a fatigue cycle).
    pub nominal_rate: f64,
    /// Damage added by plasticity in the finished cycle, if it yielded (ratcheting; a jump
    /// extrapolates it).
    pub plastic_rate: f64,
    /// Largest number of cycles this bond can jump before its own fatigue damage would take
    /// it to its yield surface at a constant nominal stress, (1 − D_f)(1 − r_max)/ρ (infinite
    /// if it is not tiring, or with [`FatigueDisplacement::DamageOnly`], under which a bond
    /// held at its displacement keeps its loading level).
    pub cycles_to_yield: f64,
    /// The same from the measured rise ṙ per cycle of its peak loading level since the previous
    /// explicit cycle, (1 − r_max)/ṙ, which includes the load that tiring neighbours shed onto
    /// it (infinite if it is not tiring or its level does not rise).
    pub cycles_to_yield_trend: f64,
    /// Cycles until a tiring bond whose peak loading level falls, extrapolated linearly from
    /// the previous explicit cycle, reaches the fatigue criterion ω (infinite otherwise).
    pub cycles_to_omega: f64,
}

impl CycleRate {
    /// The rate of a bond that does nothing in a jump (broken, or neither tiring nor yielding).
    pub fn none() -> Self {
        Self {
            rate: 0.0,
            nominal_rate: 0.0,
            plastic_rate: 0.0,
            cycles_to_yield: f64::INFINITY,
            cycles_to_yield_trend: f64::INFINITY,
            cycles_to_omega: f64::INFINITY,
        }
    }
}

impl DamagePlasticFatigue {
    /// Nominal Paris rate ρ₀ = C (Δσ_eq √(π d))^m / d of a finished cycle for a bond of
    /// fatigue length `d` (m), with `Δσ_eq = σ_eq,max − ⟨σ_eq,min⟩`.
    #[inline]
    fn nominal_rate(&self, f: &FatigueState, d: f64) -> f64 {
        let range = f.seq_max - f.seq_min.max(0.0);
        let dk = range * (std::f64::consts::PI * d).sqrt();
        self.fatigue.paris_c * dk.powf(self.fatigue.paris_m) / d
    }

    /// 1 − D_s, the intact fraction left by static damage alone (1 − D = (1 − D_s)(1 − D_f)).
    #[inline]
    fn intact_static(st: &BondState, f: &FatigueState) -> f64 {
        ((1.0 - st.damage) / (1.0 - f.fatigue_damage)).min(1.0)
    }

    /// Paris rate of a finished cycle for a bond of fatigue length `d` (m), or 0 if the cycle
    /// was below the fatigue criterion, or reached the yield surface under the seed's shift
    /// factor ([`YieldCycles::Plastic`]): `dD_f/dN = C (ΔK)^m / d`, with ΔK formed as
    /// [`FatigueForm::stress_intensity`] says (nominally `ΔK = Δσ_eq sqrt(π d)`,
    /// `Δσ_eq = σ_eq,max − ⟨σ_eq,min⟩`).
    pub fn cycle_rate(&self, st: &BondState, f: &FatigueState, d: f64) -> CycleRate {
        let form = &self.fatigue.form;
        let plastic_rate = if f.yielded {
            (st.damage - (1.0 - (-f.start[0]).exp())).max(0.0)
        } else {
            0.0
        };
        let at_yield = f.yielded || f.r_max >= 1.0;
        if (at_yield && form.yield_cycles == YieldCycles::Plastic)
            || f.r_max < form.threshold(self.fatigue.omega, f.fatigue_damage)
        {
            return CycleRate {
                plastic_rate,
                ..CycleRate::none()
            };
        }
        let rho0 = self.nominal_rate(f, d);
        let rate = rho0
            * form.rate_factor(
                self.fatigue.paris_m,
                f.fatigue_damage,
                Self::intact_static(st, f),
            );
        // At constant nominal stress the level rises as r_max (1 − D_f,0)/(1 − D_f). Without
        // a fatigue displacement a bond held at its displacement keeps its level, so only the
        // trend (load shed onto it) can take it to yield.
        // A bond already at its yield surface has none to reach.
        let own = if rate > 0.0 && !at_yield && form.displacement != FatigueDisplacement::DamageOnly
        {
            (1.0 - f.fatigue_damage) * (1.0 - f.r_max) / rate
        } else {
            f64::INFINITY
        };
        let trend = match level_slope(f) {
            Some(slope) if slope > 0.0 && !at_yield => (1.0 - f.r_max) / slope,
            _ => f64::INFINITY,
        };
        let to_omega = self.cycles_to_omega(f);
        CycleRate {
            rate,
            nominal_rate: rho0,
            plastic_rate,
            cycles_to_yield: own,
            cycles_to_yield_trend: trend,
            cycles_to_omega: to_omega,
        }
    }

    /// Cycles until the peak level of a bond whose level falls, extrapolated linearly from the
    /// previous explicit cycle, reaches ω (at least 1; infinite if the level does not fall).
    fn cycles_to_omega(&self, f: &FatigueState) -> f64 {
        match level_slope(f) {
            Some(slope) if slope < 0.0 => {
                let omega = self
                    .fatigue
                    .form
                    .threshold(self.fatigue.omega, f.fatigue_damage);
                ((f.r_max - omega) / -slope).max(1.0)
            }
            _ => f64::INFINITY,
        }
    }

    /// Applies `cycles` cycles after an explicit one and resets the cycle's extremes
    /// (contact_model.md §5.4–5.6). `c` is the bond's [`Self::cycle_rate`] of that cycle. A
    /// fatigue cycle gets the Paris damage of `cycles` cycles at the cycle's nominal stress
    /// (integrated for the ΔK form), or of fewer if its peak loading level is falling: then
    /// only the `c.cycles_to_omega` cycles until the level, extrapolated linearly from the
    /// previous explicit cycle, reaches the fatigue criterion, because below it the bond stops
    /// tiring. The damage enters κ, so D = 1 − (1 − D_static)(1 − D_f), with the fatigue
    /// displacement of the form ([`FatigueDisplacement`]); `kn` is the bond's intact normal
    /// stiffness per area (Pa/m). A cycle that yielded got its plastic increment in the
    /// explicit cycle; over a jump that increment (κ and u^p) is repeated for the
    /// `cycles − 1` skipped cycles, as cycle-jump methods extrapolate every internal
    /// variable; with [`YieldCycles::PlasticAndFatigue`] it also gets the Paris damage of
    /// `cycles` cycles, as a fatigue cycle does. Returns true if D_f reached 1.
    ///
    /// The flow form's displacement is capped at the bond's elastic opening at the cycle's
    /// peak: a fatigue increment may unload the bond to zero stress at that peak but never
    /// drive it past zero. Without the cap, Δu = Δκ u_c can exceed the elastic range many
    /// times over when σt0/k_n ≪ u_c (a stiff or ductile bond, or a long jump), and the bond
    /// snaps into compression.
    pub fn apply_cycles(
        &self,
        kn: f64,
        st: &mut BondState,
        f: &mut FatigueState,
        c: &CycleRate,
        cycles: f64,
    ) -> bool {
        let mut exhausted = false;
        let ratchet = if f.yielded {
            st.kappa - f.start[0]
        } else {
            0.0
        };
        if f.yielded && cycles > 1.0 {
            // Ratcheting decays (shake-down): per-cycle ratio q from the last two explicit
            // cycles, q = (δκ_k / δκ_prev)^(1/ΔN_prev); the skipped cycles add
            // δ (q + q² + … + q^(ΔN−1)). Without a previous ratcheting cycle, assume no decay
            // over one cycle only (the jump cap keeps that short).
            let (prev, prev_jump) = f.previous_ratchet;
            let k = if prev > 0.0 && ratchet > 0.0 {
                let q = (ratchet / prev).powf(1.0 / prev_jump.max(1.0)).min(1.0);
                if q < 1.0 - 1e-9 {
                    q * (1.0 - q.powf(cycles - 1.0)) / (1.0 - q)
                } else {
                    cycles - 1.0
                }
            } else {
                1.0f64.min(cycles - 1.0)
            };
            st.kappa += k * (st.kappa - f.start[0]);
            st.kappa_normal += k * (st.kappa_normal - f.start[1]);
            st.plastic_normal += k * (st.plastic_normal - f.start[2]);
            st.plastic_shear += k * (st.plastic_shear - f.start[3]);
            st.damage = 1.0 - (-st.kappa).exp();
        }
        // A plastic cycle has no Paris rate unless the form tires yielding bonds too.
        if c.rate > 0.0 && cycles > 0.0 {
            let tiring = cycles.min(c.cycles_to_omega);
            exhausted = self.paris_increment(kn, st, f, c.nominal_rate, tiring);
        }
        f.previous_ratchet = (ratchet, cycles);
        f.previous_level = (f.r_max, cycles);
        f.reset_cycle(st);
        exhausted
    }

    /// `cycles` Paris increments at the nominal rate `rho0`, integrated in closed form for the
    /// ΔK form ([`FatigueForm::integrate`]), converted to damage κ and to the fatigue
    /// displacement of the form ([`FatigueForm::displacement`]) at the cycle's peak (see
    /// [`Self::apply_cycles`]). Returns true if D_f reached 1.
    fn paris_increment(
        &self,
        kn: f64,
        st: &mut BondState,
        f: &mut FatigueState,
        rho0: f64,
        cycles: f64,
    ) -> bool {
        let mut exhausted = false;
        let p = &self.params;
        let form = &self.fatigue.form;
        let old = f.fatigue_damage;
        let mut new = form.integrate(
            self.fatigue.paris_m,
            rho0,
            old,
            Self::intact_static(st, f),
            cycles,
        );
        if new >= 1.0 - 1e-12 {
            new = 1.0 - 1e-12;
            exhausted = true;
        }
        let dkappa = ((1.0 - old) / (1.0 - new)).ln();
        // Flow direction at the cycle's peak, in effective stresses (as in the return map).
        let (sigma, tau) = f.peak;
        let tau_eff = tau / (1.0 - st.damage);
        let m_tau = tau_eff / (tau_eff * tau_eff + p.a0 * p.a0).sqrt();
        let norm = (p.tan_dilation * p.tan_dilation + m_tau * m_tau).sqrt();
        let (ms, mt) = (p.tan_dilation / norm, m_tau / norm);
        let c_n = ms.max(0.0) / p.softening_normal;
        let dlambda = dkappa / (c_n + mt.abs() / p.softening_shear);
        // Elastic opening at the cycle's peak (before this increment's damage).
        let k_sec = (1.0 - st.damage) * kn;
        let open = (sigma / k_sec, tau / (k_sec / p.stiffness_ratio));
        // A bond this increment breaks keeps its displacements: the force-preserving opening
        // grows without bound as D → 1, and a broken bond carries no cohesive force to keep.
        let breaks = exhausted || 1.0 - (-(st.kappa + dkappa)).exp() >= p.break_damage;
        let (du_n, du_s) = if breaks && form.displacement == FatigueDisplacement::ForcePreserving {
            (0.0, 0.0)
        } else {
            form.displacement(dkappa, (ms, mt), dlambda, open)
        };
        st.plastic_normal += du_n;
        st.plastic_shear += du_s;
        st.kappa += dkappa;
        st.kappa_normal += dlambda * c_n;
        st.damage = 1.0 - (-st.kappa).exp();
        f.fatigue_damage = new;
        f.fatigue_displacement.0 += du_n;
        f.fatigue_displacement.1 += du_s;
        exhausted
    }
}

#[cfg(test)]
mod tests;
