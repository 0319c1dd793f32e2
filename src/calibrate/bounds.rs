//! Bounds from the data: stage-1 parameters E0, σt0 and C0 may leave out `lower` and
//! `upper`, and the tool places their range around a starting value derived from the lab
//! curves and one reference DEM run.
//!
//! The reference run is the stage-1 scene at its own material on the first calibration
//! packing. By the stress-scale invariance ([`super::scale`]) a material with E0, σt0 and
//! C0 all times λ has the same curve with stresses times λ, so the modulus fixes the stress
//! scale: E0 starts at E0_scene · E_data / E_model. At a fixed E0 the strength of a beam of
//! brittle bonds grows about in proportion to its bond strengths, so σt0 and C0 start at
//! their scene values times S_data / S_model. Each range is [start / 3, 3 · start] on a log
//! scale ([`RANGE_FACTOR`]). The strain at peak follows from these two (ε ≈ S / E) and is
//! reported beside them. A calibrated value on such a bound is reported as on it, with the
//! advice to widen it.

use super::campaign::Campaign;
use super::database::{Evaluation, RunStore, key};
use super::misfit::{CurveFeatures, MonotonicTarget};
use super::params::{DerivedBounds, Scale, is_unset};
use crate::error::{Error, Result};

/// A derived range is [start / RANGE_FACTOR, start · RANGE_FACTOR].
pub const RANGE_FACTOR: f64 = 3.0;

/// The fields whose bounds may come from the data.
pub const DERIVABLE: [&str; 3] = [
    "contact_modulus_gpa",
    "tensile_strength_kpa",
    "cohesion_kpa",
];

/// Fills in the bounds that stage 1 leaves out, from the data and a reference run (recorded
/// in `db` and reused from it); `None` if every bound is given. Call before
/// [`super::run_campaign`].
pub fn resolve(c: &mut Campaign, db: &dyn RunStore) -> Result<Option<DerivedBounds>> {
    let out = derive(c, db)?;
    if out.is_some() {
        c.derived_bounds = out.clone();
    }
    Ok(out)
}

fn derive(c: &mut Campaign, db: &dyn RunStore) -> Result<Option<DerivedBounds>> {
    if !c
        .file
        .monotonic
        .parameters
        .iter()
        .any(|p| is_unset(p.lower, p.upper))
    {
        return Ok(None);
    }
    let target = MonotonicTarget::new(&c.curves);
    let data = CurveFeatures::of(&target.grid, &target.mean).ok_or_else(|| {
        Error::Search("the lab curves' mean has no rising branch to derive bounds from".into())
    })?;
    let reference = reference_run(c, db)?;
    let m = &c.monotonic_scene.file.material;
    let mut derived = Vec::new();
    for p in c.file.monotonic.parameters.iter_mut() {
        if !is_unset(p.lower, p.upper) {
            continue;
        }
        let start = match p.name.as_str() {
            "contact_modulus_gpa" => m.contact_modulus_gpa * data.modulus / reference.modulus,
            "tensile_strength_kpa" => m.tensile_strength_kpa * data.strength / reference.strength,
            "cohesion_kpa" => m.cohesion_kpa * data.strength / reference.strength,
            other => {
                return Err(Error::internal(format!(
                    "bounds of {other} left out past the campaign check"
                )));
            }
        };
        p.lower = start / RANGE_FACTOR;
        p.upper = start * RANGE_FACTOR;
        p.scale = Scale::Log;
        derived.push((p.name.clone(), start, p.lower, p.upper));
    }
    Ok(Some(DerivedBounds {
        data,
        reference_run: reference,
        parameters: derived,
    }))
}

/// The reference run's features: from the store, or one monotonic DEM run of the stage-1
/// scene on the first calibration packing.
fn reference_run(c: &Campaign, db: &dyn RunStore) -> Result<CurveFeatures> {
    let seed = super::calibration_seeds(c.file.seed, 1, 1)[0];
    let fidelity = super::fidelity_label(c);
    let context = format!(
        "{} {:?}",
        crate::solver::model_revision_tag(),
        c.monotonic_scene.file.material
    );
    let k = key("bounds_reference", &[], &[seed], &fidelity, &context);
    let from = |f: &[(String, f64)]| -> Option<CurveFeatures> {
        let get = |n: &str| f.iter().find(|(k, _)| k == n).map(|(_, v)| *v);
        Some(CurveFeatures {
            modulus: get("modulus_pa")?,
            strength: get("strength_pa")?,
            strain_at_peak: get("strain_at_peak")?,
        })
    };
    if let Some(e) = db.get(&k)
        && let Some(f) = from(&e.features)
    {
        return Ok(f);
    }
    let t = std::time::Instant::now();
    let run =
        crate::lab::run_monotonic_scene(&c.monotonic_scene.clone().with_seed(seed), &mut |_| {})?;
    let dims = run.rig.dims();
    let strain: Vec<f64> = run
        .result
        .curve
        .iter()
        .map(|p| dims.flexural_strain(p.deflection))
        .collect();
    let stress: Vec<f64> = run
        .result
        .curve
        .iter()
        .map(|p| dims.flexural_stress(p.load))
        .collect();
    let f = CurveFeatures::of(&strain, &stress).ok_or_else(|| {
        Error::Search(format!(
            "the reference run of {} (packing {seed}) has no rising branch to derive bounds from",
            c.monotonic_scene.path.display()
        ))
    })?;
    db.append(&Evaluation {
        key: k,
        stage: "bounds_reference".into(),
        seeds: vec![seed],
        fidelity,
        dem_runs: 1,
        features: vec![
            ("modulus_pa".into(), f.modulus),
            ("strength_pa".into(), f.strength),
            ("strain_at_peak".into(), f.strain_at_peak),
        ],
        wall_s: t.elapsed().as_secs_f64(),
        ..Default::default()
    })?;
    Ok(f)
}
