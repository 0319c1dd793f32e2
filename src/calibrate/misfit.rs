//! Misfits between model and lab data.
//!
//! Monotonic: whole curves. Data and model curves are each averaged over their beams on one
//! strain grid (0 to the median last strain of the data), a curve that ends early keeps its
//! last stress, and the misfit is the RMS stress difference over the grid divided by the peak
//! of the data's mean curve (a relative RMS: 0.05 = 5 %).
//!
//! Fatigue: S–N points in decades of life (a runout only counts if the model fails before
//! it: right-censoring), degradation curves in modulus ratio, combined as
//! √(w_sn·r_sn² + w_deg·r_deg²).

use serde::Serialize;

use crate::scene::lab_data::{DegradationCurve, FlexuralCurve, SnPoint};

/// Points of the strain grid.
pub const GRID_POINTS: usize = 40;

/// Linear interpolation of y(x) at `t` for increasing `x`; holds the end values outside.
pub fn interpolate(x: &[f64], y: &[f64], t: f64) -> f64 {
    match x.iter().position(|&v| v >= t) {
        None => *y.last().unwrap_or(&0.0),
        Some(0) => y[0],
        Some(k) => {
            let (x0, x1) = (x[k - 1], x[k]);
            let w = if x1 > x0 { (t - x0) / (x1 - x0) } else { 1.0 };
            y[k - 1] + w * (y[k] - y[k - 1])
        }
    }
}

/// The strain grid of a data set.
pub fn strain_grid(data: &[FlexuralCurve]) -> Vec<f64> {
    let mut ends: Vec<f64> = data
        .iter()
        .map(|c| *c.strain.last().unwrap_or(&0.0))
        .collect();
    ends.sort_by(f64::total_cmp);
    let end = ends.get(ends.len() / 2).copied().unwrap_or(0.0);
    (0..GRID_POINTS)
        .map(|k| end * k as f64 / (GRID_POINTS - 1) as f64)
        .collect()
}

/// Mean stress of several (strain, stress) curves on `grid`.
pub fn mean_curve(curves: &[(Vec<f64>, Vec<f64>)], grid: &[f64]) -> Vec<f64> {
    grid.iter()
        .map(|&e| {
            curves
                .iter()
                .map(|(x, y)| interpolate(x, y, e))
                .sum::<f64>()
                / curves.len().max(1) as f64
        })
        .collect()
}

/// Relative RMS of `model − data` on a common grid, by the data's peak.
pub fn relative_rms(model: &[f64], data: &[f64]) -> f64 {
    let peak = data.iter().copied().fold(0.0, f64::max);
    if peak <= 0.0 || model.is_empty() {
        return f64::INFINITY;
    }
    let ss: f64 = model.iter().zip(data).map(|(m, d)| (m - d).powi(2)).sum();
    (ss / model.len() as f64).sqrt() / peak
}

/// The factor λ in `range` that minimises Σ (λ·model − data)²: Σ m d / Σ m², clamped to the
/// range (the problem is a convex quadratic in λ). `None` if the range is empty or the model
/// curve is zero.
pub fn best_scale(model: &[f64], data: &[f64], range: (f64, f64)) -> Option<f64> {
    let (lo, hi) = range;
    let mm: f64 = model.iter().map(|m| m * m).sum();
    let admissible = lo <= hi && mm > 0.0;
    if !admissible {
        return None;
    }
    let md: f64 = model.iter().zip(data).map(|(m, d)| m * d).sum();
    Some((md / mm).clamp(lo, hi))
}

/// [`relative_rms`] of `λ·model − data` at the best λ in `range` ([`best_scale`]), with that
/// λ; infinite (and λ NaN) if no λ is admissible.
pub fn scaled_relative_rms(model: &[f64], data: &[f64], range: (f64, f64)) -> (f64, f64) {
    match best_scale(model, data, range) {
        Some(l) => {
            let scaled: Vec<f64> = model.iter().map(|m| l * m).collect();
            (relative_rms(&scaled, data), l)
        }
        None => (f64::INFINITY, f64::NAN),
    }
}

