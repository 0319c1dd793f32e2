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
//! for bonds that ratcheted on it. How ΔN is chosen is the policy of [`super::jump`]: no bond
//! may cross its yield surface inside a jump, and (with `resolve_omega`) a jump ends where
//! the first tiring bond's falling loading level reaches ω. The fatigue criterion is a
//! threshold: a tiring bond relaxes (its fatigue displacement unloads it), and in an
//! every-cycle run many bonds end up hovering at r ≈ ω, tiring in some cycles and not in
//! others; extrapolating their Paris rate past ω over-damages them and keeps the beam from
//! shaking down.
//!
//! Shake-down: a beam in which nothing tires or yields for a few explicit cycles ends as a
//! runout at `max_cycles`. This is a rule, not a proof: a quiet cycle leaves the bond state as
//! it was, but the dynamic state differs slightly from one explicit cycle to the next, so a
//! bond hovering just below ω can tire again later.

use rayon::prelude::*;
use serde::Serialize;

use super::census::{BondCensus, census};
use super::four_point::{Gauges, LOADING_ROLLERS, Rig, drive_loading_rollers, load};
use super::guard::{energy_guard, step_budget};
use super::hold::{SNAP_RUNAWAY, hold_and_retry};
pub use super::jump::JumpLimit;
use super::jump::{JumpCaps, JumpPolicy, JumpState};
use crate::error::{Error, Result, SimFailure};
use crate::solver::{
    Control, CycleRate, DamagePlasticFatigue, DynamicSettings, NoEquilibrium, QuasiStatic, Solver,
    StaticSettings, StaticStats,
};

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
    /// End each jump before a tiring contact's falling loading level reaches ω.
    pub resolve_omega: bool,
    /// Damage, as a fraction of `jump_damage`, a tiring bond may accumulate past an
    /// extrapolated crossing before it ends a jump ([`crate::lab::jump::SLACK`] by default).
    pub crossing_slack: f64,
    /// Failure when the modulus falls to this fraction of the initial modulus.
    pub failure_modulus_ratio: f64,
    /// Collapse when the peak deflection exceeds this multiple of the first cycle's.
    pub collapse_deflection_factor: f64,
    /// First guess of the load / roller-travel stiffness (N/m).
    pub stiffness_guess: f64,
    /// How each load cycle is solved.
    pub driver: CycleDriver,
}

/// How the load cycles of a cyclic test are solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CycleDriver {
    /// Explicit dynamics under the load servo, the haversine over one period.
    Explicit,
    /// Static equilibrium at load steps: P_min → P_max in `increments` equal steps and back
    /// in as many ([`crate::solver::QuasiStatic`]); the period plays no part.
    QuasiStatic {
        /// Load steps on each half of the cycle (≥ 1).
        increments: u32,
        /// Tolerances and cut-backs of the static solver.
        settings: StaticSettings,
        /// Implicit dynamics through a load step without a neighbouring static equilibrium
        /// (none: the explicit hold alone).
        snaps: Option<DynamicSettings>,
    },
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
    /// Flexural modulus (Pa) of the unloading branch: eq. 16 with the load range and the
    /// recoverable deflection from the peak to the end of the cycle, so permanent deflection
    /// does not lower it (none if the cycle did not unload, and in older records).
    #[serde(default)]
    pub range_modulus: Option<f64>,
    /// Mid-span deflection at the end of the cycle, the trough load (m); its growth over the
    /// cycles is the permanent deflection (absent in older records: 0).
    #[serde(default)]
    pub trough_deflection: f64,
    /// Jump applied after this cycle (cycles).
    pub jump: f64,
    /// What set that jump (absent in records written before it was kept: `none`).
    #[serde(default)]
    pub limit: JumpLimit,
    /// Solver steps at the end of the cycle, before its jump (absent in older records: 0);
    /// it dates the cracks of [`crate::lab::stages`].
    #[serde(default)]
    pub step: u64,
    /// The bonds that tired, yielded, left the criterion, cracked and broke in this cycle
    /// (absent in older records: zeros).
    #[serde(default)]
    pub census: BondCensus,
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
    /// Cycle from which no bond tired or yielded any more (the beam shook down and the test
    /// jumped to a runout), if it did.
    pub shakedown_cycle: Option<f64>,
    /// Steps taken (explicit time steps, or committed static increments).
    pub steps: u64,
    /// Work counters of the static solver, for a quasi-static test.
    pub static_stats: Option<StaticStats>,
    /// Why the static solver found no equilibrium, if it found none at some load step (a
    /// collapse detected that way, or the handover below).
    pub no_equilibrium: Option<NoEquilibrium>,
    /// Where a quasi-static test handed its remaining cycles to explicit dynamics (none:
    /// static to the end, or an explicit test).
    pub handover: Option<CyclicHandover>,
    /// Load steps of a quasi-static test that the static solver could not solve alone and
    /// an explicit hold settled, and the explicit steps those holds took.
    pub explicit_holds: u64,
    /// See `explicit_holds`.
    pub explicit_hold_steps: u64,
}

