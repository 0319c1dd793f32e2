//! The scene loader's rules: every numeric field range-checked, and the few rules that tie
//! fields together. Errors name the file, the line where known, the field, its value and the
//! allowed range.

use super::file::{SceneFile, TestSection};
use super::text::find_line;
use crate::error::InputError;

struct Checker<'a> {
    text: &'a str,
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, section: &str, key: &str, value: String, allowed: &str) -> InputError {
        InputError {
            file: self.file.to_string(),
            line: find_line(self.text, section, key),
            field: format!("{section}.{key}"),
            value,
            allowed: allowed.to_string(),
        }
    }

    /// Open interval (lo, hi); `hi = INFINITY` for "> lo".
    fn open(&self, section: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), InputError> {
        if v.is_finite() && v > lo && v < hi {
            return Ok(());
        }
        let allowed = if hi.is_infinite() {
            format!("must be > {lo}")
        } else {
            format!("must be in ({lo}, {hi})")
        };
        Err(self.err(section, key, format!("{v:?}"), &allowed))
    }

    /// Closed interval [lo, hi].
    fn closed(&self, section: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), InputError> {
        if v.is_finite() && v >= lo && v <= hi {
            return Ok(());
        }
        Err(self.err(
            section,
            key,
            format!("{v:?}"),
            &format!("must be in [{lo}, {hi}]"),
        ))
    }

    /// Half-open interval [lo, hi).
    fn from(&self, section: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), InputError> {
        if v.is_finite() && v >= lo && v < hi {
            return Ok(());
        }
        Err(self.err(
            section,
            key,
            format!("{v:?}"),
            &format!("must be in [{lo}, {hi})"),
        ))
    }
}

/// Most worker threads a scene or command accepts (0 = all cores).
pub const MAX_THREADS: usize = 1024;

/// Most load cycles a cyclic test may run.
pub const MAX_CYCLES: f64 = 1e9;

/// Most time steps between two records (the step budget of one test).
const MAX_STEPS_U64: u64 = 2_000_000_000;

/// Most discs a specimen may have: an upper estimate beyond this (a filler far finer than
/// the beam) is refused at load rather than left to exhaust memory while packing.
pub const MAX_DISCS: f64 = 2.0e6;

/// Checks a scene that was built or edited in memory against the loader's rules (errors name
/// the field, without a line).
pub fn validate_file(f: &SceneFile, file: &str) -> Result<(), InputError> {
    validate(f, "", file)
}

pub(super) fn validate(f: &SceneFile, text: &str, file: &str) -> Result<(), InputError> {
    let c = Checker { text, file };
    specimen(&c, f)?;
    material(&c, f)?;
    test(&c, f)?;
    numerics(&c, f)
}

/// `[specimen]`: sizes, porosity, tolerances, and at most [`MAX_DISCS`] discs.
fn specimen(c: &Checker, f: &SceneFile) -> Result<(), InputError> {
    let s = &f.specimen;
    let inf = f64::INFINITY;
    c.open("specimen", "length_mm", s.length_mm, 0.0, inf)?;
    c.open("specimen", "depth_mm", s.depth_mm, 0.0, inf)?;
    c.open("specimen", "thickness_mm", s.thickness_mm, 0.0, inf)?;
    c.open(
        "specimen",
        "filler_diameter_mm",
        s.filler_diameter_mm,
        0.0,
        inf,
    )?;
    c.open("specimen", "max_diameter_mm", s.max_diameter_mm, 0.0, inf)?;
    if s.max_diameter_mm < s.filler_diameter_mm {
        return Err(c.err(
            "specimen",
            "max_diameter_mm",
            format!("{}", s.max_diameter_mm),
            &format!("must be ≥ filler_diameter_mm = {}", s.filler_diameter_mm),
        ));
    }
    if s.max_diameter_mm > 0.5 * s.depth_mm.min(s.length_mm) {
        return Err(c.err(
            "specimen",
            "max_diameter_mm",
            format!("{}", s.max_diameter_mm),
            &format!("must be ≤ half the beam depth ({} mm)", 0.5 * s.depth_mm),
        ));
    }
    c.open("specimen", "porosity", s.porosity, 0.0, 0.5)?;
    // Every disc is at least the filler: the solid area over a filler disc's bounds the count.
    let discs = (1.0 - s.porosity) * s.length_mm * s.depth_mm
        / (0.25 * std::f64::consts::PI * s.filler_diameter_mm.powi(2));
    if discs > MAX_DISCS {
        return Err(c.err(
            "specimen",
            "filler_diameter_mm",
            format!("{}", s.filler_diameter_mm),
            &format!(
                "gives up to {discs:.2e} discs in this beam; at most {MAX_DISCS:.0e} are \
                 allowed (a filler diameter ≥ {:.3} mm)",
                ((1.0 - s.porosity) * s.length_mm * s.depth_mm
                    / (0.25 * std::f64::consts::PI * MAX_DISCS))
                    .sqrt()
            ),
        ));
    }
    c.open(
        "specimen",
        "overlap_tolerance",
        s.overlap_tolerance,
        0.0,
        0.2,
    )?;
    c.open("specimen", "bond_gap_ratio", s.bond_gap_ratio, 0.0, 1.0)?;

    Ok(())
}