/// Modulus, strength and strain at peak of a flexural curve, by one definition for data
/// and model alike.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveFeatures {
    /// Secant modulus at 40 % of the peak stress on the rising branch (Pa).
    pub modulus: f64,
    /// Peak stress (Pa).
    pub strength: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
}

impl CurveFeatures {
    /// Features of a curve (strain, stress in Pa); `None` if it has no positive peak.
    pub fn of(strain: &[f64], stress: &[f64]) -> Option<Self> {
        let (k, &peak) = stress
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let positive = peak > 0.0;
        if !positive || k == 0 {
            return None;
        }
        // First crossing of 40 % of the peak on the rising branch, by interpolation.
        let level = 0.4 * peak;
        let j = stress[..=k].iter().position(|&s| s >= level)?;
        let eps = if j == 0 {
            strain[0]
        } else {
            interpolate(&stress[j - 1..=j], &strain[j - 1..=j], level)
        };
        (eps > 0.0).then_some(Self {
            modulus: level / eps,
            strength: peak,
            strain_at_peak: strain[k],
        })
    }
}

/// The shape of a flexural curve in four numbers, for telling where a model's curve differs
/// from the lab's ([`ModelForm`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveShape {
    /// Peak stress (Pa).
    pub peak: f64,
    /// Strain at the peak.
    pub strain_at_peak: f64,
    /// Pre-peak non-linearity: 1 − (secant modulus at the peak) / (secant modulus at 40 %
    /// of the peak); 0 for a curve linear up to its peak.
    pub pre_peak_nonlinearity: f64,
    /// Post-peak slope, (σ at 80 % of the peak after it − peak) / (its strain − strain at
    /// peak), over peak / strain at peak (−1: falling as steeply as it rose; 0: a plateau).
    /// Measured to the last point if the curve does not fall to 80 %.
    pub post_peak_slope: f64,
}

impl CurveShape {
    /// The shape of a curve (strain, stress in Pa); `None` without a rising branch.
    pub fn of(strain: &[f64], stress: &[f64]) -> Option<Self> {
        let f = CurveFeatures::of(strain, stress)?;
        let k = stress.iter().position(|&s| s == f.strength)?;
        let secant_peak = f.strength / f.strain_at_peak;
        let after = stress[k..]
            .iter()
            .position(|&s| s <= 0.8 * f.strength)
            .map_or(stress.len() - 1, |j| k + j);
        let slope = if after > k && strain[after] > strain[k] {
            (stress[after] - stress[k]) / (strain[after] - strain[k])
        } else {
            0.0
        };
        Some(Self {
            peak: f.strength,
            strain_at_peak: f.strain_at_peak,
            pre_peak_nonlinearity: 1.0 - secant_peak / f.modulus,
            post_peak_slope: slope / secant_peak,
        })
    }
}

/// Whether the best fit is limited by the model rather than by the data's scatter, and where
/// its curve differs from the lab's.
#[derive(Debug, Clone, Serialize)]
pub struct ModelForm {
    /// `model-form error` when the misfit on fresh packings exceeds twice the misfit
    /// expected from packing scatter alone, else `within scatter`.
    pub verdict: String,
    /// Fresh-packing misfit over the expected misfit.
    pub misfit_ratio: f64,
    /// The lab mean curve's shape.
    pub data: CurveShape,
    /// The calibrated model's shape (fresh packings).
    pub model: CurveShape,
    /// Model peak over the lab's, minus 1.
    pub peak_error: f64,
    /// Model strain at peak over the lab's, minus 1.
    pub strain_at_peak_error: f64,
    /// Model pre-peak non-linearity minus the lab's.
    pub pre_peak_nonlinearity_difference: f64,
    /// Model post-peak slope minus the lab's (both relative to their own peak secant).
    pub post_peak_slope_difference: f64,
}

/// The misfit over the expected one above which the verdict is a model-form error.
pub const MODEL_FORM_FACTOR: f64 = 2.0;

/// [`ModelForm::verdict`] when the fresh-packing misfit exceeds [`MODEL_FORM_FACTOR`] times
/// the expected one.
pub const MODEL_FORM_ERROR: &str = "model-form error";

