//! The Austroads presumptive fatigue relation for cemented materials (AGPT02, recalled:
//! `[M]` in `../shared/design/austroads.md` §1.2): N = RF·[(113000/E^0.804 + 191)/με]^12,
//! E in MPa, με in microstrain. The constants are recalled, not verified; they are kept
//! here, in one place, and the reliability factors are data
//! (`data/austroads/reliability_factors.csv`).

use std::path::Path;

use crate::error::InputError;

/// Coefficient of the modulus term (με·MPa^0.804).
pub const A: f64 = 113_000.0;
/// Modulus exponent.
pub const E_EXPONENT: f64 = 0.804;
/// Constant strain term (με).
pub const B: f64 = 191.0;
/// Damage exponent.
pub const EXPONENT: f64 = 12.0;

/// K(E) = 113000/E^0.804 + 191 (με): the strain giving N = 1 at RF = 1.
pub fn k_strain(e_mpa: f64) -> f64 {
    A / e_mpa.powf(E_EXPONENT) + B
}

/// Allowable repetitions at strain `micro` (με), modulus `e_mpa`, reliability factor `rf`.
pub fn repetitions(e_mpa: f64, micro: f64, rf: f64) -> f64 {
    rf * (k_strain(e_mpa) / micro).powf(EXPONENT)
}

/// Allowable strain (με) for `n` repetitions: K·(RF/N)^(1/12).
pub fn allowable_strain(e_mpa: f64, n: f64, rf: f64) -> f64 {
    k_strain(e_mpa) * (rf / n).powf(1.0 / EXPONENT)
}

/// One row of the reliability-factor table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Reliability {
    /// Project reliability (%).
    pub reliability_pct: f64,
    /// Reliability factor.
    pub rf: f64,
}

/// Reads the reliability-factor table (`project_reliability_pct,rf`, `#` comments).
pub fn read_reliability_factors(path: &Path) -> Result<Vec<Reliability>, InputError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| InputError {
        file: name.clone(),
        line: None,
        field: "file".into(),
        value: format!("unreadable ({e})"),
        allowed: "a readable CSV file".into(),
    })?;
    let mut rows = Vec::new();
    let mut header = false;
    for (k, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header {
            if l != "project_reliability_pct,rf" {
                return Err(InputError {
                    file: name.clone(),
                    line: Some(k + 1),
                    field: "header".into(),
                    value: l.into(),
                    allowed: "project_reliability_pct,rf".into(),
                });
            }
            header = true;
            continue;
        }
        let bad = |field: &str, v: &str| InputError {
            file: name.clone(),
            line: Some(k + 1),
            field: field.into(),
            value: v.into(),
            allowed: "a positive number".into(),
        };
        let mut it = l.split(',');
        let p = it.next().unwrap_or("");
        let r = it.next().unwrap_or("");
        let pv: f64 = p
            .trim()
            .parse()
            .map_err(|_| bad("project_reliability_pct", p))?;
        let rv: f64 = r.trim().parse().map_err(|_| bad("rf", r))?;
        if !(pv > 0.0 && pv < 100.0) {
            return Err(bad("project_reliability_pct", p));
        }
        if rv.is_nan() || rv <= 0.0 {
            return Err(bad("rf", r));
        }
        rows.push(Reliability {
            reliability_pct: pv,
            rf: rv,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_values() {
        // E = 5000 MPa: 5000^0.804 = 941.8, K = 113000/941.8 + 191 = 311.0 με.
        assert!(
            (k_strain(5000.0) - 311.0).abs() < 0.05,
            "{}",
            k_strain(5000.0)
        );
        // Allowable strain at 10⁶ repetitions, RF = 1: 311.0 · 10^(−0.5) = 98.3 με.
        assert!((allowable_strain(5000.0, 1e6, 1.0) - 98.3).abs() < 0.05);
        // Table of austroads.md §1.2 at E = 2000 MPa: K 441.6, 1e5 → 169.2, 1e7 → 115.3.
        assert!((k_strain(2000.0) - 441.6).abs() < 0.05);
        assert!((allowable_strain(2000.0, 1e5, 1.0) - 169.2).abs() < 0.05);
        assert!((allowable_strain(2000.0, 1e7, 1.0) - 115.3).abs() < 0.05);
        // The two forms are inverse to each other; RF scales N linearly.
        let n = repetitions(3000.0, 120.0, 2.0);
        assert!((allowable_strain(3000.0, n, 2.0) - 120.0).abs() < 1e-9);
        assert!((repetitions(3000.0, 120.0, 1.0) * 2.0 - n).abs() < 1e-6 * n);
    }

    #[test]
    fn shipped_reliability_table_reads() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("data/austroads/reliability_factors.csv");
        let t = read_reliability_factors(&path).expect("reads");
        assert_eq!(t.len(), 5);
        assert_eq!(
            t[3],
            Reliability {
                reliability_pct: 95.0,
                rf: 1.0
            }
        );
    }
}
