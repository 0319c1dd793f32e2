//! The files of `cemdem study`: `error_vs_runtime.csv`, `error_vs_runtime.svg` and the
//! report bundle in the output folder (`sensitivity.csv`, `sensitivity.md` and `summary.json`
//! for the sensitivity study), and the cached reference beside it
//! (`<out>.reference.json`, `<out>.reference-<knob>.json`), keyed by the fingerprint of the
//! code version, the model revision, the study's settings and the scene text.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize, de::DeserializeOwned};

use super::files::{write_file, write_svg};
use super::folder::OutputDir;
use crate::error::Result;
use crate::fingerprint::Fingerprint;
use crate::report::error_svg::{cycle_jump_svg, monotonic_study_svg};
use crate::study::cycle_jump::{CycleJumpStudy, JumpReference};
use crate::study::sensitivity::Sensitivity;
use crate::study::{Errors, MonotonicKnob, MonotonicStudy, Outcome};

/// A cached result and the key it was made under.
#[derive(Serialize, Deserialize)]
struct Cached<T> {
    key: String,
    #[serde(flatten)]
    value: T,
}

/// The monotonic reference as its cache holds it.
#[derive(Serialize, Deserialize)]
struct MonotonicReference {
    outcome: Outcome,
}

/// A study's reference cache: where it is and the key it must carry.
pub struct ReferenceCache {
    path: PathBuf,
    key: String,
}

impl ReferenceCache {
    /// The cycle-jump study's cache of `scene_text` beside `out`.
    pub fn cycle_jump(out: &Path, scene_text: &str) -> Self {
        Self {
            path: out.with_extension("reference.json"),
            key: key(&[scene_text]),
        }
    }

    /// A monotonic study's cache beside `out`.
    pub fn monotonic(
        out: &Path,
        knob: MonotonicKnob,
        reference: f64,
        samples: usize,
        scene_text: &str,
    ) -> Self {
        Self {
            path: out.with_extension(format!("reference-{}.json", knob.setting_name())),
            key: key(&[
                knob.setting_name(),
                &reference.to_string(),
                &samples.to_string(),
                scene_text,
            ]),
        }
    }

    /// Where the cache is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Checks that the cache may be written: no file is there, or a cache a study wrote
    /// (whatever its key), or `overwrite` is given.
    pub fn check(&self, overwrite: bool) -> Result<()> {
        super::folder::check_file(&self.path, overwrite, &|text: &str| {
            serde_json::from_str::<serde_json::Value>(text)
                .is_ok_and(|v| v.get("key").is_some_and(serde_json::Value::is_string))
        })
    }

    fn load<T: DeserializeOwned>(&self) -> Option<T> {
        let text = std::fs::read_to_string(&self.path).ok()?;
        let c: Cached<T> = serde_json::from_str(&text).ok()?;
        (c.key == self.key).then_some(c.value)
    }

    fn store<T: Serialize>(&self, value: T) -> Result<()> {
        let text = serde_json::to_string(&Cached {
            key: self.key.clone(),
            value,
        })?;
        write_file(&self.path, text.as_bytes())
    }

    /// The cached cycle-jump reference, if its key matches.
    pub fn load_jump_reference(&self) -> Option<JumpReference> {
        self.load()
    }

    /// Caches a cycle-jump reference.
    pub fn store_jump_reference(&self, r: &JumpReference) -> Result<()> {
        self.store(r)
    }

    /// The cached monotonic reference, if its key matches.
    pub fn load_outcome(&self) -> Option<Outcome> {
        self.load::<MonotonicReference>().map(|r| r.outcome)
    }

    /// Caches a monotonic reference.
    pub fn store_outcome(&self, o: &Outcome) -> Result<()> {
        self.store(MonotonicReference { outcome: o.clone() })
    }
}

/// The key of a cache: the code version, the model revision and the given parts, one per
/// line.
fn key(parts: &[&str]) -> String {
    let mut text = format!(
        "{}\n{}",
        env!("CARGO_PKG_VERSION"),
        crate::solver::model_revision_tag()
    );
    for p in parts {
        text.push('\n');
        text.push_str(p);
    }
    Fingerprint::new().text(&text).hex()
}

/// Writes a monotonic study of `scene` (its name in the figure) into `out`.
pub fn write_monotonic_study(s: &MonotonicStudy, scene: &str, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    let mut csv = format!(
        "{},wall_s,discs,flexural_strength_mpa,rel_error_strength,se_strength,rel_error_modulus,\
         se_modulus,rel_error_strain_at_peak,se_strain_at_peak,rel_error_cycles_to_failure,\
         rel_error_curve,pareto\n",
        s.knob.setting_name()
    );
    let line = |o: &Outcome, e: Option<&Errors>, p: bool| {
        let (rel, se, c) = e.map_or(([0.0; 3], [0.0; 3], 0.0), |e| (e.rel, e.se, e.curve));
        format!(
            "{},{:.3},{:.0},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},,{:.5},{}\n",
            if o.setting.is_nan() {
                "reference".to_string()
            } else {
                o.setting.to_string()
            },
            o.wall_s,
            o.discs,
            o.strength.0,
            rel[0],
            se[0],
            rel[1],
            se[1],
            rel[2],
            se[2],
            c,
            p
        )
    };
    csv.push_str(&line(&s.reference, None, false));
    for ((o, e), p) in s.rows.iter().zip(&s.front) {
        csv.push_str(&line(o, Some(e), *p));
    }
    write_file(&dir.file("error_vs_runtime.csv"), csv.as_bytes())?;
    write_svg(
        &dir.file("error_vs_runtime.svg"),
        &monotonic_study_svg(s, scene)?,
    )?;
    dir.write_index("cemdem study — figures")?;
    dir.commit()?;
    Ok(())
}