/// Where a quasi-static cyclic test went on by explicit dynamics: a load step at which the
/// static solver, and the explicit hold after it, found no equilibrium while the deflection
/// had not run away. Such a state is not a collapse (the held dynamics settle, slowly, at
/// that load) but a snap or a softening mode the static solver cannot converge through; the
/// explicit driver solves that cycle again from its start and every cycle after it, and its
/// own rules (modulus drop, collapse, runout) end the test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CyclicHandover {
    /// Cycle count N of the cycle the static solver could not finish (0: the seating at
    /// P_min, after which every cycle is explicit).
    pub cycle: f64,
    /// The load step it found no equilibrium at (N).
    pub load: f64,
    /// The largest mid-span deflection reached by then, over the first cycle's peak
    /// deflection (not a number for a handover at seating, cycle 0).
    pub deflection_ratio: f64,
    /// What the static solver reported after the hold.
    pub reason: NoEquilibrium,
}

/// Loop-carried state of the load servo: roller travel, the work put in (for the energy
/// guard), the load / travel stiffness and the trough of the last cycle.
#[derive(Debug, Clone, Copy)]
struct ServoState {
    travel: f64,
    work: f64,
    stiffness: f64,
    x_min_seen: f64,
    p_min_seen: f64,
}

/// What one explicit cycle measured.
#[derive(Debug, Clone, Copy)]
struct CycleMeasure {
    p_peak: f64,
    d_peak: f64,
    /// Load and deflection at the end of the cycle (the trough after the peak).
    p_end: f64,
    d_end: f64,
    d_max: f64,
}

/// Runs one explicit load cycle P_min → P_max → P_min and re-measures the servo stiffness.
fn explicit_cycle(
    s: &mut Solver<DamagePlasticFatigue>,
    gauges: &Gauges,
    prog: &CyclicProgram,
    steps_per_cycle: u64,
    sv: &mut ServoState,
) -> Result<CycleMeasure> {
    let dt = s.numerics.dt;
    let tau = prog.period / 20.0;
    let (mut p_peak, mut d_peak, mut x_peak, mut d_max) =
        (f64::NEG_INFINITY, 0.0, sv.travel, f64::NEG_INFINITY);
    for k in 0..steps_per_cycle {
        let phase = std::f64::consts::PI * (k + 1) as f64 / steps_per_cycle as f64;
        let target = prog.p_min + (prog.p_max - prog.p_min) * phase.sin().powi(2);
        let rate =
            (prog.p_max - prog.p_min) * (2.0 * phase).sin() * std::f64::consts::PI / prog.period;
        let dx = servo(s, target, rate, sv.stiffness, tau, dt);
        sv.travel += dx;
        let p = load(s);
        sv.work += (p * dx).max(0.0);
        if p > p_peak {
            p_peak = p;
            d_peak = gauges.deflection(&s.particles);
            x_peak = sv.travel;
        }
        if k % 50 == 0 {
            d_max = d_max.max(gauges.deflection(&s.particles));
            check_health(s, sv.work)?;
        }
    }
    let p_end = load(s);
    // Re-measure the servo stiffness from this cycle's load and travel ranges.
    if p_peak - sv.p_min_seen > 0.2 * (prog.p_max - prog.p_min) && x_peak > sv.x_min_seen {
        sv.stiffness = (p_peak - sv.p_min_seen) / (x_peak - sv.x_min_seen);
    }
    (sv.x_min_seen, sv.p_min_seen) = (sv.travel, p_end);
    Ok(CycleMeasure {
        p_peak,
        d_peak,
        p_end,
        d_end: gauges.deflection(&s.particles),
        d_max: d_max.max(d_peak),
    })
}

