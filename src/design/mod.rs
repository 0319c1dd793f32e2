//! Austroads-style design-parameter tables from calibration and ensemble outputs.
//!
//! Inputs are output folders: a monotonic ensemble (strength, modulus and strain-at-break
//! statistics), a cyclic ensemble (S–N results per packing), or a calibration (the
//! calibrated model on its confirmation packings). Each value of the table names where it
//! comes from: ensemble statistics, the calibrated model, a fit to S–N results, or the
//! Austroads presumptive relation (recalled, not verified: [`austroads`]).

pub mod austroads;
pub mod fits;
pub mod table;

use std::path::{Path, PathBuf};

use polars::prelude::*;
use polars_io::prelude::*;

use crate::scene::lab_data::SnPoint;

use crate::error::{Error, InputError, Result};
use crate::scene::Scene;

/// Monotonic properties of the material.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Monotonic {
    /// Mean flexural strength (MPa).
    pub strength_mean_mpa: f64,
    /// Standard deviation of the strength between specimens (MPa), if known.
    pub strength_sd_mpa: Option<f64>,
    /// Mean flexural modulus (MPa).
    pub modulus_mean_mpa: f64,
    /// Mean flexural strain at the peak (με), if known.
    pub strain_at_break_micro: Option<f64>,
    /// Specimens behind the values.
    pub specimens: usize,
    /// Where they come from.
    pub source: String,
}

/// One fatigue test.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct FatigueTest {
    /// Stress ratio, cycles to failure (or reached, if a runout) and runout.
    #[serde(flatten)]
    pub test: SnPoint,
    /// Initial tensile strain amplitude at the peak load (με), if known per test.
    pub strain_micro: Option<f64>,
}

/// Fatigue results of the material.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Fatigue {
    /// The tests.
    pub tests: Vec<FatigueTest>,
    /// Where they come from.
    pub source: String,
}

/// What the input folders gave.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    /// Monotonic properties.
    pub monotonic: Option<Monotonic>,
    /// Fatigue tests.
    pub fatigue: Option<Fatigue>,
}

fn bad(dir: &Path, what: &str) -> Error {
    InputError {
        file: dir.display().to_string(),
        line: None,
        field: "folder".into(),
        value: what.into(),
        allowed: "an output folder of `cemdem ensemble` (summary.json and ensemble.csv) or of `cemdem calibrate` (summary.json and evaluations.jsonl)".into(),
    }
    .into()
}

