//! The cycle-jump policy of the cyclic test: after each explicit cycle, how many cycles ΔN the
//! end-of-cycle pass applies, and what set that number (contact_model.md §5.6–5.8).
//!
//! ΔN = 1 during the warm-up, when jumping is off, when no bond tires or yields, and in the
//! settling cycle after a jump (the first cycle after a jump carries the re-equilibration,
//! and extrapolating its increments over-predicts damage). Otherwise ΔN is the smallest of:
//! the damage increment per jump over the largest rate; the cycles that would take the
//! tiring bond closest to yield onto its yield surface by its own fatigue, or by the measured
//! rise of its peak loading level; the cycles until a tiring bond's falling level reaches ω
//! (with `resolve_omega`); `max_jump`; and the cycles left to `max_cycles`.
//!
//! Shake-down: when no bond tires or yields for [`SHAKEDOWN_CYCLES`] explicit cycles in a row
//! after the warm-up, the beam is taken to have shaken down and the test jumps to
//! `max_cycles` (a rule, not a proof: see the cyclic driver's docs).

use serde::Serialize;

use crate::solver::{Bond, CycleRate};

/// What set the length of a jump (the smallest of the caps, or why there was none).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum JumpLimit {
    /// Warm-up cycle, ΔN = 1 mode, or no bond tiring or yielding: ΔN = 1.
    #[default]
    None,
    /// The settling cycle after a jump: ΔN = 1.
    Settling,
    /// The damage increment per jump (`jump_damage` over the largest rate).
    Damage,
    /// A tiring bond's own fatigue would take it to its yield surface.
    Yield,
    /// A tiring bond's measured level trend would take it to its yield surface.
    YieldTrend,
    /// A tiring bond's falling level would reach ω.
    Omega,
    /// `max_jump`.
    MaxJump,
    /// The end of the test (`max_cycles`).
    MaxCycles,
    /// Shake-down: the test jumps to `max_cycles`.
    Shakedown,
}

impl JumpLimit {
    /// The name used in `summary.json` and `degradation.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Settling => "settling",
            Self::Damage => "damage",
            Self::Yield => "yield",
            Self::YieldTrend => "yield_trend",
            Self::Omega => "omega",
            Self::MaxJump => "max_jump",
            Self::MaxCycles => "max_cycles",
            Self::Shakedown => "shakedown",
        }
    }
}

/// The default crossing slack: damage, as a fraction of `jump_damage`, that a tiring bond
/// may get wrong past a crossing extrapolated from its measured level trend (of ω or of its
/// yield surface) before it limits a jump. It is a fraction of a cycle for bonds that tire at
/// ordinary rates (1e-4 per cycle), but bonds with negligible rates (C × 1e-6), whose level
/// only jitters, do not force every-cycle runs. Scenes set it as `jump_crossing_slack`.
pub const SLACK: f64 = crate::scene::DEFAULT_CROSSING_SLACK;

/// Consecutive explicit cycles without any tiring or yielding bond that mark a shake-down.
pub const SHAKEDOWN_CYCLES: u32 = 5;

/// The settings of the policy (the cyclic programme's jump fields).
#[derive(Debug, Clone, Copy)]
pub struct JumpPolicy {
    /// Explicit cycles with ΔN = 1 before jumping.
    pub warmup_cycles: u32,
    /// Damage increment per jump (0 = no jumping).
    pub jump_damage: f64,
    /// Largest jump (cycles).
    pub max_jump: f64,
    /// The test's last cycle.
    pub max_cycles: f64,
    /// Cap jumps where a tiring bond's falling level reaches ω.
    pub resolve_omega: bool,
}

/// The caps the bonds of one explicit cycle put on the next jump, from their end-of-cycle
/// rates (cycles; infinite where nothing limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpCaps {
    /// Largest damage rate per cycle, Paris or plastic (0: nothing tires or yields).
    pub rate_max: f64,
    /// Fewest cycles to a yield surface by a bond's own fatigue.
    pub own: f64,
    /// Fewest cycles to a yield surface by a bond's measured level trend (with slack).
    pub trend: f64,
    /// Fewest cycles until a falling level reaches ω (with slack).
    pub omega: f64,
}

