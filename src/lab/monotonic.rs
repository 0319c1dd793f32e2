//! Virtual monotonic four-point-bending test under displacement control of the loading
//! rollers, through the peak into the post-peak stage, by explicit dynamics or by static
//! equilibria at displacement steps with an explicit hold through snaps.

use serde::Serialize;

use super::four_point::{Gauges, LOADING_ROLLERS, Rig, drive_loading_rollers, load};
use super::guard::{energy_guard, step_budget};
use super::hold::hold_and_retry;
use super::reduction::chord_stiffness;
use crate::error::{Error, Result, SimFailure};
use crate::solver::{
    BondLaw, Control, NoEquilibrium, QuasiStatic, Solver, StaticSettings, StaticStats,
};

/// How a monotonic test is solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MonotonicDriver {
    /// Explicit dynamics with the loading rollers moving at the roller speed.
    Explicit,
    /// Static equilibrium after each displacement step of the loading rollers, a step being
    /// the travel the explicit test makes between two recorded points (see
    /// [`run_monotonic`]).
    QuasiStatic {
        /// Settings of the static solver.
        settings: StaticSettings,
        /// Go through a step without a neighbouring equilibrium (a snap) by implicit
        /// dynamics first ([`crate::solver::QuasiStatic::settle_dynamically`]), the explicit
        /// hold being the fallback; false: the explicit hold alone.
        implicit_snaps: bool,
    },
}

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
    /// The driver.
    pub driver: MonotonicDriver,
}

/// One recorded point of the load–deflection curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CurvePoint {
    /// Explicit time steps taken so far (a quasi-static test counts its solved displacement
    /// steps here until it hands over to explicit dynamics).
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

/// Where a quasi-static monotonic test handed over to explicit dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Handover {
    /// Mid-span deflection at the handover (m).
    pub deflection: f64,
    /// Load at the last solved state (N).
    pub load: f64,
    /// What the static solver reported after the hold.
    pub reason: NoEquilibrium,
}

/// How a quasi-static monotonic test went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticPath {
    /// Roller displacement per step (m).
    pub step: f64,
    /// Displacement steps solved as static equilibria.
    pub solved_steps: u64,
    /// Steps the static solver could not settle alone, held by explicit dynamics.
    pub explicit_holds: u64,
    /// Explicit time steps of those holds.
    pub explicit_hold_steps: u64,
    /// Where the test went on by explicit dynamics to its end (none: static to the end).
    pub handover: Option<Handover>,
    /// The static solver's work counters.
    pub stats: StaticStats,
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
    /// Kinetic / strain energy at the peak (quasi-static check; 0 at a static peak).
    pub kinetic_to_strain_at_peak: f64,
    /// Explicit time steps taken (holds and handover included).
    pub steps: u64,
    /// Why the test stopped.
    pub stop_reason: StopReason,
    /// The quasi-static driver's path (none for an explicit test).
    pub static_path: Option<StaticPath>,
    /// Beam states captured for VTK (empty unless the program asks for them).
    #[serde(skip)]
    pub snapshots: Vec<super::Snapshot>,
}

