//! Virtual cyclic (fatigue) four-point-bending test under load control, with cycle jumping
//! (contact_model.md §5.6–5.8).
//!
//! Loading: a haversine P(t) = P_min + (P_max − P_min) sin²(π t / T) applied by a servo on
//! the loading rollers, v = [dP/dt + (P_target − P)/τ] / K, where K is the load / roller-travel
//! stiffness measured while seating and re-measured every explicit cycle, and τ = T/20.
//!
//! Cycles: a few warm-up cycles with ΔN = 1, then each explicit cycle is followed by one
//! deterministic end-of-cycle pass over all bonds that applies ΔN − 1 further cycles: Paris
//! damage for bonds that stayed below their yield surface, and the repeated plastic increment
//! for bonds that ratcheted on it. ΔN is capped by a damage increment per jump (for both kinds
//! of increment) and by the number of cycles that would bring the tiring contact closest to
//! yield onto its yield surface, so no contact crosses it inside a jump.

use rayon::prelude::*;
use serde::Serialize;

use super::four_point::{Gauges, Rig, load};
use super::guard::energy_guard;
use crate::error::{Error, Result, SimFailure};
use crate::solver::{DamagePlasticFatigue, Solver};

/// Loading programme of a cyclic test (SI).
#[derive(Debug, Clone, Copy)]
pub struct CyclicProgram {
    /// Peak load (N).
    pub p_max: f64,
    /// Trough load (N).
    pub p_min: f64,
    /// Load period T (s).
    pub period: f64,
    /// Explicit cycles with ΔN = 1 before jumping (shake-down).
    pub warmup_cycles: u32,
    /// Stop as a runout at this many cycles.
    pub max_cycles: f64,
    /// Damage increment per jump (0 = no jumping, ΔN = 1).
    pub jump_damage: f64,
    /// Largest jump (cycles).
    pub max_jump: f64,
    /// Failure when the modulus falls to this fraction of the initial modulus.
    pub failure_modulus_ratio: f64,
    /// Collapse when the peak deflection exceeds this multiple of the first cycle's.
    pub collapse_deflection_factor: f64,
    /// First guess of the load / roller-travel stiffness (N/m).
    pub stiffness_guess: f64,
}

/// One explicit cycle.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize)]
pub struct CycleRecord {
    /// Cycle count N when this explicit cycle ran.
    pub cycle: f64,
    /// Flexural modulus of the cycle (Pa), seed eq. 16 with the peak load and its deflection.
    pub modulus: f64,
    /// Largest mid-span deflection of the cycle (m).
    pub max_deflection: f64,
    /// Peak load reached (N).
    pub peak_load: f64,
    /// Jump applied after this cycle (cycles).
    pub jump: f64,
}

/// How a cyclic test ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CyclicEnd {
    /// The modulus fell to the failure fraction of the initial modulus.
    ModulusDrop,
    /// The beam collapsed (deflection runaway or peak load no longer reached).
    Collapse,
    /// `max_cycles` reached without failure.
    Runout,
}