/// `[material]`: every contact parameter, and C0 > σt0 tanφ.
fn material(c: &Checker, f: &SceneFile) -> Result<(), InputError> {
    let inf = f64::INFINITY;
    let m = &f.material;
    c.open(
        "material",
        "contact_modulus_gpa",
        m.contact_modulus_gpa,
        0.0,
        inf,
    )?;
    c.open("material", "stiffness_ratio", m.stiffness_ratio, 0.0, inf)?;
    c.open(
        "material",
        "tensile_strength_kpa",
        m.tensile_strength_kpa,
        0.0,
        inf,
    )?;
    c.open("material", "cohesion_kpa", m.cohesion_kpa, 0.0, inf)?;
    c.open(
        "material",
        "softening_normal_mm",
        m.softening_normal_mm,
        0.0,
        inf,
    )?;
    c.open(
        "material",
        "softening_shear_mm",
        m.softening_shear_mm,
        0.0,
        inf,
    )?;
    c.from(
        "material",
        "friction_angle_deg",
        m.friction_angle_deg,
        0.0,
        90.0,
    )?;
    c.open(
        "material",
        "dilation_angle_deg",
        m.dilation_angle_deg,
        0.0,
        90.0,
    )?;
    c.open(
        "material",
        "bulk_density_kg_m3",
        m.bulk_density_kg_m3,
        0.0,
        inf,
    )?;
    c.open("material", "bond_width_ratio", m.bond_width_ratio, 0.0, inf)?;
    let limit = m.tensile_strength_kpa * m.friction_angle_deg.to_radians().tan();
    if m.cohesion_kpa <= limit {
        return Err(c.err(
            "material",
            "cohesion_kpa",
            format!("{}", m.cohesion_kpa),
            &format!("must exceed tensile_strength_kpa × tan(friction_angle_deg) = {limit:.4}"),
        ));
    }

    Ok(())
}