/// Runs the test. `progress` receives the fraction of the deflection budget used.
///
/// Under [`MonotonicDriver::QuasiStatic`] the loading rollers move down in equal steps, each
/// solved as static equilibrium and recorded; a step is the travel of the explicit test
/// between two records (roller speed × time step × `record_every`), so both drivers record
/// the curve at the same roller positions. Before the peak, a step the static solver cannot
/// settle (a local snap: bonds softening faster than the rollers unload them) is held by
/// explicit dynamics with the rollers at the step's position, in chunks of the time the
/// explicit test takes over one step, the static solver trying again after each chunk; the
/// damped dynamics take the physical path through the snap. Past the peak (the load below
/// the peak so far), or where the hold finds no equilibrium either, the test goes on by
/// explicit dynamics to its end, the discs starting with the velocities of the static path,
/// and the result says where ([`StaticPath::handover`]).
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
    let mut rec = Recorder::default();
    let (stop_reason, static_path) = match prog.driver {
        MonotonicDriver::Explicit => (
            explicit_stage(s, gauges, prog, &mut rec, Some(0), max_steps, progress)?,
            None,
        ),
        MonotonicDriver::QuasiStatic {
            settings,
            implicit_snaps,
        } => {
            let dy = prog.roller_speed * dt * prog.record_every.max(1) as f64;
            let budget = (3.0 * prog.max_deflection / dy)
                .ceil()
                .min(max_steps as f64) as u64;
            // The implicit dynamics of a snap: the beam's first flexural mode from beam theory
            // at the scene's contact modulus (E = 0.35 E0, what the default packing gives),
            // the scene's damping; displacement control, no servo.
            let snaps = implicit_snaps.then(|| {
                let k = rig
                    .dims()
                    .beam_theory_stiffness(0.35, s.law.params().contact_modulus);
                super::hold::snap_dynamics(
                    s.particles.mass.iter().sum(),
                    k,
                    s.numerics.damping,
                    0.0,
                )
            });
            let plan = StaticPlan {
                dy,
                budget,
                settings,
                snaps,
            };
            let (stop, path) = static_stage(s, gauges, prog, plan, &mut rec, progress)?;
            let stop = match stop {
                Some(stop) => stop,
                None => {
                    let from = s.step_count;
                    explicit_stage(s, gauges, prog, &mut rec, None, from + max_steps, progress)?
                }
            };
            (stop, Some(path))
        }
    };
    let Recorder {
        curve,
        peak_load,
        peak_index,
        energy_ratio,
        mut snapshots,
        ..
    } = rec;
    if prog.snapshot_last && snapshots.last().is_none_or(|l| l.step != s.step_count) {
        snapshots.push(super::Snapshot::capture(s));
    }
    let dims = rig.dims();
    let pk = curve.get(peak_index).copied().unwrap_or(CurvePoint {
        step: 0,
        deflection: 0.0,
        load: 0.0,
    });
    let rising = curve.get(..=peak_index).unwrap_or(&curve[..]);
    let defl: Vec<f64> = rising.iter().map(|c| c.deflection).collect();
    let loads: Vec<f64> = rising.iter().map(|c| c.load).collect();
    let Some(k) = chord_stiffness(&defl, &loads, 0.1 * peak_load, 0.4 * peak_load) else {
        return Err(Error::sim(
            SimFailure::NotQuasiStatic,
            format!(
                "fewer than two recorded points between 10 and 40 % of the peak load on the \
                 rising branch ({} points up to the peak): the test is too fast for this beam; \
                 lower the roller speed, or record more often (numerics.record_every; \
                 numerics.static_monotonic_steps for the quasi-static solver)",
                rising.len()
            ),
        ));
    };
    let (strength, modulus) = (
        dims.flexural_stress(peak_load),
        dims.flexural_modulus(k, 1.0),
    );
    if !(strength.is_finite() && modulus.is_finite() && strength > 0.0) {
        return Err(Error::sim(
            SimFailure::NonFiniteResult,
            format!("flexural strength {strength} Pa, modulus {modulus} Pa"),
        ));
    }
    Ok(MonotonicResult {
        peak_load,
        flexural_strength: strength,
        flexural_modulus: modulus,
        strain_at_peak: dims.flexural_strain(pk.deflection),
        kinetic_to_strain_at_peak: energy_ratio,
        steps: s.step_count,
        stop_reason,
        static_path,
        curve,
        peak_index,
        snapshots,
    })
}

/// The curve, its peak and the work the rollers put in: what both drivers record.
#[derive(Default)]
struct Recorder {
    curve: Vec<CurvePoint>,
    peak_load: f64,
    peak_index: usize,
    energy_ratio: f64,
    work: f64,
    last_travel: f64,
    snapshots: Vec<super::Snapshot>,
}

