//! Sensitivity of a monotonic curve's shape to every `[material]` field, one at a time.
//!
//! Each field is set below and above the scene's value (a factor of 0.5 and 2 for
//! strengths, stiffnesses and softening lengths; 0.5 and 1.5 for the angles and the bond
//! width ratio; bond bending switched off), every setting runs on the same `samples`
//! packings as the scene itself, and the mean of each packing's curve shape
//! ([`CurveShape`]: peak, strain at peak, pre-peak non-linearity, post-peak slope) is
//! compared with the scene's. The table tells which freedoms of the model move which
//! feature of the curve, so a user whose fit shows a model-form error can see which of them
//! could close the gap.

use rayon::prelude::*;
use serde::Serialize;

use crate::calibrate::misfit::CurveShape;
use crate::ensemble::member_seed;
use crate::error::{Error, Result};
use crate::lab::run_monotonic_scene;
use crate::scene::{MaterialSection, Scene};

/// One change of the material.
#[derive(Debug, Clone, Serialize)]
pub struct Setting {
    /// The `[material]` field.
    pub field: &'static str,
    /// What was done to it (`× 0.5`, `off`, …).
    pub change: String,
}

/// The mean shape of one setting over the packings.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The change (`None`: the scene itself).
    pub setting: Option<Setting>,
    /// Mean shape over the packings.
    pub shape: CurveShape,
    /// Peak over the scene's, minus 1.
    pub peak_change: f64,
    /// Strain at peak over the scene's, minus 1.
    pub strain_at_peak_change: f64,
    /// Pre-peak non-linearity minus the scene's.
    pub nonlinearity_change: f64,
    /// Post-peak slope minus the scene's.
    pub post_peak_slope_change: f64,
}

/// A sensitivity study: the scene's row first, then one per setting.
#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    /// Packings per setting.
    pub samples: usize,
    /// DEM runs the study made (settings × packings).
    pub runs: usize,
    /// Wall time of the study (s).
    pub wall_s: f64,
    /// The rows.
    pub rows: Vec<Row>,
    /// Changes the material rules refuse at this scene, with why.
    pub left_out: Vec<(Setting, String)>,
}

type Apply = fn(&mut MaterialSection, f64);

/// Every change studied: field, factor (NaN: switch off) and how to apply it.
fn changes() -> Vec<(&'static str, f64, Apply)> {
    let mut v: Vec<(&'static str, f64, Apply)> = Vec::new();
    let fields: [(&'static str, [f64; 2], Apply); 10] = [
        ("contact_modulus_gpa", [0.5, 2.0], |m, k| {
            m.contact_modulus_gpa *= k
        }),
        ("stiffness_ratio", [0.5, 2.0], |m, k| m.stiffness_ratio *= k),
        ("tensile_strength_kpa", [0.5, 2.0], |m, k| {
            m.tensile_strength_kpa *= k
        }),
        ("cohesion_kpa", [0.5, 2.0], |m, k| m.cohesion_kpa *= k),
        ("softening_normal_mm", [0.5, 2.0], |m, k| {
            m.softening_normal_mm *= k
        }),
        ("softening_shear_mm", [0.5, 2.0], |m, k| {
            m.softening_shear_mm *= k
        }),
        ("friction_angle_deg", [0.5, 1.5], |m, k| {
            m.friction_angle_deg *= k
        }),
        ("dilation_angle_deg", [0.5, 1.5], |m, k| {
            m.dilation_angle_deg *= k
        }),
        ("bond_width_ratio", [0.5, 1.5], |m, k| {
            m.bond_width_ratio *= k
        }),
        ("bond_bending", [f64::NAN, f64::NAN], |m, _| {
            m.bond_bending = false
        }),
    ];
    for (name, factors, apply) in fields {
        if factors[0].is_nan() {
            v.push((name, f64::NAN, apply));
        } else {
            for k in factors {
                v.push((name, k, apply));
            }
        }
    }
    v
}

/// The curve shape of one run of `scene` at packing `k` of the study.
fn shape_of(scene: &Scene, k: usize) -> Result<CurveShape> {
    let seed = member_seed(scene.file.specimen.seed, k);
    let run = run_monotonic_scene(&scene.clone().with_seed(seed), &mut |_| {})?;
    let dims = run.rig.dims();
    let c = &run.result.curve;
    let strain: Vec<f64> = c
        .iter()
        .map(|p| dims.flexural_strain(p.deflection))
        .collect();
    let stress: Vec<f64> = c.iter().map(|p| dims.flexural_stress(p.load)).collect();
    CurveShape::of(&strain, &stress)
        .ok_or_else(|| Error::Search("a sensitivity run with no rising branch".into()))
}

/// The mean of each feature over the packings of one setting.
fn mean_shape(shapes: &[CurveShape]) -> CurveShape {
    let n = shapes.len().max(1) as f64;
    let mean = |f: fn(&CurveShape) -> f64| shapes.iter().map(f).sum::<f64>() / n;
    CurveShape {
        peak: mean(|s| s.peak),
        strain_at_peak: mean(|s| s.strain_at_peak),
        pre_peak_nonlinearity: mean(|s| s.pre_peak_nonlinearity),
        post_peak_slope: mean(|s| s.post_peak_slope),
    }
}

/// Runs the study: every run of every setting in one batch across the worker threads (the
/// same cost per run as a calibration's search); `each` is told of every row, in order,
/// once the batch is done.
pub fn sensitivity(
    scene: &Scene,
    samples: usize,
    each: &mut dyn FnMut(&Row),
) -> Result<Sensitivity> {
    let start = std::time::Instant::now();
    let mut settings: Vec<(Option<Setting>, Scene)> = vec![(None, scene.clone())];
    let mut left_out = Vec::new();
    for (field, k, apply) in changes() {
        let mut s = scene.clone();
        apply(&mut s.file.material, k);
        let change = if k.is_nan() {
            "off".to_string()
        } else {
            format!("× {k}")
        };
        // A change the material rules refuse (e.g. C0 ≤ σt0·tan φ) is left out, not fatal.
        match crate::scene::material_params(&s.file.material) {
            Err(why) => left_out.push((Setting { field, change }, why)),
            Ok(_) => settings.push((Some(Setting { field, change }), s)),
        }
    }
    let jobs: Vec<(usize, usize)> = (0..settings.len())
        .flat_map(|i| (0..samples).map(move |k| (i, k)))
        .collect();
    let shapes: Vec<Result<CurveShape>> = jobs
        .par_iter()
        .map(|&(i, k)| shape_of(&settings[i].1, k))
        .collect();
    let shapes = shapes.into_iter().collect::<Result<Vec<_>>>()?;
    let means: Vec<CurveShape> = shapes.chunks(samples.max(1)).map(mean_shape).collect();
    let base = means
        .first()
        .copied()
        .ok_or_else(|| Error::internal("a sensitivity study without the scene's own row"))?;
    let mut rows = Vec::with_capacity(settings.len());
    for ((setting, _), shape) in settings.into_iter().zip(means) {
        let r = Row {
            setting,
            peak_change: shape.peak / base.peak - 1.0,
            strain_at_peak_change: shape.strain_at_peak / base.strain_at_peak - 1.0,
            nonlinearity_change: shape.pre_peak_nonlinearity - base.pre_peak_nonlinearity,
            post_peak_slope_change: shape.post_peak_slope - base.post_peak_slope,
            shape,
        };
        each(&r);
        rows.push(r);
    }
    Ok(Sensitivity {
        samples,
        runs: jobs.len(),
        wall_s: start.elapsed().as_secs_f64(),
        rows,
        left_out,
    })
}