impl JumpCaps {
    /// The caps of the intact bonds at their cycle rates. A bond whose Paris damage beyond
    /// a measured-trend crossing (of ω, or of its yield surface) would stay below
    /// `crossing_slack` × `jump_damage` does not limit the jump.
    pub fn of(bonds: &[Bond], rates: &[CycleRate], jump_damage: f64, crossing_slack: f64) -> Self {
        bonds
            .iter()
            .zip(rates)
            .filter(|(b, _)| b.is_intact())
            .fold(Self::none(), |a, (_, c)| {
                let slack = if c.rate > 0.0 {
                    crossing_slack * jump_damage / c.rate
                } else {
                    0.0
                };
                Self {
                    rate_max: a.rate_max.max(c.rate.max(c.plastic_rate)),
                    own: a.own.min(c.cycles_to_yield),
                    trend: a.trend.min(c.cycles_to_yield_trend + slack),
                    omega: a.omega.min(c.cycles_to_omega + slack),
                }
            })
    }

    /// No bond tires or yields.
    pub fn none() -> Self {
        Self {
            rate_max: 0.0,
            own: f64::INFINITY,
            trend: f64::INFINITY,
            omega: f64::INFINITY,
        }
    }
}

/// What the policy carries from one explicit cycle to the next.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JumpState {
    /// The jump after the previous explicit cycle (0 before the first).
    pub last_jump: f64,
    /// Explicit cycles in a row, after the warm-up, in which nothing tired or yielded.
    pub quiet: u32,
    /// The cycle from which the beam counts as shaken down, once it has.
    pub shakedown: Option<f64>,
}