fn read_json(path: &Path) -> Result<serde_json::Value> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::Record {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Reads every input folder into one set of inputs (later folders fill what earlier ones
/// left empty).
pub fn load_inputs(dirs: &[PathBuf]) -> Result<Inputs> {
    let mut inputs = Inputs::default();
    for d in dirs {
        let summary = d.join("summary.json");
        if !summary.exists() {
            return Err(bad(d, "no summary.json"));
        }
        if d.join("ensemble.csv").exists() {
            load_ensemble(d, &mut inputs)?;
        } else if d.join("evaluations.jsonl").exists() {
            load_calibration(d, &mut inputs)?;
        } else {
            return Err(bad(d, "neither ensemble.csv nor evaluations.jsonl"));
        }
    }
    Ok(inputs)
}

/// Long because every column of an ensemble table is read and checked by name.
fn load_ensemble(d: &Path, inputs: &mut Inputs) -> Result<()> {
    let s = read_json(&d.join("summary.json"))?;
    let g = &s["groups"][0];
    if g["stress_ratio"].is_null() {
        let o = &g["outputs"];
        let strength = &o["flexural_strength_mpa"];
        let n = strength["n"].as_u64().unwrap_or(0) as usize;
        let finite = |v: &serde_json::Value| v.as_f64().is_some_and(f64::is_finite);
        if n == 0 || !finite(&strength["mean"]) || !finite(&o["flexural_modulus_mpa"]["mean"]) {
            return Err(bad(
                d,
                "an ensemble without strength and modulus statistics (no member succeeded)",
            ));
        }
        inputs.monotonic.get_or_insert(Monotonic {
            strength_mean_mpa: strength["mean"].as_f64().unwrap_or(f64::NAN),
            strength_sd_mpa: strength["std_dev"].as_f64(),
            modulus_mean_mpa: o["flexural_modulus_mpa"]["mean"]
                .as_f64()
                .unwrap_or(f64::NAN),
            strain_at_break_micro: o["strain_at_peak"]["mean"].as_f64().map(|v| v * 1e6),
            specimens: n,
            source: format!("ensemble statistics ({}, {n} packings)", d.display()),
        });
        return Ok(());
    }
    // Cyclic: per-packing results from ensemble.csv (polars), strains from the rig.
    let scene_path = s["scene"].as_str().unwrap_or_default();
    let scene = Scene::load(Path::new(scene_path))?;
    let (span_mm, _, _) = scene.file.test.rig_mm();
    let (w, h) = (
        scene.file.specimen.thickness_mm * 1e-3,
        scene.file.specimen.depth_mm * 1e-3,
    );
    let span = span_mm * 1e-3;
    let path = d.join("ensemble.csv");
    let df = CsvReadOptions::default()
        .with_has_header(true)
        .with_infer_schema_length(Some(0))
        .try_into_reader_with_file_path(Some(path.clone()))
        .and_then(|r| r.finish())
        .map_err(|e| Error::Table {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
    let col = |name: &str| -> Result<Vec<f64>> {
        let c = df
            .column(name)
            .and_then(|c| c.cast(&DataType::Float64))
            .map_err(|e| Error::Table {
                file: path.display().to_string(),
                message: format!("column {name}: {e}"),
            })?;
        let ca = c
            .f64()
            .map_err(|e| Error::Table {
                file: path.display().to_string(),
                message: format!("column {name}: {e}"),
            })?
            .clone();
        Ok(ca.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    };
    let (sr, n, runout, e0, peak) = (
        col("stress_ratio")?,
        col("cycles_to_failure")?,
        col("runout")?,
        col("initial_modulus_mpa")?,
        col("peak_load_n")?,
    );
    let tests = (0..sr.len())
        .filter(|&i| sr[i].is_finite() && n[i].is_finite())
        .map(|i| FatigueTest {
            test: SnPoint {
                stress_ratio: sr[i],
                cycles: n[i],
                runout: runout[i] > 0.5,
            },
            strain_micro: (e0[i] > 0.0).then(|| peak[i] * span / (w * h * h) / (e0[i] * 1e6) * 1e6),
        })
        .collect::<Vec<_>>();
    if inputs.fatigue.is_none() {
        inputs.fatigue = Some(Fatigue {
            source: format!(
                "S–N results of the cyclic ensemble ({}, {} tests)",
                d.display(),
                tests.len()
            ),
            tests,
        });
    }
    Ok(())
}

fn load_calibration(d: &Path, inputs: &mut Inputs) -> Result<()> {
    let path = d.join("evaluations.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let rows: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let last = |stage: &str| {
        rows.iter()
            .rev()
            .find(|r| r["stage"] == stage && r["purpose"] == "confirm")
    };
    let feature = |r: &serde_json::Value, name: &str| {
        r["features"]
            .as_array()
            .and_then(|a| a.iter().find(|f| f[0] == name))
            .and_then(|f| f[1].as_f64())
    };
    if let Some(r) = last("monotonic")
        && inputs.monotonic.is_none()
    {
        let k = r["seeds"].as_array().map_or(0, Vec::len);
        inputs.monotonic = Some(Monotonic {
            strength_mean_mpa: feature(r, "flexural_strength_mpa").unwrap_or(f64::NAN),
            strength_sd_mpa: None,
            modulus_mean_mpa: feature(r, "flexural_modulus_mpa").unwrap_or(f64::NAN),
            strain_at_break_micro: None,
            specimens: k,
            source: format!(
                "calibrated model ({}, {k} confirmation packings)",
                d.display()
            ),
        });
    }
    if let Some(r) = last("fatigue")
        && inputs.fatigue.is_none()
    {
        let tests: Vec<FatigueTest> = r["lives"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|l| FatigueTest {
                        test: SnPoint {
                            stress_ratio: l["stress_ratio"].as_f64().unwrap_or(f64::NAN),
                            cycles: l["cycles"].as_f64().unwrap_or(f64::NAN),
                            runout: l["runout"].as_bool().unwrap_or(false),
                        },
                        strain_micro: None,
                    })
                    .collect()
            })
            .unwrap_or_default();
        inputs.fatigue = Some(Fatigue {
            source: format!(
                "calibrated model, cyclic runs on confirmation packings ({}, {} tests)",
                d.display(),
                tests.len()
            ),
            tests,
        });
    }
    Ok(())
}
