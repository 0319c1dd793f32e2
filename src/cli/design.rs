//! `cemdem design <dir>… --out <dir> [--material NAME] [--reliability-factors FILE]` and
//! `cemdem report <dir>`.

use std::path::PathBuf;

use clap::Args;

use crate::design::austroads::{default_reliability_factors, read_reliability_factors};
use crate::design::{load_inputs, table};
use crate::error::Error;

/// Arguments of `cemdem design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// Output folders of `cemdem ensemble` (monotonic and/or cyclic) or `cemdem calibrate`;
    /// earlier folders take precedence for what several give.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Let cemdem write into an existing folder it did not write: files of the names it
    /// writes are replaced, nothing else in the folder is touched. The working directory,
    /// its ancestors, the home directory and a filesystem root stay refused.
    #[arg(long)]
    pub overwrite: bool,
    /// Material name for the table.
    #[arg(long, default_value = "cemented material")]
    pub material: String,
    /// Reliability-factor table (`project_reliability_pct,rf`); default: the table built
    /// into cemdem (`data/austroads/reliability_factors.csv`).
    #[arg(long)]
    pub reliability_factors: Option<PathBuf>,
}

/// Executes `cemdem design`.
pub fn execute(a: &DesignArgs) -> Result<(), Error> {
    let rf = match &a.reliability_factors {
        Some(p) => read_reliability_factors(p)?,
        None => default_reliability_factors()?,
    };
    let inputs = load_inputs(&a.inputs)?;
    let t = table::build(&a.material, &inputs, &rf);
    crate::output::folder::claim(&a.out, a.overwrite)?;
    let files = crate::output::design::write_design_table(&t, &a.out)?;
    for r in &t.rows {
        println!(
            "  {:<58} {:>12.5} {:<10} {}",
            r.quantity, r.value, r.unit, r.source
        );
    }
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// Arguments of `cemdem report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Output folder of any cemdem command.
    pub dir: PathBuf,
    /// Page title.
    #[arg(long)]
    pub title: Option<String>,
    /// Replace an `index.html` in the folder that cemdem did not write.
    #[arg(long)]
    pub overwrite: bool,
}

/// Executes `cemdem report`.
pub fn execute_report(a: &ReportArgs) -> Result<(), Error> {
    if !a.dir.is_dir() {
        return Err(crate::error::InputError {
            file: a.dir.display().to_string(),
            line: None,
            field: "dir".into(),
            value: "not a folder".into(),
            allowed: "an output folder of a cemdem command".into(),
        }
        .into());
    }
    // An index.html cemdem did not write is the user's: replaced only when told to.
    crate::output::folder::check_file(
        &a.dir.join("index.html"),
        a.overwrite,
        &crate::output::bundle::is_our_index,
    )?;
    let title = a
        .title
        .clone()
        .unwrap_or_else(|| format!("cemdem report — {}", a.dir.display()));
    let (p, n) = crate::output::bundle::write_index(&a.dir, &title)?;
    println!("wrote {} ({n} figures)", p.display());
    Ok(())
}
