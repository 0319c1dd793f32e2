//! Ownership of output folders. A folder cemdem writes carries a marker file
//! ([`MARKER`]); a folder without one belongs to the user, and cemdem writes into it only when
//! told to (`--overwrite`), and even then deletes nothing in it. The working directory, its
//! ancestors, the home directory and a filesystem root are never output folders.
//!
//! Two kinds of folder use the marker:
//!
//! - **staged** folders ([`OutputDir`]): written whole under `<out>.partial` and moved
//!   into place. The marker lists the files of the last run, so that the next run replaces
//!   exactly those and leaves every other file where it is;
//! - **incremental** folders ([`claim`]): ensembles, S–N points, calibrations, twin data and
//!   design tables, written file by file (so that a killed run resumes). Their marker lists no
//!   files: cemdem only ever replaces files of the names it writes there.

use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, InputError, Result};

/// The marker file of an output folder cemdem wrote.
pub const MARKER: &str = ".cemdem-output";

/// What the marker file holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Marker {
    /// Always `cemdem`.
    program: String,
    /// The version that wrote the folder.
    version: String,
    /// Files of the last staged run, relative to the folder (none for an incremental folder).
    #[serde(default)]
    files: Option<Vec<String>>,
}

impl Marker {
    fn new(files: Option<Vec<String>>) -> Self {
        Self {
            program: "cemdem".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            files,
        }
    }
}

/// The marker of `dir`, if it holds one cemdem wrote.
fn read_marker(dir: &Path) -> Option<Marker> {
    let text = std::fs::read_to_string(dir.join(MARKER)).ok()?;
    serde_json::from_str::<Marker>(&text)
        .ok()
        .filter(|m| m.program == "cemdem")
}

fn write_marker(dir: &Path, m: &Marker) -> Result<()> {
    super::files::write_file_atomic(&dir.join(MARKER), serde_json::to_string(m)?.as_bytes())
}

/// Whether `dir` is a folder cemdem wrote (it holds the marker).
pub fn is_ours(dir: &Path) -> bool {
    read_marker(dir).is_some()
}

fn refuse(out: &Path, why: String) -> Error {
    InputError {
        file: "command line".into(),
        line: None,
        field: "--out".into(),
        value: out.display().to_string(),
        allowed: why,
    }
    .into()
}

/// `p` as an absolute path with `.` and `..` resolved and every symbolic link of the part
/// that exists followed.
fn resolve(p: &Path) -> Result<PathBuf> {
    let abs = std::path::absolute(p).map_err(|e| Error::io(p, e))?;
    let mut lexical = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                lexical.pop();
            }
            Component::CurDir => {}
            c => lexical.push(c),
        }
    }
    // Follow links on the longest part that exists; append the rest as written.
    let mut existing = lexical.clone();
    let mut rest = Vec::new();
    loop {
        if let Ok(c) = existing.canonicalize() {
            let mut r = c;
            for part in rest.iter().rev() {
                r.push(part);
            }
            return Ok(r);
        }
        match (
            existing.file_name().map(|n| n.to_os_string()),
            existing.parent(),
        ) {
            (Some(name), Some(parent)) => {
                rest.push(name);
                existing = parent.to_path_buf();
            }
            _ => return Ok(lexical),
        }
    }
}

fn canonical(p: Option<PathBuf>) -> Option<PathBuf> {
    p.and_then(|p| p.canonicalize().ok())
}

/// Whether a folder is empty (or unreadable as a folder: then not).
fn is_empty_dir(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut r| r.next().is_none())
}