/// Solves one load cycle P_min → P_max → P_min as static equilibria at `increments` load
/// steps each way. A load step without equilibrium, even after the explicit hold, ends the
/// cycle at the held state and returns the load step; the caller reads a runaway deflection
/// there as a collapse and otherwise hands the test over to explicit cycles.
fn static_cycle(
    s: &mut Solver<DamagePlasticFatigue>,
    qs: &mut QuasiStatic<DamagePlasticFatigue>,
    gauges: &Gauges,
    prog: &CyclicProgram,
    increments: u32,
    hold: &mut Hold,
    d_first: f64,
) -> (CycleMeasure, Option<(NoEquilibrium, f64)>) {
    let n = increments.max(1);
    let mut m = CycleMeasure {
        p_peak: load(s),
        d_peak: gauges.deflection(&s.particles),
        p_end: load(s),
        d_end: gauges.deflection(&s.particles),
        d_max: gauges.deflection(&s.particles),
    };
    let path = (1..=n)
        .map(|k| prog.p_min + (prog.p_max - prog.p_min) * f64::from(k) / f64::from(n))
        .chain(
            (0..n)
                .rev()
                .map(|k| prog.p_min + (prog.p_max - prog.p_min) * f64::from(k) / f64::from(n)),
        );
    for target in path {
        if let Err(e) = qs.solve(s, Control::Load(target))
            && let Err(e) = {
                // The deflection beyond which the caller counts a collapse (in the first
                // cycle, relative to its solved states so far).
                let reference = if d_first.is_finite() {
                    d_first
                } else {
                    m.d_max
                };
                let runaway = prog.collapse_deflection_factor * reference;
                hold.settle(s, qs, gauges, target, runaway, e)
            }
        {
            // The deflection the dynamics reached while holding: a beam loaded beyond its
            // strength runs away there, which the caller reads as a collapse.
            m.d_max = m.d_max.max(hold.held_deflection);
            return (m, Some((e, target)));
        }
        let (p, d) = (load(s), gauges.deflection(&s.particles));
        if p > m.p_peak {
            (m.p_peak, m.d_peak) = (p, d);
        }
        m.d_max = m.d_max.max(d);
        (m.p_end, m.d_end) = (p, d);
    }
    (m, None)
}

/// The explicit hold of the quasi-static driver: where the static solver finds no
/// equilibrium at a load step (a snap it could not follow), explicit dynamics under the load
/// servo hold that load from the last committed state, in chunks, and after each chunk the
/// static solver tries again from the dynamic state, without cut-backs or relaxation (and,
/// after the last chunk, with both). The damped dynamics take the physical path through the
/// snap; the static solver polishes the state they reach.
#[derive(Debug, Clone, Copy)]
struct Hold {
    /// Explicit steps of one chunk.
    chunk: u64,
    /// Chunks before the static solver's last resort.
    max_chunks: u32,
    /// Chunks after the last resort, watching for a runaway deflection, before the hold
    /// gives up.
    watch_chunks: u32,
    /// Servo time constant (s) and the load / travel stiffness (N/m).
    tau: f64,
    stiffness: f64,
    /// Counters for the summary: explicit holds and their steps.
    holds: u64,
    steps: u64,
    /// The largest mid-span deflection at the end of a chunk of the last hold (m).
    held_deflection: f64,
    /// Implicit dynamics tried first (none: the explicit hold alone).
    snaps: Option<DynamicSettings>,
}

impl Hold {
    fn new(prog: &CyclicProgram, dt: f64) -> Self {
        let per_cycle = (prog.period / dt).round().max(20.0) as u64;
        let (tau, stiffness) = (prog.period / 20.0, prog.stiffness_guess);
        Self {
            chunk: (per_cycle / 20).max(10),
            max_chunks: 20,
            watch_chunks: 200,
            tau,
            stiffness,
            holds: 0,
            steps: 0,
            held_deflection: 0.0,
            // The implicit dynamics carry the explicit hold's load servo (its time constant
            // and stiffness).
            snaps: match prog.driver {
                CycleDriver::QuasiStatic { snaps, .. } => snaps.map(|d| DynamicSettings {
                    servo: tau * stiffness,
                    ..d
                }),
                CycleDriver::Explicit => None,
            },
        }
    }

