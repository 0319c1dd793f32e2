//! Helpers shared by the calibration tests.

use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Runs the cemdem binary with `args`, capturing its output.
pub fn cemdem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

/// The `summary.json` of an output folder.
pub fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}
