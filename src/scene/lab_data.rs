//! Laboratory data files (CSV, read with polars): monotonic flexural curves,
//! modulus-degradation curves and S–N points.
//!
//! Schemas (`docs/calibration.md`, "Lab data"):
//! - monotonic curve, one file per beam: `flexural_strain,flexural_stress_mpa`;
//! - modulus degradation, one file per beam: `cycle` and either `flexural_modulus_mpa` or
//!   `modulus_ratio`;
//! - S–N: `stress_ratio,cycles_to_failure,runout` (`runout` is 0/1 or true/false; a runout is
//!   a right-censored life).
//!
//! Lines starting with `#` before the header are provenance comments (generated twin data
//! says there how it was made). Every cell is checked; errors name the file, the line, the
//! column, the value and what is allowed. Strain written in microstrain where strain is
//! expected is detected from its magnitude.

use std::io::Cursor;
use std::path::Path;

use polars::prelude::*;
use polars_io::prelude::*;

use crate::error::InputError;

/// One monotonic flexural curve (SI: strain –, stress Pa).
#[derive(Debug, Clone, PartialEq)]
pub struct FlexuralCurve {
    /// File it came from.
    pub file: String,
    /// Flexural strain (–).
    pub strain: Vec<f64>,
    /// Flexural stress (Pa).
    pub stress: Vec<f64>,
}

impl FlexuralCurve {
    /// Peak stress (Pa).
    pub fn peak(&self) -> f64 {
        self.stress.iter().copied().fold(0.0, f64::max)
    }
}

/// One modulus-degradation curve, as modulus ratios E_N / E_first.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DegradationCurve {
    /// File it came from.
    pub file: String,
    /// Cycle numbers (increasing).
    pub cycle: Vec<f64>,
    /// Modulus ratio (the first row's modulus is 1 when moduli were given).
    pub ratio: Vec<f64>,
}

/// One S–N test result: of a lab test, of a model run, or a point of a figure.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SnPoint {
    /// Peak stress / flexural strength.
    pub stress_ratio: f64,
    /// Cycles to failure, or cycles reached by a runout.
    pub cycles: f64,
    /// True if the test stopped without failure (right-censored).
    pub runout: bool,
}

/// A table of string cells with the file line of each row (the reader of every data CSV).
pub(crate) struct Table {
    file: String,
    frame: DataFrame,
    lines: Vec<usize>,
}