/// [`ModelForm::verdict`] otherwise.
pub const WITHIN_SCATTER: &str = "within scatter";

impl ModelForm {
    /// The verdict on a fit: the lab's mean curve and the model's (on the same grid), the
    /// misfit on fresh packings and the one expected from packing scatter. `None` without
    /// an expected misfit (a single lab beam) or a rising branch.
    pub fn judge(
        grid: &[f64],
        data: &[f64],
        model: &[f64],
        fresh: f64,
        expected: Option<f64>,
    ) -> Option<Self> {
        let expected = expected.filter(|e| *e > 0.0)?;
        let (d, m) = (CurveShape::of(grid, data)?, CurveShape::of(grid, model)?);
        let ratio = fresh / expected;
        Some(Self {
            verdict: if ratio > MODEL_FORM_FACTOR {
                MODEL_FORM_ERROR.into()
            } else {
                WITHIN_SCATTER.into()
            },
            misfit_ratio: ratio,
            peak_error: m.peak / d.peak - 1.0,
            strain_at_peak_error: m.strain_at_peak / d.strain_at_peak - 1.0,
            pre_peak_nonlinearity_difference: m.pre_peak_nonlinearity - d.pre_peak_nonlinearity,
            post_peak_slope_difference: m.post_peak_slope - d.post_peak_slope,
            data: d,
            model: m,
        })
    }
}

/// The data side of the monotonic misfit, computed once.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MonotonicTarget {
    /// Strain grid.
    pub grid: Vec<f64>,
    /// Mean data stress on the grid (Pa).
    pub mean: Vec<f64>,
    /// RMS of single beams about the data mean, relative to its peak: the beam-to-beam
    /// scatter (sample estimate, n − 1).
    pub beam_scatter: f64,
    /// Number of beams.
    pub beams: usize,
}