    /// Holds `target` explicitly until the static solver converges; if it does not within
    /// the chunks, the static solver tries once more from the held state with the default
    /// relaxation budget. Returns the static solver's error if that fails too (or the first
    /// error if the state went non-finite).
    fn settle(
        &mut self,
        s: &mut Solver<DamagePlasticFatigue>,
        qs: &mut QuasiStatic<DamagePlasticFatigue>,
        gauges: &Gauges,
        target: f64,
        runaway: f64,
        first: NoEquilibrium,
    ) -> std::result::Result<(), NoEquilibrium> {
        let control = Control::Load(target);
        let mut first = first;
        if let Some(d) = self.snaps {
            // Implicit dynamics through the snap. A snap may settle far beyond the deflection
            // before it (in the first cycle `runaway` is relative to the states solved so
            // far), so only a deflection past SNAP_RUNAWAY × `runaway` stops them as a
            // collapse; the cycle's own rules judge the settled state.
            let mut held = 0.0f64;
            let bound = SNAP_RUNAWAY * runaway;
            let mut keep_going = |s: &Solver<DamagePlasticFatigue>| {
                let y = gauges.deflection(&s.particles);
                held = held.max(y);
                y.is_finite() && y <= bound
            };
            match qs.settle_dynamically(s, control, d, 1, &mut keep_going) {
                Ok(_) => return Ok(()),
                Err(e) => {
                    self.held_deflection = held;
                    if held.is_nan() || held > bound {
                        return Err(e);
                    }
                    first = e;
                }
            }
        }
        self.holds += 1;
        let dt = s.numerics.dt;
        let (chunk, stiffness, tau) = (self.chunk, self.stiffness, self.tau);
        // The deflection is read by the watch while the chunk runner updates it.
        let (steps, held) = (std::cell::Cell::new(0u64), std::cell::Cell::new(0.0f64));
        let run = |s: &mut Solver<DamagePlasticFatigue>| {
            for _ in 0..chunk {
                servo(s, target, 0.0, stiffness, tau, dt);
            }
            steps.set(steps.get() + chunk);
            held.set(held.get().max(gauges.deflection(&s.particles)));
        };
        let mut outcome = hold_and_retry(s, qs, control, self.max_chunks, true, first, &mut |s| {
            run(s);
            true
        });
        // Then hold on, up to `watch_chunks` more chunks, until the static solver converges
        // or the deflection runs away past `runaway` (a collapse under load control).
        if let Err(e) = outcome {
            outcome = hold_and_retry(s, qs, control, self.watch_chunks, false, e, &mut |s| {
                if held.get() > runaway || !s.particles.y.iter().all(|v| v.is_finite()) {
                    return false;
                }
                run(s);
                true
            });
        }
        self.steps += steps.get();
        self.held_deflection = held.get();
        outcome
    }
}

/// The end-of-cycle rates of every bond (one pass, parallel over bonds, each independent).
fn cycle_rates(s: &Solver<DamagePlasticFatigue>) -> Vec<CycleRate> {
    let law = s.law;
    let thickness = s.numerics.thickness;
    s.bonds
        .par_iter()
        .zip(s.extras.par_iter())
        .map(|(b, f)| {
            if b.is_intact() {
                law.cycle_rate(&b.state, f, b.area / thickness)
            } else {
                CycleRate::none()
            }
        })
        .collect()
}

/// Applies `jump` cycles to every bond at the rates of the explicit cycle just run and breaks
/// exhausted bonds; one deterministic pass.
fn apply_jump(s: &mut Solver<DamagePlasticFatigue>, rates: &[CycleRate], jump: f64) {
    let law = s.law;
    let step = s.step_count.min(u32::MAX as u64 - 1) as u32;
    s.bonds
        .par_iter_mut()
        .zip(s.extras.par_iter_mut())
        .enumerate()
        .for_each(|(i, (b, f))| {
            if !b.is_intact() {
                f.reset_cycle(&b.state);
                return;
            }
            let exhausted = law.apply_cycles(b.kn, &mut b.state, f, &rates[i], jump);
            if exhausted || b.state.damage >= law.params.break_damage {
                b.break_now(step);
            }
        });
}

