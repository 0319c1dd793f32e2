//! The files of `cemdem design`: the design-parameter table as Markdown, CSV, HTML and JSON,
//! and the report bundle.

use std::path::{Path, PathBuf};

use super::bundle::write_index;
use super::files::write_file_atomic;
use crate::design::table::{DesignTable, render};
use crate::error::Result;

/// Writes the table's files and `index.html` into `out`; returns the table files.
pub fn write_design_table(t: &DesignTable, out: &Path) -> Result<Vec<PathBuf>> {
    super::folder::claim(out, false)?;
    let mut files = Vec::new();
    for (name, text) in render(t)? {
        let p = out.join(name);
        write_file_atomic(&p, text.as_bytes())?;
        files.push(p);
    }
    write_index(out, &format!("cemdem design — {}", t.material))?;
    Ok(files)
}
