use super::*;

const KN: f64 = 1.55e11;
const D: f64 = 5e-3; // fatigue length 2 R̄ of a 5 mm-radius bond

fn law() -> DamagePlasticFatigue {
    DamagePlasticFatigue {
        params: CohesiveParams::seed_paper(),
        fatigue: FatigueParams::seed_paper(),
    }
}

/// One stress-controlled cycle 0 → σ_max → 0 in pure tension; returns the end-of-cycle
/// rate (the extremes are left in `f`).
fn tension_cycle(
    l: &DamagePlasticFatigue,
    st: &mut BondState,
    f: &mut FatigueState,
    sigma_max: f64,
) -> CycleRate {
    for k in 0..=20 {
        let s = sigma_max * (std::f64::consts::PI * k as f64 / 20.0).sin().powi(2);
        let u = st.plastic_normal + s / ((1.0 - st.damage) * KN);
        l.update(KN, u, 0.0, st, f);
    }
    l.cycle_rate(st, f, D)
}

#[test]
fn loading_level_closed_forms() {
    let p = CohesiveParams::seed_paper();
    assert!((loading_level(&p, 0.5 * p.tensile_strength, 0.0) - 0.5).abs() < 1e-12);
    let tau0 = p.shear_strength_at_zero_normal();
    assert!((loading_level(&p, 0.0, 0.7 * tau0) - 0.7).abs() < 1e-12);
    assert_eq!(loading_level(&p, -1e5, 0.0), 0.0);
    // r = 1 exactly on the yield surface.
    let (s, t) = (
        -20e3,
        ((p.cohesion + 20e3 * p.tan_friction).powi(2) - p.a0 * p.a0).sqrt(),
    );
    assert!((loading_level(&p, s, t) - 1.0).abs() < 1e-9);
}

/// F1: constant nominal stress cycles; the bond yields after exactly
/// ceil((1 − r0)/ρ) fatigue cycles, ρ = C (r0 σt0 sqrt(π d))^m / d.
#[test]
fn f1_paris_life_of_one_contact() {
    let l = law();
    for r0 in [0.86, 0.9, 0.95] {
        let sigma = r0 * l.params.tensile_strength;
        let rho = l.fatigue.paris_c
            * (sigma * (std::f64::consts::PI * D).sqrt()).powf(l.fatigue.paris_m)
            / D;
        let expected = ((1.0 - r0) / rho).ceil() as u64;
        let (mut st, mut f) = (BondState::default(), FatigueState::default());
        let mut n = 0u64;
        loop {
            let c = tension_cycle(&l, &mut st, &mut f, sigma);
            if f.yielded {
                break;
            }
            assert!(
                (c.rate / rho - 1.0).abs() < 1e-9,
                "rate {} vs {rho}",
                c.rate
            );
            l.apply_cycles(KN, &mut st, &mut f, &c, 1.0);
            // Damage composition: no static damage before yield, so D = D_f.
            assert!((st.damage - f.fatigue_damage).abs() < 1e-9);
            n += 1;
            assert!(n < 10 * expected, "never yielded");
        }
        assert_eq!(n, expected, "r0 = {r0}");
    }
}

/// A bond whose peak level fell from 0.90 to 0.86 over a 10-cycle jump (−0.004 per cycle)
/// reaches ω = 0.84 after 5 more cycles: a 100-cycle jump gives it 5 Paris increments.
#[test]
fn a_falling_loading_level_stops_tiring_at_the_fatigue_criterion() {
    let l = law();
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    f.previous_level = (0.90, 10.0);
    let c = tension_cycle(&l, &mut st, &mut f, 0.86 * l.params.tensile_strength);
    assert!((f.r_max - 0.86).abs() < 1e-12);
    assert!(c.rate > 0.0);
    // The jump cap that ends a jump where the level reaches ω.
    assert!(
        (c.cycles_to_omega - 5.0).abs() < 1e-9,
        "{}",
        c.cycles_to_omega
    );
    l.apply_cycles(KN, &mut st, &mut f, &c, 100.0);
    assert!((f.fatigue_damage / (5.0 * c.rate) - 1.0).abs() < 1e-9);
    assert_eq!(f.previous_level, (0.86, 100.0));
    // Without a falling level the whole jump tires the bond.
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let c = tension_cycle(&l, &mut st, &mut f, 0.86 * l.params.tensile_strength);
    assert_eq!(c.cycles_to_omega, f64::INFINITY);
    l.apply_cycles(KN, &mut st, &mut f, &c, 100.0);
    assert!((f.fatigue_damage / (100.0 * c.rate) - 1.0).abs() < 1e-9);
}

