//! Checks of command-line values: each names the argument, its value and the allowed range,
//! as an input error (exit code 2). Values that end up in a scene are checked against the
//! scene loader's own rules, after they are set.

use crate::error::{Error, InputError};
use crate::scene::{Scene, validate_file};

/// Most worker threads a command accepts (0 = all cores).
pub use crate::scene::MAX_THREADS;

/// An input error about a command-line argument.
pub fn bad(arg: &str, value: impl std::fmt::Display, allowed: &str) -> Error {
    InputError {
        file: "command line".into(),
        line: None,
        field: arg.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
    .into()
}

/// `--threads`: 0 (all cores) to [`MAX_THREADS`].
pub fn threads(arg: &str, t: usize) -> Result<(), Error> {
    if t > MAX_THREADS {
        return Err(bad(
            arg,
            t,
            &format!("0 (all cores) to {MAX_THREADS} worker threads"),
        ));
    }
    Ok(())
}

/// A count in `lo..=hi`.
pub fn count(arg: &str, v: u64, lo: u64, hi: u64) -> Result<(), Error> {
    if v < lo || v > hi {
        return Err(bad(arg, v, &format!("an integer from {lo} to {hi}")));
    }
    Ok(())
}

/// A finite number in `(lo, hi]` (`lo_open`) or `[lo, hi]`.
pub fn number(arg: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), Error> {
    let above = if lo_open { v > lo } else { v >= lo };
    if !(v.is_finite() && above && v <= hi) {
        let open = if lo_open { "(" } else { "[" };
        return Err(bad(arg, v, &format!("a number in {open}{lo}, {hi}]")));
    }
    Ok(())
}

/// Most stress ratios a command accepts.
pub const MAX_STRESS_RATIOS: usize = 64;

/// Stress ratios P_max / P_ult: each in (0, 1.2], no two the same, at most
/// [`MAX_STRESS_RATIOS`].
pub fn stress_ratios(arg: &str, ratios: &[f64]) -> Result<(), Error> {
    if ratios.len() > MAX_STRESS_RATIOS {
        return Err(bad(
            arg,
            format!("{} values", ratios.len()),
            &format!("at most {MAX_STRESS_RATIOS} stress ratios"),
        ));
    }
    for (k, &sr) in ratios.iter().enumerate() {
        if !(sr.is_finite() && sr > 0.0 && sr <= 1.2) {
            return Err(bad(arg, sr, "each stress ratio in (0, 1.2]"));
        }
        if ratios[..k].contains(&sr) {
            return Err(bad(
                arg,
                sr,
                "each stress ratio once (this one is given twice)",
            ));
        }
    }
    Ok(())
}

/// Checks a scene edited by a command-line value against the scene loader's rules: the
/// error names the argument and its value, and says which scene rule the value broke.
pub fn scene_rules(arg: &str, value: impl std::fmt::Display, scene: &Scene) -> Result<(), Error> {
    validate_file(&scene.file, &scene.path.display().to_string()).map_err(|e| {
        bad(
            arg,
            &value,
            &format!("it sets {} = {}, which {}", e.field, e.value, e.allowed),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_names_the_argument_and_the_range() {
        let e = number("--settings", f64::NAN, 0.0, 2.0, true).unwrap_err();
        assert!(e.is_input());
        assert_eq!(
            e.to_string(),
            "command line: field `--settings` = NaN: a number in (0, 2]"
        );
        assert!(number("--settings", 0.0, 0.0, 2.0, true).is_err());
        assert!(number("--settings", 0.0, 0.0, 2.0, false).is_ok());
        assert!(number("--settings", 2.0, 0.0, 2.0, true).is_ok());
        assert!(count("--samples", 0, 1, 10).is_err());
        assert!(threads("--threads", MAX_THREADS + 1).is_err());
        assert!(threads("--threads", 0).is_ok());
        assert!(stress_ratios("--stress-ratios", &[0.8, 1.3]).is_err());
        assert!(stress_ratios("--stress-ratios", &[0.8, 1.2]).is_ok());
        assert!(stress_ratios("--stress-ratios", &[0.8, 0.8]).is_err());
        assert!(stress_ratios("--stress-ratios", &[0.5; 65]).is_err());
    }
}