/// Writes a cycle-jump study of `scene` (its name in the figure) into `out`.
pub fn write_cycle_jump_study(s: &CycleJumpStudy, scene: &str, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    let r = &s.reference;
    let mut csv = String::from(
        "jump_damage,wall_s,speedup,cycles_to_failure,explicit_cycles,rel_error_cycles_to_failure,rms_error_modulus_ratio,pareto,jump_limits\n",
    );
    csv.push_str(&format!(
        "0,{:.3},{:.2},{},{},{:.5},{:.5},false,\n",
        r.wall_s, 1.0, r.cycles_to_failure, r.explicit_cycles, 0.0, 0.0
    ));
    for (row, p) in s.rows.iter().zip(&s.front) {
        csv.push_str(&format!(
            "{},{:.3},{:.2},{},{},{:.5},{:.5},{},{}\n",
            row.tolerance,
            row.wall_s,
            r.wall_s / row.wall_s,
            row.cycles_to_failure,
            row.explicit_cycles,
            row.error_cycles_to_failure,
            row.error_curve,
            p,
            row.jump_limits
        ));
    }
    write_file(&dir.file("error_vs_runtime.csv"), csv.as_bytes())?;
    write_svg(
        &dir.file("error_vs_runtime.svg"),
        &cycle_jump_svg(s, scene)?,
    )?;
    dir.write_index("cemdem study — figures")?;
    dir.commit()?;
    Ok(())
}

/// Writes a sensitivity study of `scene`: `sensitivity.csv`, `sensitivity.md` (the table)
/// and `summary.json`.
pub fn write_sensitivity(s: &Sensitivity, scene: &str, out: &Path) -> Result<()> {
    let dir = OutputDir::create(out)?;
    let mut csv = String::from(
        "field,change,peak_mpa,strain_at_peak,pre_peak_nonlinearity,post_peak_slope,\
         peak_change,strain_at_peak_change,nonlinearity_change,post_peak_slope_change\n",
    );
    let mut md = format!(
        "# Sensitivity of the curve shape: {scene}\n\nOne `[material]` field at a time, the mean over {} packings. Peak and strain at peak as a change against the scene; pre-peak non-linearity (1 − secant at peak / secant at 40 %) and post-peak slope (over peak / strain at peak) as a difference.\n\n| field | change | peak | strain at peak | pre-peak non-linearity | post-peak slope |\n|---|---|---|---|---|---|\n",
        s.samples
    );
    for r in &s.rows {
        let (field, change) = r
            .setting
            .as_ref()
            .map_or(("(scene)", "–".to_string()), |x| {
                (x.field, x.change.clone())
            });
        csv.push_str(&format!(
            "{field},{change},{:.6},{:.6e},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}\n",
            r.shape.peak * 1e-6,
            r.shape.strain_at_peak,
            r.shape.pre_peak_nonlinearity,
            r.shape.post_peak_slope,
            r.peak_change,
            r.strain_at_peak_change,
            r.nonlinearity_change,
            r.post_peak_slope_change
        ));
        if r.setting.is_none() {
            md.push_str(&format!(
                "| (scene) | – | {:.4} MPa | {:.3e} | {:.3} | {:.3} |\n",
                r.shape.peak * 1e-6,
                r.shape.strain_at_peak,
                r.shape.pre_peak_nonlinearity,
                r.shape.post_peak_slope
            ));
        } else {
            md.push_str(&format!(
                "| {field} | {change} | {:+.0} % | {:+.0} % | {:+.3} | {:+.3} |\n",
                100.0 * r.peak_change,
                100.0 * r.strain_at_peak_change,
                r.nonlinearity_change,
                r.post_peak_slope_change
            ));
        }
    }
    if !s.left_out.is_empty() {
        md.push_str("\nLeft out (refused by the material rules at this scene):\n\n");
        for (x, why) in &s.left_out {
            md.push_str(&format!("- {} {}: {why}\n", x.field, x.change));
        }
    }
    write_file(&dir.file("sensitivity.csv"), csv.as_bytes())?;
    write_file(&dir.file("sensitivity.md"), md.as_bytes())?;
    write_file(
        &dir.file("summary.json"),
        serde_json::to_string_pretty(s)?.as_bytes(),
    )?;
    dir.commit()?;
    Ok(())
}
