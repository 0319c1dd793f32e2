//! The quasi-static implicit driver: each load state solved as static equilibrium of the
//! same discs, bonds, contacts and rollers the explicit step moves.
//!
//! Unknowns are the increments of the discs' displacements and rotations since the last
//! committed state (three per disc) and, under load control, the common travel of the driven
//! rollers. The residual is the sum of bond, contact and roller forces on every disc, computed
//! by the same law functions as the explicit step (`solver::step`): a trial evaluation copies
//! each bond's committed state and applies the whole increment in one law update (a backward
//! Euler return mapping), and a converged increment commits those copies. One law, two
//! drivers: the closed-form tests of the law cover both.
//!
//! Iteration is a modified Newton–Raphson with line search. The tangent is the secant
//! stiffness of the damaged-elastic state, `A (1 − D) kn` in opening (`A kn` in closure),
//! `A (1 − D) ks` in shear and `(1 − D) k_b` in bending, frictional contacts stiff in closure
//! only (an active set re-read at every refactorisation), roller contacts stiff while in
//! contact; it is symmetric positive definite after a tiny regularisation of the diagonal,
//! and is factorised by a sparse Cholesky ([`super::sparse`]). The factor is kept across
//! iterations, increments and cycles and renewed only when an iteration contracts the
//! residual by less than [`StaticSettings::refactor_contraction`]: in an elastic or slowly
//! damaging beam one factorisation serves many load cycles.
//!
//! Where Newton stalls (a disc held by few bonds, one of which softens, snaps to a new
//! position: a local snap-back, which explicit dynamics passes through), the increment goes
//! on by pseudo-transient relaxation: backward-Euler steps of overdamped dynamics with a
//! damping that falls as the residual does, until the steps are Newton's again.
//!
//! The beam's one rigid mode the rollers leave free (horizontal translation; the rollers push
//! vertically only) is removed by a horizontal spring of the roller stiffness on one disc,
//! which carries no force in equilibrium because nothing else pushes horizontally.

use super::Solver;
use super::bonds::Bond;
use super::energy::Dissipation;
use super::kinematics::pair_kinematics_increment;
use super::law::BondLaw;
use super::particles::Particles;
use super::sparse::{Factor, Pattern};
use super::step::{bond_force, contact_force_of};
use dynamics::Motion;
pub use dynamics::{DynamicReport, DynamicSettings};

/// Settings of the quasi-static driver.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StaticSettings {
    /// Equilibrium when the residual norm falls to this fraction of the load scale (the sum
    /// of the rollers' reactions, or the target load).
    pub tolerance: f64,
    /// Iterations allowed for one increment before it counts as not converged.
    pub max_iterations: u32,
    /// The factor is renewed after an iteration whose residual ratio new/old exceeds this.
    pub refactor_contraction: f64,
    /// Halvings of a load or displacement increment that did not converge, before the
    /// driver reports that no equilibrium was found.
    pub max_cutbacks: u32,
    /// Steps of pseudo-transient relaxation allowed for one increment when Newton stalls
    /// (0 = none): see [`QuasiStatic`].
    pub relaxation_steps: u32,
}

impl Default for StaticSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            max_iterations: 60,
            refactor_contraction: 0.2,
            max_cutbacks: 6,
            relaxation_steps: 1000,
        }
    }
}

/// What a load state prescribes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// The driven rollers move together by this vertical displacement from their committed
    /// position (m, up positive; a loading roller pressing down moves by a negative value).
    Displacement(f64),
    /// The driven rollers carry this total reaction (N, positive when the beam pushes them
    /// up), moving together by whatever travel that takes.
    Load(f64),
}

/// Why an increment found no equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoEquilibrium {
    /// The iterations did not reach the tolerance, even after the cut-backs: under load
    /// control past the peak, the beam has collapsed.
    NotConverged,
    /// The tangent could not be factorised (a mechanism or a non-finite state).
    Singular,
}

/// A solved (committed) state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// Iterations taken, over all sub-increments.
    pub iterations: u32,
    /// Sub-increments the load or displacement step was cut into (1 = none).
    pub increments: u32,
    /// Final residual norm relative to the load scale.
    pub residual: f64,
}