/// A bond whose peak level rose from 0.80 to 0.90 over 10 cycles (load shed onto it) may
/// jump only the 10 cycles that take it to its yield surface, far fewer than its own
/// fatigue damage would allow.
#[test]
fn a_rising_loading_level_caps_the_jump_before_the_yield_surface() {
    let l = law();
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let c = tension_cycle(&l, &mut st, &mut f, 0.9 * l.params.tensile_strength);
    let own = c.cycles_to_yield;
    assert!(own > 100.0, "{own}");
    f.previous_level = (0.80, 10.0);
    let c = l.cycle_rate(&st, &f, D);
    assert!((c.cycles_to_yield - own).abs() < 1e-9 * own);
    assert!(
        (c.cycles_to_yield_trend - 10.0).abs() < 1e-9,
        "{}",
        c.cycles_to_yield_trend
    );
}

#[test]
fn below_the_fatigue_criterion_nothing_tires() {
    let l = law();
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    for _ in 0..1000 {
        let c = tension_cycle(&l, &mut st, &mut f, 0.83 * l.params.tensile_strength);
        assert_eq!(c.rate, 0.0);
        l.apply_cycles(KN, &mut st, &mut f, &c, 1.0);
    }
    assert_eq!(st.damage, 0.0);
    assert_eq!(f.fatigue_damage, 0.0);
}

#[test]
fn a_plastic_cycle_gets_no_fatigue_increment() {
    let l = law();
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    // Drive beyond the tensile strength in displacement: the return mapping activates.
    l.update(
        KN,
        2.0 * l.params.tensile_strength / KN,
        0.0,
        &mut st,
        &mut f,
    );
    assert!(f.yielded);
    let c = l.cycle_rate(&st, &f, D);
    assert_eq!(c.rate, 0.0);
    assert!(c.plastic_rate > 0.0);
}

#[test]
fn a_jump_extrapolates_the_decaying_plastic_increment_of_a_yielding_cycle() {
    let l = law();
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let uy = l.params.tensile_strength / KN;
    // A cycle that ratchets: open a little beyond yield.
    l.update(KN, uy + 1e-7, 0.0, &mut st, &mut f);
    let (k1, up1) = (st.kappa, st.plastic_normal);
    assert!(f.yielded && k1 > 0.0);
    // Without an earlier ratcheting cycle, one skipped cycle is extrapolated.
    l.apply_cycles(KN, &mut st, &mut f, &CycleRate::none(), 10.0);
    assert!((st.kappa / (2.0 * k1) - 1.0).abs() < 1e-12);
    assert!((st.plastic_normal / (2.0 * up1) - 1.0).abs() < 1e-12);
    assert!(!f.yielded && f.start[0] == st.kappa);
    // A second ratcheting cycle with half the increment: q = 0.5 per cycle over the
    // 10-cycle jump, so the next 4 skipped cycles add δ (q + q² + q³ + q⁴).
    let (k2, d2) = (st.kappa, 0.5 * k1 * 0.5f64.powf(9.0));
    st.kappa += d2;
    f.yielded = true;
    l.apply_cycles(KN, &mut st, &mut f, &CycleRate::none(), 5.0);
    let q = (d2 / k1).powf(1.0 / 10.0);
    let sum = q + q * q + q.powi(3) + q.powi(4);
    assert!(((st.kappa - k2) / (d2 * (1.0 + sum)) - 1.0).abs() < 1e-9);
}

#[test]
fn fatigue_displacement_accumulates_as_opening_in_tension() {
    let l = law();
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let c = tension_cycle(&l, &mut st, &mut f, 0.9 * l.params.tensile_strength);
    l.apply_cycles(KN, &mut st, &mut f, &c, 100.0);
    assert!(f.fatigue_displacement.0 > 0.0);
    assert!((st.plastic_normal - f.fatigue_displacement.0).abs() < 1e-18);
    // In pure tension the flow is pure opening, so κ = u^f / u_n^c exactly.
    assert!((st.kappa - f.fatigue_displacement.0 / l.params.softening_normal).abs() < 1e-12);
}

fn law_with(form: FatigueForm) -> DamagePlasticFatigue {
    let mut l = law();
    l.fatigue.form = form;
    l
}