/// Runs the cyclic test. `progress` receives the fraction of `max_cycles` on a log scale.
///
/// Long because the cycle loop keeps every end-of-test rule (modulus drop, collapse, runout) in one place.
pub fn run_cyclic(
    s: &mut Solver<DamagePlasticFatigue>,
    rig: &Rig,
    gauges: &Gauges,
    prog: &CyclicProgram,
    progress: &mut dyn FnMut(f64),
) -> Result<CyclicResult> {
    let dims = rig.dims();
    let dt = s.numerics.dt;
    let mut sv = ServoState {
        travel: 0.0,
        work: 0.0,
        stiffness: prog.stiffness_guess,
        x_min_seen: 0.0,
        p_min_seen: 0.0,
    };
    let cycle_steps = || -> Result<u64> {
        Ok(step_budget(prog.period, dt, "load cycle")?
            .round()
            .max(20.0) as u64)
    };
    let mut handover = None;
    let mut hold = Hold::new(prog, dt);
    let (mut qs, mut steps_per_cycle) = match prog.driver {
        CycleDriver::QuasiStatic { settings, .. } => {
            let mut qs = QuasiStatic::new(s, &LOADING_ROLLERS, settings);
            // Seating: the static state at P_min, through the implicit dynamics where the
            // static solver alone finds none. Where neither does, the test is explicit from
            // the start (seated from the state the solver left).
            let seated = qs
                .solve(s, Control::Load(prog.p_min))
                .map(|_| ())
                .or_else(|e| match hold.snaps {
                    Some(d) => qs
                        .settle_dynamically(s, Control::Load(prog.p_min), d, 1, &mut |_| true)
                        .map(|_| ()),
                    None => Err(e),
                });
            match seated {
                Ok(()) => (Some(qs), 0),
                Err(reason) => {
                    handover = Some(CyclicHandover {
                        cycle: 0.0,
                        load: prog.p_min,
                        deflection_ratio: f64::NAN,
                        reason,
                    });
                    let steps = cycle_steps()?;
                    ramp_explicit(s, prog, load(s), steps, prog.period, &mut sv)?;
                    (Some(qs), steps)
                }
            }
        }
        CycleDriver::Explicit => {
            let steps = cycle_steps()?;
            seat_explicit(s, prog, steps, &mut sv)?;
            (None, steps)
        }
    };

    let mut cycles = Vec::new();
    let mut n = 0.0f64;
    let mut explicit = 0u32;
    let policy = JumpPolicy {
        warmup_cycles: prog.warmup_cycles,
        jump_damage: prog.jump_damage,
        max_jump: prog.max_jump,
        max_cycles: prog.max_cycles,
        resolve_omega: prog.resolve_omega,
    };
    let mut jumps = JumpState::default();
    let mut e_init = f64::NAN;
    let mut d_first = f64::NAN;
    let mut modulus_drop = None;
    let mut collapse = None;
    let mut no_equilibrium = handover.map(|h: CyclicHandover| h.reason);
    let end;
    loop {
        let (m, failed) = match (&mut qs, prog.driver) {
            (Some(qs), CycleDriver::QuasiStatic { increments, .. }) if handover.is_none() => {
                static_cycle(s, qs, gauges, prog, increments, &mut hold, d_first)
            }
            _ => (
                explicit_cycle(s, gauges, prog, steps_per_cycle, &mut sv)?,
                None,
            ),
        };
        no_equilibrium = no_equilibrium.or(failed.map(|f| f.0));
        let (p_peak, d_peak, d_max) = (m.p_peak, m.d_peak, m.d_max);
        // The unloading secant over the cycle's recoverable deflection, beside eq. 16's
        // total-deflection modulus (contact_model.md §5.8); none if the cycle did not unload.
        let range_modulus = (p_peak > m.p_end && d_peak > m.d_end)
            .then(|| dims.flexural_modulus(p_peak - m.p_end, d_peak - m.d_end));
        explicit += 1;
        let modulus = dims.flexural_modulus(p_peak, d_peak);
        if explicit == 1 {
            d_first = d_peak;
        }
        // A lost static equilibrium is a collapse once the deflection has run away (the
        // explicit hold watches for that), and a failure if the states solved so far show
        // the modulus drop. Otherwise the static solver could not tell a collapse from a
        // snap it did not resolve: explicit dynamics solve this cycle again from the held
        // state, and every cycle after it.
        if let Some((reason, load_step)) = failed {
            let runaway = d_max > prog.collapse_deflection_factor * d_first;
            let warm = explicit >= prog.warmup_cycles.max(1);
            let e_ref = if e_init.is_nan() { modulus } else { e_init };
            let dropped = warm && modulus <= prog.failure_modulus_ratio * e_ref;
            if !runaway && !dropped {
                handover = Some(CyclicHandover {
                    cycle: n + 1.0,
                    load: load_step,
                    deflection_ratio: d_max / d_first,
                    reason,
                });
                steps_per_cycle = cycle_steps()?;
                hand_over(s, prog, gauges, steps_per_cycle, &mut sv)?;
                explicit -= 1;
                if explicit == 0 {
                    d_first = f64::NAN;
                }
                continue;
            }
        }
        if !(modulus.is_finite() && d_max.is_finite() && p_peak.is_finite()) {
            return Err(Error::sim(
                SimFailure::NonFiniteResult,
                format!(
                    "cycle {}: modulus {modulus}, deflection {d_max} m, peak load {p_peak} N \
                     (a load or a beam the measurement cannot resolve)",
                    n + 1.0
                ),
            ));
        }
        if explicit == prog.warmup_cycles.max(1) {
            e_init = modulus;
        }

        // End-of-cycle pass: Paris rates, jump length, fatigue increments (one pass, parallel
        // over bonds, each bond independent: deterministic).
        let rates = cycle_rates(s);
        let census = census(s, &rates);
        let caps = JumpCaps::of(&s.bonds, &rates, prog.jump_damage, prog.crossing_slack);
        let (jump, limit) = policy.next(&mut jumps, explicit, n, &caps);
        apply_jump(s, &rates, jump);
        cycles.push(CycleRecord {
            cycle: n + 1.0,
            modulus,
            max_deflection: d_max,
            peak_load: p_peak,
            range_modulus,
            trough_deflection: m.d_end,
            jump,
            limit,
            step: s.step_count,
            census,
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
        // the servo (or the static solver) no longer reaching 90 % of the peak load.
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
        shakedown_cycle: jumps.shakedown,
        steps: s.step_count,
        static_stats: qs.map(|q| q.stats),
        no_equilibrium,
        handover,
        explicit_holds: hold.holds,
        explicit_hold_steps: hold.steps,
    })
}

/// Explicit seating: ramps the load from 0 to P_min over one period under the servo.
fn seat_explicit(
    s: &mut Solver<DamagePlasticFatigue>,
    prog: &CyclicProgram,
    steps_per_cycle: u64,
    sv: &mut ServoState,
) -> Result<()> {
    ramp_explicit(s, prog, 0.0, steps_per_cycle, prog.period, sv)
}

/// The handover of a quasi-static test to explicit cycles: from the state the hold left
/// (the beam under the servo at the load step the static solver could not solve), the servo
/// unloads it to P_min over half a period, as the haversine would, and the servo's records
/// start from there. The energy guard counts ½ P_max δ, with δ the held mid-span
/// deflection, as the work already put in (the beam's stored energy is of that order).
fn hand_over(
    s: &mut Solver<DamagePlasticFatigue>,
    prog: &CyclicProgram,
    gauges: &Gauges,
    steps_per_cycle: u64,
    sv: &mut ServoState,
) -> Result<()> {
    sv.travel = 0.0;
    sv.work = 0.5 * prog.p_max * gauges.deflection(&s.particles).abs();
    let half = (steps_per_cycle / 2).max(10);
    ramp_explicit(s, prog, load(s), half, 0.5 * prog.period, sv)
}

/// Ramps the servo's target linearly from `from` to P_min in `steps` steps lasting
/// `duration`, then records the trough for the servo's stiffness measurement.
fn ramp_explicit(
    s: &mut Solver<DamagePlasticFatigue>,
    prog: &CyclicProgram,
    from: f64,
    steps: u64,
    duration: f64,
    sv: &mut ServoState,
) -> Result<()> {
    let (dt, tau) = (s.numerics.dt, prog.period / 20.0);
    let rate = (prog.p_min - from) / duration;
    // Energy guard: cumulative positive work of the rollers, against the kinetic energy.
    for k in 0..steps {
        let target = from + (prog.p_min - from) * (k + 1) as f64 / steps as f64;
        let dx = servo(s, target, rate, sv.stiffness, tau, dt);
        sv.travel += dx;
        sv.work += (load(s) * dx).max(0.0);
        if k % 50 == 0 {
            check_health(s, sv.work)?;
        }
    }
    (sv.x_min_seen, sv.p_min_seen) = (sv.travel, load(s));
    Ok(())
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
    drive_loading_rollers(s, -v);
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
