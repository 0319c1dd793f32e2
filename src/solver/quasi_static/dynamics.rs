//! Implicit dynamics through a snap: Newmark steps of the lumped-mass equations of motion on
//! the quasi-static driver's own tangent and factor ([`QuasiStatic::settle_dynamically`]).

use super::super::Solver;
use super::super::law::BondLaw;
use super::{Control, NoEquilibrium, QuasiStatic};

/// Settings of the implicit dynamics through a snap ([`QuasiStatic::settle_dynamically`]):
/// Newmark steps of the lumped-mass equations of motion `M a + c M v + f_int(u) = f_ext` on
/// the same tangent and sparse Cholesky factor as the static steps (the effective stiffness
/// `K + (1/(β Δt²) + c γ/(β Δt)) M`, kept across steps).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DynamicSettings {
    /// Time step (s).
    pub dt: f64,
    /// Mass-proportional damping coefficient c (1/s).
    pub damping: f64,
    /// Numerical damping α ≥ 0 of the Newmark family: γ = 1/2 + α, β = (1/2 + α)²/4 (0 is
    /// the average-acceleration rule, which keeps every mode's energy).
    pub alpha: f64,
    /// Most time steps before the dynamics give up.
    pub max_steps: u32,
    /// Under load control, the lag of the load servo, τ K (N s/m: its time constant times the
    /// load / travel stiffness it assumes): in each step the driven rollers' load falls
    /// short of the target by τ K Δtravel / Δt, as a first-order servo's does, so that a beam
    /// that softens suddenly is unloaded while the rollers catch up (0: the load is held
    /// exactly).
    pub servo: f64,
    /// A static solve from the dynamic state is tried (every few steps) once the inertial and
    /// damping forces `M (a + c v)` fall to this fraction of the load scale: near a new
    /// equilibrium, Newton finishes what the dynamics would take many steps to settle.
    pub polish_below: f64,
}

impl DynamicSettings {
    /// `γ` and `β` of the Newmark rule.
    fn newmark(&self) -> (f64, f64) {
        let g = 0.5 + self.alpha;
        (g, 0.25 * (g + 0.5) * (g + 0.5))
    }
}

/// What a dynamic settlement did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct DynamicReport {
    /// Time steps taken.
    pub steps: u32,
    /// Newton iterations over those steps.
    pub iterations: u32,
    /// Steps repeated with half the time step after a step did not converge.
    pub step_cutbacks: u32,
}

/// The lumped masses and the motion of the committed state, while the driver integrates in
/// time.
#[derive(Debug, Clone)]
pub(super) struct Motion {
    pub(super) settings: DynamicSettings,
    /// Time step of the current step (s): the settings' one, or a cut-back.
    pub(super) dt: f64,
    /// Mass (kg, kg, kg m²) of every disc unknown.
    pub(super) mass: Vec<f64>,
    /// Velocity and acceleration of every disc unknown in the committed state.
    pub(super) v: Vec<f64>,
    pub(super) a: Vec<f64>,
}

impl Motion {
    /// Acceleration and velocity of unknown `k` at the end of a step of increment `du`.
    #[inline]
    pub(super) fn at(&self, k: usize, du: f64) -> (f64, f64) {
        let (g, b) = self.settings.newmark();
        let dt = self.dt;
        let a = (du - dt * self.v[k] - dt * dt * (0.5 - b) * self.a[k]) / (b * dt * dt);
        let v = self.v[k] + dt * ((1.0 - g) * self.a[k] + g * a);
        (a, v)
    }

    /// The effective-stiffness diagonal of unknown `k`.
    pub(super) fn diagonal(&self, k: usize) -> f64 {
        let (g, b) = self.settings.newmark();
        let dt = self.dt;
        self.mass[k] * (1.0 / (b * dt * dt) + self.settings.damping * g / (b * dt))
    }
}