/// Work counters of the driver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct StaticStats {
    /// Committed increments.
    pub increments: u64,
    /// Residual evaluations that were Newton iterations.
    pub iterations: u64,
    /// Residual evaluations in total (iterations and line-search trials).
    pub residual_evaluations: u64,
    /// Numeric factorisations.
    pub factorisations: u64,
    /// Symbolic analyses (a new pair list or a change of control kind).
    pub analyses: u64,
    /// Increments cut back after a failed attempt.
    pub cutbacks: u64,
    /// Pseudo-transient relaxation steps (each a factorisation).
    pub relaxation_steps: u64,
    /// Increments that needed relaxation to converge.
    pub relaxed_increments: u64,
    /// Entries of the last Cholesky factor.
    pub factor_entries: u64,
    /// Snaps gone through by implicit dynamics ([`QuasiStatic::settle_dynamically`]).
    pub dynamic_settlements: u64,
    /// Of those, the ones that did not settle within their steps.
    pub dynamic_failures: u64,
    /// Implicit dynamic time steps.
    pub dynamic_steps: u64,
}

/// The quasi-static driver of one solver: its driven rollers, settings, kept factorisation
/// and scratch state.
#[derive(Debug)]
pub struct QuasiStatic<L: BondLaw> {
    driven: Vec<usize>,
    settings: StaticSettings,
    /// Work counters.
    pub stats: StaticStats,
    /// The disc whose horizontal spring removes the rigid mode (none once discs are gripped).
    pin: Option<usize>,
    pin_stiffness: f64,
    /// Gripped discs and the increment of their [x, y, θ] displacement each displacement
    /// step prescribes.
    grips: Vec<(usize, [f64; 3])>,
    /// The reactions of the grips in the last committed state, [fx, fy, moment] (N, N, N m).
    grip_reactions: Vec<[f64; 3]>,
    /// Relative residual norms of the last increment, one per evaluation that was accepted
    /// (the start, then each iteration).
    history: Vec<f64>,
    /// Pattern, factor and whether it has a travel unknown, with the contact-rebuild count it
    /// was built at.
    system: Option<System>,
    /// The factor no longer matches the state well enough: renew before the next solve.
    stale: bool,
    trial: Particles,
    bonds: Vec<Bond>,
    extras: Vec<L::Extra>,
    shear: Vec<f64>,
    slip: Vec<f64>,
    residual: Vec<f64>,
    du: Vec<f64>,
    delta: Vec<f64>,
    reactions: Vec<f64>,
    r_mean: f64,
    regularisation: f64,
    /// Round-off floor of the residual norm (N): the force error of a pair whose length is
    /// computed from coordinates of the beam's size, in quadrature over the bonds.
    noise: f64,
    /// Inertia while integrating in time (none: static steps).
    motion: Option<Motion>,
    /// Relative norm of the inertial and damping forces of the last evaluation (0 in static
    /// steps).
    inertial_norm: f64,
}

#[derive(Debug)]
struct System {
    pattern: Pattern,
    factor: Factor,
    values: Vec<f64>,
    travel: bool,
    rebuilds: u64,
}

