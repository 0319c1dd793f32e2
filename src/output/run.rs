//! The files of a single run: `summary.json`, `curve.csv` or `degradation.csv`, the figures and
//! VTK snapshots the scene's `[outputs]` ask for, in an output folder that appears only when
//! it is complete.

use std::path::Path;

use super::files::{write_file, write_json};
use super::folder::OutputDir;
use crate::error::Result;
use crate::lab::{BeamDims, BeamPicture, CurvePoint, CyclicRun, MonotonicRun};
use crate::scene::Scene;

/// Writes `curve.csv`: `step,deflection_mm,load_n,flexural_stress_mpa,flexural_strain`.
pub fn write_curve(path: &Path, curve: &[CurvePoint], dims: &BeamDims) -> Result<()> {
    let mut s = String::from("step,deflection_mm,load_n,flexural_stress_mpa,flexural_strain\n");
    for c in curve {
        s.push_str(&format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e}\n",
            c.step,
            c.deflection * 1e3,
            c.load,
            dims.flexural_stress(c.load) * 1e-6,
            dims.flexural_strain(c.deflection)
        ));
    }
    write_file(path, s.as_bytes())
}

/// Writes the run's files into `out` (atomically: all or nothing).
pub fn write_monotonic_outputs(run: &MonotonicRun, scene: &Scene, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    let dims = run.rig.dims();
    let o = &scene.file.outputs;
    write_json(&dir.file("summary.json"), &run.summary)?;
    if o.curve {
        write_curve(&dir.file("curve.csv"), &run.result.curve, &dims)?;
    }
    let name = scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if o.report_svg {
        let title = format!(
            "Monotonic four-point bending — {name}, seed {}",
            run.summary.seed
        );
        crate::output::write_svg(
            &dir.file("report.svg"),
            &crate::report::stress_strain_svg(&run.result, &dims, &title)?,
        )?;
    }
    if o.vtk {
        super::vtk::write_snapshots(dir.path(), &run.result.snapshots)?;
    }
    if let Some(pic) = &run.picture {
        let title = format!(
            "Cracks at the end of the test — {name}, seed {}: {} cracked, {} broken bonds",
            run.summary.seed,
            pic.cracks.len(),
            run.summary.broken_bonds
        );
        crate::output::write_svg(
            &dir.file("cracks.svg"),
            &crate::report::cracks_svg(pic, &title)?,
        )?;
    }
    dir.write_index(&format!("cemdem run — {}", scene.path.display()))?;
    dir.commit()?;
    Ok(())
}

/// Writes `summary.json`, `degradation.csv`, `report.svg` and `cracks.svg` (all or nothing).
pub fn write_cyclic_outputs(run: &CyclicRun, scene: &Scene, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    write_json(&dir.file("summary.json"), &run.summary)?;
    let e0 = run.result.initial_modulus;
    // The schema's four columns, then the jump after each explicit cycle and what set it,
    // then the cycle's bond census, the unloading secant modulus and the trough deflection.
    let mut csv = String::from(
        "cycle,flexural_modulus_mpa,modulus_ratio,max_deflection_mm,jump,jump_limit,\
         tiring_bonds,yielding_bonds,left_criterion_bonds,cracked_bonds,broken_bonds,\
         range_modulus_mpa,trough_deflection_mm\n",
    );
    for c in &run.result.cycles {
        let b = &c.census;
        csv.push_str(&format!(
            "{},{:.6e},{:.6e},{:.6e},{},{},{},{},{},{},{},{},{:.6e}\n",
            c.cycle,
            c.modulus * 1e-6,
            c.modulus / e0,
            c.max_deflection * 1e3,
            c.jump,
            c.limit.name(),
            b.tiring,
            b.yielding,
            b.left_criterion,
            b.cracked,
            b.broken,
            c.range_modulus
                .map_or_else(String::new, |e| format!("{:.6e}", e * 1e-6)),
            c.trough_deflection * 1e3
        ));
    }
    write_file(&dir.file("degradation.csv"), csv.as_bytes())?;
    let name = scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if scene.file.outputs.report_svg {
        let title = format!(
            "Cyclic four-point bending — {name}, seed {}, SR {:.2}",
            run.summary.seed, run.summary.stress_ratio
        );
        crate::output::write_svg(
            &dir.file("report.svg"),
            &crate::report::degradation_svg(
                &run.result,
                run.summary.behaviour.stages.as_ref(),
                &title,
            )?,
        )?;
    }
    if let Some(pic) = &run.picture {
        let title = format!(
            "Cracks at the end of the cyclic test — {name}, seed {}, N = {:.0}",
            run.summary.seed, run.summary.cycles_to_failure
        );
        crate::output::write_svg(
            &dir.file("cracks.svg"),
            &crate::report::cracks_svg(pic, &title)?,
        )?;
        // The cracks at the end of stages 1 and 2, from the bonds' crack and break steps.
        let b = &run.summary.behaviour;
        if b.stages.is_some() {
            for (k, st) in b.cracks.iter().take(2).enumerate() {
                let then = BeamPicture {
                    cracks: pic
                        .cracks
                        .iter()
                        .filter_map(|c| c.at_step(st.step))
                        .collect(),
                    ..pic.clone()
                };
                let title = format!(
                    "Cracks at the end of stage {} — {name}, seed {}, N = {:.0}",
                    k + 1,
                    run.summary.seed,
                    st.cycle
                );
                crate::output::write_svg(
                    &dir.file(&format!("cracks_stage{}.svg", k + 1)),
                    &crate::report::cracks_svg(&then, &title)?,
                )?;
            }
        }
    }
    if let Some(snap) = &run.snapshot {
        super::vtk::write_snapshots(dir.path(), std::slice::from_ref(snap))?;
    }
    dir.write_index(&format!("cemdem run — {}", scene.path.display()))?;
    dir.commit()?;
    Ok(())
}