impl JumpPolicy {
    /// The jump after explicit cycle number `explicit` (1-based), which ran at cycle count
    /// `n` + 1, given the caps its bonds set; updates the carried state.
    pub fn next(
        &self,
        state: &mut JumpState,
        explicit: u32,
        n: f64,
        caps: &JumpCaps,
    ) -> (f64, JumpLimit) {
        let settling = state.last_jump > 1.0;
        if explicit >= self.warmup_cycles.max(1) && caps.rate_max <= 0.0 {
            state.quiet += 1;
        } else {
            state.quiet = 0;
        }
        if state.quiet >= SHAKEDOWN_CYCLES && state.shakedown.is_none() {
            state.shakedown = Some(n + 1.0);
        }
        let (jump, limit) = if state.shakedown.is_some() {
            ((self.max_cycles - n).max(1.0), JumpLimit::Shakedown)
        } else if explicit < self.warmup_cycles || self.jump_damage <= 0.0 || caps.rate_max <= 0.0 {
            (1.0, JumpLimit::None)
        } else if settling {
            (1.0, JumpLimit::Settling)
        } else {
            let omega = if self.resolve_omega {
                caps.omega
            } else {
                f64::INFINITY
            };
            // The smallest cap wins (the first listed on a tie).
            let (cap, limit) = [
                (self.jump_damage / caps.rate_max, JumpLimit::Damage),
                (caps.own, JumpLimit::Yield),
                (caps.trend, JumpLimit::YieldTrend),
                (omega, JumpLimit::Omega),
                (self.max_jump, JumpLimit::MaxJump),
                (self.max_cycles - n, JumpLimit::MaxCycles),
            ]
            .into_iter()
            .fold((f64::INFINITY, JumpLimit::None), |a, b| {
                if b.0 < a.0 { b } else { a }
            });
            (cap.floor().max(1.0), limit)
        };
        state.last_jump = jump;
        (jump, limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::cohesive::BondState;
    use crate::solver::{CohesiveParams, DamagePlasticFatigue, FatigueParams, FatigueState};

    fn policy() -> JumpPolicy {
        JumpPolicy {
            warmup_cycles: 3,
            jump_damage: 0.02,
            max_jump: 1e4,
            max_cycles: 1e6,
            resolve_omega: true,
        }
    }

    fn tiring(rate: f64) -> JumpCaps {
        JumpCaps {
            rate_max: rate,
            ..JumpCaps::none()
        }
    }

    #[test]
    fn jump_limit_names_are_their_serialised_names() {
        use JumpLimit::*;
        for l in [
            None, Settling, Damage, Yield, YieldTrend, Omega, MaxJump, MaxCycles, Shakedown,
        ] {
            assert_eq!(serde_json::to_value(l).unwrap(), l.name());
        }
        // Records cached before the field existed read as `none`.
        let old = r#"{"cycle":1.0,"modulus":1.0,"max_deflection":0.0,"peak_load":1.0,"jump":1.0}"#;
        let r: crate::lab::CycleRecord = serde_json::from_str(old).unwrap();
        assert_eq!(r.limit, None);
    }

    #[test]
    fn warm_up_then_the_damage_cap_then_a_settling_cycle() {
        let p = policy();
        let mut s = JumpState::default();
        let caps = tiring(1e-5);
        for k in 1..3 {
            assert_eq!(
                p.next(&mut s, k, k as f64 - 1.0, &caps),
                (1.0, JumpLimit::None)
            );
        }
        // jump_damage / rate = 0.02 / 1e-5, 2000 less a rounding error, floored.
        assert_eq!(p.next(&mut s, 3, 2.0, &caps), (1999.0, JumpLimit::Damage));
        assert_eq!(p.next(&mut s, 4, 2001.0, &caps), (1.0, JumpLimit::Settling));
        assert_eq!(
            p.next(&mut s, 5, 2002.0, &caps),
            (1999.0, JumpLimit::Damage)
        );
    }

    #[test]
    fn the_smallest_cap_wins_floored_and_at_least_one_cycle() {
        let p = policy();
        let at = |caps: JumpCaps, n: f64| {
            let mut s = JumpState::default();
            p.next(&mut s, 10, n, &caps)
        };
        let base = tiring(1e-6); // damage cap 20 000 > max_jump 10 000
        assert_eq!(at(base, 0.0), (1e4, JumpLimit::MaxJump));
        assert_eq!(at(base, 1e6 - 700.5), (700.0, JumpLimit::MaxCycles));
        let c = JumpCaps { own: 42.7, ..base };
        assert_eq!(at(c, 0.0), (42.0, JumpLimit::Yield));
        let c = JumpCaps { trend: 17.2, ..c };
        assert_eq!(at(c, 0.0), (17.0, JumpLimit::YieldTrend));
        let c = JumpCaps { omega: 0.3, ..c };
        assert_eq!(at(c, 0.0), (1.0, JumpLimit::Omega));
        // Without ω resolution the ω cap is ignored.
        let loose = JumpPolicy {
            resolve_omega: false,
            ..p
        };
        assert_eq!(
            loose.next(&mut JumpState::default(), 10, 0.0, &c),
            (17.0, JumpLimit::YieldTrend)
        );
        // A tie goes to the first cap listed.
        let tie = JumpCaps {
            own: 20_000.0,
            ..tiring(1e-6)
        };
        let wide = JumpPolicy { max_jump: 1e9, ..p };
        assert_eq!(
            wide.next(&mut JumpState::default(), 10, 0.0, &tie),
            (20_000.0, JumpLimit::Damage)
        );
        // No jumping at all with jump_damage = 0.
        let off = JumpPolicy {
            jump_damage: 0.0,
            ..p
        };
        assert_eq!(
            off.next(&mut JumpState::default(), 10, 0.0, &base),
            (1.0, JumpLimit::None)
        );
    }

    #[test]
    fn five_quiet_cycles_after_the_warm_up_are_a_shake_down() {
        let p = policy();
        let mut s = JumpState::default();
        let quiet = JumpCaps::none();
        // Quiet warm-up cycles do not count.
        for k in 1..3 {
            assert_eq!(p.next(&mut s, k, k as f64 - 1.0, &quiet).1, JumpLimit::None);
        }
        assert_eq!(s.quiet, 0);
        for k in 3..7 {
            assert_eq!(
                p.next(&mut s, k, k as f64 - 1.0, &quiet),
                (1.0, JumpLimit::None)
            );
        }
        // A tiring cycle resets the count.
        p.next(&mut s, 7, 6.0, &tiring(1e-5));
        assert_eq!((s.quiet, s.shakedown), (0, None));
        for k in 8..12 {
            p.next(&mut s, k, k as f64 - 1.0, &quiet);
        }
        assert_eq!(s.shakedown, None);
        // The fifth quiet cycle in a row, at N = 12: jump to max_cycles.
        assert_eq!(
            p.next(&mut s, 12, 11.0, &quiet),
            (1e6 - 11.0, JumpLimit::Shakedown)
        );
        assert_eq!(s.shakedown, Some(12.0));
    }

    #[test]
    fn the_caps_of_a_bond_set_come_from_the_intact_bonds_only() {
        let rate = |r: f64, own: f64| CycleRate {
            rate: r,
            cycles_to_yield: own,
            ..CycleRate::none()
        };
        let bond = |intact: bool| {
            let mut b = Bond {
                i: 0,
                j: 1,
                broken_step: u32::MAX,
                cracked_step: u32::MAX,
                status: crate::solver::BondStatus::Intact,
                rest_length: 1e-3,
                kn: 1e11,
                area: 1e-5,
                bending: 0.0,
                shear: 0.0,
                rotation: 0.0,
                state: BondState::default(),
            };
            if !intact {
                b.break_now(0);
            }
            b
        };
        let caps = JumpCaps::of(
            &[bond(true), bond(false), bond(true)],
            &[rate(1e-5, 300.0), rate(1.0, 1.0), rate(2e-5, 900.0)],
            0.02,
            SLACK,
        );
        assert_eq!(caps.rate_max, 2e-5);
        assert_eq!(caps.own, 300.0);
        assert_eq!(caps.trend, f64::INFINITY);
    }

    /// One bond under constant nominal tension cycles (r0 = 0.9), with the driver's jump
    /// policy: the life matches the every-cycle closed form ceil((1 − r0)/ρ) within one cycle
    /// with far fewer explicit cycles.
    #[test]
    fn the_policy_reproduces_the_paris_life_of_one_contact() {
        const KN: f64 = 1.55e11;
        const D: f64 = 5e-3;
        let l = DamagePlasticFatigue {
            params: CohesiveParams::seed_paper(),
            fatigue: FatigueParams::seed_paper(),
        };
        let sigma = 0.9 * l.params.tensile_strength;
        let rho = l.fatigue.paris_c
            * (sigma * (std::f64::consts::PI * D).sqrt()).powf(l.fatigue.paris_m)
            / D;
        let expected = ((1.0 - 0.9) / rho).ceil();
        let p = JumpPolicy {
            warmup_cycles: 1,
            ..policy()
        };
        let (mut st, mut f) = (BondState::default(), FatigueState::default());
        let mut js = JumpState::default();
        let (mut n, mut explicit) = (0.0, 0u32);
        loop {
            for k in 0..=20 {
                let s = sigma * (std::f64::consts::PI * k as f64 / 20.0).sin().powi(2);
                let u = st.plastic_normal + s / ((1.0 - st.damage) * KN);
                crate::solver::BondLaw::update(&l, KN, u, 0.0, &mut st, &mut f);
            }
            let c = l.cycle_rate(&st, &f, D);
            explicit += 1;
            if f.yielded {
                break;
            }
            let caps = JumpCaps {
                rate_max: c.rate,
                own: c.cycles_to_yield,
                ..JumpCaps::none()
            };
            let (jump, _) = p.next(&mut js, explicit, n, &caps);
            l.apply_cycles(KN, &mut st, &mut f, &c, jump);
            n += jump;
        }
        assert!((n - expected).abs() <= 1.0, "{n} vs {expected}");
        assert!(explicit < 60, "{explicit} explicit cycles");
    }
}