fn form(si: StressIntensity, disp: FatigueDisplacement, crit: FatigueCriterion) -> FatigueForm {
    FatigueForm {
        stress_intensity: si,
        displacement: disp,
        criterion: crit,
        ..FatigueForm::default()
    }
}

/// Nominal Paris rate of a pure-tension cycle 0 → σ.
fn rho0(l: &DamagePlasticFatigue, sigma: f64) -> f64 {
    l.fatigue.paris_c * (sigma * (std::f64::consts::PI * D).sqrt()).powf(l.fatigue.paris_m) / D
}

/// Cycles of constant nominal stress until the bond yields (single cycles).
fn stress_life(l: &DamagePlasticFatigue, r0: f64) -> u64 {
    let sigma = r0 * l.params.tensile_strength;
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let mut n = 0u64;
    loop {
        let c = tension_cycle(l, &mut st, &mut f, sigma);
        if f.yielded {
            return n;
        }
        assert!(c.rate > 0.0, "stopped tiring after {n} cycles");
        l.apply_cycles(KN, &mut st, &mut f, &c, 1.0);
        n += 1;
        assert!(n < 1_000_000, "never yielded");
    }
}

/// Effective ΔK under constant nominal stress: dD/dN = ρ₀ (1 − D)^(−m), so the bond yields
/// (1 − D = r0) after (1 − r0^(m+1)) / ((m + 1) ρ₀) cycles.
#[test]
fn effective_stress_intensity_life_of_one_contact() {
    let l = law_with(form(
        StressIntensity::Effective,
        FatigueDisplacement::Flow,
        FatigueCriterion::Fixed,
    ));
    let m = l.fatigue.paris_m;
    for r0 in [0.86, 0.9, 0.95] {
        let rho = rho0(&l, r0 * l.params.tensile_strength);
        let expected = ((1.0 - r0.powf(m + 1.0)) / ((m + 1.0) * rho)).ceil() as u64;
        assert_eq!(stress_life(&l, r0), expected, "r0 = {r0}");
        // Shorter than the nominal life (1 − r0)/ρ₀: the ligament stress rises.
        assert!((expected as f64) < (1.0 - r0) / rho);
    }
}

/// Crack-length ΔK under constant nominal stress: the rate of the initial crack a₀ until D_f
/// = a₀, then dD/dN = ρ₀ D^(m/2); the bond yields at D = 1 − r0 after
/// a₀^(1 − m/2)/ρ₀ + ((1 − r0)^e − a₀^e)/(e ρ₀) cycles, e = 1 − m/2.
#[test]
fn crack_length_stress_intensity_life_of_one_contact() {
    let l = law_with(form(
        StressIntensity::CrackLength,
        FatigueDisplacement::Flow,
        FatigueCriterion::Fixed,
    ));
    let (m, a0) = (l.fatigue.paris_m, l.fatigue.form.initial_crack);
    let e = 1.0 - 0.5 * m;
    for r0 in [0.86, 0.9, 0.95] {
        let rho = rho0(&l, r0 * l.params.tensile_strength);
        let n = a0.powf(e) / rho + ((1.0 - r0).powf(e) - a0.powf(e)) / (e * rho);
        assert_eq!(stress_life(&l, r0), n.ceil() as u64, "r0 = {r0}");
    }
}