/// Result of a cyclic test.
#[derive(Debug, Clone, Serialize)]
pub struct CyclicResult {
    /// Explicit cycles, in order.
    pub cycles: Vec<CycleRecord>,
    /// Cycles to failure (or the cycle count at runout).
    pub cycles_to_failure: f64,
    /// First cycle at which the modulus criterion was met, if it was.
    pub cycles_to_modulus_drop: Option<f64>,
    /// First cycle at which the beam collapsed, if it did.
    pub cycles_to_collapse: Option<f64>,
    /// How the test ended.
    pub end: CyclicEnd,
    /// Modulus of the first explicit cycle after warm-up (Pa).
    pub initial_modulus: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Runs the cyclic test. `progress` receives the fraction of `max_cycles` on a log scale.
pub fn run_cyclic(
    s: &mut Solver<DamagePlasticFatigue>,
    rig: &Rig,
    gauges: &Gauges,
    prog: &CyclicProgram,
    progress: &mut dyn FnMut(f64),
) -> Result<CyclicResult> {
    let dims = rig.dims();
    let dt = s.numerics.dt;
    let steps_per_cycle = (prog.period / dt).round().max(20.0) as u64;
    let tau = prog.period / 20.0;
    let mut stiffness = prog.stiffness_guess;
    let mut travel = 0.0f64;

    // Seating: ramp the load from 0 to P_min over one period.
    // Energy guard: cumulative positive work of the rollers, against the kinetic energy.
    let mut work = 0.0f64;
    for k in 0..steps_per_cycle {
        let target = prog.p_min * (k + 1) as f64 / steps_per_cycle as f64;
        let rate = prog.p_min / prog.period;
        let dx = servo(s, target, rate, stiffness, tau, dt);
        travel += dx;
        work += (load(s) * dx).max(0.0);
        if k % 50 == 0 {
            check_health(s, work)?;
        }
    }
    let (mut x_min_seen, mut p_min_seen) = (travel, load(s));

    let mut cycles = Vec::new();
    let mut n = 0.0f64;
    let mut explicit = 0u32;
    let mut last_jump = 1.0f64;
    let mut e_init = f64::NAN;
    let mut d_first = f64::NAN;
    let mut modulus_drop = None;
    let mut collapse = None;
    let end;
    loop {
        // One explicit cycle.
        let (mut p_peak, mut d_peak, mut x_peak, mut d_max) =
            (f64::NEG_INFINITY, 0.0, travel, f64::NEG_INFINITY);
        for k in 0..steps_per_cycle {
            let phase = std::f64::consts::PI * (k + 1) as f64 / steps_per_cycle as f64;
            let target = prog.p_min + (prog.p_max - prog.p_min) * phase.sin().powi(2);
            let rate = (prog.p_max - prog.p_min) * (2.0 * phase).sin() * std::f64::consts::PI
                / prog.period;
            let dx = servo(s, target, rate, stiffness, tau, dt);
            travel += dx;
            let p = load(s);
            work += (p * dx).max(0.0);
            if p > p_peak {
                p_peak = p;
                d_peak = gauges.deflection(&s.particles);
                x_peak = travel;
            }
            if k % 50 == 0 {
                d_max = d_max.max(gauges.deflection(&s.particles));
                check_health(s, work)?;
            }
        }
        let p_end = load(s);
        // Re-measure the servo stiffness from this cycle's load and travel ranges.
        if p_peak - p_min_seen > 0.2 * (prog.p_max - prog.p_min) && x_peak > x_min_seen {
            stiffness = (p_peak - p_min_seen) / (x_peak - x_min_seen);
        }
        (x_min_seen, p_min_seen) = (travel, p_end);
        explicit += 1;
        let modulus = dims.flexural_modulus(p_peak, d_peak);
        if explicit == 1 {
            d_first = d_peak;
        }
        if explicit == prog.warmup_cycles.max(1) {
            e_init = modulus;
        }

        // End-of-cycle pass: Paris rates, jump length, fatigue increments (one pass, parallel
        // over bonds, each bond independent: deterministic).
        let law = s.law;
        let thickness = s.numerics.thickness;
        let (rate_max, yield_cap) = s
            .bonds
            .par_iter()
            .zip(s.extras.par_iter())
            .filter(|(b, _)| b.is_intact())
            .map(|(b, f)| {
                let c = law.cycle_rate(&b.state, f, b.area / thickness);
                (c.rate.max(c.plastic_rate), c.cycles_to_yield)
            })
            .reduce(|| (0.0, f64::INFINITY), |a, b| (a.0.max(b.0), a.1.min(b.1)));
        // After a jump, one settling cycle (ΔN = 1) lets the load redistribute before the next
        // jump is sized: the first cycle after a jump carries the re-equilibration, and
        // extrapolating its increments over-predicts damage.
        let settling = last_jump > 1.0;
        let jump = if explicit < prog.warmup_cycles
            || prog.jump_damage <= 0.0
            || rate_max <= 0.0
            || settling
        {
            1.0
        } else {
            (prog.jump_damage / rate_max)
                .min(yield_cap)
                .min(prog.max_jump)
                .min(prog.max_cycles - n)
                .floor()
                .max(1.0)
        };
        let step = s.step_count.min(u32::MAX as u64 - 1) as u32;
        s.bonds
            .par_iter_mut()
            .zip(s.extras.par_iter_mut())
            .for_each(|(b, f)| {
                if !b.is_intact() {
                    f.reset_cycle(&b.state);
                    return;
                }
                let c = law.cycle_rate(&b.state, f, b.area / thickness);
                let exhausted = law.apply_cycles(b.kn, &mut b.state, f, c.rate, jump);
                if exhausted || b.state.damage >= law.params.break_damage {
                    b.break_now(step);
                }
            });
        last_jump = jump;
        cycles.push(CycleRecord {
            cycle: n + 1.0,
            modulus,
            max_deflection: d_max.max(d_peak),
            peak_load: p_peak,
            jump,
        });
        n += jump;
        progress((n.max(1.0).ln() / prog.max_cycles.max(2.0).ln()).clamp(0.0, 1.0));

        if explicit >= prog.warmup_cycles.max(1)
            && modulus_drop.is_none()
            && modulus <= prog.failure_modulus_ratio * e_init
        {
            modulus_drop = Some(n);
        }
        // Collapse from the first cycle on: deflection runaway relative to the first cycle, or
        // the servo no longer reaching 90 % of the peak load.
        let runaway = d_max > prog.collapse_deflection_factor * d_first;
        let unreachable = p_peak < 0.9 * prog.p_max;
        if collapse.is_none() && (runaway || unreachable || !modulus.is_finite()) {
            collapse = Some(n);
        }
        if modulus_drop.is_some() {
            end = CyclicEnd::ModulusDrop;
            break;
        }
        if collapse.is_some() {
            end = CyclicEnd::Collapse;
            break;
        }
        if n >= prog.max_cycles {
            end = CyclicEnd::Runout;
            break;
        }
    }
    // A test that ended before the warm-up finished has no post-warm-up modulus: use the first.
    if e_init.is_nan() {
        e_init = cycles.first().map_or(f64::NAN, |c: &CycleRecord| c.modulus);
    }
    let cycles_to_failure = match end {
        CyclicEnd::ModulusDrop => modulus_drop.unwrap_or(n),
        CyclicEnd::Collapse => collapse.unwrap_or(n),
        CyclicEnd::Runout => n,
    };
    Ok(CyclicResult {
        cycles,
        cycles_to_failure,
        cycles_to_modulus_drop: modulus_drop,
        cycles_to_collapse: collapse,
        end,
        initial_modulus: e_init,
        steps: s.step_count,
    })
}

/// One servo-controlled step; returns the roller travel of the step (m, downward positive).
fn servo(
    s: &mut Solver<DamagePlasticFatigue>,
    target: f64,
    rate: f64,
    stiffness: f64,
    tau: f64,
    dt: f64,
) -> f64 {
    let p = load(s);
    let v = (rate + (target - p) / tau) / stiffness;
    s.rollers[2].vy = -v;
    s.rollers[3].vy = -v;
    s.step();
    v * dt
}

/// Runtime guard: finite positions, and kinetic energy within twice the work put in.
fn check_health(s: &Solver<DamagePlasticFatigue>, work: f64) -> Result<()> {
    if !s.particles.y.iter().all(|v| v.is_finite()) {
        return Err(Error::sim(
            SimFailure::UnstableTimeStep,
            format!("non-finite disc positions at step {}", s.step_count),
        ));
    }
    energy_guard(
        s.particles.kinetic_energy(),
        work,
        s.step_count,
        "the load period is too short for this beam",
    )
}