impl<L: BondLaw> QuasiStatic<L> {
    /// Goes through a load state `control` that Newton cannot reach from the committed state
    /// (a snap: a softening bond lets discs jump to another equilibrium) by implicit
    /// dynamics: from the committed state at rest, the load (or the roller displacement) is
    /// brought to `control` over `ramp_steps` Newmark steps of `settings.dt` and then held,
    /// each step solved like a static increment with the inertial and damping forces added
    /// (the same tangent plus the effective-mass diagonal, the factor kept across steps while
    /// it contracts), until those forces fall below the tolerance, or below `polish_below`
    /// and a static solve from there converges. A step that
    /// does not converge is repeated with half the time step (up to 8 times in a row). On
    /// success the committed state is a static equilibrium of `control` at rest; on failure
    /// it is the last dynamic state, with the discs' velocities. `keep_going` is asked after
    /// every step whether to go on (a driver stops a deflection that runs away).
    pub fn settle_dynamically(
        &mut self,
        s: &mut Solver<L>,
        control: Control,
        settings: DynamicSettings,
        ramp_steps: u32,
        keep_going: &mut dyn FnMut(&Solver<L>) -> bool,
    ) -> Result<DynamicReport, NoEquilibrium> {
        let p = &s.particles;
        let n = p.len();
        let mut mass = vec![0.0; 3 * n];
        for k in 0..n {
            mass[3 * k] = p.mass[k];
            mass[3 * k + 1] = p.mass[k];
            mass[3 * k + 2] = p.inertia[k];
        }
        s.refresh_contacts();
        let start = match control {
            Control::Load(_) => self.driven_load(s),
            Control::Displacement(_) => 0.0,
        };
        let saved = self.settings;
        self.settings.relaxation_steps = 0;
        self.settings.max_cutbacks = 0;
        self.motion = Some(Motion {
            settings,
            dt: settings.dt,
            mass,
            v: vec![0.0; 3 * n],
            a: vec![0.0; 3 * n],
        });
        self.stale = true;
        let tol = self.settings.tolerance;
        let ramp = f64::from(ramp_steps.max(1));
        let mut report = DynamicReport::default();
        let (mut cuts, mut good, mut tried_at) = (0u32, 0u32, 0u32);
        // The fraction of the ramp applied so far.
        let mut applied = 0.0f64;
        let outcome = loop {
            if report.steps >= settings.max_steps {
                break Err(NoEquilibrium::NotConverged);
            }
            let dt = self.motion.as_ref().map_or(settings.dt, |m| m.dt);
            let to = (applied + dt / (settings.dt * ramp)).min(1.0);
            let (target, share) = match control {
                Control::Load(p1) => (Control::Load(start + to * (p1 - start)), 0.0),
                Control::Displacement(d) => {
                    (Control::Displacement((to - applied) * d), to - applied)
                }
            };
            match self.increment(s, target, share) {
                Ok((iterations, _)) => {
                    report.steps += 1;
                    report.iterations += iterations;
                    applied = to;
                    cuts = 0;
                    good += 1;
                    if !keep_going(s) {
                        break Err(NoEquilibrium::NotConverged);
                    }
                    // Back to the full time step after a few good steps at a cut-back one.
                    if let Some(m) = self.motion.as_mut()
                        && m.dt < settings.dt
                        && good >= 4
                    {
                        m.dt = (2.0 * m.dt).min(settings.dt);
                        self.stale = true;
                        good = 0;
                    }
                    if applied < 1.0 {
                        continue;
                    }
                    if self.inertial_norm <= tol {
                        break Ok(());
                    }
                    // Nearly at rest: a static solve polishes the state (at most every
                    // fourth step; the dynamics go on from the same state if it fails).
                    if self.inertial_norm <= settings.polish_below && report.steps >= tried_at + 4 {
                        tried_at = report.steps;
                        let motion = self.motion.take();
                        self.stale = true;
                        let hold = match control {
                            Control::Load(p1) => Control::Load(p1),
                            Control::Displacement(_) => Control::Displacement(0.0),
                        };
                        if self.increment(s, hold, 0.0).is_ok() {
                            break Ok(());
                        }
                        self.motion = motion;
                        self.stale = true;
                    }
                }
                Err(NoEquilibrium::NotConverged) if cuts < 8 => {
                    cuts += 1;
                    good = 0;
                    report.step_cutbacks += 1;
                    if let Some(m) = self.motion.as_mut() {
                        m.dt *= 0.5;
                    }
                    self.stale = true;
                }
                Err(e) => break Err(e),
            }
        };
        self.motion = None;
        self.stale = true;
        self.settings = saved;
        self.stats.dynamic_steps += u64::from(report.steps);
        self.stats.dynamic_settlements += 1;
        match outcome {
            Ok(()) => {
                let p = &mut s.particles;
                p.vx.fill(0.0);
                p.vy.fill(0.0);
                p.omega.fill(0.0);
                Ok(report)
            }
            Err(e) => {
                self.stats.dynamic_failures += 1;
                Err(e)
            }
        }
    }
}
