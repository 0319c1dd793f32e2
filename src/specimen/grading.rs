//! Aggregate grading given as a sieve table (sieve size in mm, percentage passing by mass).
//!
//! File format (CSV, `#` comments allowed):
//! ```text
//! sieve_mm,passing_pct
//! 19.0,100
//! 13.2,85
//! ...
//! ```
//! Sieves may come in any order; passing must not decrease with sieve size.

use crate::error::InputError;

/// A validated sieve table, sieves ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct Grading {
    /// Sieve sizes (m), ascending.
    pub sieves: Vec<f64>,
    /// Fraction passing (0–1) at each sieve.
    pub passing: Vec<f64>,
}

impl Grading {
    /// Parses a grading table from text; `file` is used in error messages.
    ///
    /// Long because every malformed line of a sieve table gets its own message.
    pub fn parse(text: &str, file: &str) -> Result<Self, InputError> {
        let err = |line: usize, field: &str, value: &str, allowed: &str| InputError {
            file: file.to_string(),
            line: Some(line),
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        };
        let mut rows: Vec<(f64, f64, usize)> = Vec::new();
        let mut header_seen = false;
        for (idx, raw) in text.lines().enumerate() {
            let line_no = idx + 1;
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if !header_seen {
                if cells != ["sieve_mm", "passing_pct"] {
                    return Err(err(
                        line_no,
                        "header",
                        &format!("`{line}`"),
                        "the first row must be `sieve_mm,passing_pct`",
                    ));
                }
                header_seen = true;
                continue;
            }
            if cells.len() != 2 {
                return Err(err(
                    line_no,
                    "row",
                    &format!("`{line}`"),
                    "two cells: sieve_mm,passing_pct",
                ));
            }
            let size: f64 = cells[0]
                .parse()
                .map_err(|_| err(line_no, "sieve_mm", cells[0], "a number in mm, > 0"))?;
            let pass: f64 = cells[1]
                .parse()
                .map_err(|_| err(line_no, "passing_pct", cells[1], "a number in [0, 100]"))?;
            if !(size.is_finite() && size > 0.0) {
                return Err(err(line_no, "sieve_mm", cells[0], "must be > 0 mm"));
            }
            if !(0.0..=100.0).contains(&pass) {
                return Err(err(line_no, "passing_pct", cells[1], "must be in [0, 100]"));
            }
            rows.push((size * 1e-3, pass / 100.0, line_no));
        }
        if !header_seen || rows.len() < 2 {
            return Err(InputError {
                file: file.to_string(),
                line: None,
                field: "rows".into(),
                value: format!("{} sieve rows", rows.len()),
                allowed: "a header `sieve_mm,passing_pct` and at least two sieves".into(),
            });
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in rows.windows(2) {
            if w[1].0 == w[0].0 {
                return Err(err(
                    w[1].2,
                    "sieve_mm",
                    &format!("{}", w[1].0 * 1e3),
                    "each sieve once",
                ));
            }
            if w[1].1 < w[0].1 {
                return Err(err(
                    w[1].2,
                    "passing_pct",
                    &format!("{}", w[1].1 * 100.0),
                    &format!(
                        "must not be below the {} % passing the smaller {} mm sieve",
                        w[0].1 * 100.0,
                        w[0].0 * 1e3
                    ),
                ));
            }
        }
        Ok(Self {
            sieves: rows.iter().map(|r| r.0).collect(),
            passing: rows.iter().map(|r| r.1).collect(),
        })
    }

    /// Reads and parses a grading file.
    pub fn read(path: &std::path::Path) -> Result<Self, InputError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| InputError {
            file: file.clone(),
            line: None,
            field: "grading_file".into(),
            value: format!("unreadable ({e})"),
            allowed: "a readable CSV file `sieve_mm,passing_pct`".into(),
        })?;
        Self::parse(&text, &file)
    }

    /// Fraction passing a size `d` (m) by linear interpolation in log size; 0 below the
    /// smallest sieve's passing is held constant, 1 above the largest sieve.
    pub fn passing_at(&self, d: f64) -> f64 {
        let n = self.sieves.len();
        if d <= self.sieves[0] {
            return self.passing[0];
        }
        if d >= self.sieves[n - 1] {
            return self.passing[n - 1];
        }
        let k = self.sieves.partition_point(|&s| s <= d) - 1;
        let (a, b) = (self.sieves[k].ln(), self.sieves[k + 1].ln());
        let t = (d.ln() - a) / (b - a);
        self.passing[k] + t * (self.passing[k + 1] - self.passing[k])
    }

    /// Size classes between `d_min` and `d_max` (m): (lower size, upper size, mass fraction of
    /// the whole grading). Mass passing `d_min` is not included (it becomes filler).
    pub fn classes(&self, d_min: f64, d_max: f64) -> Vec<(f64, f64, f64)> {
        let mut edges: Vec<f64> = vec![d_min];
        edges.extend(
            self.sieves
                .iter()
                .copied()
                .filter(|&s| s > d_min && s < d_max),
        );
        edges.push(d_max);
        edges
            .windows(2)
            .map(|w| (w[0], w[1], self.passing_at(w[1]) - self.passing_at(w[0])))
            .filter(|c| c.2 > 0.0)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_interpolates() {
        let g = Grading::parse(
            "# c\nsieve_mm,passing_pct\n19,100\n1,20\n4.75,50\n",
            "g.csv",
        )
        .unwrap();
        assert_eq!(g.sieves.len(), 3);
        assert!((g.passing_at(1e-3) - 0.2).abs() < 1e-12);
        assert!((g.passing_at(19e-3) - 1.0).abs() < 1e-12);
        let c = g.classes(1e-3, 19e-3);
        let total: f64 = c.iter().map(|c| c.2).sum();
        assert!((total - 0.8).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_rows_with_line_numbers() {
        let e = Grading::parse("sieve_mm,passing_pct\n19,100\n4.75,abc\n", "g.csv").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert_eq!(e.field, "passing_pct");
        let e = Grading::parse("sieve_mm,passing_pct\n19,100\n4.75,120\n", "g.csv").unwrap_err();
        assert!(e.allowed.contains("[0, 100]"));
        let e = Grading::parse("sieve_mm,passing_pct\n19,40\n4.75,50\n", "g.csv").unwrap_err();
        assert_eq!(e.field, "passing_pct");
        let e = Grading::parse("size,pass\n19,40\n", "g.csv").unwrap_err();
        assert_eq!(e.field, "header");
        let e = Grading::parse("sieve_mm,passing_pct\n-1,40\n4,50\n", "g.csv").unwrap_err();
        assert_eq!(e.field, "sieve_mm");
    }
}
