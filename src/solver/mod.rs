//! The embedded 2D bonded DEM solver: discs, bonds, frictional contacts, rollers, and the
//! leapfrog step with Cundall local damping (seed paper eqs 1–8).
//!
//! Hot data is stored contiguously (discs as structure of arrays in spatial order, bonds as one
//! `Vec` sorted by disc), and a step is three passes: pair forces scattered directly onto the
//! discs in two colours of slabs (parallel over slabs, see [`slabs`]), the rollers (serial, a
//! few discs), and the integration (parallel over discs). Because every sum is taken in the
//! same order whatever the thread count, results are bit-identical for 1 or N threads.

pub mod bonds;
pub mod cohesive;
pub mod contacts;
pub mod energy;
pub mod fatigue;
pub mod grid;
mod integrate;
pub mod kinematics;
pub mod law;
pub mod material;
pub mod particles;
pub mod quasi_static;
pub mod rollers;
pub mod slabs;
pub mod sparse;
mod step;
pub mod timestep;

/// Revision of the model's numbers: raised whenever a change alters what a run computes, so
/// that stored results (run databases, ensemble members, study caches) are not reused across
/// it. `CHANGELOG.md` says what each revision changed.
pub const MODEL_REVISION: u32 = 4;

/// `"model revision N"`: the text that cache and database keys include.
pub fn model_revision_tag() -> String {
    format!("model revision {MODEL_REVISION}")
}

pub use bonds::{Bond, BondStatus};
pub use fatigue::{
    CycleRate, DamagePlasticFatigue, FatigueCriterion, FatigueDisplacement, FatigueForm,
    FatigueParams, FatigueState, StressIntensity, YieldCycles,
};
pub use law::{BondLaw, DamagePlastic};
pub use material::CohesiveParams;
pub use particles::Particles;
pub use quasi_static::{
    Control, DynamicReport, DynamicSettings, Equilibrium, NoEquilibrium, QuasiStatic,
    StaticSettings, StaticStats,
};
pub use rollers::Roller;

use cohesive::BondState;
use contacts::Contacts;
use slabs::Slabs;

/// Numerical settings of the solver (SI).
#[derive(Debug, Clone, Copy)]
pub struct Numerics {
    /// Cundall local damping coefficient α in [0, 1).
    pub damping: f64,
    /// Time step (s).
    pub dt: f64,
    /// Model thickness t_z (m).
    pub thickness: f64,
    /// Bond half-width ratio λ̄: R̄ = λ̄ min(Ri, Rj).
    pub bond_width_ratio: f64,
    /// Bonds carry a bending moment M = (1 − D) kn0 I (θ_j − θ_i), I = (2/3) R̄³ t_z
    /// (contact_model.md §3.7). Without it, a group of discs held to the beam by one bond is a
    /// hinge mechanism.
    pub bond_bending: bool,
}

/// Independent tasks of the two parallel passes of a step (see [`Solver::parallel_tasks`]),
/// and how the pair work of every step so far was shared between the worker threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParallelTasks {
    /// Slabs of the less numerous colour: tasks of each half of the pair pass.
    pub pair_tasks: usize,
    /// Disc chunks of the integration pass.
    pub integration_tasks: usize,
    /// Pairs (bonds and contacts) each rayon worker computed in the explicit steps so far,
    /// by worker index (modulo [`WORK_SLOTS`]; the last slot also counts work outside a
    /// pool). What the determinism test reads to know that two threads really shared it.
    pub pair_work_by_worker: [u64; WORK_SLOTS],
}

/// Worker slots of [`ParallelTasks::pair_work_by_worker`].
pub const WORK_SLOTS: usize = 16;

/// Pair work per rayon worker: one relaxed atomic add per slab task (a few per step), off
/// the per-pair path.
#[derive(Debug, Default)]
pub struct WorkTally([std::sync::atomic::AtomicU64; WORK_SLOTS]);

impl WorkTally {
    fn add(&self, pairs: usize) {
        let slot = rayon::current_thread_index().map_or(WORK_SLOTS - 1, |t| t % WORK_SLOTS);
        self.0[slot].fetch_add(pairs as u64, std::sync::atomic::Ordering::Relaxed);
    }

    fn snapshot(&self) -> [u64; WORK_SLOTS] {
        std::array::from_fn(|k| self.0[k].load(std::sync::atomic::Ordering::Relaxed))
    }
}