/// Transition ΔK under constant nominal stress: the nominal rate ρ₀ until D = D_t, then the
/// effective rate continuous there, ρ₀ ((1 − D_t)/(1 − D))^m. A bond that yields before D_t
/// (at D = 1 − r0) lives the nominal life; one past it lives
/// D_t/ρ₀ + ((1 − D_t)^(m+1) − r0^(m+1)) / ((m + 1) ρ₀ (1 − D_t)^m).
#[test]
fn transition_stress_intensity_life_of_one_contact() {
    let mut f = form(
        StressIntensity::Transition,
        FatigueDisplacement::Flow,
        FatigueCriterion::Fixed,
    );
    f.transition_damage = 0.05;
    let l = law_with(f);
    let (m, dt) = (l.fatigue.paris_m, f.transition_damage);
    for r0 in [0.86, 0.9, 0.93, 0.97] {
        let rho = rho0(&l, r0 * l.params.tensile_strength);
        let n = if 1.0 - r0 <= dt {
            (1.0 - r0) / rho
        } else {
            dt / rho
                + ((1.0 - dt).powf(m + 1.0) - r0.powf(m + 1.0))
                    / ((m + 1.0) * rho * (1.0 - dt).powf(m))
        };
        assert_eq!(stress_life(&l, r0), n.ceil() as u64, "r0 = {r0}");
        // Between the effective life (shorter) and the nominal one.
        assert!(n <= (1.0 - r0) / rho * (1.0 + 1e-12));
        assert!(n >= (1.0 - r0.powf(m + 1.0)) / ((m + 1.0) * rho) * (1.0 - 1e-12));
    }
    // D_t = 1 is the nominal form and D_t = 0 the effective one, for any state.
    let (nominal, effective) = (
        form(
            StressIntensity::Nominal,
            FatigueDisplacement::Flow,
            FatigueCriterion::Fixed,
        ),
        form(
            StressIntensity::Effective,
            FatigueDisplacement::Flow,
            FatigueCriterion::Fixed,
        ),
    );
    for (df, is) in [(0.0, 1.0), (0.2, 0.9), (0.6, 0.5)] {
        let mut t = f;
        t.transition_damage = 1.0;
        assert_eq!(t.rate_factor(m, df, is), nominal.rate_factor(m, df, is));
        assert_eq!(
            t.integrate(m, 1e-3, df, is, 50.0),
            nominal.integrate(m, 1e-3, df, is, 50.0)
        );
        t.transition_damage = 0.0;
        let (a, b) = (t.rate_factor(m, df, is), effective.rate_factor(m, df, is));
        assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
        let (a, b) = (
            t.integrate(m, 1e-3, df, is, 50.0),
            effective.integrate(m, 1e-3, df, is, 50.0),
        );
        assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
    }
}

/// One jump of N cycles gives the damage of N single cycles, for every ΔK form (the rate is
/// integrated in closed form at constant nominal stress).
#[test]
fn a_jump_integrates_the_paris_law_of_every_stress_intensity_form() {
    for si in [
        StressIntensity::Nominal,
        StressIntensity::Effective,
        StressIntensity::CrackLength,
        StressIntensity::Transition,
    ] {
        let mut f = form(si, FatigueDisplacement::Flow, FatigueCriterion::Fixed);
        // The jump crosses the transition (1 − D = 0.9 (1 − D_f) reaches 1 − D_t = 0.88).
        f.transition_damage = 0.12;
        let (m, rho, s) = (1.2, 2e-4, 0.9);
        let mut single = 0.003;
        for _ in 0..700 {
            single = f.integrate(m, rho, single, s, 1.0);
        }
        let jump = f.integrate(m, rho, 0.003, s, 700.0);
        assert!(
            (jump / single - 1.0).abs() < 1e-9,
            "{si:?}: {jump} vs {single}"
        );
        // Exhaustion within a long jump returns 1.
        assert_eq!(f.integrate(m, rho, 0.003, s, 1e7), 1.0, "{si:?}");
    }
}

/// One displacement cycle from the bond's zero-stress opening (at most `u_max`) to `u_max`
/// and back; returns the cycle's peak normal stress (the extremes are left in `f`).
fn displacement_cycle(
    l: &DamagePlasticFatigue,
    st: &mut BondState,
    f: &mut FatigueState,
    u_max: f64,
) -> f64 {
    let u0 = st.plastic_normal.min(u_max);
    let mut peak = 0.0f64;
    for k in 0..=20 {
        let u = u0 + (u_max - u0) * (std::f64::consts::PI * k as f64 / 20.0).sin().powi(2);
        peak = peak.max(l.update(KN, u, 0.0, st, f).sigma);
    }
    peak
}

/// Displacement cycles from the bond's zero-stress opening to a fixed peak opening
/// u_max = r0 σt0 / kn, for `cycles` cycles or until it yields or breaks. Returns the cycles
/// run, the law's state and each cycle's (peak stress, peak loading level).
fn displacement_cycles(
    l: &DamagePlasticFatigue,
    r0: f64,
    cycles: u64,
) -> (u64, BondState, FatigueState, Vec<(f64, f64)>) {
    let u_max = r0 * l.params.tensile_strength / KN;
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let mut peaks = Vec::new();
    for n in 0..cycles {
        let peak = displacement_cycle(l, &mut st, &mut f, u_max);
        peaks.push((peak, f.r_max));
        let c = l.cycle_rate(&st, &f, D);
        if f.yielded {
            return (n, st, f, peaks);
        }
        l.apply_cycles(KN, &mut st, &mut f, &c, 1.0);
        if st.damage >= l.params.break_damage {
            return (n + 1, st, f, peaks);
        }
    }
    (cycles, st, f, peaks)
}

