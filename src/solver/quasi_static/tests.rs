//! Tests of the quasi-static driver: tangent, convergence, agreement with explicit runs.
use super::*;
use crate::solver::{CohesiveParams, DamagePlastic, Numerics, Roller};

const R: f64 = 2.5e-3;

fn numerics() -> Numerics {
    Numerics {
        damping: 0.7,
        dt: 1e-7,
        thickness: 0.05,
        bond_width_ratio: 1.0,
        bond_bending: true,
    }
}

fn law(strength_scale: f64) -> DamagePlastic {
    let mut params = CohesiveParams::seed_paper();
    params.tensile_strength *= strength_scale;
    params.cohesion *= strength_scale;
    params.a0 *= strength_scale;
    DamagePlastic { params }
}

/// A `cols` × `rows` square lattice of touching discs of radius R, each bonded to its
/// right and upper neighbour: a small beam.
fn lattice(cols: usize, rows: usize, law: DamagePlastic) -> Solver<DamagePlastic> {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for r in 0..rows {
        for c in 0..cols {
            x.push(R + 2.0 * R * c as f64);
            y.push(R + 2.0 * R * r as f64);
        }
    }
    let radius = vec![R; x.len()];
    let p = Particles::from_discs(&x, &y, &radius, 2400.0, 0.05);
    let mut pairs = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let k = (r * cols + c) as u32;
            if c + 1 < cols {
                pairs.push((k, k + 1));
            }
            if r + 1 < rows {
                pairs.push((k, k + cols as u32));
            }
        }
    }
    pairs.sort_unstable();
    Solver::new(law, p, &pairs, numerics())
}

/// Supports under the second and second-to-last columns, loading rollers over the thirds.
fn install(s: &mut Solver<DamagePlastic>, cols: usize, rows: usize) {
    let k = s.law.params.contact_modulus * 0.05;
    let at = |c: usize| R + 2.0 * R * c as f64;
    let top = 2.0 * R * rows as f64;
    let mut rollers = vec![
        Roller::new(at(1), -0.5 * R, 0.5 * R, k, true),
        Roller::new(at(cols - 2), -0.5 * R, 0.5 * R, k, true),
        Roller::new(at(cols / 3), top + 0.5 * R, 0.5 * R, k, false),
        Roller::new(at(cols - 1 - cols / 3), top + 0.5 * R, 0.5 * R, k, false),
    ];
    for r in &mut rollers {
        r.select(&s.particles);
    }
    s.rollers = rollers;
}

#[test]
fn single_bond_path_matches_the_explicit_driver() {
    let l = law(1.0);
    let uy = l.params.tensile_strength / l.params.normal_stiffness(R, R);
    // Tension to 160 elastic openings (deep softening) with unloadings on the way, some
    // shear and rotation throughout.
    let mut path = Vec::new();
    for k in 0..80 {
        path.push([2.0 * uy, 0.2 * uy, 0.05 * uy / R]);
        if k % 20 == 19 {
            for _ in 0..6 {
                path.push([-0.4 * uy, 0.0, -0.01 * uy / R]);
            }
        }
    }
    let make = || {
        let p = Particles::from_discs(&[0.0, 2.0 * R], &[0.0, 0.0], &[R, R], 2400.0, 0.05);
        Solver::new(l, p, &[(0, 1)], numerics())
    };
    let mut qs = make();
    let mut driver = QuasiStatic::new(&qs, &[], StaticSettings::default());
    let mut ex = make();
    ex.numerics.damping = 0.0;
    for k in 0..2 {
        ex.particles.inv_mass[k] = 0.0;
        ex.particles.inv_inertia[k] = 0.0;
    }
    let dt = ex.numerics.dt;
    let (mut x1, mut y1) = (2.0 * R, 0.0);
    let mut plastic_seen = false;
    for d in &path {
        driver.set_grips(&[(0, [0.0; 3]), (1, *d)]);
        let eq = driver.solve(&mut qs, Control::Displacement(0.0));
        assert!(eq.is_ok(), "{eq:?}");
        // Explicit: the step reads the pair at the moved positions with the increment as
        // velocity × Δt (massless discs keep their velocity); undo its own position update.
        x1 += d[0];
        y1 += d[1];
        let p = &mut ex.particles;
        (p.x[1], p.y[1]) = (x1, y1);
        (p.vx[1], p.vy[1], p.omega[1]) = (d[0] / dt, d[1] / dt, d[2] / dt);
        ex.step();
        let p = &mut ex.particles;
        (p.x[1], p.y[1]) = (x1, y1);
        let (a, b) = (&qs.bonds[0], &ex.bonds[0]);
        let close = |u: f64, v: f64, scale: f64| (u - v).abs() <= 1e-9 * scale;
        assert!(close(a.state.damage, b.state.damage, 1.0));
        assert!(close(a.state.plastic_normal, b.state.plastic_normal, uy));
        assert!(close(a.state.plastic_shear, b.state.plastic_shear, uy));
        assert!(close(a.shear, b.shear, uy));
        assert!(close(a.rotation, b.rotation, uy / R));
        assert_eq!(a.status, b.status);
        plastic_seen |= a.state.damage > 0.5;
    }
    assert!(plastic_seen, "the path must reach deep softening");
}

