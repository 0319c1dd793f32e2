//! Fidelity studies: error against run time of a numerical knob.
//!
//! Monotonic knobs: the time-step factor, the loading rate, the damping coefficient, the
//! particle resolution and selective mass scaling. Each setting runs the scene with that one
//! knob changed; its error is measured against a reference run (the finest setting), which the
//! caller may supply from a cache because it is the expensive one. The resolution knob
//! changes the packing, so single runs would compare microstructures rather than resolutions:
//! it runs a small ensemble per level and reports the difference of ensemble means with its
//! standard error. The stress-scale knobs check the invariance the calibration relies on:
//! E0, σt0 and C0 (and every stiffness that follows E0) times λ leave the displacement
//! response unchanged and scale every stress by λ, so their outcomes are divided by λ before
//! they are compared. With the disc density unchanged, times scale by 1/√λ (wave speeds by
//! √λ): at the same dimensionless loading rate (roller speed × √λ, ramp ÷ √λ) the explicit
//! run takes the same steps with forces × λ, equal to round-off; at the same roller speed it
//! differs by the loading-rate error. The cycle-jump study of cyclic scenes is in
//! [`cycle_jump`].

pub mod cycle_jump;
pub mod sensitivity;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ensemble::member_seed;
use crate::error::{Error, Result};
use crate::lab::run_monotonic_scene;
use crate::scene::{Scene, TestSection};

/// A monotonic fidelity knob.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MonotonicKnob {
    /// `numerics.time_step_factor`.
    TimeStep,
    /// Roller speed, as a multiple of the scene's.
    LoadingRate,
    /// `numerics.damping`.
    Damping,
    /// `specimen.filler_diameter_mm` (the smallest disc size).
    Resolution,
    /// `numerics.mass_floor_diameter_mm` (selective mass scaling of the small discs).
    MassFloor,
    /// Stress scale λ at the same dimensionless loading rate: `contact_modulus_gpa`,
    /// `tensile_strength_kpa` and `cohesion_kpa` times λ, the roller speed times √λ and the
    /// ramp time divided by √λ; stresses are compared divided by λ.
    StressScale,
    /// Stress scale λ at the scene's roller speed and ramp (the physical test of a stiffer or
    /// softer material of the same density); stresses compared divided by λ.
    StressScaleFixedSpeed,
}

impl MonotonicKnob {
    /// Settings studied by default, and the reference setting.
    pub fn defaults(self) -> (Vec<f64>, f64) {
        match self {
            Self::TimeStep => (vec![0.9, 0.7, 0.5, 0.25], 0.1),
            Self::LoadingRate => (vec![4.0, 2.0, 1.0, 0.5], 0.25),
            // The reference of the damping study is the scene's own damping at a quarter of
            // its roller speed: the quasi-static answer that every damping value should give.
            Self::Damping => (vec![0.3, 0.5, 0.7, 0.9], f64::NAN),
            Self::Resolution => (vec![4.0, 3.0], 2.0),
            // The reference is the unscaled beam.
            Self::MassFloor => (vec![1.5, 2.0, 3.0, 4.0], 0.0),
            Self::StressScale | Self::StressScaleFixedSpeed => (vec![0.1, 10.0], 1.0),
        }
    }

    /// Name of the setting column.
    pub fn setting_name(self) -> &'static str {
        match self {
            Self::TimeStep => "time_step_factor",
            Self::LoadingRate => "roller_speed_multiplier",
            Self::Damping => "damping",
            Self::Resolution => "filler_diameter_mm",
            Self::MassFloor => "mass_floor_diameter_mm",
            Self::StressScale => "stress_scale",
            Self::StressScaleFixedSpeed => "stress_scale_fixed_speed",
        }
    }

    /// The scene with the knob set to `v` (NaN: the damping reference).
    pub fn apply(self, scene: &Scene, v: f64) -> Scene {
        let mut s = scene.clone();
        let speed = |s: &mut Scene, k: f64| {
            if let TestSection::Monotonic(t) = &mut s.file.test {
                t.roller_speed_mm_s *= k;
            }
        };
        match self {
            Self::TimeStep => s.file.numerics.time_step_factor = v,
            Self::LoadingRate => speed(&mut s, v),
            Self::Damping if v.is_nan() => speed(&mut s, 0.25),
            Self::Damping => s.file.numerics.damping = v,
            Self::Resolution => s.file.specimen.filler_diameter_mm = v,
            Self::MassFloor => s.file.numerics.mass_floor_diameter_mm = v,
            Self::StressScale | Self::StressScaleFixedSpeed => {
                let m = &mut s.file.material;
                m.contact_modulus_gpa *= v;
                m.tensile_strength_kpa *= v;
                m.cohesion_kpa *= v;
                if self == Self::StressScale
                    && let TestSection::Monotonic(t) = &mut s.file.test
                {
                    t.roller_speed_mm_s *= v.sqrt();
                    t.ramp_ms /= v.sqrt();
                }
            }
        }
        s
    }

    /// The factor an outcome's stresses are divided by before they are compared: λ for the
    /// stress scale, 1 otherwise.
    pub fn stress_divisor(self, v: f64) -> f64 {
        match self {
            Self::StressScale | Self::StressScaleFixedSpeed => v,
            _ => 1.0,
        }
    }
}