/// A bonded disc assembly ready to step, generic over the bond law.
#[derive(Debug)]
pub struct Solver<L: BondLaw> {
    /// The bond law (parameters and, for fatigue, its update).
    pub law: L,
    /// Disc state.
    pub particles: Particles,
    /// Bonds, sorted by (i, j).
    pub bonds: Vec<Bond>,
    /// Extra per-bond state of the law (empty-sized for the plain law).
    pub extras: Vec<L::Extra>,
    /// Frictional contacts of unbonded pairs.
    pub contacts: Contacts,
    /// Rigid rollers.
    pub rollers: Vec<Roller>,
    /// Numerical settings.
    pub numerics: Numerics,
    /// Steps taken.
    pub step_count: u64,
    /// Energy sums, tracked only when `Some` (set it before stepping).
    pub energy: Option<energy::EnergyLedger>,
    bond_pairs: Vec<(u32, u32)>,
    slabs: Slabs,
    /// Pair-force accumulator per disc, [fx, fy, moment] (N, N, N m): one cache line holds
    /// two discs' sums, and the scatter of a pair touches two slots.
    force: Vec<[f64; 3]>,
    /// External (roller) vertical force on each disc in the current step (N).
    ext_fy: Vec<f64>,
    /// Per-chunk energy sums of the integration pass (used when `energy` is tracked).
    chunk_sums: Vec<[f64; 2]>,
    /// Pair work per worker thread.
    work: WorkTally,
}

impl<L: BondLaw> Solver<L> {
    /// Builds a solver from discs and bonded pairs (i < j, sorted, stress-free at the current
    /// positions). Bond area and stiffness follow contact_model.md §3.4–3.5.
    ///
    /// # Panics
    /// If a pair is not (i < j) with both discs in range: the step relies on it.
    pub fn new(law: L, particles: Particles, pairs: &[(u32, u32)], numerics: Numerics) -> Self {
        let prm = *law.params();
        let n = particles.len();
        assert!(
            pairs.iter().all(|&(i, j)| i < j && (j as usize) < n),
            "bonded pairs must be (i < j) with j < number of discs"
        );
        let bonds: Vec<Bond> = pairs
            .iter()
            .map(|&(i, j)| {
                let (a, b) = (i as usize, j as usize);
                let (ri, rj) = (particles.radius[a], particles.radius[b]);
                let dx = particles.x[b] - particles.x[a];
                let dy = particles.y[b] - particles.y[a];
                Bond {
                    i,
                    j,
                    broken_step: u32::MAX,
                    cracked_step: u32::MAX,
                    status: BondStatus::Intact,
                    rest_length: (dx * dx + dy * dy).sqrt(),
                    kn: prm.normal_stiffness(ri, rj),
                    area: bond_area(ri, rj, numerics),
                    bending: if numerics.bond_bending {
                        prm.normal_stiffness(ri, rj)
                            * bond_inertia(bond_area(ri, rj, numerics), numerics.thickness)
                    } else {
                        0.0
                    },
                    shear: 0.0,
                    rotation: 0.0,
                    state: BondState::default(),
                }
            })
            .collect();
        let skin = 0.25
            * particles
                .radius
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
        Self {
            extras: vec![L::Extra::default(); bonds.len()],
            slabs: Slabs::build(n, pairs, &[]),
            force: vec![[0.0; 3]; n],
            bond_pairs: pairs.to_vec(),
            bonds,
            contacts: Contacts::new(skin),
            rollers: Vec::new(),
            law,
            particles,
            numerics,
            step_count: 0,
            energy: None,
            chunk_sums: Vec::new(),
            ext_fy: vec![0.0; n],
            work: WorkTally::default(),
        }
    }

    /// The independent tasks each parallel pass of a step hands to rayon with the current
    /// decomposition: the slabs of the smaller colour of the pair pass, and the disc chunks of
    /// the integration. Both depend on the disc count and the pair lists only, never on the
    /// thread count (that is what keeps results bit-identical); a pass with one task runs
    /// serially whatever the pool size.
    pub fn parallel_tasks(&self) -> ParallelTasks {
        ParallelTasks {
            pair_tasks: self.slabs.len() / 2,
            integration_tasks: integrate::chunks(self.particles.len()),
            pair_work_by_worker: self.work.snapshot(),
        }
    }

    /// Number of bonds whose damage has reached [`bonds::CRACK_DAMAGE`] (cracked or broken).
    pub fn cracked_bonds(&self) -> usize {
        self.bonds
            .iter()
            .filter(|b| b.cracked_step != u32::MAX)
            .count()
    }