impl MonotonicTarget {
    /// Builds the target from the lab curves.
    pub fn new(data: &[FlexuralCurve]) -> Self {
        let grid = strain_grid(data);
        let curves: Vec<_> = data
            .iter()
            .map(|c| (c.strain.clone(), c.stress.clone()))
            .collect();
        let mean = mean_curve(&curves, &grid);
        let n = data.len();
        let beam_scatter = if n > 1 {
            let ss: f64 = curves
                .iter()
                .map(|c| relative_rms(&mean_curve(std::slice::from_ref(c), &grid), &mean).powi(2))
                .sum();
            (ss / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Self {
            grid,
            mean,
            beam_scatter,
            beams: n,
        }
    }

    /// Misfit of model curves (strain, stress in Pa), averaged over the model's packings.
    pub fn misfit(&self, model: &[(Vec<f64>, Vec<f64>)]) -> (f64, Vec<f64>) {
        let m = mean_curve(model, &self.grid);
        (relative_rms(&m, &self.mean), m)
    }

    /// [`Self::misfit`] with the model's stresses times the best λ in `range`; returns the
    /// misfit, the unscaled mean curve and λ.
    pub fn scaled_misfit(
        &self,
        model: &[(Vec<f64>, Vec<f64>)],
        range: (f64, f64),
    ) -> (f64, Vec<f64>, f64) {
        let m = mean_curve(model, &self.grid);
        let (f, l) = scaled_relative_rms(&m, &self.mean, range);
        (f, m, l)
    }
}

/// The stress ratios of the S–N points and degradation curves, increasing, each once.
pub fn tested_stress_ratios(sn: &[SnPoint], degradation: &[(f64, DegradationCurve)]) -> Vec<f64> {
    let mut v: Vec<f64> = sn
        .iter()
        .map(|p| p.stress_ratio)
        .chain(degradation.iter().map(|d| d.0))
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    v
}

/// Cycle caps of the model's runs by stress ratio, for a life cap `factor` (> 1): `factor` ×
/// the longest lab life at that ratio, taken over the S–N failures and the last cycle of the
/// degradation curves; at a ratio where every S–N test is a runout (and no degradation curve
/// is longer), the longest runout, since a model life beyond it fits as well as any. Never
/// above `max_cycles`.
pub fn life_caps(
    sn: &[SnPoint],
    degradation: &[(f64, DegradationCurve)],
    factor: f64,
    max_cycles: f64,
) -> Vec<(f64, f64)> {
    let same = |a: f64, b: f64| (a - b).abs() < 1e-9;
    tested_stress_ratios(sn, degradation)
        .into_iter()
        .map(|sr| {
            let failed = sn
                .iter()
                .filter(|p| same(p.stress_ratio, sr) && !p.runout)
                .map(|p| p.cycles)
                .fold(0.0, f64::max);
            let runout = sn
                .iter()
                .filter(|p| same(p.stress_ratio, sr) && p.runout)
                .map(|p| p.cycles)
                .fold(0.0, f64::max);
            let curves = degradation
                .iter()
                .filter(|d| same(d.0, sr))
                .filter_map(|d| d.1.cycle.last().copied())
                .fold(0.0, f64::max);
            let cap = if failed > 0.0 {
                factor * failed.max(curves)
            } else {
                runout.max(curves)
            };
            (
                sr,
                if cap > 0.0 {
                    cap.min(max_cycles)
                } else {
                    max_cycles
                },
            )
        })
        .collect()
}

/// One model result at a stress ratio.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ModelLife {
    /// Stress ratio, cycles to failure (or reached at the cycle cap) and runout.
    #[serde(flatten)]
    pub life: SnPoint,
    /// (cycle, modulus ratio) record.
    pub degradation: Vec<(f64, f64)>,
}

/// S–N misfit (decades, RMS) of the data points against model lives at the same stress
/// ratios (median log10 N of the model's packings at each ratio).
pub fn sn_misfit(data: &[SnPoint], model: &[ModelLife]) -> Option<f64> {
    let mut ss = 0.0;
    let mut n = 0;
    for p in data {
        let mut logs: Vec<f64> = model
            .iter()
            .filter(|m| (m.life.stress_ratio - p.stress_ratio).abs() < 1e-9)
            .map(|m| m.life.cycles.max(1.0).log10())
            .collect();
        if logs.is_empty() {
            continue;
        }
        logs.sort_by(f64::total_cmp);
        let med = if logs.len() % 2 == 1 {
            logs[logs.len() / 2]
        } else {
            0.5 * (logs[logs.len() / 2 - 1] + logs[logs.len() / 2])
        };
        let d = p.cycles.log10();
        let r = if p.runout {
            (d - med).max(0.0)
        } else {
            med - d
        };
        ss += r * r;
        n += 1;
    }
    (n > 0).then(|| (ss / n as f64).sqrt())
}

/// Degradation misfit (modulus ratio, RMS over all data points): the model's mean ratio
/// over its packings at each data cycle, interpolated in log cycle; a model curve that ends
/// (failure) holds its last ratio.
pub fn degradation_misfit(data: &[(f64, DegradationCurve)], model: &[ModelLife]) -> Option<f64> {
    let mut ss = 0.0;
    let mut n = 0;
    for (sr, curve) in data {
        // Each run's record as (log10 cycle, ratio) columns, built once.
        let runs: Vec<(Vec<f64>, Vec<f64>)> = model
            .iter()
            .filter(|m| (m.life.stress_ratio - sr).abs() < 1e-9 && !m.degradation.is_empty())
            .map(|m| {
                m.degradation
                    .iter()
                    .map(|p| (p.0.max(1.0).log10(), p.1))
                    .unzip()
            })
            .collect();
        if runs.is_empty() {
            continue;
        }
        for (&c, &r) in curve.cycle.iter().zip(&curve.ratio) {
            let m: f64 = runs
                .iter()
                .map(|(x, y)| interpolate(x, y, c.max(1.0).log10()))
                .sum::<f64>()
                / runs.len() as f64;
            ss += (m - r).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (ss / n as f64).sqrt())
}

/// Splits S–N tests into those the fit uses and static failures: tests that failed at or
/// before `static_cycles` broke under the first loads, not by fatigue (their life has no
/// initial modulus to fall from). Runouts are always kept.
pub fn split_static_failures(sn: Vec<SnPoint>, static_cycles: f64) -> (Vec<SnPoint>, Vec<SnPoint>) {
    sn.into_iter()
        .partition(|t| t.runout || t.cycles > static_cycles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shape_tells_a_brittle_curve_from_a_ductile_one() {
        let strain: Vec<f64> = (0..=40).map(|k| k as f64 * 1e-5).collect();
        // Linear to 1 MPa at 1e-4, then down to 0 at 1.5e-4 (brittle) or 4e-4 (ductile).
        let curve = |end: f64| -> Vec<f64> {
            strain
                .iter()
                .map(|&e| {
                    if e <= 1e-4 {
                        1e10 * e
                    } else {
                        (1e6 * (end - e) / (end - 1e-4)).max(0.0)
                    }
                })
                .collect()
        };
        let (brittle, ductile) = (curve(1.5e-4), curve(4e-4));
        let b = CurveShape::of(&strain, &brittle).unwrap();
        let d = CurveShape::of(&strain, &ductile).unwrap();
        assert!(b.pre_peak_nonlinearity.abs() < 1e-12, "{b:?}");
        assert!((b.post_peak_slope + 2.0).abs() < 1e-9, "{b:?}");
        assert!((d.post_peak_slope + 1.0 / 3.0).abs() < 1e-9, "{d:?}");
        let v = ModelForm::judge(&strain, &brittle, &ductile, 0.2, Some(0.05)).unwrap();
        assert_eq!(v.verdict, "model-form error");
        assert!(v.peak_error.abs() < 1e-12 && v.post_peak_slope_difference > 1.5);
        let ok = ModelForm::judge(&strain, &brittle, &brittle, 0.06, Some(0.05)).unwrap();
        assert_eq!(ok.verdict, "within scatter");
        assert!(ModelForm::judge(&strain, &brittle, &brittle, 0.06, None).is_none());
    }

    #[test]
    fn features_of_a_softening_curve() {
        // σ = E ε up to ε = 1e-4 (E = 10 GPa, peak 1 MPa), then falling.
        let strain: Vec<f64> = (0..=30).map(|k| k as f64 * 1e-5).collect();
        let stress: Vec<f64> = strain
            .iter()
            .map(|&e| {
                if e <= 1e-4 {
                    1e10 * e
                } else {
                    1e6 - 2e9 * (e - 1e-4)
                }
            })
            .collect();
        let f = CurveFeatures::of(&strain, &stress).unwrap();
        assert!((f.modulus / 1e10 - 1.0).abs() < 1e-12, "{f:?}");
        assert_eq!((f.strength, f.strain_at_peak), (1e6, strain[10]));
        assert!(CurveFeatures::of(&strain, &vec![0.0; strain.len()]).is_none());
    }

    #[test]
    fn the_best_scale_is_the_least_squares_factor_within_its_range() {
        let model = [1.0, 2.0, 3.0];
        let data = [2.0, 4.0, 6.0];
        assert_eq!(best_scale(&model, &data, (0.1, 10.0)), Some(2.0));
        assert_eq!(best_scale(&model, &data, (0.1, 1.5)), Some(1.5));
        assert_eq!(best_scale(&model, &data, (3.0, 1.0)), None);
        assert_eq!(best_scale(&[0.0; 3], &data, (0.1, 10.0)), None);
        let (f, l) = scaled_relative_rms(&model, &data, (0.1, 10.0));
        assert!(f.abs() < 1e-15 && l == 2.0);
        // Clamped at 1.5: residuals 0.5, 1, 1.5 over the peak 6.
        let (f, _) = scaled_relative_rms(&model, &data, (0.1, 1.5));
        assert!((f - (3.5f64 / 3.0).sqrt() / 6.0).abs() < 1e-12, "{f}");
    }

    #[test]
    fn first_cycle_failures_are_static_and_runouts_stay() {
        let t = |cycles: f64, runout: bool| SnPoint {
            stress_ratio: 0.9,
            cycles,
            runout,
        };
        let (kept, left) = split_static_failures(
            vec![t(344.0, false), t(1.0, false), t(1.0, true), t(2.0, false)],
            1.0,
        );
        assert_eq!(kept, vec![t(344.0, false), t(1.0, true), t(2.0, false)]);
        assert_eq!(left, vec![t(1.0, false)]);
    }

    #[test]
    fn life_caps_follow_the_longest_lab_life_at_each_ratio() {
        let pt = |stress_ratio, cycles, runout| SnPoint {
            stress_ratio,
            cycles,
            runout,
        };
        let sn = [
            pt(0.75, 1e5, true),
            pt(0.75, 1e5, true),
            pt(0.85, 495.0, false),
            pt(0.85, 1183.0, false),
            pt(0.9, 300.0, false),
        ];
        let curve = |last: f64| DegradationCurve {
            file: "d.csv".into(),
            cycle: vec![1.0, last],
            ratio: vec![1.0, 0.9],
        };
        let deg = [(0.75, curve(1e5)), (0.9, curve(2000.0))];
        let caps = life_caps(&sn, &deg, 5.0, 2e5);
        // Runouts only: the longest runout (a longer model life fits as well); failures: the
        // factor times the longest life, a degradation curve included; never above max_cycles.
        assert_eq!(caps, vec![(0.75, 1e5), (0.85, 5915.0), (0.9, 10_000.0)]);
        assert_eq!(life_caps(&sn, &deg, 500.0, 2e5)[1], (0.85, 2e5));
    }

    #[test]
    fn interpolation_holds_the_ends() {
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 10.0, 4.0];
        assert_eq!(interpolate(&x, &y, -1.0), 0.0);
        assert_eq!(interpolate(&x, &y, 0.5), 5.0);
        assert_eq!(interpolate(&x, &y, 1.5), 7.0);
        assert_eq!(interpolate(&x, &y, 3.0), 4.0);
    }

    #[test]
    fn identical_curves_have_no_misfit_and_a_scaled_one_its_scale() {
        let strain: Vec<f64> = (0..50).map(|k| k as f64 * 4e-6).collect();
        let stress: Vec<f64> = strain.iter().map(|e| 5e9 * e * (1.0 - e / 4e-4)).collect();
        let c = FlexuralCurve {
            file: "x".into(),
            strain: strain.clone(),
            stress: stress.clone(),
        };
        let t = MonotonicTarget::new(&[c.clone(), c]);
        assert_eq!(t.beam_scatter, 0.0);
        let (r, _) = t.misfit(&[(strain.clone(), stress.clone())]);
        assert!(r < 1e-12);
        let scaled: Vec<f64> = stress.iter().map(|s| 1.1 * s).collect();
        let (r, _) = t.misfit(&[(strain, scaled)]);
        // RMS of 0.1·σ(ε) over the grid, by the peak.
        let rms =
            (t.mean.iter().map(|s| (0.1 * s).powi(2)).sum::<f64>() / t.mean.len() as f64).sqrt();
        let peak = t.mean.iter().copied().fold(0.0, f64::max);
        assert!((r - rms / peak).abs() < 1e-12);
    }

    #[test]
    fn runouts_are_censored_in_the_sn_misfit() {
        let data = [
            SnPoint {
                stress_ratio: 0.8,
                cycles: 1e4,
                runout: false,
            },
            SnPoint {
                stress_ratio: 0.7,
                cycles: 1e5,
                runout: true,
            },
        ];
        let model = |n7: f64| {
            vec![
                ModelLife {
                    life: SnPoint {
                        stress_ratio: 0.8,
                        cycles: 1e3,
                        runout: false,
                    },
                    degradation: vec![],
                },
                ModelLife {
                    life: SnPoint {
                        stress_ratio: 0.7,
                        cycles: n7,
                        runout: false,
                    },
                    degradation: vec![],
                },
            ]
        };
        // The model outlives the runout: no penalty for that point; 1 decade on the other.
        let r = sn_misfit(&data, &model(1e6)).expect("points");
        assert!((r - (0.5f64).sqrt()).abs() < 1e-12);
        // The model fails 1 decade before the runout count: penalised.
        let r = sn_misfit(&data, &model(1e4)).expect("points");
        assert!((r - 1.0).abs() < 1e-12);
    }
}
