//! Twin lab data: files in the lab-data schemas made by cemdem at stated parameters, each
//! headed by a comment that says exactly how it was made (generated data are never measured
//! data, and the header says so). A packing or run that fails is reported and left out,
//! never hidden.

use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use super::files::write_file_atomic;
use crate::error::Result;
use crate::lab::run_monotonic_scene;
use crate::scene::{Scene, TestSection};

/// What to generate.
pub struct TwinRequest {
    /// The scene with the stated parameters set.
    pub scene: Scene,
    /// Packing seeds, one beam each.
    pub seeds: Vec<u64>,
    /// Cyclic scenes: the stress ratios (every seed at every ratio).
    pub stress_ratios: Vec<f64>,
    /// The command that asked for them, for the files' headers.
    pub command: String,
    /// Output folder.
    pub out: PathBuf,
    /// Whether the folder may be an existing one cemdem did not write
    /// ([`super::folder::check`]).
    pub overwrite: bool,
    /// Monotonic curves: relative sd of the multiplicative Gaussian noise on each stress
    /// value (0: none); the generator is seeded by the packing seed.
    pub noise: f64,
}

/// Runs the twin beams and writes their files (`beam_<seed>.csv`, or `sn.csv` and
/// `degradation_sr<ratio>_<seed>.csv`); `report` is told of each file and each failed run.
///
/// Long because the two data formats (curves; S–N and degradation) with their provenance headers.
pub fn write_twin_data(req: &TwinRequest, report: &mut dyn FnMut(&str)) -> Result<()> {
    let cmd = &req.command;
    // The folder is made once there is something to write: a twin whose every run fails
    // leaves none.
    super::folder::check(&req.out, req.overwrite)?;
    let all_failed = |n: usize, first: Option<String>| {
        crate::error::Error::Failed(format!(
            "every one of the {n} twin runs failed, so no data were written; the first: {}",
            first.unwrap_or_default()
        ))
    };
    let noise = if req.noise > 0.0 {
        format!(
            "stress × (1 + {} N(0, 1)), independent per point, ChaCha8 seeded by the packing seed",
            req.noise
        )
    } else {
        "no noise added".into()
    };
    let head = |what: &str, seed: Option<u64>| {
        format!(
            "# GENERATED twin data, not measured: {what} of cemdem {} ({}).\n# Made by: {cmd}\n# Packing seed: {}; material as in the scene with the --set values; {noise}.\n",
            env!("CARGO_PKG_VERSION"),
            req.scene.path.display(),
            seed.map_or("see each row's beam".into(), |s| s.to_string()),
        )
    };
    match &req.scene.file.test {
        TestSection::Monotonic(_) => {
            let runs: Vec<_> = req
                .seeds
                .par_iter()
                .map(|&s| {
                    (
                        s,
                        run_monotonic_scene(&req.scene.clone().with_seed(s), &mut |_| {}),
                    )
                })
                .collect();
            if runs.iter().all(|(_, r)| r.is_err()) {
                let first = runs
                    .iter()
                    .find_map(|(_, r)| r.as_ref().err().map(|e| e.to_string()));
                return Err(all_failed(runs.len(), first));
            }
            super::folder::claim(&req.out, req.overwrite)?;
            for (s, r) in runs {
                // A packing or run that fails is reported and left out, never hidden.
                let r = match r {
                    Ok(r) => r,
                    Err(e) => {
                        report(&format!("seed {s}: {e} (no beam_{s}.csv written)"));
                        continue;
                    }
                };
                let dims = r.rig.dims();
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s);
                let mut t = head("monotonic four-point bending", Some(s));
                t.push_str("flexural_strain,flexural_stress_mpa\n");
                let mut last = 0.0;
                for p in &r.result.curve {
                    // Lab data rise monotonically in strain; drop rebounds of the gauge.
                    let e = dims.flexural_strain(p.deflection).max(0.0);
                    if e < last {
                        continue;
                    }
                    last = e;
                    let factor = if req.noise > 0.0 {
                        let z: f64 = rng.sample(rand_distr::StandardNormal);
                        1.0 + req.noise * z
                    } else {
                        1.0
                    };
                    t.push_str(&format!(
                        "{:.6e},{:.6e}\n",
                        e,
                        (dims.flexural_stress(p.load) * 1e-6 * factor).max(0.0)
                    ));
                }
                let path = req.out.join(format!("beam_{s}.csv"));
                write_file_atomic(&path, t.as_bytes())?;
                report(&format!(
                    "wrote {} (strength {:.4} MPa)",
                    path.display(),
                    r.summary.flexural_strength_mpa
                ));
            }
        }
        TestSection::Cyclic(_) => {
            if req.stress_ratios.is_empty() {
                return Err(crate::error::InputError {
                    file: "command line".into(),
                    line: None,
                    field: "--stress-ratios".into(),
                    value: "none".into(),
                    allowed: "at least one stress ratio for a cyclic scene".into(),
                }
                .into());
            }
            let runs = crate::lab::run_grid(&req.scene, &req.stress_ratios, &req.seeds, None, None);
            if runs.iter().all(|(_, _, r)| r.is_err()) {
                let first = runs
                    .iter()
                    .find_map(|(_, _, r)| r.as_ref().err().map(|e| e.to_string()));
                return Err(all_failed(runs.len(), first));
            }
            super::folder::claim(&req.out, req.overwrite)?;
            let mut sn = head("cyclic four-point bending (S–N)", None);
            sn.push_str("# Columns after the runout flag are not part of the schema: beam = packing seed.\n");
            // A run that fails numerically is reported and left out, never hidden.
            let mut ok = Vec::new();
            for (sr, s, r) in runs {
                match r {
                    Ok(r) => ok.push((sr, s, r)),
                    Err(e) => {
                        report(&format!("seed {s} at SR {sr}: {e} (left out)"));
                        let first = e
                            .to_string()
                            .split(':')
                            .next()
                            .unwrap_or("failed")
                            .to_string();
                        sn.push_str(&format!("# seed {s} at stress ratio {sr}: the DEM run failed ({first}) and is left out\n"));
                    }
                }
            }
            let runs = ok;
            sn.push_str("stress_ratio,cycles_to_failure,runout,beam\n");
            for (sr, s, r) in &runs {
                sn.push_str(&format!(
                    "{sr},{:.0},{},{s}\n",
                    r.summary.cycles_to_failure,
                    u8::from(r.summary.runout)
                ));
                let e0 = r.result.initial_modulus;
                let mut t = head(
                    &format!("modulus degradation at stress ratio {sr}"),
                    Some(*s),
                );
                t.push_str("cycle,modulus_ratio\n");
                let mut last = 0.0;
                for c in &r.result.cycles {
                    if c.cycle <= last || e0 <= 0.0 {
                        continue;
                    }
                    last = c.cycle;
                    t.push_str(&format!("{:.0},{:.6}\n", c.cycle, c.modulus / e0));
                }
                let path = req
                    .out
                    .join(format!("degradation_sr{:03.0}_{s}.csv", sr * 100.0));
                write_file_atomic(&path, t.as_bytes())?;
            }
            let path = req.out.join("sn.csv");
            write_file_atomic(&path, sn.as_bytes())?;
            report(&format!("wrote {} ({} tests)", path.display(), runs.len()));
        }
    }
    Ok(())
}