    /// Bytes held by the solver's arrays (capacity, not length): discs, bonds, law extras,
    /// contact list, slabs and force buffers. The rollers' few candidate lists are left out.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let p = &self.particles;
        let f64s = [
            &p.x,
            &p.y,
            &p.vx,
            &p.vy,
            &p.omega,
            &p.theta,
            &p.radius,
            &p.mass,
            &p.inertia,
            &p.inv_mass,
            &p.inv_inertia,
            &p.x0,
            &p.y0,
            &self.ext_fy,
        ]
        .iter()
        .map(|v| v.capacity())
        .sum::<usize>();
        f64s * size_of::<f64>()
            + self.force.capacity() * size_of::<[f64; 3]>()
            + self.bonds.capacity() * size_of::<Bond>()
            + self.extras.capacity() * size_of::<L::Extra>()
            + self.bond_pairs.capacity() * size_of::<(u32, u32)>()
            + self.contacts.heap_bytes()
            + self.slabs.heap_bytes()
    }

    /// Elastic energy of the roller contacts (J), ½ k overlap² per disc under a strip.
    pub fn roller_energy(&self) -> f64 {
        self.rollers
            .iter()
            .map(|r| r.spring_energy(&self.particles))
            .sum()
    }

    /// Rebuilds the contact list (and the slabs) if some disc moved far enough since the last
    /// rebuild; the quasi-static driver calls it after every committed state.
    pub fn refresh_contacts(&mut self) {
        if self.contacts.needs_rebuild(&self.particles) {
            self.contacts.rebuild(&self.particles, &self.bond_pairs);
            self.slabs = Slabs::build(self.particles.len(), &self.bond_pairs, &self.contacts.pairs);
        }
    }

    /// Number of bonds that are no longer intact.
    pub fn broken_bonds(&self) -> usize {
        self.bonds.iter().filter(|b| !b.is_intact()).count()
    }

    /// Elastic energy stored in the bonds (J) (see [`Bond::stored_energy`]).
    pub fn strain_energy(&self) -> f64 {
        let prm = self.law.params();
        let p = &self.particles;
        let mut e = 0.0;
        for b in &self.bonds {
            let (i, j) = (b.i as usize, b.j as usize);
            let l = ((p.x[j] - p.x[i]).powi(2) + (p.y[j] - p.y[i]).powi(2)).sqrt();
            let [springs, bending] = b.stored_energy(
                prm.stiffness_ratio,
                l - b.rest_length,
                self.numerics.thickness,
            );
            e += springs;
            e += bending;
        }
        e
    }

    /// Elastic energy stored in the frictional contacts of unbonded pairs (J), ½ A (kn e_n² +
    /// ks e_s²) for each pair in closure.
    pub fn contact_energy(&self) -> f64 {
        let prm = self.law.params();
        let p = &self.particles;
        let c = &self.contacts;
        let mut e = 0.0;
        for (k, &(i, j)) in c.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let l = ((p.x[j] - p.x[i]).powi(2) + (p.y[j] - p.y[i]).powi(2)).sqrt();
            let e_n = l - ri - rj;
            if e_n < 0.0 {
                let kn = prm.normal_stiffness(ri, rj);
                let e_s = c.shear[k] - c.slip[k];
                e += 0.5
                    * bond_area(ri, rj, self.numerics)
                    * (kn * e_n * e_n + kn * prm.shear_to_normal * e_s * e_s);
            }
        }
        e
    }

    /// The energy balance now, if energy is tracked (see [`energy`]).
    pub fn energy_balance(&self) -> Option<energy::EnergyBalance> {
        self.energy.map(|e| {
            e.balance(
                self.particles.kinetic_energy(),
                self.strain_energy() + self.contact_energy(),
                self.roller_energy(),
            )
        })
    }
}

/// Second moment of the bond section, I = t_z (2R̄)³ / 12 = (2/3) R̄³ t_z (m⁴), from the area
/// A = 2 R̄ t_z.
#[inline]
pub fn bond_inertia(area: f64, thickness: f64) -> f64 {
    let half = 0.5 * area / thickness;
    2.0 / 3.0 * half * half * half * thickness
}

/// Bond area A = 2 λ̄ min(Ri, Rj) t_z (m²), the PFC rectangular-section convention (§3.4).
#[inline]
pub fn bond_area(ri: f64, rj: f64, n: Numerics) -> f64 {
    2.0 * n.bond_width_ratio * ri.min(rj) * n.thickness
}