/// The outputs of one setting (means over members for the resolution knob).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Outcome {
    /// The setting.
    pub setting: f64,
    /// Wall time of one run (s); the mean per member for the resolution knob.
    pub wall_s: f64,
    /// Flexural strength (MPa), with its standard error (0 for a single run).
    pub strength: (f64, f64),
    /// Flexural modulus (MPa), with its standard error.
    pub modulus: (f64, f64),
    /// Strain at peak, with its standard error.
    pub strain: (f64, f64),
    /// Flexural stress–strain curve (strain, stress MPa) of the first member.
    pub curve: Vec<(f64, f64)>,
    /// Discs (mean).
    pub discs: f64,
    /// Members of a resolution level whose packing or run failed, left out of the means.
    #[serde(default)]
    pub left_out: Vec<String>,
}

/// Runs the scene at setting `v`: one run, or `samples` members for the resolution knob.
pub fn outcome(knob: MonotonicKnob, scene: &Scene, v: f64, samples: usize) -> Result<Outcome> {
    let s = knob.apply(scene, v);
    let n = if knob == MonotonicKnob::Resolution {
        samples.max(2)
    } else {
        1
    };
    let base = s.file.specimen.seed;
    let runs: Vec<Result<crate::lab::MonotonicRun>> = (0..n)
        .into_par_iter()
        .map(|k| {
            let sc = if n > 1 {
                s.clone().with_seed(member_seed(base, k))
            } else {
                s.clone()
            };
            run_monotonic_scene(&sc, &mut |_| {})
        })
        .collect();
    // A member whose packing or run failed is left out (and reported), as in ensembles; a
    // single run's failure is the study's.
    let mut ok = Vec::new();
    let mut first_err = None;
    let mut left_out = Vec::new();
    for r in runs {
        match r {
            Ok(r) => ok.push(r),
            Err(e) => {
                left_out.push(e.to_string());
                first_err.get_or_insert(e);
            }
        }
    }
    if ok.is_empty() {
        return Err(first_err.unwrap_or_else(|| Error::internal("a study setting with no runs")));
    }
    let runs = ok;
    let stat = |f: &dyn Fn(&crate::lab::MonotonicRun) -> f64| -> (f64, f64) {
        let v: Vec<f64> = runs.iter().map(f).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        if v.len() < 2 {
            return (m, 0.0);
        }
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (m, (var / v.len() as f64).sqrt())
    };
    let first = runs
        .first()
        .ok_or_else(|| Error::internal("a study setting with no runs"))?;
    let dims = first.rig.dims();
    let k = knob.stress_divisor(v);
    let scaled = |(m, se): (f64, f64)| (m / k, se / k);
    Ok(Outcome {
        setting: v,
        wall_s: stat(&|r| r.summary.wall_s).0,
        strength: scaled(stat(&|r| r.summary.flexural_strength_mpa)),
        modulus: scaled(stat(&|r| r.summary.flexural_modulus_mpa)),
        strain: stat(&|r| r.summary.strain_at_peak),
        curve: first
            .result
            .curve
            .iter()
            .map(|c| {
                (
                    dims.flexural_strain(c.deflection),
                    dims.flexural_stress(c.load) * 1e-6 / k,
                )
            })
            .collect(),
        discs: stat(&|r| r.summary.particles as f64).0,
        left_out,
    })
}

/// Errors of one setting against the reference.
#[derive(Debug, Clone, Copy)]
pub struct Errors {
    /// Relative errors of strength, modulus and strain at peak.
    pub rel: [f64; 3],
    /// Their standard errors (resolution knob; 0 otherwise).
    pub se: [f64; 3],
    /// RMS difference of the stress–strain curves over the reference's strain range, relative
    /// to the reference strength.
    pub curve: f64,
}