impl Recorder {
    /// Records the state of `s` as point `step` at roller travel `travel` (m, down
    /// positive); returns why the test is over, if it is.
    fn record<L: BondLaw>(
        &mut self,
        s: &Solver<L>,
        gauges: &Gauges,
        prog: &MonotonicProgram,
        step: u64,
        travel: f64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Option<StopReason>> {
        let p = load(s);
        let d = gauges.deflection(&s.particles);
        self.work += p.max(0.0) * (travel - self.last_travel);
        self.last_travel = travel;
        if !(p.is_finite() && d.is_finite()) {
            return Err(Error::sim(
                SimFailure::UnstableTimeStep,
                format!("non-finite load or deflection at step {}", s.step_count),
            ));
        }
        let ke = s.particles.kinetic_energy();
        energy_guard(
            ke,
            self.work,
            s.step_count,
            "the loading is too fast for this stiffness and strength (lower the roller speed; \
             the impact stress grows as sqrt(E0) × speed)",
        )?;
        self.curve.push(CurvePoint {
            step,
            deflection: d,
            load: p,
        });
        if p > self.peak_load {
            self.peak_load = p;
            self.peak_index = self.curve.len() - 1;
            let se = s.strain_energy();
            self.energy_ratio = if se > 0.0 { ke / se } else { 0.0 };
        }
        progress((d / prog.max_deflection).clamp(0.0, 1.0));
        // A softening branch needs damage: early dynamic load oscillations are not a peak.
        let past_peak = self.curve.len() - 1 > self.peak_index
            && self.peak_load > 0.0
            && d > self.curve[self.peak_index].deflection;
        if past_peak && p < prog.stop_load_ratio * self.peak_load && s.cracked_bonds() > 0 {
            return Ok(Some(StopReason::PostPeakDrop));
        }
        if d >= prog.max_deflection {
            return Ok(Some(StopReason::MaxDeflection));
        }
        Ok(None)
    }
}

/// Explicit dynamics at the roller speed, ramped up from rest from step `ramp_from` (or at
/// full speed from the first step), until a stop rule or step `max_steps`.
fn explicit_stage<L: BondLaw>(
    s: &mut Solver<L>,
    gauges: &Gauges,
    prog: &MonotonicProgram,
    rec: &mut Recorder,
    ramp_from: Option<u64>,
    max_steps: u64,
    progress: &mut dyn FnMut(f64),
) -> Result<StopReason> {
    let dt = s.numerics.dt;
    let mut travel = rec.last_travel;
    loop {
        let v = prog.roller_speed
            * if let Some(from) = ramp_from
                && prog.ramp > 0.0
            {
                let t = (s.step_count - from) as f64 * dt;
                (t / prog.ramp).min(1.0)
            } else {
                1.0
            };
        drive_loading_rollers(s, -v);
        s.step();
        travel += v * dt;
        if prog.snapshot_every > 0 && s.step_count.is_multiple_of(prog.snapshot_every) {
            rec.snapshots.push(super::Snapshot::capture(s));
        }
        if !s.step_count.is_multiple_of(prog.record_every) {
            if s.step_count > max_steps {
                return Ok(StopReason::MaxDeflection);
            }
            continue;
        }
        if let Some(stop) = rec.record(s, gauges, prog, s.step_count, travel, progress)? {
            return Ok(stop);
        }
        if s.step_count > max_steps {
            return Ok(StopReason::MaxDeflection);
        }
    }
}

/// The displacement steps of a quasi-static test.
#[derive(Debug, Clone, Copy)]
struct StaticPlan {
    /// Roller displacement per step (m).
    dy: f64,
    /// Most steps.
    budget: u64,
    settings: StaticSettings,
    snaps: Option<crate::solver::DynamicSettings>,
}

/// Static equilibria at the plan's displacement steps, with the explicit hold through snaps. Returns the stop reason, or none where the test must go on
/// by explicit dynamics ([`StaticPath::handover`] says where).
fn static_stage<L: BondLaw>(
    s: &mut Solver<L>,
    gauges: &Gauges,
    prog: &MonotonicProgram,
    plan: StaticPlan,
    rec: &mut Recorder,
    progress: &mut dyn FnMut(f64),
) -> Result<(Option<StopReason>, StaticPath)> {
    let StaticPlan {
        dy,
        budget,
        settings,
        snaps,
    } = plan;
    let mut qs = QuasiStatic::new(s, &LOADING_ROLLERS, settings);
    let mut hold = DisplacementHold::new(dy / prog.roller_speed, s.numerics.dt);
    hold.snaps = snaps;
    let roller = LOADING_ROLLERS[0];
    let y_start = s.rollers[roller].y;
    let mut path = StaticPath {
        step: dy,
        solved_steps: 0,
        explicit_holds: 0,
        explicit_hold_steps: 0,
        handover: None,
        stats: StaticStats::default(),
    };
    let mut stop = Some(StopReason::MaxDeflection);
    // The state before the last solved step: where the test hands over to explicit dynamics,
    // the discs start with the velocities of the static path at the roller speed (the
    // difference of the last two states over the time the explicit test takes between
    // them), so that the dynamics do not start from rest in a loaded beam.
    let mut before = Kinematic::of(s, roller);
    // Past the peak the static path is extended by relaxation before the handover (where
    // the implicit dynamics take the snaps before it, they have none of their own).
    let past_peak_settings = StaticSettings {
        relaxation_steps: settings.relaxation_steps.max(30),
        ..settings
    };
    for k in 1..=budget {
        let target = s.rollers[roller].y - dy;
        let last = Kinematic::of(s, roller);
        // Past the peak, a step the static solver cannot settle is the softening branch
        // itself: explicit dynamics follow it from the last solved state (the implicit
        // dynamics could, at about seven times the cost on the quick beam).
        let past_peak = rec.curve.last().is_some_and(|c| c.load < rec.peak_load);
        if past_peak {
            qs.set_settings(past_peak_settings);
        }
        let r0 = qs.solve(s, Control::Displacement(-dy));
        if let Err(first) = r0
            && let Err(reason) = if past_peak {
                Err(first)
            } else {
                hold.settle(s, &mut qs, target, first)
            }
        {
            path.handover = Some(Handover {
                deflection: gauges.deflection(&s.particles),
                load: rec.curve.last().map_or(0.0, |c| c.load),
                reason,
            });
            stop = None;
            before.launch(s, roller, prog.roller_speed);
            break;
        }
        before = last;
        path.solved_steps += 1;
        let travel = y_start - s.rollers[roller].y;
        if let Some(r) = rec.record(s, gauges, prog, k, travel, progress)? {
            stop = Some(r);
            break;
        }
    }
    path.explicit_holds = hold.holds;
    path.explicit_hold_steps = hold.steps;
    path.stats = qs.stats;
    Ok((stop, path))
}

/// Disc positions and rotations and the loading rollers' height of one state.
struct Kinematic {
    x: Vec<f64>,
    y: Vec<f64>,
    theta: Vec<f64>,
    roller_y: f64,
}

impl Kinematic {
    fn of<L: BondLaw>(s: &Solver<L>, roller: usize) -> Self {
        Self {
            x: s.particles.x.clone(),
            y: s.particles.y.clone(),
            theta: s.particles.theta.clone(),
            roller_y: s.rollers[roller].y,
        }
    }