/// The flow form unloads a bond held at a fixed peak opening: it stops tiring once its
/// loading level k_n e / σt0 has fallen to ω, after a fatigue κ of about
/// (r0 − ω) σt0 / (k_n u_n^c). This is the shake-down of the full-size beam.
#[test]
fn the_flow_displacement_unloads_a_bond_at_fixed_opening_until_it_stops_tiring() {
    let l = law();
    let r0 = 0.9;
    let (n, st, _, peaks) = displacement_cycles(&l, r0, 5000);
    assert_eq!(n, 5000, "yielded or broke");
    let kappa_stop =
        (r0 - l.fatigue.omega) * l.params.tensile_strength / (KN * l.params.softening_normal);
    let one_cycle = rho0(&l, r0 * l.params.tensile_strength);
    assert!(
        st.kappa >= kappa_stop && st.kappa <= kappa_stop + 2.0 * one_cycle,
        "κ {} vs {kappa_stop}",
        st.kappa
    );
    assert!(peaks[4999].1 < l.fatigue.omega);
}

/// Damage only: a bond held at a fixed peak opening keeps its loading level and its stress
/// falls as (1 − D), so dD/dN = ρ₀ (1 − D)^m; it breaks at D_b after
/// ((1 − D_b)^(1−m) − 1) / ((m − 1) ρ₀) cycles (within the single-cycle discretisation).
#[test]
fn damage_only_tires_a_bond_at_fixed_opening_until_it_breaks() {
    let l = law_with(form(
        StressIntensity::Nominal,
        FatigueDisplacement::DamageOnly,
        FatigueCriterion::Fixed,
    ));
    let (m, r0) = (l.fatigue.paris_m, 0.9);
    let rho = rho0(&l, r0 * l.params.tensile_strength);
    let db = l.params.break_damage;
    let expected = ((1.0 - db).powf(1.0 - m) - 1.0) / ((m - 1.0) * rho);
    let (n, st, _, peaks) = displacement_cycles(&l, r0, 1_000_000);
    assert!(st.damage >= db, "did not break: D = {}", st.damage);
    assert_eq!(st.plastic_normal, 0.0);
    for &(_, r) in &peaks {
        assert!((r / r0 - 1.0).abs() < 1e-9, "level {r}");
    }
    assert!(
        (n as f64 / expected - 1.0).abs() < 0.01,
        "{n} vs {expected}"
    );
}

/// Force preserving: a bond held at a fixed peak opening keeps its peak force, so its level
/// rises as r0/(1 − D) and it yields after ceil((1 − r0)/ρ₀) cycles, as under constant stress.
#[test]
fn force_preserving_displacement_keeps_the_peak_force_until_the_bond_yields() {
    let l = law_with(form(
        StressIntensity::Nominal,
        FatigueDisplacement::ForcePreserving,
        FatigueCriterion::Fixed,
    ));
    let r0 = 0.9;
    let rho = rho0(&l, r0 * l.params.tensile_strength);
    let expected = ((1.0 - r0) / rho).ceil() as u64;
    let (n, st, _, peaks) = displacement_cycles(&l, r0, 1_000_000);
    assert_eq!(n, expected);
    let sigma0 = r0 * l.params.tensile_strength;
    for (p, _) in &peaks[..peaks.len() - 1] {
        assert!((p / sigma0 - 1.0).abs() < 1e-9, "peak {p} vs {sigma0}");
    }
    assert!(st.plastic_normal < 0.0);
}

/// The evolving criterion lets a bond with fatigue damage D_f tire down to ω (1 − D_f).
#[test]
fn the_evolving_criterion_shrinks_with_fatigue_damage() {
    for (crit, tires) in [
        (FatigueCriterion::Fixed, false),
        (FatigueCriterion::Evolving, true),
    ] {
        let l = law_with(form(
            StressIntensity::Nominal,
            FatigueDisplacement::Flow,
            crit,
        ));
        let (mut st, mut f) = (BondState::default(), FatigueState::default());
        f.fatigue_damage = 0.1;
        st.kappa = -(0.9f64).ln();
        st.damage = 0.1;
        // r = r0 / (1 − D) = 0.80: below ω = 0.84, above ω (1 − D_f) = 0.756.
        let c = tension_cycle(&l, &mut st, &mut f, 0.8 * 0.9 * l.params.tensile_strength);
        assert!((f.r_max - 0.8).abs() < 1e-9, "{}", f.r_max);
        assert_eq!(c.rate > 0.0, tires, "{crit:?}");
    }
    let f = form(
        StressIntensity::Nominal,
        FatigueDisplacement::Flow,
        FatigueCriterion::Evolving,
    );
    assert!((f.threshold(0.84, 0.25) - 0.63).abs() < 1e-12);
}