impl<L: BondLaw> QuasiStatic<L> {
    /// A driver for `s`, whose rollers `driven` (indices into `s.rollers`) the controls move.
    ///
    /// # Panics
    /// If a driven index is not a roller of `s`.
    pub fn new(s: &Solver<L>, driven: &[usize], settings: StaticSettings) -> Self {
        assert!(driven.iter().all(|&k| k < s.rollers.len()));
        let p = &s.particles;
        let n = p.len();
        let (cx, cy) = if n == 0 {
            (0.0, 0.0)
        } else {
            (
                p.x.iter().sum::<f64>() / n as f64,
                p.y.iter().sum::<f64>() / n as f64,
            )
        };
        let pin = (0..n)
            .min_by(|&a, &b| {
                let d = |k: usize| (p.x[k] - cx).powi(2) + (p.y[k] - cy).powi(2);
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(0);
        let pin_stiffness = s.rollers.first().map_or_else(
            || s.law.params().contact_modulus * s.numerics.thickness * s.numerics.bond_width_ratio,
            |r| r.stiffness,
        );
        let r_mean = if n == 0 {
            1.0
        } else {
            p.radius.iter().sum::<f64>() / n as f64
        };
        let ak = if s.bonds.is_empty() {
            pin_stiffness
        } else {
            s.bonds.iter().map(|b| b.area * b.kn).sum::<f64>() / s.bonds.len() as f64
        };
        Self {
            driven: driven.to_vec(),
            settings,
            stats: StaticStats::default(),
            pin: (n > 0).then_some(pin),
            pin_stiffness,
            grips: Vec::new(),
            grip_reactions: Vec::new(),
            history: Vec::new(),
            system: None,
            stale: true,
            trial: p.clone(),
            bonds: s.bonds.clone(),
            extras: s.extras.clone(),
            shear: Vec::new(),
            slip: Vec::new(),
            residual: vec![0.0; 3 * n + 1],
            du: vec![0.0; 3 * n + 1],
            delta: vec![0.0; 3 * n + 1],
            reactions: vec![0.0; s.rollers.len()],
            r_mean,
            regularisation: 1e-9 * ak,
            noise: residual_noise(p, &s.bonds),
            motion: None,
            inertial_norm: 0.0,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &StaticSettings {
        &self.settings
    }

    /// Replaces the settings (the kept factor and counters stay).
    pub fn set_settings(&mut self, settings: StaticSettings) {
        self.settings = settings;
    }

    /// Grips discs: each listed disc's displacement and rotation are prescribed, by the given
    /// increment `[dx, dy, dθ]` (m, m, rad) in every [`Control::Displacement`] step and by
    /// zero under load control. Replaces earlier grips; with any grip the horizontal pin
    /// spring is dropped (the grips hold the assembly).
    ///
    /// # Panics
    /// If a disc index is out of range.
    pub fn set_grips(&mut self, grips: &[(u32, [f64; 3])]) {
        assert!(grips.iter().all(|&(k, _)| (k as usize) < self.trial.len()));
        self.grips = grips.iter().map(|&(k, d)| (k as usize, d)).collect();
        self.grip_reactions = vec![[0.0; 3]; grips.len()];
        if !grips.is_empty() {
            self.pin = None;
        }
        self.stale = true;
    }

    /// Relative residual norms of the last increment tried: the starting residual, then the
    /// residual after each iteration.
    pub fn residual_history(&self) -> &[f64] {
        &self.history
    }

    /// Forces and moments the grips exert on their discs in the last committed state, in the
    /// order of [`QuasiStatic::set_grips`].
    pub fn grip_reactions(&self) -> &[[f64; 3]] {
        &self.grip_reactions
    }

    /// Solves the load state `control` from the committed state of `s` and commits it; an
    /// increment that does not converge is halved (up to `max_cutbacks` times), each half
    /// solved and committed in turn. On failure the solver keeps the last committed state.
    pub fn solve(
        &mut self,
        s: &mut Solver<L>,
        control: Control,
    ) -> Result<Equilibrium, NoEquilibrium> {
        s.refresh_contacts();
        let start = match control {
            Control::Displacement(_) => Control::Displacement(0.0),
            Control::Load(_) => Control::Load(self.driven_load(s)),
        };
        let mut done = Equilibrium {
            iterations: 0,
            increments: 0,
            residual: 0.0,
        };
        // Fractions of the step from `start` to `control`: solved so far, and the next try.
        let (mut reached, mut size, mut cuts) = (0.0f64, 1.0f64, 0u32);
        while reached < 1.0 {
            let to = (reached + size).min(1.0);
            let (target, grip_share) = match (start, control) {
                (Control::Load(p0), Control::Load(p1)) => (Control::Load(p0 + to * (p1 - p0)), 0.0),
                (_, Control::Displacement(d)) => {
                    (Control::Displacement((to - reached) * d), to - reached)
                }
                (_, Control::Load(p)) => (Control::Load(p), 0.0),
            };
            match self.increment(s, target, grip_share) {
                Ok((iterations, residual)) => {
                    done.iterations += iterations;
                    done.increments += 1;
                    done.residual = residual;
                    reached = to;
                    size = (2.0 * size).min(1.0);
                }
                Err(NoEquilibrium::NotConverged) if cuts < self.settings.max_cutbacks => {
                    cuts += 1;
                    size *= 0.5;
                    self.stats.cutbacks += 1;
                }
                Err(e) => return Err(e),
            }
        }
        Ok(done)
    }

    /// One numeric factorisation of the tangent at the committed state of `s` (assembly
    /// included), under displacement control (`load_control` false) or load control: the
    /// kernel whose cost a benchmark measures. Leaves the committed state unchanged.
    pub fn factorise_committed(
        &mut self,
        s: &Solver<L>,
        load_control: bool,
    ) -> Result<(), NoEquilibrium> {
        self.ensure_system(s, load_control)?;
        self.du.fill(0.0);
        let target = if load_control {
            self.driven_load(s)
        } else {
            0.0
        };
        self.evaluate(s, 0.0, load_control, target);
        self.refactor(s, load_control, 0.0)
    }

    /// One modified-Newton iteration's work at the committed state of `s` with the kept
    /// factor: a residual evaluation and a solve (no line search, nothing committed). Returns
    /// the relative residual norm; call [`QuasiStatic::factorise_committed`] first.
    pub fn iterate_committed(&mut self, s: &Solver<L>, load_control: bool) -> f64 {
        let dofs = 3 * s.particles.len() + usize::from(load_control);
        self.du.fill(0.0);
        let target = if load_control {
            self.driven_load(s)
        } else {
            0.0
        };
        let norm = self.evaluate(s, 0.0, load_control, target);
        self.delta[..dofs].copy_from_slice(&self.residual[..dofs]);
        if let Some(sys) = self.system.as_mut() {
            sys.factor.solve(&mut self.delta[..dofs]);
        }
        norm
    }

    /// Sum of the driven rollers' committed reactions (N).
    pub fn driven_load(&self, s: &Solver<L>) -> f64 {
        self.driven.iter().map(|&k| s.rollers[k].reaction_y).sum()
    }

    /// One increment without cut-backs: iterations, then the commit.
    /// `grip_share` is the fraction of the grips' increments this increment prescribes.
    fn increment(
        &mut self,
        s: &mut Solver<L>,
        control: Control,
        grip_share: f64,
    ) -> Result<(u32, f64), NoEquilibrium> {
        let travel = matches!(control, Control::Load(_));
        self.ensure_system(s, travel)?;
        let n = s.particles.len();
        let dofs = 3 * n + usize::from(travel);
        self.du[..].fill(0.0);
        // In a time step, Newton starts from the motion carried on (u + Δt v + Δt²/2 a).
        if let Some(m) = &self.motion {
            let dt = m.dt;
            for k in 0..3 * n {
                self.du[k] = dt * m.v[k] + 0.5 * dt * dt * m.a[k];
            }
        }
        for &(k, d) in &self.grips {
            for (q, dq) in d.iter().enumerate() {
                self.du[3 * k + q] = grip_share * dq;
            }
        }
        let prescribed = match control {
            Control::Displacement(d) => d,
            Control::Load(_) => 0.0,
        };
        let target_load = match control {
            Control::Load(p) => p,
            Control::Displacement(_) => 0.0,
        };
        let mut norm = self.evaluate(s, prescribed, travel, target_load);
        self.history.clear();
        self.history.push(norm);
        let tol = self.settings.tolerance;
        let mut iterations = 0u32;
        // A NaN residual is not converged: it iterates (and fails), never commits.
        while norm.is_nan() || norm > tol {
            if iterations >= self.settings.max_iterations || !norm.is_finite() {
                norm = self.relax(s, prescribed, travel, target_load)?;
                break;
            }
            iterations += 1;
            self.stats.iterations += 1;
            // A factor assembled at this very point: if it finds no descent, nothing will.
            let fresh = self.stale;
            if fresh {
                self.refactor(s, travel, 0.0)?;
            }
            self.delta[..dofs].copy_from_slice(&self.residual[..dofs]);
            let sys = self.system.as_mut().ok_or(NoEquilibrium::Singular)?;
            sys.factor.solve(&mut self.delta[..dofs]);
            // Backtracking line search on the residual norm.
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..6 {
                for k in 0..dofs {
                    self.du[k] += alpha * self.delta[k];
                }
                let trial = self.evaluate(s, prescribed, travel, target_load);
                if trial < norm {
                    accepted = Some(trial);
                    break;
                }
                for k in 0..dofs {
                    self.du[k] -= alpha * self.delta[k];
                }
                alpha *= 0.5;
            }
            match accepted {
                Some(new) => {
                    if new > self.settings.refactor_contraction * norm {
                        self.stale = true;
                    }
                    norm = new;
                    self.history.push(norm);
                }
                None if fresh => {
                    norm = self.relax(s, prescribed, travel, target_load)?;
                    break;
                }
                None => {
                    // A lagged factor that no longer descends: renew it and retry from the
                    // last accepted point (re-evaluated, so the trial state is that point's).
                    self.stale = true;
                    norm = self.evaluate(s, prescribed, travel, target_load);
                }
            }
        }
        self.commit(s, prescribed, travel);
        Ok((iterations, norm))
    }

    /// Pseudo-transient relaxation from the last evaluated point, for an increment where
    /// Newton stalls (typically a local snap-back: a disc held by few bonds, one of which
    /// softens). Each step is a backward-Euler step of overdamped dynamics,
    /// `(K + μ diag K) δ = r`, accepted whatever the residual does, with μ halved after a
    /// step that lowers the residual norm and doubled after one that raises it: far from
    /// equilibrium it follows the damped path through the snap that explicit dynamics takes,
    /// near it μ → 0 and the steps become Newton's. Returns the converged norm.
    fn relax(
        &mut self,
        s: &Solver<L>,
        prescribed: f64,
        travel: bool,
        target_load: f64,
    ) -> Result<f64, NoEquilibrium> {
        let dofs = 3 * s.particles.len() + usize::from(travel);
        let tol = self.settings.tolerance;
        let mut norm = self.evaluate(s, prescribed, travel, target_load);
        let start = norm;
        let mut shift = 1.0f64;
        for _ in 0..self.settings.relaxation_steps {
            self.stats.relaxation_steps += 1;
            self.refactor(s, travel, shift)?;
            self.delta[..dofs].copy_from_slice(&self.residual[..dofs]);
            let sys = self.system.as_mut().ok_or(NoEquilibrium::Singular)?;
            sys.factor.solve(&mut self.delta[..dofs]);
            for k in 0..dofs {
                self.du[k] += self.delta[k];
            }
            let new = self.evaluate(s, prescribed, travel, target_load);
            if !new.is_finite() || new > 1e6 * start.max(tol) {
                for k in 0..dofs {
                    self.du[k] -= self.delta[k];
                }
                norm = self.evaluate(s, prescribed, travel, target_load);
                shift *= 10.0;
                continue;
            }
            shift = if new < norm { 0.5 * shift } else { 2.0 * shift };
            norm = new;
            self.history.push(norm);
            if norm <= tol {
                // The factor carries a shift: renew it before the next Newton solve.
                self.stale = true;
                self.stats.relaxed_increments += 1;
                return Ok(norm);
            }
        }
        self.stale = true;
        Err(NoEquilibrium::NotConverged)
    }

    /// Builds the pattern and its symbolic analysis when the pair list or the control kind
    /// changed.
    fn ensure_system(&mut self, s: &Solver<L>, travel: bool) -> Result<(), NoEquilibrium> {
        let fresh = match &self.system {
            Some(sys) => sys.travel != travel || sys.rebuilds != s.contacts.rebuilds,
            None => true,
        };
        if !fresh {
            return Ok(());
        }
        let mut pairs: Vec<(u32, u32)> = s.bonds.iter().map(|b| (b.i, b.j)).collect();
        pairs.extend_from_slice(&s.contacts.pairs);
        let travel_discs: Vec<u32> = self
            .driven
            .iter()
            .flat_map(|&k| s.rollers[k].candidates().iter().copied())
            .collect();
        let pattern = Pattern::new(s.particles.len(), &pairs, travel, &travel_discs);
        let factor = Factor::analyse(&pattern).map_err(|_| NoEquilibrium::Singular)?;
        self.stats.analyses += 1;
        self.stats.factor_entries = factor.factor_entries as u64;
        let values = vec![0.0; pattern.nnz()];
        self.system = Some(System {
            pattern,
            factor,
            values,
            travel,
            rebuilds: s.contacts.rebuilds,
        });
        self.stale = true;
        Ok(())
    }

    /// Trial positions for the current increment `du`, with the driven rollers displaced by
    /// `prescribed` (displacement control) or by the travel unknown (load control); returns
    /// the residual norm relative to the load scale and leaves the residual (forces on the
    /// unknowns) in `self.residual` and the trial pair states in the scratch copies.
    fn evaluate(&mut self, s: &Solver<L>, prescribed: f64, travel: bool, target: f64) -> f64 {
        self.stats.residual_evaluations += 1;
        let p = &s.particles;
        let n = p.len();
        for k in 0..n {
            self.trial.x[k] = p.x[k] + self.du[3 * k];
            self.trial.y[k] = p.y[k] + self.du[3 * k + 1];
        }
        let r = &mut self.residual;
        r.fill(0.0);
        let step = s.step_count.min(u32::MAX as u64 - 1) as u32;
        let mut diss = Dissipation::default();
        self.bonds.copy_from_slice(&s.bonds);
        self.extras.copy_from_slice(&s.extras);
        let du = &self.du;
        let inc = |k: usize| [du[3 * k], du[3 * k + 1], du[3 * k + 2]];
        for (b, e) in self.bonds.iter_mut().zip(self.extras.iter_mut()) {
            let (i, j) = (b.i as usize, b.j as usize);
            let kin = pair_kinematics_increment(&self.trial, i, j, inc(i), inc(j));
            let f = bond_force::<L, false>(
                &s.law,
                b,
                e,
                &kin,
                step,
                s.numerics.bond_bending,
                &mut diss,
            );
            scatter(r, i, j, &f);
        }
        let c = &s.contacts;
        self.shear.clear();
        self.shear.extend_from_slice(&c.shear);
        self.slip.clear();
        self.slip.extend_from_slice(&c.slip);
        let prm = s.law.params();
        for (k, &(i, j)) in c.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let kin = pair_kinematics_increment(&self.trial, i, j, inc(i), inc(j));
            let f = contact_force_of::<false>(
                prm,
                s.numerics,
                [p.radius[i], p.radius[j]],
                &kin,
                &mut self.shear[k],
                &mut self.slip[k],
                &mut diss,
            );
            scatter(r, i, j, &f);
        }
        let lift = if travel { du[3 * n] } else { prescribed };
        let mut scale = 0.0;
        for (q, roller) in s.rollers.iter().enumerate() {
            let shift = if self.driven.contains(&q) { lift } else { 0.0 };
            let surface = roller.surface() + shift;
            let mut reaction = 0.0;
            for &k in roller.candidates() {
                let k = k as usize;
                let overlap = roller.side * (surface - self.trial.y[k]) + p.radius[k];
                if overlap > 0.0 {
                    let f = roller.side * roller.stiffness * overlap;
                    r[3 * k + 1] += f;
                    reaction -= f;
                }
            }
            self.reactions[q] = reaction;
            scale += reaction.abs();
        }
        if let Some(pin) = self.pin {
            r[3 * pin] -= self.pin_stiffness * du[3 * pin];
        }
        // Inertial and damping forces of the step, while integrating in time.
        let mut inertial = 0.0;
        if let Some(m) = &self.motion {
            let c = m.settings.damping;
            let inv_r = 1.0 / self.r_mean;
            for k in 0..3 * n {
                let (a, v) = m.at(k, du[k]);
                let f = m.mass[k] * (a + c * v);
                r[k] -= f;
                inertial += if k % 3 == 2 {
                    (f * inv_r).powi(2)
                } else {
                    f * f
                };
            }
        }
        for (g, &(k, _)) in self.grips.iter().enumerate() {
            for q in 0..3 {
                self.grip_reactions[g][q] = -r[3 * k + q];
                r[3 * k + q] = 0.0;
            }
            scale += self.grip_reactions[g][0].abs() + self.grip_reactions[g][1].abs();
        }
        if travel {
            let load: f64 = self.driven.iter().map(|&q| self.reactions[q]).sum();
            r[3 * n] = load - target;
            // The servo's lag while integrating in time.
            if let Some(m) = &self.motion {
                r[3 * n] -= m.settings.servo / m.dt * du[3 * n];
            }
            scale = scale.max(2.0 * target.abs());
        }
        // Below the round-off floor no iteration can help: count it as converged.
        let floor =
            (self.noise / self.settings.tolerance).max(1e-12 * self.pin_stiffness * self.r_mean);
        let inv_r = 1.0 / self.r_mean;
        let mut sq = 0.0;
        for k in 0..n {
            sq += r[3 * k] * r[3 * k] + r[3 * k + 1] * r[3 * k + 1];
            sq += (r[3 * k + 2] * inv_r).powi(2);
        }
        if travel {
            sq += r[3 * n] * r[3 * n];
        }
        self.inertial_norm = inertial.sqrt() / scale.max(floor);
        sq.sqrt() / scale.max(floor)
    }

    /// Commits the last evaluated trial state into the solver.
    fn commit(&mut self, s: &mut Solver<L>, prescribed: f64, travel: bool) {
        let n = s.particles.len();
        let p = &mut s.particles;
        for k in 0..n {
            p.x[k] += self.du[3 * k];
            p.y[k] += self.du[3 * k + 1];
            p.theta[k] += self.du[3 * k + 2];
        }
        match self.motion.as_mut() {
            // The motion of the step's end becomes the committed one.
            Some(m) => {
                for k in 0..3 * n {
                    let (a, v) = m.at(k, self.du[k]);
                    (m.a[k], m.v[k]) = (a, v);
                }
                for k in 0..n {
                    (p.vx[k], p.vy[k], p.omega[k]) = (m.v[3 * k], m.v[3 * k + 1], m.v[3 * k + 2]);
                }
            }
            None => {
                p.vx.fill(0.0);
                p.vy.fill(0.0);
                p.omega.fill(0.0);
            }
        }
        s.bonds.copy_from_slice(&self.bonds);
        s.extras.copy_from_slice(&self.extras);
        s.contacts.shear.copy_from_slice(&self.shear);
        s.contacts.slip.copy_from_slice(&self.slip);
        let lift = if travel { self.du[3 * n] } else { prescribed };
        for (q, roller) in s.rollers.iter_mut().enumerate() {
            if self.driven.contains(&q) {
                roller.y += lift;
            }
            roller.reaction_y = self.reactions[q];
            roller.vy = 0.0;
        }
        s.step_count += 1;
        self.stats.increments += 1;
        s.refresh_contacts();
    }
}

/// The round-off floor of the residual norm (N): a pair length computed from coordinates
/// of magnitude X carries an error of a few ε X, and its bond force that times A kn; summed
/// in quadrature over the bonds, with a safety factor of 4.
fn residual_noise(p: &Particles, bonds: &[Bond]) -> f64 {
    let extent =
        p.x.iter()
            .chain(p.y.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
    let sq: f64 = bonds
        .iter()
        .map(|b| (b.area * b.kn * f64::EPSILON * extent).powi(2))
        .sum();
    4.0 * (2.0 * sq).sqrt()
}

/// Adds a pair force (on disc i; the opposite on disc j; both moments) to the residual.
#[inline]
fn scatter(r: &mut [f64], i: usize, j: usize, f: &super::bonds::PairForce) {
    r[3 * i] += f.fx;
    r[3 * i + 1] += f.fy;
    r[3 * i + 2] += f.m[0];
    r[3 * j] -= f.fx;
    r[3 * j + 1] -= f.fy;
    r[3 * j + 2] += f.m[1];
}

mod assemble;
mod dynamics;
mod tangent;
#[cfg(test)]
mod tests;