    /// Gives the discs of `s` the velocities that carry this state to the current one while
    /// the loading rollers travel at `speed` (m/s), and sets the rollers moving.
    fn launch<L: BondLaw>(&self, s: &mut Solver<L>, roller: usize, speed: f64) {
        let travel = self.roller_y - s.rollers[roller].y;
        let rate = if travel > 0.0 { speed / travel } else { 0.0 };
        let p = &mut s.particles;
        for k in 0..p.len() {
            p.vx[k] = (p.x[k] - self.x[k]) * rate;
            p.vy[k] = (p.y[k] - self.y[k]) * rate;
            p.omega[k] = (p.theta[k] - self.theta[k]) * rate;
        }
        drive_loading_rollers(s, -speed);
    }
}

/// The explicit hold of a displacement step the static solver could not settle: explicit
/// dynamics move the loading rollers to the step's position over the first chunk and hold
/// them there, the static solver trying again after each chunk without cut-backs or
/// relaxation (and, after the last chunk, with both, the full relaxation budget).
struct DisplacementHold {
    /// Explicit steps of one chunk: the steps the explicit test takes over one displacement
    /// step at its roller speed (at least 20).
    chunk: u64,
    /// Chunks before the static solver's last resort.
    max_chunks: u32,
    holds: u64,
    steps: u64,
    /// Implicit dynamics tried first (none: the explicit hold alone).
    snaps: Option<crate::solver::DynamicSettings>,
}

impl DisplacementHold {
    fn new(step_time: f64, dt: f64) -> Self {
        let chunk = (step_time / dt).round();
        Self {
            chunk: if chunk.is_finite() {
                chunk.clamp(20.0, 1e7) as u64
            } else {
                20
            },
            max_chunks: 20,
            holds: 0,
            steps: 0,
            snaps: None,
        }
    }

    /// Holds the loading rollers at height `target` (m) until the static solver converges.
    fn settle<L: BondLaw>(
        &mut self,
        s: &mut Solver<L>,
        qs: &mut QuasiStatic<L>,
        target: f64,
        first: NoEquilibrium,
    ) -> std::result::Result<(), NoEquilibrium> {
        let roller = LOADING_ROLLERS[0];
        let mut first = first;
        if let Some(d) = self.snaps {
            let rest = target - s.rollers[roller].y;
            match qs.settle_dynamically(s, Control::Displacement(rest), d, 1, &mut |_| true) {
                Ok(_) => return Ok(()),
                Err(e) => first = e,
            }
        }
        self.holds += 1;
        let dt = s.numerics.dt;
        let chunk = self.chunk;
        let (mut steps, mut first_chunk) = (0u64, true);
        let outcome = hold_and_retry(
            s,
            qs,
            Control::Displacement(0.0),
            self.max_chunks,
            true,
            first,
            &mut |s| {
                for i in 0..chunk {
                    let vy = if first_chunk {
                        (target - s.rollers[roller].y) / ((chunk - i) as f64 * dt)
                    } else {
                        0.0
                    };
                    drive_loading_rollers(s, vy);
                    s.step();
                }
                drive_loading_rollers(s, 0.0);
                first_chunk = false;
                steps += chunk;
                true
            },
        );
        self.steps += steps;
        outcome
    }
}
