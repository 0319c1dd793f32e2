//! The files of an ensemble: one JSON file per member run under `members/` (written as each
//! finishes, so a killed ensemble resumes with only the missing members), `ensemble.csv`,
//! `summary.json`, the figures and the report bundle.

use std::path::{Path, PathBuf};

use super::bundle::write_index;
use super::files::{write_file, write_file_atomic, write_json, write_svg};
use crate::ensemble::summary::EnsembleSummary;
use crate::ensemble::{Member, MemberStore, members_csv};
use crate::error::{Error, Result};
use crate::report::ensemble_svg::{degradation_overlay_svg, ecdf_svg, psn_svg};
use crate::scene::TestSection;

/// The `members/` folder of an ensemble's output folder.
pub struct MemberFiles {
    dir: PathBuf,
}

impl MemberFiles {
    /// The member folder of `out`, created if missing (`out` is claimed as an output
    /// folder first: [`super::folder::claim`]).
    pub fn create(out: &Path) -> Result<Self> {
        super::folder::claim(out, false)?;
        let dir = out.join("members");
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(Self { dir })
    }

    /// File of one member run.
    pub fn path(&self, index: usize, sr: Option<f64>) -> PathBuf {
        let name = match sr {
            Some(sr) => format!("{index:04}_sr{sr:.4}.json"),
            None => format!("{index:04}.json"),
        };
        self.dir.join(name)
    }
}

impl MemberFiles {
    /// Removes the stored run of a member, if any (a fresh, non-resumed cluster run).
    pub fn remove(&self, index: usize, sr: Option<f64>) -> Result<()> {
        super::files::remove_if_exists(&self.path(index, sr))
    }
}

impl MemberStore for MemberFiles {
    fn load(&self, index: usize, sr: Option<f64>) -> Option<Member> {
        let text = std::fs::read_to_string(self.path(index, sr)).ok()?;
        serde_json::from_str(&text).ok()
    }

    fn save(&self, m: &Member) -> Result<()> {
        let text = serde_json::to_string_pretty(m)?;
        write_file_atomic(&self.path(m.index, m.stress_ratio), text.as_bytes())
    }
}

/// Writes `ensemble.csv`, `summary.json`, the figures and `index.html` into `out`.
pub fn write_ensemble_outputs(
    out: &Path,
    test: &TestSection,
    members: &[Member],
    summary: &EnsembleSummary,
    title: &str,
) -> Result<()> {
    super::folder::claim(out, false)?;
    write_file(&out.join("ensemble.csv"), members_csv(members).as_bytes())?;
    write_json(&out.join("summary.json"), summary)?;
    let column = |name: &str| -> Vec<f64> {
        members
            .iter()
            .filter_map(|m| m.values.get(name).copied())
            .collect()
    };
    match test {
        TestSection::Monotonic(_) => {
            for (name, desc) in [
                ("flexural_strength_mpa", "flexural strength (MPa)"),
                ("flexural_modulus_mpa", "flexural modulus (MPa)"),
                ("strain_at_peak", "flexural strain at peak (–)"),
            ] {
                let svg = ecdf_svg(
                    &column(name),
                    desc,
                    &format!("{} members: {desc}", members.len()),
                )?;
                write_svg(&out.join(format!("ecdf_{name}.svg")), &svg)?;
            }
        }
        TestSection::Cyclic(_) => {
            let svg = ecdf_svg(
                &column("log10_cycles_to_failure"),
                "log10 cycles to failure (runouts at their count)",
                &format!("{} member runs: fatigue life", members.len()),
            )?;
            write_svg(&out.join("ecdf_log10_cycles_to_failure.svg"), &svg)?;
            write_svg(&out.join("psn.svg"), &psn_svg(members, summary)?)?;
            write_svg(
                &out.join("degradation_overlay.svg"),
                &degradation_overlay_svg(members)?,
            )?;
        }
    }
    write_index(out, title)?;
    Ok(())
}