/// Errors of `o` against `r`.
pub fn errors(o: &Outcome, r: &Outcome) -> Errors {
    let rel = |a: (f64, f64), b: (f64, f64)| {
        let e = (a.0 / b.0 - 1.0).abs();
        let se = (a.1 * a.1 + b.1 * b.1).sqrt() / b.0.abs();
        (e, se)
    };
    let (s, m, e) = (
        rel(o.strength, r.strength),
        rel(o.modulus, r.modulus),
        rel(o.strain, r.strain),
    );
    Errors {
        rel: [s.0, m.0, e.0],
        se: [s.1, m.1, e.1],
        curve: curve_error(&o.curve, &r.curve, r.strength.0),
    }
}

/// RMS of σ_o(ε) − σ_r(ε) at the reference's points, over the strain range both curves
/// cover, divided by `scale`.
pub fn curve_error(o: &[(f64, f64)], r: &[(f64, f64)], scale: f64) -> f64 {
    let hi = o.last().map_or(0.0, |p| p.0);
    let mut sq = 0.0;
    let mut n = 0usize;
    for &(eps, sig) in r.iter().filter(|p| p.0 <= hi && p.0 >= 0.0) {
        if let Some(v) = interpolate(o, eps) {
            sq += (v - sig).powi(2);
            n += 1;
        }
    }
    if n == 0 {
        return f64::NAN;
    }
    (sq / n as f64).sqrt() / scale.abs()
}

/// Linear interpolation of y at x on a curve sorted by x (first crossing).
fn interpolate(c: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = c.iter().position(|p| p.0 >= x)?;
    if k == 0 {
        return Some(c[0].1);
    }
    let (a, b) = (c[k - 1], c[k]);
    let t = if b.0 > a.0 {
        (x - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(a.1 + t * (b.1 - a.1))
}

/// A monotonic study: the reference and each setting with its errors.
#[derive(Debug, Clone)]
pub struct MonotonicStudy {
    /// The knob.
    pub knob: MonotonicKnob,
    /// The reference run.
    pub reference: Outcome,
    /// Each setting, in the order given, with its errors against the reference.
    pub rows: Vec<(Outcome, Errors)>,
    /// Whether each setting is on the Pareto front of (wall time, worst error).
    pub front: Vec<bool>,
}

impl Errors {
    /// The largest of the errors (strength, modulus, strain at peak, curve).
    pub fn worst(&self) -> f64 {
        self.rel.iter().cloned().fold(self.curve, f64::max)
    }
}

/// Runs every setting of `knob` against `reference` (an [`outcome`] of the reference
/// setting); `each` is told of every finished setting.
pub fn monotonic_study(
    knob: MonotonicKnob,
    scene: &Scene,
    settings: &[f64],
    samples: usize,
    reference: Outcome,
    each: &mut dyn FnMut(&Outcome, &Errors),
) -> Result<MonotonicStudy> {
    let mut rows = Vec::with_capacity(settings.len());
    for &v in settings {
        let o = outcome(knob, scene, v, samples)?;
        let e = errors(&o, &reference);
        each(&o, &e);
        rows.push((o, e));
    }
    let worst: Vec<(f64, f64)> = rows.iter().map(|(o, e)| (o.wall_s, e.worst())).collect();
    Ok(MonotonicStudy {
        knob,
        reference,
        front: pareto(&worst),
        rows,
    })
}

/// Indices of the settings on the Pareto front of (wall time, error): no other setting is
/// both faster and more accurate.
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(w, e)| {
            !points
                .iter()
                .any(|&(w2, e2)| w2 <= w && e2 <= e && (w2 < w || e2 < e))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_and_curve_error() {
        let front = pareto(&[(1.0, 0.5), (2.0, 0.1), (3.0, 0.2), (4.0, 0.01)]);
        assert_eq!(front, vec![true, true, false, true]);
        let r = [(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)];
        let o = [(0.0, 0.0), (2.0, 2.2)];
        // o at the reference points: 0, 1.1, 2.2 → RMS of (0, 0.1, 0.2) / 2.
        let e = curve_error(&o, &r, 2.0);
        assert!((e - (0.05f64 / 3.0).sqrt() / 2.0).abs() < 1e-12, "{e}");
    }
}