#[test]
fn tangent_is_the_derivative_of_the_residual_on_an_elastic_lattice() {
    let (cols, rows) = (8, 3);
    let mut s = lattice(cols, rows, law(1.0));
    install(&mut s, cols, rows);
    let mut driver = QuasiStatic::new(&s, &[2, 3], StaticSettings::default());
    driver
        .solve(&mut s, Control::Load(5.0))
        .expect("elastic load");
    let n = s.particles.len();
    let dofs = 3 * n + 1;
    driver.ensure_system(&s, true).expect("system");
    driver.du.fill(0.0);
    driver.evaluate(&s, 0.0, true, 5.0);
    driver.refactor(&s, true, 0.0).expect("factor");
    let sys = driver.system.as_ref().expect("system");
    let k = sys.pattern.dense(&sys.values);
    let h = 1e-10;
    let mut worst: f64 = 0.0;
    let mut worst_at = String::new();
    for a in 0..dofs {
        let scale = if a < 3 * n && a % 3 == 2 { h / R } else { h };
        driver.du.fill(0.0);
        driver.du[a] = scale;
        driver.evaluate(&s, 0.0, true, 5.0);
        let plus = driver.residual[..dofs].to_vec();
        driver.du[a] = -scale;
        driver.evaluate(&s, 0.0, true, 5.0);
        for b in 0..dofs {
            let fd = -(plus[b] - driver.residual[b]) / (2.0 * scale);
            // Relative to the entry's scale sqrt(K_aa K_bb), so rotational and
            // translational entries count alike.
            let err = (fd - k[b][a]).abs() / (k[a][a] * k[b][b]).abs().sqrt();
            if err > worst {
                worst_at = format!("dof {b} by {a}: fd {fd:e}, tangent {:e}", k[b][a]);
            }
            worst = worst.max(err);
        }
    }
    assert!(
        worst < 1e-4,
        "worst relative tangent error {worst:e} at {worst_at}"
    );
}

