//! Virtual monotonic four-point-bending test under displacement control of the loading
//! rollers, through the peak into the post-peak stage.

use serde::Serialize;

use super::four_point::{Gauges, Rig, drive_loading_rollers, load};
use super::guard::{energy_guard, step_budget};
use super::reduction::chord_stiffness;
use crate::error::{Error, Result, SimFailure};
use crate::solver::{BondLaw, Solver};

/// Loading programme of a monotonic test (SI).
#[derive(Debug, Clone, Copy)]
pub struct MonotonicProgram {
    /// Loading-roller speed (m/s), downward.
    pub roller_speed: f64,
    /// Ramp time from rest to full speed (s).
    pub ramp: f64,
    /// Stop once the post-peak load falls below this fraction of the peak.
    pub stop_load_ratio: f64,
    /// Stop at this mid-span deflection (m).
    pub max_deflection: f64,
    /// Record every this many steps.
    pub record_every: u64,
    /// Capture the beam state for VTK every this many steps (0: never) ...
    pub snapshot_every: u64,
    /// ... and at the last step.
    pub snapshot_last: bool,
}

/// One recorded point of the load–deflection curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CurvePoint {
    /// Step number.
    pub step: u64,
    /// Mid-span deflection δ (m).
    pub deflection: f64,
    /// Total load P (N) on the model thickness.
    pub load: f64,
}

/// Why a monotonic test stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The load fell below `stop_load_ratio` × peak after the peak.
    PostPeakDrop,
    /// The deflection reached `max_deflection`.
    MaxDeflection,
}

/// Result of a monotonic test, SI units.
#[derive(Debug, Clone, Serialize)]
pub struct MonotonicResult {
    /// Recorded curve.
    pub curve: Vec<CurvePoint>,
    /// Index of the peak load in `curve`.
    pub peak_index: usize,
    /// Peak load (N).
    pub peak_load: f64,
    /// Flexural strength FS at the peak (Pa), eq. 14.
    pub flexural_strength: f64,
    /// Flexural modulus (Pa), eq. 16 with the chord stiffness between 10 % and 40 % of the
    /// peak load on the rising branch.
    pub flexural_modulus: f64,
    /// Flexural strain at the peak (–), eq. 15.
    pub strain_at_peak: f64,
    /// Kinetic / strain energy at the peak (quasi-static check).
    pub kinetic_to_strain_at_peak: f64,
    /// Steps taken.
    pub steps: u64,
    /// Why the test stopped.
    pub stop_reason: StopReason,
    /// Beam states captured for VTK (empty unless the program asks for them).
    #[serde(skip)]
    pub snapshots: Vec<super::Snapshot>,
}

/// Runs the test. `progress` receives the fraction of the deflection budget used.
///
/// Long because the step loop keeps the recording, the runtime guards and every stop rule in one place.
pub fn run_monotonic<L: BondLaw>(
    s: &mut Solver<L>,
    rig: &Rig,
    gauges: &Gauges,
    prog: &MonotonicProgram,
    progress: &mut dyn FnMut(f64),
) -> Result<MonotonicResult> {
    let dt = s.numerics.dt;
    let max_steps = step_budget(
        3.0 * (prog.max_deflection / prog.roller_speed + prog.ramp),
        dt,
        "monotonic test",
    )? as u64
        + 1000;
    let mut curve = Vec::new();
    let (mut peak_load, mut peak_index) = (0.0f64, 0usize);
    let mut energy_ratio = 0.0;
    let mut work = 0.0;
    let mut last_travel = 0.0;
    let mut travel = 0.0;
    let stop_reason;
    let mut snapshots = Vec::new();
    loop {
        let t = s.step_count as f64 * dt;
        let v = prog.roller_speed
            * if prog.ramp > 0.0 {
                (t / prog.ramp).min(1.0)
            } else {
                1.0
            };
        drive_loading_rollers(s, -v);
        s.step();
        travel += v * dt;
        if prog.snapshot_every > 0 && s.step_count.is_multiple_of(prog.snapshot_every) {
            snapshots.push(super::Snapshot::capture(s));
        }
        if !s.step_count.is_multiple_of(prog.record_every) {
            if s.step_count > max_steps {
                stop_reason = StopReason::MaxDeflection;
                break;
            }
            continue;
        }
        let p = load(s);
        let d = gauges.deflection(&s.particles);
        work += p.max(0.0) * (travel - last_travel);
        last_travel = travel;
        if !(p.is_finite() && d.is_finite()) {
            return Err(Error::sim(
                SimFailure::UnstableTimeStep,
                format!("non-finite load or deflection at step {}", s.step_count),
            ));
        }
        let ke = s.particles.kinetic_energy();
        energy_guard(
            ke,
            work,
            s.step_count,
            "the loading is too fast for this stiffness and strength (lower the roller speed; \
             the impact stress grows as sqrt(E0) × speed)",
        )?;
        curve.push(CurvePoint {
            step: s.step_count,
            deflection: d,
            load: p,
        });
        if p > peak_load {
            peak_load = p;
            peak_index = curve.len() - 1;
            let se = s.strain_energy();
            energy_ratio = if se > 0.0 { ke / se } else { 0.0 };
        }
        progress((d / prog.max_deflection).clamp(0.0, 1.0));
        // A softening branch needs damage: early dynamic load oscillations are not a peak.
        let past_peak =
            curve.len() - 1 > peak_index && peak_load > 0.0 && d > curve[peak_index].deflection;
        if past_peak && p < prog.stop_load_ratio * peak_load && s.cracked_bonds() > 0 {
            stop_reason = StopReason::PostPeakDrop;
            break;
        }
        if d >= prog.max_deflection || s.step_count > max_steps {
            stop_reason = StopReason::MaxDeflection;
            break;
        }
    }
    if prog.snapshot_last && snapshots.last().is_none_or(|l| l.step != s.step_count) {
        snapshots.push(super::Snapshot::capture(s));
    }
    let dims = rig.dims();
    let pk = curve.get(peak_index).copied().unwrap_or(CurvePoint {
        step: 0,
        deflection: 0.0,
        load: 0.0,
    });
    let rising = &curve[..=peak_index.min(curve.len().saturating_sub(1))];
    let defl: Vec<f64> = rising.iter().map(|c| c.deflection).collect();
    let loads: Vec<f64> = rising.iter().map(|c| c.load).collect();
    let Some(k) = chord_stiffness(&defl, &loads, 0.1 * peak_load, 0.4 * peak_load) else {
        return Err(Error::sim(
            SimFailure::NotQuasiStatic,
            format!(
                "fewer than two recorded points between 10 and 40 % of the peak load on the \
                 rising branch ({} points up to the peak): the test is too fast for this beam; \
                 lower the roller speed, or record more often (numerics.record_every)",
                rising.len()
            ),
        ));
    };
    Ok(MonotonicResult {
        peak_load,
        flexural_strength: dims.flexural_stress(peak_load),
        flexural_modulus: dims.flexural_modulus(k, 1.0),
        strain_at_peak: dims.flexural_strain(pk.deflection),
        kinetic_to_strain_at_peak: energy_ratio,
        steps: s.step_count,
        stop_reason,
        curve,
        peak_index,
        snapshots,
    })
}