/// `[test]` (and `[fatigue]` for a cyclic test).
fn test(c: &Checker, f: &SceneFile) -> Result<(), InputError> {
    let (inf, s, file) = (f64::INFINITY, &f.specimen, c.file);
    match &f.test {
        TestSection::Cyclic(t) => {
            let sec = "test";
            c.open(sec, "span_mm", t.span_mm, 0.0, s.length_mm)?;
            c.open(sec, "loading_span_mm", t.loading_span_mm, 0.0, t.span_mm)?;
            c.open(sec, "roller_radius_mm", t.roller_radius_mm, 0.0, inf)?;
            c.open(sec, "stress_ratio", t.stress_ratio, 0.0, 1.2 + 1e-12)?;
            if let Some(p) = t.ultimate_load_n {
                c.open(sec, "ultimate_load_n", p, 0.0, inf)?;
            }
            c.open(
                sec,
                "ultimate_roller_speed_mm_s",
                t.ultimate_roller_speed_mm_s,
                0.0,
                inf,
            )?;
            c.from(sec, "min_load_ratio", t.min_load_ratio, 0.0, 1.0)?;
            c.open(sec, "period_ms", t.period_ms, 0.0, inf)?;
            // 10⁹ cycles: three decades past the longest fatigue lives the practice tests.
            c.open(sec, "max_cycles", t.max_cycles, 0.0, MAX_CYCLES + 1.0)?;
            if t.warmup_cycles > 1000 {
                return Err(c.err(
                    sec,
                    "warmup_cycles",
                    t.warmup_cycles.to_string(),
                    "0 to 1000",
                ));
            }
            c.from(sec, "jump_damage", t.jump_damage, 0.0, 1.0)?;
            c.from(sec, "max_jump", t.max_jump, 1.0, inf)?;
            c.from(sec, "jump_crossing_slack", t.jump_crossing_slack, 0.0, 10.0)?;
            c.open(
                sec,
                "failure_modulus_ratio",
                t.failure_modulus_ratio,
                0.0,
                1.0,
            )?;
            c.open(
                sec,
                "collapse_deflection_factor",
                t.collapse_deflection_factor,
                1.0,
                inf,
            )?;
            match &f.fatigue {
                None => {
                    return Err(InputError {
                        file: file.to_string(),
                        line: None,
                        field: "fatigue".into(),
                        value: "missing".into(),
                        allowed:
                            "a cyclic scene needs a [fatigue] section (paris_c, paris_m, omega)"
                                .into(),
                    });
                }
                Some(fs) => {
                    c.from("fatigue", "paris_c", fs.paris_c, 0.0, inf)?;
                    c.open("fatigue", "paris_m", fs.paris_m, 0.0, inf)?;
                    c.open("fatigue", "omega", fs.omega, 0.0, 1.0)?;
                    c.open("fatigue", "initial_crack", fs.initial_crack, 0.0, 1.0)?;
                    c.closed(
                        "fatigue",
                        "transition_damage",
                        fs.transition_damage,
                        0.0,
                        1.0,
                    )?;
                }
            }
        }
        TestSection::Monotonic(t) => {
            let sec = "test";
            c.open(sec, "span_mm", t.span_mm, 0.0, s.length_mm)?;
            c.open(sec, "loading_span_mm", t.loading_span_mm, 0.0, t.span_mm)?;
            c.open(sec, "roller_radius_mm", t.roller_radius_mm, 0.0, inf)?;
            c.open(sec, "roller_speed_mm_s", t.roller_speed_mm_s, 0.0, inf)?;
            c.from(sec, "ramp_ms", t.ramp_ms, 0.0, inf)?;
            c.open(sec, "stop_load_ratio", t.stop_load_ratio, 0.0, 1.0)?;
            c.open(sec, "max_deflection_mm", t.max_deflection_mm, 0.0, inf)?;
        }
    }

    Ok(())
}

/// `[numerics]`.
fn numerics(c: &Checker, f: &SceneFile) -> Result<(), InputError> {
    let (inf, s) = (f64::INFINITY, &f.specimen);
    let n = &f.numerics;
    // 1: the estimated critical step (an upper estimate of the highest frequency, so the
    // leapfrog scheme is stable up to it); beyond it the scheme may diverge.
    c.open(
        "numerics",
        "time_step_factor",
        n.time_step_factor,
        0.0,
        1.0 + 1e-12,
    )?;
    if n.threads > MAX_THREADS {
        return Err(c.err(
            "numerics",
            "threads",
            n.threads.to_string(),
            &format!("0 (all cores) to {MAX_THREADS} worker threads"),
        ));
    }
    c.from("numerics", "damping", n.damping, 0.0, 1.0)?;
    c.open("numerics", "density_scale", n.density_scale, 0.0, inf)?;
    c.from(
        "numerics",
        "mass_floor_diameter_mm",
        n.mass_floor_diameter_mm,
        0.0,
        s.max_diameter_mm,
    )?;
    if n.record_every == 0 || n.record_every > MAX_STEPS_U64 {
        return Err(c.err(
            "numerics",
            "record_every",
            n.record_every.to_string(),
            &format!("1 to {MAX_STEPS_U64} (and at most a twentieth of the test's steps, checked once the beam is packed)"),
        ));
    }
    if !(1..=1000).contains(&n.static_increments) {
        return Err(c.err(
            "numerics",
            "static_increments",
            n.static_increments.to_string(),
            "1 to 1000",
        ));
    }
    c.open("numerics", "static_tolerance", n.static_tolerance, 0.0, 0.1)?;
    c.open(
        "numerics",
        "static_monotonic_tolerance",
        n.static_monotonic_tolerance,
        0.0,
        0.1,
    )?;
    Ok(())
}
