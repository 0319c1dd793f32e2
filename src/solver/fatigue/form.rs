//! The model forms of the fatigue law: how the stress-intensity range is formed, what the
//! fatigue damage does to a bond's displacements, and where the fatigue criterion lies.
//!
//! The seed paper (Nguyen et al. 2019, eqs. 9–13) names these ingredients without defining
//! them (contact_model.md §5.1). Each choice is a scene option of the fatigue law, used only
//! in the end-of-cycle pass, never in the per-step update. The forms and their single-bond
//! closed forms are listed in docs/fatigue_law.md.

use serde::{Deserialize, Serialize};

/// How the stress-intensity range ΔK of a fatigue cycle is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressIntensity {
    /// ΔK = Δσ_eq √(π d), with the nominal (bond-area) stress range. The Paris rate of a bond
    /// under constant nominal stress is constant.
    #[default]
    Nominal,
    /// ΔK = Δσ_eq √(π d) / (1 − D): the stress carried by the intact ligament. The rate
    /// rises as the bond is damaged.
    Effective,
    /// ΔK = Δσ_eq √(π a) with the crack length a = max(D_f, a₀/d)·d. This is a Paris law in
    /// the crack length, which speeds up as the crack grows; a₀/d is
    /// [`FatigueForm::initial_crack`].
    CrackLength,
    /// Nominal below the transition damage D_t ([`FatigueForm::transition_damage`]),
    /// effective above it: ΔK = Δσ_eq √(π d) · max(1, (1 − D_t)/(1 − D)). Distributed
    /// micro-cracks in the cement, which shed their load as the bond softens, until they
    /// coalesce at D_t into one crack whose intact ligament carries the stress. The rate of a
    /// bond held at a fixed opening first falls with its damage and then stops falling; under
    /// load shed from its neighbours it rises. `transition_damage` 1 is the nominal form, 0
    /// the effective one. This form is a proposal of cemdem's, outside the seed's eqs. 9–13.
    Transition,
}

/// What a fatigue damage increment does to the bond's irreversible displacements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FatigueDisplacement {
    /// An irreversible displacement along the flow direction at the cycle's peak, derived
    /// from the damage increment through the softening lengths as for plastic flow. It is
    /// capped at the bond's elastic opening at that peak. It unloads a bond held at a fixed
    /// displacement.
    #[default]
    Flow,
    /// Damage only. A bond held at a fixed displacement keeps its loading level; its force
    /// falls by (1 − D).
    DamageOnly,
    /// The displacement that keeps the bond's force at the cycle's peak displacement
    /// unchanged: the lost stiffness is made up by a larger elastic opening, so the intact
    /// ligament carries the load and the bond's loading level rises as at constant stress.
    ForcePreserving,
}

/// Where the fatigue criterion lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FatigueCriterion {
    /// A bond tires in a cycle whose peak loading level r_max ≥ ω. The criterion shrinks
    /// with the damage D exactly as the yield surface does.
    #[default]
    Fixed,
    /// A bond tires in a cycle whose peak loading level r_max ≥ ω (1 − D_f). The fatigue
    /// surface also shrinks with the accumulated fatigue damage, so a bond that has started
    /// to tire keeps tiring at lower levels. This follows the seed's Fig. 3, "the evolution of
    /// the fatigue criterion against the increment of damage".
    Evolving,
}

/// What a cycle in which a bond reaches its yield surface does to it (the seed's shift factor
/// f_i of eq. 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YieldCycles {
    /// The seed's rule (f_i = 0): a cycle that reaches the yield surface adds its plastic
    /// damage only, and a bond tires only in cycles that stay below it (ω ≤ r_max < 1).
    #[default]
    Plastic,
    /// A cycle that reaches the yield surface adds its plastic damage and, at its stress
    /// range, the Paris increment too: a bond above the fatigue criterion tires whether or
    /// not it also yields. This form is a proposal of cemdem's, outside the seed's eq. 12.
    PlasticAndFatigue,
}

/// The model form of the fatigue law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FatigueForm {
    /// How ΔK is formed.
    pub stress_intensity: StressIntensity,
    /// What fatigue damage does to the displacements.
    pub displacement: FatigueDisplacement,
    /// Where the fatigue criterion lies.
    pub criterion: FatigueCriterion,
    /// Whether a cycle that reaches the yield surface also tires the bond.
    #[serde(default)]
    pub yield_cycles: YieldCycles,
    /// Initial crack length as a fraction of the bond width, a₀/d, for
    /// [`StressIntensity::CrackLength`] (0 < a₀/d < 1).
    pub initial_crack: f64,
    /// Damage D_t at which [`StressIntensity::Transition`] turns from the nominal to the
    /// effective ΔK (0 ≤ D_t ≤ 1).
    pub transition_damage: f64,
}

impl Default for FatigueForm {
    fn default() -> Self {
        Self {
            stress_intensity: StressIntensity::Nominal,
            displacement: FatigueDisplacement::Flow,
            criterion: FatigueCriterion::Fixed,
            yield_cycles: YieldCycles::Plastic,
            initial_crack: 0.01,
            transition_damage: 0.5,
        }
    }
}

impl FatigueForm {
    /// The fatigue criterion in loading level for a bond with fatigue damage `df`.
    #[inline]
    pub fn threshold(&self, omega: f64, df: f64) -> f64 {
        match self.criterion {
            FatigueCriterion::Fixed => omega,
            FatigueCriterion::Evolving => omega * (1.0 - df),
        }
    }