impl Table {
    /// Reads a CSV file (leading `#` comments allowed) as text cells.
    pub(crate) fn read(path: &Path) -> Result<Self, InputError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| InputError {
            file: file.clone(),
            line: None,
            field: "file".into(),
            value: format!("unreadable ({e})"),
            allowed: "a readable CSV file".into(),
        })?;
        Self::parse(&text, &file)
    }

    /// Parses CSV text read from `file` (named in errors).
    pub(crate) fn parse(text: &str, file: &str) -> Result<Self, InputError> {
        let file = file.to_string();
        let err = |line: Option<usize>, field: &str, value: String, allowed: &str| InputError {
            file: file.clone(),
            line,
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        // Leading `#` comments are provenance; data rows keep their file line numbers.
        let mut body = String::new();
        let mut lines = Vec::new();
        let mut header_seen = false;
        for (k, raw) in text.lines().enumerate() {
            let t = raw.trim();
            if t.is_empty() || (!header_seen && t.starts_with('#')) {
                continue;
            }
            if header_seen {
                lines.push(k + 1);
            }
            header_seen = true;
            body.push_str(raw);
            body.push('\n');
        }
        if lines.is_empty() {
            return Err(err(
                None,
                "rows",
                "none".into(),
                "a header line and at least one data row",
            ));
        }
        let frame = CsvReadOptions::default()
            .with_has_header(true)
            .with_infer_schema_length(Some(0))
            .into_reader_with_file_handle(Cursor::new(body.into_bytes()))
            .finish()
            .map_err(|e| {
                err(
                    None,
                    "csv",
                    e.to_string(),
                    "well-formed comma-separated rows",
                )
            })?;
        if frame.height() == 0 || frame.height() > lines.len() {
            return Err(err(
                None,
                "rows",
                format!("{} parsed from {} lines", frame.height(), lines.len()),
                "a header line and one data row per line",
            ));
        }
        Ok(Self { file, frame, lines })
    }

    fn columns(&self) -> Vec<String> {
        self.frame
            .get_column_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    fn has(&self, name: &str) -> bool {
        self.columns().iter().any(|c| c == name)
    }

    fn missing(&self, name: &str, expected: &str) -> InputError {
        InputError {
            file: self.file.clone(),
            line: Some(self.header_line()),
            field: name.into(),
            value: format!("missing (header has {})", self.columns().join(",")),
            allowed: format!("a header with the columns {expected}"),
        }
    }

    /// An input error at data row `row` of column `field`.
    pub(crate) fn error_at(
        &self,
        row: usize,
        field: &str,
        value: String,
        allowed: &str,
    ) -> InputError {
        InputError {
            file: self.file.clone(),
            line: self.lines.get(row).copied(),
            field: field.into(),
            value,
            allowed: allowed.into(),
        }
    }

    fn header_line(&self) -> usize {
        self.lines.first().map_or(1, |l| l - 1)
    }

    /// The column's cells as text, with their lines.
    fn cells(&self, name: &str, expected: &str) -> Result<Vec<(usize, String)>, InputError> {
        let col = self
            .frame
            .column(name)
            .map_err(|_| self.missing(name, expected))?;
        let s = col
            .as_materialized_series()
            .cast(&DataType::String)
            .map_err(|e| InputError {
                file: self.file.clone(),
                line: None,
                field: name.into(),
                value: e.to_string(),
                allowed: "text or numbers".into(),
            })?;
        let ca = s.str().map_err(|e| InputError {
            file: self.file.clone(),
            line: None,
            field: name.into(),
            value: e.to_string(),
            allowed: "text or numbers".into(),
        })?;
        Ok(ca
            .iter()
            .enumerate()
            .map(|(i, v)| {
                (
                    self.lines.get(i).copied().unwrap_or(0),
                    v.unwrap_or("").trim().to_string(),
                )
            })
            .collect())
    }

    /// Non-negative finite numbers of a column.
    pub(crate) fn numbers(&self, name: &str, expected: &str) -> Result<Vec<f64>, InputError> {
        self.cells(name, expected)?
            .into_iter()
            .map(|(line, v)| {
                let bad = |allowed: &str| InputError {
                    file: self.file.clone(),
                    line: Some(line),
                    field: name.into(),
                    value: if v.is_empty() {
                        "empty".into()
                    } else {
                        v.clone()
                    },
                    allowed: allowed.into(),
                };
                let x: f64 = v.parse().map_err(|_| bad("a number"))?;
                if !x.is_finite() {
                    return Err(bad("a finite number"));
                }
                if x < 0.0 {
                    return Err(bad("a value ≥ 0"));
                }
                Ok(x)
            })
            .collect()
    }
}

const CURVE_COLUMNS: &str = "flexural_strain,flexural_stress_mpa";

/// Largest plausible flexural strain of a cemented beam; more means microstrain was given.
const MAX_STRAIN: f64 = 0.02;

/// Reads one monotonic curve (`flexural_strain,flexural_stress_mpa`).
pub fn read_flexural_curve(path: &Path) -> Result<FlexuralCurve, InputError> {
    flexural_curve(Table::read(path)?)
}

/// Parses one monotonic curve from CSV text (`file` names it in errors).
pub fn parse_flexural_curve(text: &str, file: &str) -> Result<FlexuralCurve, InputError> {
    flexural_curve(Table::parse(text, file)?)
}

fn flexural_curve(t: Table) -> Result<FlexuralCurve, InputError> {
    let strain = t.numbers("flexural_strain", CURVE_COLUMNS)?;
    let stress = t.numbers("flexural_stress_mpa", CURVE_COLUMNS)?;
    if let Some((i, &e)) = strain
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .filter(|(_, e)| **e > MAX_STRAIN)
    {
        let micro = (10.0..=1e5).contains(&e);
        return Err(InputError {
            file: t.file.clone(),
            line: t.lines.get(i).copied(),
            field: "flexural_strain".into(),
            value: format!("{e}"),
            allowed: if micro {
                format!(
                    "strain (–), not microstrain: this column looks like microstrain \
                     (largest {e}); divide it by 10⁶ (largest allowed {MAX_STRAIN})"
                )
            } else {
                format!("a strain ≤ {MAX_STRAIN}")
            },
        });
    }
    if let Some(i) = (1..strain.len()).find(|&i| strain[i] < strain[i - 1]) {
        return Err(InputError {
            file: t.file.clone(),
            line: t.lines.get(i).copied(),
            field: "flexural_strain".into(),
            value: format!("{} after {}", strain[i], strain[i - 1]),
            allowed: "strains that do not decrease down the file".into(),
        });
    }
    if strain.len() < 3 {
        return Err(InputError {
            file: t.file.clone(),
            line: None,
            field: "rows".into(),
            value: strain.len().to_string(),
            allowed: "at least 3 points on a curve".into(),
        });
    }
    Ok(FlexuralCurve {
        file: t.file,
        strain,
        stress: stress.into_iter().map(|s| s * 1e6).collect(),
    })
}

/// Reads one modulus-degradation curve (`cycle` and `flexural_modulus_mpa` or
/// `modulus_ratio`).
pub fn read_degradation(path: &Path) -> Result<DegradationCurve, InputError> {
    degradation(Table::read(path)?)
}

/// Parses one modulus-degradation curve from CSV text (`file` names it in errors).
pub fn parse_degradation(text: &str, file: &str) -> Result<DegradationCurve, InputError> {
    degradation(Table::parse(text, file)?)
}

fn degradation(t: Table) -> Result<DegradationCurve, InputError> {
    const COLS: &str = "cycle and flexural_modulus_mpa (or modulus_ratio)";
    let cycle = t.numbers("cycle", COLS)?;
    let ratio = if t.has("modulus_ratio") {
        let r = t.numbers("modulus_ratio", COLS)?;
        if let Some(i) = r.iter().position(|&x| x > 1.5) {
            return Err(InputError {
                file: t.file.clone(),
                line: t.lines.get(i).copied(),
                field: "modulus_ratio".into(),
                value: format!("{}", r[i]),
                allowed: "a ratio E_N/E_1 in 0–1.5 (give moduli in flexural_modulus_mpa)".into(),
            });
        }
        r
    } else if t.has("flexural_modulus_mpa") {
        let m = t.numbers("flexural_modulus_mpa", COLS)?;
        let first = m.first().copied().unwrap_or(0.0);
        if first <= 0.0 {
            return Err(InputError {
                file: t.file.clone(),
                line: t.lines.first().copied(),
                field: "flexural_modulus_mpa".into(),
                value: format!("{first}"),
                allowed: "a first modulus > 0".into(),
            });
        }
        m.into_iter().map(|x| x / first).collect()
    } else {
        return Err(t.missing("modulus_ratio", COLS));
    };
    if let Some(i) = (1..cycle.len()).find(|&i| cycle[i] <= cycle[i - 1]) {
        return Err(InputError {
            file: t.file.clone(),
            line: t.lines.get(i).copied(),
            field: "cycle".into(),
            value: format!("{} after {}", cycle[i], cycle[i - 1]),
            allowed: "increasing cycle numbers".into(),
        });
    }
    Ok(DegradationCurve {
        file: t.file,
        cycle,
        ratio,
    })
}

/// Reads S–N points (`stress_ratio,cycles_to_failure,runout`).
pub fn read_sn(path: &Path) -> Result<Vec<SnPoint>, InputError> {
    sn_points(Table::read(path)?)
}

/// Parses S–N points from CSV text (`file` names it in errors).
pub fn parse_sn(text: &str, file: &str) -> Result<Vec<SnPoint>, InputError> {
    sn_points(Table::parse(text, file)?)
}

fn sn_points(t: Table) -> Result<Vec<SnPoint>, InputError> {
    const COLS: &str = "stress_ratio,cycles_to_failure,runout";
    let sr = t.numbers("stress_ratio", COLS)?;
    let n = t.numbers("cycles_to_failure", COLS)?;
    let runout: Vec<bool> = t
        .cells("runout", COLS)?
        .into_iter()
        .map(|(line, v)| match v.to_ascii_lowercase().as_str() {
            "0" | "false" | "no" => Ok(false),
            "1" | "true" | "yes" => Ok(true),
            _ => Err(InputError {
                file: t.file.clone(),
                line: Some(line),
                field: "runout".into(),
                value: if v.is_empty() { "empty".into() } else { v },
                allowed: "0 or 1 (true or false)".into(),
            }),
        })
        .collect::<Result<_, _>>()?;
    for (i, (&s, &c)) in sr.iter().zip(&n).enumerate() {
        let line = t.lines.get(i).copied();
        if !(0.0 < s && s <= 1.0) {
            return Err(InputError {
                file: t.file.clone(),
                line,
                field: "stress_ratio".into(),
                value: format!("{s}"),
                allowed: "a stress ratio in (0, 1] (percent? divide by 100)".into(),
            });
        }
        if c < 1.0 {
            return Err(InputError {
                file: t.file.clone(),
                line,
                field: "cycles_to_failure".into(),
                value: format!("{c}"),
                allowed: "a cycle count ≥ 1".into(),
            });
        }
    }
    Ok(sr
        .into_iter()
        .zip(n)
        .zip(runout)
        .map(|((stress_ratio, cycles), runout)| SnPoint {
            stress_ratio,
            cycles,
            runout,
        })
        .collect())
}

/// Per stress ratio: (stress ratio, tests, failures, median log10 N of the failures), by a
/// polars lazy group-by; for the data summary of a campaign.
pub fn sn_groups(points: &[SnPoint]) -> Result<Vec<(f64, u32, u32, f64)>, PolarsError> {
    let df = df!(
        "sr" => points.iter().map(|p| (p.stress_ratio * 1e4).round() / 1e4).collect::<Vec<_>>(),
        "log_n" => points.iter().map(|p| p.cycles.log10()).collect::<Vec<_>>(),
        "failed" => points.iter().map(|p| u32::from(!p.runout)).collect::<Vec<_>>(),
    )?;
    let out = df
        .lazy()
        .group_by([col("sr")])
        .agg([
            col("log_n").count().alias("tests"),
            col("failed").sum().alias("failures"),
            col("log_n")
                .filter(col("failed").eq(lit(1u32)))
                .median()
                .alias("median_log_n"),
        ])
        .sort(["sr"], Default::default())
        .collect()?;
    let sr = out.column("sr")?.f64()?.clone();
    let tests = out.column("tests")?.cast(&DataType::UInt32)?;
    let fails = out.column("failures")?.cast(&DataType::UInt32)?;
    let med = out.column("median_log_n")?.f64()?.clone();
    let tests = tests.u32()?;
    let fails = fails.u32()?;
    Ok((0..out.height())
        .map(|i| {
            (
                sr.get(i).unwrap_or(f64::NAN),
                tests.get(i).unwrap_or(0),
                fails.get(i).unwrap_or(0),
                med.get(i).unwrap_or(f64::NAN),
            )
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("cemdem-lab-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp dir");
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p
    }

    #[test]
    fn reads_a_curve_with_comments() {
        let p = write(
            "c.csv",
            "# twin data\nflexural_strain,flexural_stress_mpa\n0,0\n1e-4,0.5\n2e-4,0.8\n",
        );
        let c = read_flexural_curve(&p).expect("valid");
        assert_eq!(c.strain, vec![0.0, 1e-4, 2e-4]);
        assert!((c.peak() - 0.8e6).abs() < 1e-6);
    }

    #[test]
    fn names_line_and_column_of_bad_cells() {
        let p = write(
            "bad.csv",
            "# c\nflexural_strain,flexural_stress_mpa\n0,0\n1e-4,abc\n",
        );
        let e = read_flexural_curve(&p).expect_err("non-numeric");
        assert_eq!(e.line, Some(4));
        assert_eq!(e.field, "flexural_stress_mpa");
        let p = write(
            "neg.csv",
            "flexural_strain,flexural_stress_mpa\n0,0\n1e-4,-1\n",
        );
        let e = read_flexural_curve(&p).expect_err("negative");
        assert_eq!((e.line, e.allowed.as_str()), (Some(3), "a value ≥ 0"));
        let p = write("miss.csv", "strain,flexural_stress_mpa\n0,0\n");
        let e = read_flexural_curve(&p).expect_err("misnamed");
        assert_eq!(e.field, "flexural_strain");
        assert!(e.value.contains("strain,flexural_stress_mpa"), "{e}");
    }

    #[test]
    fn detects_microstrain() {
        let p = write(
            "micro.csv",
            "flexural_strain,flexural_stress_mpa\n0,0\n80,0.5\n160,0.8\n",
        );
        let e = read_flexural_curve(&p).expect_err("microstrain");
        assert!(e.allowed.contains("microstrain"), "{e}");
        assert_eq!(e.line, Some(4));
    }

    #[test]
    fn reads_sn_and_groups_it() {
        let p = write(
            "sn.csv",
            "stress_ratio,cycles_to_failure,runout\n0.8,1000,0\n0.8,3000,0\n0.7,1e6,1\n0.7,2e5,0\n",
        );
        let sn = read_sn(&p).expect("valid");
        assert_eq!(sn.len(), 4);
        assert!(sn[2].runout);
        let g = sn_groups(&sn).expect("groups");
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].1, g[0].2), (2, 1));
        assert!((g[0].3 - 2e5f64.log10()).abs() < 1e-12);
        assert!((g[1].3 - 0.5 * (3.0 + 3000f64.log10())).abs() < 1e-12);
        let p = write(
            "sn_bad.csv",
            "stress_ratio,cycles_to_failure,runout\n80,1000,0\n",
        );
        let e = read_sn(&p).expect_err("percent");
        assert!(e.allowed.contains("percent"));
    }

    #[test]
    fn degradation_from_moduli() {
        let p = write(
            "d.csv",
            "cycle,flexural_modulus_mpa\n1,5000\n10,4500\n100,4000\n",
        );
        let d = read_degradation(&p).expect("valid");
        assert_eq!(d.ratio, vec![1.0, 0.9, 0.8]);
    }
}