#[test]
fn modified_newton_converges_on_an_elastic_lattice_beam() {
    let (cols, rows) = (30, 5);
    let mut s = lattice(cols, rows, law(1.0));
    install(&mut s, cols, rows);
    let mut driver = QuasiStatic::new(
        &s,
        &[2, 3],
        StaticSettings {
            tolerance: 1e-10,
            ..StaticSettings::default()
        },
    );
    // Seat, then load to a small fraction of the strength.
    let eq = driver
        .solve(&mut s, Control::Load(1.0))
        .expect("elastic seating");
    assert!(eq.iterations >= 1);
    let eq = driver
        .solve(&mut s, Control::Load(20.0))
        .expect("elastic load");
    let h = driver.residual_history().to_vec();
    let ratios: Vec<f64> = h.windows(2).map(|w| w[1] / w[0]).collect();
    // The secant tangent is exact for the linear springs; what it leaves out is second
    // order in the increment (the pair axis turning under the increment, which the
    // incremental shear measure sees), so convergence is linear with a small rate:
    // measured 3e-3 per iteration here, far below the refactor threshold.
    assert!(eq.iterations <= 5, "{eq:?}");
    assert!(
        ratios.len() >= 3,
        "residual history {h:?}, ratios {ratios:?}"
    );
    assert!(
        ratios.iter().all(|&q| q < 1e-2),
        "residual history {h:?}, ratios {ratios:?}"
    );
    assert!((driver.driven_load(&s) - 20.0).abs() <= 1e-6 * 20.0);
    assert!(s.bonds.iter().all(|b| b.state.damage == 0.0));
    // A second, equal load step reuses the factor: no new factorisation.
    let before = driver.stats.factorisations;
    driver
        .solve(&mut s, Control::Load(10.0))
        .expect("unloading");
    driver
        .solve(&mut s, Control::Load(20.0))
        .expect("reloading");
    assert_eq!(driver.stats.factorisations, before);
}

#[test]
fn quasi_static_matches_a_relaxed_explicit_run() {
    let (cols, rows) = (24, 4);
    let travel = -2e-6;
    let mut qs = lattice(cols, rows, law(1.0));
    install(&mut qs, cols, rows);
    let mut ex = lattice(cols, rows, law(1.0));
    install(&mut ex, cols, rows);
    let mut driver = QuasiStatic::new(&qs, &[2, 3], StaticSettings::default());
    driver
        .solve(&mut qs, Control::Displacement(travel))
        .expect("elastic displacement step");
    let p_static = driver.driven_load(&qs);
    // Explicit: the same travel over a slow ramp, then a long damped hold.
    ex.numerics.dt = 0.3 * ex.critical_time_step();
    let ramp = 20_000;
    for k in 0..ramp + 60_000 {
        let v = if k < ramp {
            travel / (ramp as f64 * ex.numerics.dt)
        } else {
            0.0
        };
        ex.rollers[2].vy = v;
        ex.rollers[3].vy = v;
        ex.step();
    }
    let p_explicit = ex.rollers[2].reaction_y + ex.rollers[3].reaction_y;
    let rel = (p_static - p_explicit).abs() / p_explicit.abs();
    assert!(p_static > 0.0);
    assert!(
        rel < 1e-3,
        "load at the travel: static {p_static} N, explicit {p_explicit} N ({rel:e})"
    );
    let rel_y = (qs.particles.y[cols / 2] - ex.particles.y[cols / 2]).abs()
        / (qs.particles.y[cols / 2] - qs.particles.y0[cols / 2]).abs();
    assert!(rel_y < 1e-2, "{rel_y}");
}

#[test]
fn collapse_under_load_control_is_classified() {
    let (cols, rows) = (20, 3);
    let mut s = lattice(cols, rows, law(1.0));
    install(&mut s, cols, rows);
    let mut driver = QuasiStatic::new(&s, &[2, 3], StaticSettings::default());
    driver.solve(&mut s, Control::Load(1.0)).expect("seating");
    // Far past the lattice's strength: there is no equilibrium to find.
    let out = driver.solve(&mut s, Control::Load(1e6));
    // Either class is a collapse: the iterations stall, or the broken lattice becomes a
    // mechanism whose tangent has no Cholesky factor.
    assert!(
        matches!(
            out,
            Err(NoEquilibrium::NotConverged | NoEquilibrium::Singular)
        ),
        "{out:?}"
    );
    assert!(s.particles.y.iter().all(|v| v.is_finite()));
    assert!(driver.driven_load(&s) < 1e6);
}
