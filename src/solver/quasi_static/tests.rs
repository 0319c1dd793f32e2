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

/// A bond pulled through a soft spring snaps: past the peak of the spring-and-bond system the
/// displacement-controlled static path has no neighbouring equilibrium, and the implicit
/// dynamics take the discs to the far equilibrium. Disc 0 is gripped; disc 1 hangs below it
/// on the bond; a loading roller of stiffness k_r (half the bond's steepest softening
/// stiffness A σt / u_c) presses disc 1 down by X. Strongly overdamped, the opening grows monotonically
/// through the snap, so the settled state lies on the monotonic mode-I curve of the law,
/// A σt exp(−(u − u_y)/u_c) = k_r (X − u), with damage 1 − exp(−(u − u_y)/u_c).
#[test]
fn a_bond_snapping_through_a_soft_spring_settles_on_the_closed_form() {
    let l = law(1.0);
    let prm = l.params;
    // Bending keeps disc 1's rotation stiff (without it, rolling about disc 0 is free).
    let nm = numerics();
    // Disc 0 a hair to the side, so that the roller's narrow strip over disc 1 misses it.
    let p = Particles::from_discs(&[1e-2 * R, 0.0], &[0.0, -2.0 * R], &[R, R], 2400.0, 0.05);
    let mut s = Solver::new(l, p, &[(0, 1)], nm);
    let area = 2.0 * R * 0.05;
    let uc = prm.softening_normal;
    // Half the bond's steepest softening stiffness: the snap lands at D ≈ 0.8, not at a
    // broken bond.
    let k_r = 0.5 * area * prm.tensile_strength / uc;
    let strip = 2e-3 * R;
    // The strip's surface at disc 1's top.
    s.rollers = vec![Roller::new(0.0, -R + strip, strip, k_r, false)];
    s.rollers[0].select(&s.particles);
    assert_eq!(s.rollers[0].candidates(), &[1]);
    let kn = prm.normal_stiffness(R, R);
    let uy = prm.tensile_strength / kn;
    let mut qs = QuasiStatic::new(
        &s,
        &[0],
        StaticSettings {
            tolerance: 1e-8,
            max_cutbacks: 0,
            relaxation_steps: 0,
            ..StaticSettings::default()
        },
    );
    qs.set_grips(&[(0, [0.0; 3])]);
    let opening = |s: &Solver<DamagePlastic>| {
        let p = &s.particles;
        (p.x[1] - p.x[0]).hypot(p.y[1] - p.y[0]) - s.bonds[0].rest_length
    };
    // Travel at the peak of the bond force: u_y + A σt / k_r.
    let peak_travel = uy + area * prm.tensile_strength / k_r;
    let steps = 50;
    let dx = 1.2 * peak_travel / steps as f64;
    let mut travel = 0.0;
    let mut snapped = None;
    for _ in 0..steps {
        travel += dx;
        if let Err(e) = qs.solve(&mut s, Control::Displacement(-dx)) {
            assert_eq!(e, NoEquilibrium::NotConverged);
            let m = s.particles.mass[1];
            let omega = (k_r / m).sqrt();
            // Overdamped (ξ = 5 for the disc on the spring), so that the opening grows
            // nearly monotonically through the snap.
            let d = DynamicSettings {
                dt: 0.1 / omega,
                damping: 10.0 * omega,
                alpha: 0.05,
                max_steps: 20_000,
                servo: 0.0,
                polish_below: 1e-2,
            };
            snapped =
                Some(
                    qs.settle_dynamically(&mut s, Control::Displacement(-dx), d, 1, &mut |_| true),
                );
            break;
        }
    }
    let report = snapped
        .expect("the static path reached a snap")
        .expect("settled");
    assert!(report.steps > 10, "{report:?}");
    // Past the peak the bond pulls less than the spring at every opening near u_y; the one
    // root of A σ(u) = k_r (X − u) is on the far softening branch (bisection).
    let f = |u: f64| area * prm.tensile_strength * (-(u - uy) / uc).exp() - k_r * (travel - u);
    let (mut lo, mut hi) = (uy, travel);
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let u_star = 0.5 * (lo + hi);
    let d_star = 1.0 - (-(u_star - uy) / uc).exp();
    assert!((0.7..0.9).contains(&d_star), "{d_star}");
    let (u, d) = (opening(&s), s.bonds[0].state.damage);
    // The dynamics carry the opening a little past the monotonic root before the bond
    // unloads (damage only grows), so the state is at or just beyond the closed form's.
    assert!(
        u >= u_star * (1.0 - 1e-6) && u < 1.03 * u_star,
        "opening {u:e} against the closed form {u_star:e}"
    );
    assert!(
        d >= d_star - 1e-6 && d < d_star + 0.03,
        "damage {d} against {d_star}"
    );
    // At rest and in static equilibrium: the roller carries what the bond holds.
    let spring = k_r * (travel - u);
    assert!(
        (s.rollers[0].reaction_y - spring).abs() < 1e-3 * spring,
        "roller {} against the spring's {spring}",
        s.rollers[0].reaction_y
    );
    assert!(s.particles.vy.iter().all(|&v| v == 0.0));
    // The explicit solver through the same snap, with its local damping, overshoots further
    // (on this case an opening 28 % larger and D = 0.89): the path through a snap depends on
    // how the dynamics are damped, which is why the check is against the overdamped limit.
    let stats = qs.stats;
    assert_eq!(stats.dynamic_settlements, 1);
    // The effective stiffness is factorised far less often than once a step.
    assert!(
        stats.factorisations < u64::from(report.steps) / 2,
        "{stats:?}, {report:?}"
    );
}
