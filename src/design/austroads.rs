//! The Austroads presumptive fatigue relation for cemented materials (AGPT02, recalled:
//! `[M]` in `../shared/design/austroads.md` §1.2): N = RF·[(113000/E^0.804 + 191)/με]^12,
//! E in MPa, με in microstrain. The constants are recalled, not verified; they are kept
//! here, in one place, and the reliability factors are data
//! (`data/austroads/reliability_factors.csv`).

use std::path::Path;

use crate::error::InputError;
use crate::scene::lab_data::Table;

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

/// Reads the reliability-factor table (`project_reliability_pct,rf`, `#` comments), with the
/// lab-data reader's checks and error messages.
pub fn read_reliability_factors(path: &Path) -> Result<Vec<Reliability>, InputError> {
    reliability_factors(Table::read(path)?)
}

/// The reliability-factor table that ships with cemdem (`data/austroads/reliability_factors.csv`,
/// built into the program so that it needs no file beside it).
pub fn default_reliability_factors() -> Result<Vec<Reliability>, InputError> {
    reliability_factors(Table::parse(
        include_str!("../../data/austroads/reliability_factors.csv"),
        "data/austroads/reliability_factors.csv (built in)",
    )?)
}

fn reliability_factors(t: Table) -> Result<Vec<Reliability>, InputError> {
    const COLS: &str = "project_reliability_pct,rf";
    let pct = t.numbers("project_reliability_pct", COLS)?;
    let rf = t.numbers("rf", COLS)?;
    for (k, (&p, &r)) in pct.iter().zip(&rf).enumerate() {
        if !(p > 0.0 && p < 100.0) {
            return Err(t.error_at(
                k,
                "project_reliability_pct",
                p.to_string(),
                "a reliability in (0, 100) %",
            ));
        }
        if r <= 0.0 {
            return Err(t.error_at(k, "rf", r.to_string(), "a reliability factor > 0"));
        }
    }
    Ok(pct
        .into_iter()
        .zip(rf)
        .map(|(reliability_pct, rf)| Reliability {
            reliability_pct,
            rf,
        })
        .collect())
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