    /// The factor g by which the ΔK form multiplies the nominal Paris rate
    /// ρ₀ = C (Δσ_eq √(π d))^m / d. `df` is the fatigue damage and `intact_static` is
    /// 1 − D_s, where D_s is the static part of the damage, so that 1 − D = (1 − D_s)(1 − D_f).
    #[inline]
    pub fn rate_factor(&self, m: f64, df: f64, intact_static: f64) -> f64 {
        match self.stress_intensity {
            StressIntensity::Nominal => 1.0,
            StressIntensity::Effective => (intact_static * (1.0 - df)).powf(-m),
            StressIntensity::CrackLength => df.max(self.initial_crack).powf(0.5 * m),
            StressIntensity::Transition => {
                let intact = intact_static * (1.0 - df);
                let at = 1.0 - self.transition_damage;
                if intact >= at {
                    1.0
                } else {
                    (at / intact).powf(m)
                }
            }
        }
    }

    /// The fatigue damage after `cycles` cycles at the nominal rate `rho0`, starting from `df`.
    /// The nominal stress range and the static damage are held constant. The rate
    /// dD_f/dN = ρ₀ g(D_f) is integrated in closed form, so one jump of N cycles gives the
    /// same damage as N single cycles. Returns 1 if the bond is exhausted within the cycles.
    pub fn integrate(&self, m: f64, rho0: f64, df: f64, intact_static: f64, cycles: f64) -> f64 {
        if cycles <= 0.0 || rho0 <= 0.0 {
            return df;
        }
        let out = match self.stress_intensity {
            StressIntensity::Nominal => df + rho0 * cycles,
            StressIntensity::Transition => {
                // Nominal up to the fatigue damage at which 1 − D = 1 − D_t, then effective
                // with the rate continuous there: dD_f/dN = ρ₀ ((1 − D_t)/((1 − D_s)(1 − D_f)))^m.
                let at = 1.0 - self.transition_damage;
                let df_t = 1.0 - at / intact_static.max(f64::MIN_POSITIVE);
                match linear_until(df, rho0, df_t, cycles) {
                    Ok(done) => done,
                    Err((df, left)) => {
                        let rate = rho0 * (at / intact_static).powf(m);
                        ligament(m, df, (m + 1.0) * rate * left)
                    }
                }
            }
            // d(1 − D_f)^(m+1)/dN = −(m + 1) ρ₀ (1 − D_s)^(−m).
            StressIntensity::Effective => {
                ligament(m, df, (m + 1.0) * rho0 * intact_static.powf(-m) * cycles)
            }
            StressIntensity::CrackLength => {
                // Below the initial crack the rate is that of the initial crack.
                let a0 = self.initial_crack;
                match linear_until(df, rho0 * a0.powf(0.5 * m), a0, cycles) {
                    Ok(done) => done,
                    Err((df, left)) => {
                        // dD_f/dN = ρ₀ D_f^(m/2): D_f^e grows by e ρ₀ per cycle, e = 1 − m/2.
                        let e = 1.0 - 0.5 * m;
                        if e.abs() < 1e-12 {
                            df * (rho0 * left).exp()
                        } else {
                            let y = df.powf(e) + e * rho0 * left;
                            if y <= 0.0 {
                                f64::INFINITY
                            } else {
                                y.powf(1.0 / e)
                            }
                        }
                    }
                }
            }
        };
        out.min(1.0)
    }

    /// The change (normal, shear) of the irreversible displacements of one fatigue increment.
    /// `dkappa` is the increment of κ. `flow` is the unit flow direction (m_σ, m_τ) at the
    /// cycle's peak and `dlambda` its multiplier. `open` is the bond's elastic opening
    /// (normal ≥ 0, shear signed) at that peak, before the increment.
    #[inline]
    pub fn displacement(
        &self,
        dkappa: f64,
        flow: (f64, f64),
        dlambda: f64,
        open: (f64, f64),
    ) -> (f64, f64) {
        match self.displacement {
            FatigueDisplacement::Flow => {
                let (on, os) = (open.0.max(0.0), open.1.abs());
                (
                    (dlambda * flow.0).clamp(-on, on),
                    (dlambda * flow.1).clamp(-os, os),
                )
            }
            FatigueDisplacement::DamageOnly => (0.0, 0.0),
            FatigueDisplacement::ForcePreserving => {
                // (1 − D_new) e_new = (1 − D_old) e_old with (1 − D_old)/(1 − D_new) = e^Δκ:
                // the plastic displacement moves back by e_old (e^Δκ − 1). Compression is
                // not degraded, so a closed bond keeps its normal displacement.
                let grow = dkappa.exp_m1();
                (-open.0.max(0.0) * grow, -open.1 * grow)
            }
        }
    }
}

/// Damage growing at the constant `rate` from `df` toward `until`: `Ok` with the damage after
/// `cycles` if it does not get there, else `Err` with `until` and the cycles left.
#[inline]
fn linear_until(df: f64, rate: f64, until: f64, cycles: f64) -> Result<f64, (f64, f64)> {
    if df >= until {
        return Err((df, cycles));
    }
    let to_until = (until - df) / rate;
    if cycles <= to_until {
        Ok((df + rate * cycles).min(1.0))
    } else {
        Err((until, cycles - to_until))
    }
}

/// The fatigue damage after (1 − D_f)^(m+1) has fallen by `fall` from its value at `df`: the
/// effective-ΔK law dD_f/dN = ρ (1 − D_f)^(−m), over which it falls by (m + 1) ρ per cycle.
/// 1 if the ligament is exhausted.
#[inline]
fn ligament(m: f64, df: f64, fall: f64) -> f64 {
    let x = (1.0 - df).powf(m + 1.0) - fall;
    if x <= 0.0 {
        1.0
    } else {
        1.0 - x.powf(1.0 / (m + 1.0))
    }
}
