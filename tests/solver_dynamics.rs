//! Dynamics of the solver on a bonded hexagonal lattice (no rollers, no loading).

use cemdem::solver::{CohesiveParams, DamagePlastic, Numerics, Particles, Solver};
use rand::{Rng, SeedableRng};

/// A bonded hexagonal patch of equal discs with small random velocities.
fn lattice(modulus_factor: f64, dt_factor: f64, damping: f64) -> Solver<DamagePlastic> {
    let r = 1e-3;
    let (nx, ny) = (30, 12);
    let (mut x, mut y, mut rad) = (Vec::new(), Vec::new(), Vec::new());
    for row in 0..ny {
        for col in 0..nx {
            x.push(2.0 * r * col as f64 + if row % 2 == 1 { r } else { 0.0 });
            y.push(3f64.sqrt() * r * row as f64);
            rad.push(r);
        }
    }
    let mut particles = Particles::from_discs(&x, &y, &rad, 2700.0, 0.05);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for k in 0..particles.len() {
        particles.vx[k] = rng.random_range(-1e-3..1e-3);
        particles.vy[k] = rng.random_range(-1e-3..1e-3);
        particles.omega[k] = rng.random_range(-1.0..1.0);
    }
    let pairs = cemdem::solver::grid::pairs_within(&x, &y, &rad, 1e-6 * r);
    let mut params = CohesiveParams::seed_paper();
    params.contact_modulus *= modulus_factor;
    // Strong bonds: the test is about elastic dynamics.
    params.tensile_strength *= 1e3;
    params.cohesion *= 1e3;
    params.a0 *= 1e3;
    let numerics = Numerics {
        damping,
        dt: 0.0,
        thickness: 0.05,
        bond_width_ratio: 1.0,
        bond_bending: true,
    };
    let mut s = Solver::new(DamagePlastic { params }, particles, &pairs, numerics);
    s.numerics.dt = dt_factor * s.critical_time_step();
    s
}

fn total_energy(s: &Solver<DamagePlastic>) -> f64 {
    s.particles.kinetic_energy() + s.strain_energy()
}

#[test]
fn undamped_elastic_assembly_conserves_energy() {
    let mut s = lattice(1.0, 0.1, 0.0);
    assert!(s.bonds.len() > 900);
    // Leapfrog: kinetic energy from half-step velocities lags the strain energy by half a
    // step, so compare energies after the first step and allow the O((ω Δt)²) oscillation.
    s.step();
    let e0 = total_energy(&s);
    let mut worst: f64 = 0.0;
    for k in 0..20_000 {
        s.step();
        if k % 100 == 0 {
            worst = worst.max((total_energy(&s) / e0 - 1.0).abs());
        }
    }
    assert!(worst < 0.01, "energy drifted by {:.3} %", worst * 100.0);
    assert_eq!(s.broken_bonds(), 0);
}

#[test]
fn damping_dissipates_energy() {
    let mut s = lattice(1.0, 0.5, 0.7);
    s.step();
    let e0 = total_energy(&s);
    for _ in 0..5_000 {
        s.step();
    }
    assert!(total_energy(&s) < 0.1 * e0);
}

#[test]
fn automatic_time_step_keeps_a_thousand_times_stiffer_assembly_bounded() {
    let soft = lattice(1.0, 0.5, 0.0);
    let mut stiff = lattice(1000.0, 0.5, 0.0);
    // The step shrinks with √stiffness.
    let ratio = soft.numerics.dt / stiff.numerics.dt;
    assert!(
        (ratio / 1000f64.sqrt() - 1.0).abs() < 1e-9,
        "dt ratio {ratio}"
    );
    stiff.step();
    let e0 = total_energy(&stiff);
    for _ in 0..20_000 {
        stiff.step();
    }
    let e = total_energy(&stiff);
    assert!(e.is_finite() && e < 1.05 * e0, "energy {e} vs {e0}");
    assert!(stiff.particles.x.iter().all(|v| v.is_finite()));
}

#[test]
fn a_time_step_far_above_critical_blows_up() {
    // The guard of the estimate: it is not so conservative that 3× the step is still stable.
    let mut s = lattice(1.0, 3.0, 0.0);
    s.step();
    let e0 = total_energy(&s);
    for _ in 0..2_000 {
        s.step();
        let e = total_energy(&s);
        if !e.is_finite() || e > 10.0 * e0 {
            break;
        }
    }
    let e = total_energy(&s);
    assert!(
        !e.is_finite() || e > 10.0 * e0,
        "3× critical step stayed stable: {e} vs {e0}"
    );
}