/// An output directory written under a temporary name (`<target>.partial`) and moved into
/// place on `commit`; dropped without commit, it removes itself, so a failed run leaves
/// nothing behind. The target must be a folder cemdem may write ([`check`]);
/// committing into an existing one replaces only the files its last run wrote.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Checks `target` and creates its staging folder `<target>.partial` (replacing a stale
    /// one cemdem left).
    pub fn create(target: &Path) -> Result<Self> {
        check(target, false)?;
        let partial = partial_of(target)?;
        create_partial(target, &partial)?;
        Ok(Self {
            target: target.to_path_buf(),
            partial,
            committed: false,
        })
    }

    /// Path of a file inside the (partial) directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.partial.join(name)
    }

    /// The directory being written (before the commit).
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Writes `index.html` linking the folder's figures (see [`super::bundle::write_index`]).
    pub fn write_index(&self, title: &str) -> Result<()> {
        super::bundle::write_index(&self.partial, title).map(|_| ())
    }

    /// Moves the finished directory into place: a new target is created whole; in an
    /// existing one, the files of its previous run are replaced and every other file stays.
    pub fn commit(mut self) -> Result<PathBuf> {
        // Whatever happens now, the finished results are not removed: a failed move leaves
        // them in the staging folder.
        self.committed = true;
        commit(&self.partial, &self.target)?;
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        // The staging folder is cemdem's own (created fresh and marked by `create`).
        if !self.committed && is_ours(&self.partial) {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}

/// Checks that `out` may be an output folder, without touching anything: refused (an input
/// error naming `--out`) when it resolves to a filesystem root, the home directory, the
/// working directory or one of its ancestors, an existing file, or an existing non-empty
/// folder cemdem did not write (unless `overwrite`).
pub fn check(out: &Path, overwrite: bool) -> Result<()> {
    if out.as_os_str().is_empty() {
        return Err(refuse(out, "a folder path (got an empty one)".into()));
    }
    let target = resolve(out)?;
    if target.parent().is_none() {
        return Err(refuse(
            out,
            "a folder of its own for the outputs, not a filesystem root".into(),
        ));
    }
    if let Some(home) = canonical(std::env::var_os("HOME").map(PathBuf::from))
        && home == target
    {
        return Err(refuse(
            out,
            "a folder of its own for the outputs, not the home directory".into(),
        ));
    }
    if let Some(cwd) = canonical(std::env::current_dir().ok())
        && cwd.starts_with(&target)
    {
        return Err(refuse(
            out,
            format!(
                "a folder of its own for the outputs, not the working directory or a folder \
                 that holds it ({})",
                target.display()
            ),
        ));
    }
    if target.exists() {
        if !target.is_dir() {
            return Err(refuse(
                out,
                "a folder; this is an existing file, which cemdem does not replace".into(),
            ));
        }
        if !(is_ours(&target) || is_empty_dir(&target) || overwrite) {
            return Err(refuse(
                out,
                format!(
                    "a new folder, or one cemdem wrote (it holds {MARKER}); this existing \
                     folder was not written by cemdem: choose another, or give --overwrite to \
                     write into it (files of the names cemdem writes are replaced, nothing \
                     else is touched)"
                ),
            ));
        }
    }
    Ok(())
}

/// [`check`] for a staged folder ([`OutputDir`]): also refuses when its staging name
/// `<out>.partial` is taken by something cemdem did not write.
pub fn check_staged(out: &Path, overwrite: bool) -> Result<()> {
    check(out, overwrite)?;
    let partial = partial_of(out)?;
    if partial.exists() && !(partial.is_dir() && is_ours(&partial)) {
        return Err(refuse(
            out,
            format!(
                "a folder whose staging name {} is free; something cemdem did not write is \
                 there: move it away",
                partial.display()
            ),
        ));
    }
    Ok(())
}

/// [`check`], and for an existing folder cemdem did not write that `overwrite` lets it use
/// (or an empty one), writes the marker: from then on the folder is an output folder. A
/// folder that does not exist is left for its writer to create. Call it once the work is
/// done, right before the outputs are written.
pub fn adopt(out: &Path, overwrite: bool) -> Result<()> {
    check(out, overwrite)?;
    if out.is_dir() && !is_ours(out) {
        write_marker(out, &Marker::new(Some(Vec::new())))?;
    }
    Ok(())
}

/// [`check`], then creates `out` (with its parents) as an incremental output folder with its
/// marker, or takes an existing one (its marker written if `overwrite` let it in). Every
/// writer of an incremental folder calls it before its first file; a command calls it once
/// its arguments and input files have passed their checks.
pub fn claim(out: &Path, overwrite: bool) -> Result<()> {
    check(out, overwrite)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    if !is_ours(out) {
        write_marker(out, &Marker::new(None))?;
    }
    Ok(())
}

/// Checks that a file at `path` may be written: it does not exist, or it is a file that
/// `written_by_us` recognises as cemdem's, or `overwrite` is given. Never a folder.
pub fn check_file(
    path: &Path,
    overwrite: bool,
    written_by_us: &dyn Fn(&str) -> bool,
) -> Result<()> {
    if path.is_dir() {
        return Err(refuse(
            path,
            "a file path; this is an existing folder".into(),
        ));
    }
    if path.exists()
        && !overwrite
        && !std::fs::read_to_string(path).is_ok_and(|t| written_by_us(&t))
    {
        return Err(InputError {
            file: "command line".into(),
            line: None,
            field: "output file".into(),
            value: path.display().to_string(),
            allowed: "a new file, or one cemdem wrote; this existing file was not written by \
                      cemdem: choose another, or give --overwrite to replace it"
                .into(),
        }
        .into());
    }
    Ok(())
}

/// The `.partial` folder beside a staged target: `<name>.partial`.
fn partial_of(target: &Path) -> Result<PathBuf> {
    let resolved = resolve(target)?;
    let name = resolved
        .file_name()
        .ok_or_else(|| refuse(target, "a folder with a name".into()))?;
    let mut n = name.to_os_string();
    n.push(".partial");
    Ok(resolved.with_file_name(n))
}

/// Creates the staging folder `partial` (marked as cemdem's), replacing a stale one cemdem
/// left; refuses one that is not cemdem's.
fn create_partial(target: &Path, partial: &Path) -> Result<()> {
    if partial.exists() {
        if !(partial.is_dir() && is_ours(partial)) {
            return Err(refuse(
                target,
                format!(
                    "a folder whose staging name {} is free; something cemdem did not write \
                     is there: move it away",
                    partial.display()
                ),
            ));
        }
        std::fs::remove_dir_all(partial).map_err(|e| Error::io(partial, e))?;
    }
    if let Some(parent) = partial.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    std::fs::create_dir(partial).map_err(|e| Error::io(partial, e))?;
    write_marker(partial, &Marker::new(Some(Vec::new())))
}

/// Every file below `dir` except the marker, relative to it, sorted.
fn files_below(dir: &Path) -> Result<Vec<PathBuf>> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        for e in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
            let e = e.map_err(|e| Error::io(dir, e))?;
            let p = e.path();
            let ty = e.file_type().map_err(|e| Error::io(&p, e))?;
            if ty.is_dir() {
                walk(base, &p, out)?;
            } else if let Ok(rel) = p.strip_prefix(base)
                && rel != Path::new(MARKER)
            {
                out.push(rel.to_path_buf());
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort();
    Ok(out)
}

/// A manifest entry that stays inside its folder (relative, no `..`).
fn inside(rel: &str) -> Option<PathBuf> {
    let p = PathBuf::from(rel);
    p.components()
        .all(|c| matches!(c, Component::Normal(_)))
        .then_some(p)
        .filter(|p| !p.as_os_str().is_empty())
}

/// Removes `dir` and its parents up to (not including) `stop` while they are empty.
fn prune_empty(mut dir: &Path, stop: &Path) {
    while dir != stop && dir.starts_with(stop) && std::fs::remove_dir(dir).is_ok() {
        match dir.parent() {
            Some(p) => dir = p,
            None => break,
        }
    }
}

/// Moves a finished staging folder into `target`. A new target is the staging folder renamed;
/// an existing one (cemdem's, or adopted) loses the files its marker lists from the last run
/// and gains the new ones; any other file in it stays.
fn commit(partial: &Path, target: &Path) -> Result<()> {
    let files = files_below(partial)?;
    let names: Vec<String> = files
        .iter()
        .map(|f| f.to_string_lossy().replace('\\', "/"))
        .collect();
    if !target.exists() {
        write_marker(partial, &Marker::new(Some(names)))?;
        return std::fs::rename(partial, target).map_err(|e| Error::io(target, e));
    }
    if !(target.is_dir() && (is_ours(target) || is_empty_dir(target))) {
        return Err(refuse(
            target,
            format!(
                "a folder cemdem wrote; it changed while the run went on (the results are \
                 kept in {})",
                partial.display()
            ),
        ));
    }
    let old = read_marker(target)
        .and_then(|m| m.files)
        .unwrap_or_default();
    for rel in old.iter().filter_map(|r| inside(r)) {
        let p = target.join(&rel);
        if p.symlink_metadata().is_ok_and(|m| !m.is_dir()) {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
        if let Some(parent) = p.parent() {
            prune_empty(parent, target);
        }
    }
    for rel in &files {
        let (from, to) = (partial.join(rel), target.join(rel));
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        std::fs::rename(&from, &to).map_err(|e| Error::io(&to, e))?;
    }
    write_marker(target, &Marker::new(Some(names)))?;
    // What is left of the staging folder: its marker and empty folders, all cemdem's.
    std::fs::remove_dir_all(partial).map_err(|e| Error::io(partial, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cemdem-folder-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn roots_home_and_the_working_directory_are_refused() {
        assert!(check(Path::new("/"), true).is_err());
        assert!(check(Path::new("."), true).is_err());
        assert!(check(Path::new(".."), true).is_err());
        assert!(check(Path::new("src/.."), true).is_err());
        if let Some(home) = std::env::var_os("HOME") {
            assert!(check(Path::new(&home), true).is_err());
        }
        assert!(check(Path::new(""), true).is_err());
    }

    #[test]
    fn a_foreign_folder_needs_overwrite_and_keeps_its_files() {
        let d = tmp("foreign");
        std::fs::write(d.join("mine.txt"), b"user").unwrap();
        let e = check(&d, false).unwrap_err();
        assert!(e.is_input(), "{e}");
        assert!(e.to_string().contains("--overwrite"), "{e}");
        adopt(&d, true).unwrap();
        assert!(is_ours(&d));
        // A staged run into it: the user's file stays, the run's files arrive.
        let partial = partial_of(&d).unwrap();
        create_partial(&d, &partial).unwrap();
        std::fs::write(partial.join("summary.json"), b"{}").unwrap();
        commit(&partial, &d).unwrap();
        assert_eq!(std::fs::read(d.join("mine.txt")).unwrap(), b"user");
        assert!(d.join("summary.json").exists());
        assert!(!partial.exists());
        // The next run replaces its own file only.
        create_partial(&d, &partial).unwrap();
        std::fs::create_dir_all(partial.join("sub")).unwrap();
        std::fs::write(partial.join("sub/a.svg"), b"<svg/>").unwrap();
        commit(&partial, &d).unwrap();
        assert!(!d.join("summary.json").exists());
        assert!(d.join("sub/a.svg").exists());
        assert_eq!(std::fs::read(d.join("mine.txt")).unwrap(), b"user");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_foreign_staging_folder_is_not_removed() {
        let d = tmp("staging");
        let target = d.join("out");
        let partial = partial_of(&target).unwrap();
        std::fs::create_dir_all(&partial).unwrap();
        std::fs::write(partial.join("notes"), b"keep").unwrap();
        assert!(create_partial(&target, &partial).is_err());
        assert_eq!(std::fs::read(partial.join("notes")).unwrap(), b"keep");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn manifest_entries_stay_inside_the_folder() {
        assert!(inside("../x").is_none());
        assert!(inside("/etc/passwd").is_none());
        assert!(inside("").is_none());
        assert_eq!(inside("a/b.svg"), Some(PathBuf::from("a/b.svg")));
    }
}