/// A force-preserving increment that breaks the bond leaves its displacements alone: the
/// opening that would keep the force grows without bound as D → 1.
#[test]
fn a_force_preserving_increment_that_breaks_the_bond_moves_nothing() {
    let l = law_with(form(
        StressIntensity::Nominal,
        FatigueDisplacement::ForcePreserving,
        FatigueCriterion::Fixed,
    ));
    let (mut st, mut f) = (BondState::default(), FatigueState::default());
    let c = tension_cycle(&l, &mut st, &mut f, 0.9 * l.params.tensile_strength);
    assert!(l.apply_cycles(KN, &mut st, &mut f, &c, 1e9), "exhausted");
    assert_eq!((st.plastic_normal, st.plastic_shear), (0.0, 0.0));
    assert!(st.damage >= l.params.break_damage);
}

/// Displacement cycles to a fixed peak opening past the yield surface, damage only. After the
/// first (plastic) cycle the bond sits on its yield surface at every peak. The seed's shift
/// factor never tires it; `plastic_and_fatigue` does: its stress σt0 (1 − D) falls with the
/// damage, so dD/dN = (1 − D₁) ρ_t (1 − D)^m with ρ_t the Paris rate at σt0 and D₁ the plastic
/// damage of the first cycle, and it breaks at D_b after
/// ((1 − D_b)^(1−m) − (1 − D₁)^(1−m)) / ((m − 1)(1 − D₁) ρ_t) cycles.
#[test]
fn a_bond_held_on_its_yield_surface_tires_only_when_yielding_cycles_tire() {
    let run = |yield_cycles: YieldCycles, cycles: u64| {
        let l = law_with(FatigueForm {
            displacement: FatigueDisplacement::DamageOnly,
            yield_cycles,
            ..FatigueForm::default()
        });
        let u_max = 1.5 * l.params.tensile_strength / KN;
        let (mut st, mut f) = (BondState::default(), FatigueState::default());
        let mut first = None;
        for n in 0..cycles {
            displacement_cycle(&l, &mut st, &mut f, u_max);
            let c = l.cycle_rate(&st, &f, D);
            assert!(
                f.r_max > 1.0 - 1e-9,
                "left the yield surface: r {}",
                f.r_max
            );
            l.apply_cycles(KN, &mut st, &mut f, &c, 1.0);
            first.get_or_insert(st.damage);
            if st.damage >= l.params.break_damage {
                return (l, n + 1, first.unwrap_or(0.0), st, f);
            }
        }
        (l, cycles, first.unwrap_or(0.0), st, f)
    };
    // The first cycle yields under either rule. Under the seed's rule the bond stops tiring: a peak a rounding error below the surface
    // may count as one fatigue cycle, no more.
    let (l, n, d1_seed, st, f) = run(YieldCycles::Plastic, 20_000);
    let rho_t = rho0(&l, l.params.tensile_strength);
    assert_eq!(n, 20_000, "the seed's rule broke the bond");
    assert!(d1_seed > 0.0);
    assert!(f.fatigue_damage < 1.5 * rho_t, "D_f {}", f.fatigue_damage);
    assert!(
        st.damage < 1.05 * d1_seed,
        "D {} after the first {d1_seed}",
        st.damage
    );
    let (l, n, d1, st, _) = run(YieldCycles::PlasticAndFatigue, 1_000_000);
    assert!(
        st.damage >= l.params.break_damage,
        "did not break: D = {}",
        st.damage
    );
    let m = l.fatigue.paris_m;
    // The first cycle's Paris increment came on top of its plastic damage, at the cycle's
    // peak stress, which lies between σt0 (1 − D₁) (after the plastic step) and σt0.
    let paris = d1 - d1_seed;
    let top = (1.0 - d1_seed) * rho_t;
    assert!(
        paris <= top && paris >= top * (1.0 - d1_seed).powf(m),
        "{paris} vs {top}"
    );
    let db = l.params.break_damage;
    let expected = ((1.0 - db).powf(1.0 - m) - (1.0 - d1_seed).powf(1.0 - m))
        / ((m - 1.0) * (1.0 - d1_seed) * rho_t);
    assert!(
        (n as f64 / expected - 1.0).abs() < 0.01,
        "{n} vs {expected}"
    );
}
