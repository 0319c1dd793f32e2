//! The design-parameter table and its Markdown, CSV and HTML forms.

use serde::Serialize;

use super::Inputs;
use super::austroads::{Reliability, allowable_strain, k_strain};
use super::fits::{fit_strain_form, fit_stress_ratio_form};
use crate::error::Result;

/// z of the 10 % lower characteristic value (normal).
const Z10: f64 = 1.281_551_565_5;

/// One row: a quantity, its value, unit and source.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// What it is.
    pub quantity: String,
    /// Its value (NaN when not available: `n/a` in the Markdown and HTML tables, an empty
    /// cell in the CSV, `null` in the JSON).
    pub value: f64,
    /// Unit.
    pub unit: String,
    /// Where it comes from.
    pub source: String,
}

/// Allowable strain for one project reliability.
#[derive(Debug, Clone, Serialize)]
pub struct AllowableRow {
    /// Project reliability (%).
    pub reliability_pct: f64,
    /// Reliability factor.
    pub rf: f64,
    /// Allowable strain (με) at 10⁵, 10⁶, 10⁷ repetitions.
    pub strain_micro: [f64; 3],
}

/// The whole table.
#[derive(Debug, Clone, Serialize)]
pub struct DesignTable {
    /// Material name.
    pub material: String,
    /// Property rows.
    pub rows: Vec<Row>,
    /// Presumptive allowable strains.
    pub allowable: Vec<AllowableRow>,
    /// Notes (what was left out and why).
    pub notes: Vec<String>,
}

const PRESUMPTIVE: &str = "Austroads presumptive relation N = RF·[(113000/E^0.804 + 191)/με]^12 at the material's modulus (recalled, not verified)";

/// Builds the table.
///
/// Long because one row per design quantity, each with its source, in the order of the table.
pub fn build(material: &str, inputs: &Inputs, rf: &[Reliability]) -> DesignTable {
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    let mut row = |q: &str, v: f64, u: &str, s: &str| {
        rows.push(Row {
            quantity: q.into(),
            value: v,
            unit: u.into(),
            source: s.into(),
        })
    };
    let mut modulus = None;
    let mut strength = None;
    if let Some(m) = &inputs.monotonic {
        row(
            "flexural strength, mean",
            m.strength_mean_mpa,
            "MPa",
            &m.source,
        );
        match m.strength_sd_mpa {
            Some(sd) => row(
                "flexural strength, 10 % characteristic (mean − 1.28 sd)",
                m.strength_mean_mpa - Z10 * sd,
                "MPa",
                &m.source,
            ),
            None => notes.push("No 10 % characteristic strength: the input gives a mean only (run an ensemble for the scatter).".into()),
        }
        row(
            "flexural modulus, mean",
            m.modulus_mean_mpa,
            "MPa",
            &m.source,
        );
        if let Some(e) = m.strain_at_break_micro {
            row("strain at break (at peak stress), mean", e, "µε", &m.source);
        }
        modulus = Some(m.modulus_mean_mpa);
        strength = Some(m.strength_mean_mpa);
    } else {
        notes.push(
            "No monotonic input: strength, modulus and the presumptive relation are left out."
                .into(),
        );
    }
    if let Some(f) = &inputs.fatigue {
        let failures: Vec<_> = f.tests.iter().filter(|t| !t.test.runout).collect();
        let runouts = f.tests.len() - failures.len();
        let src = format!("fit to {} S–N failures of {}", failures.len(), f.source);
        if runouts > 0 {
            notes.push(format!(
                "{runouts} runout(s) left out of the least-squares fits (ASTM E739 practice)."
            ));
        }
        let sr_pts: Vec<(f64, f64)> = failures
            .iter()
            .map(|t| (t.test.stress_ratio, t.test.cycles))
            .collect();
        let n_max = failures.iter().map(|t| t.test.cycles).fold(0.0, f64::max);
        if !failures.is_empty() && n_max < 1e5 {
            notes.push(format!(
                "The values at 10⁵ cycles extrapolate the fitted lines beyond the longest tested \
                 life ({n_max:.0} cycles); ASTM E739 treats a line as valid only inside the tested range."
            ));
        }
        if let Some(fit) = fit_stress_ratio_form(&sr_pts) {
            row("stress-ratio form SR = a − b·log10 N: a", fit.a, "–", &src);
            row("stress-ratio form: b", fit.b, "per decade", &src);
            let sr5 = fit.ratio_at(1e5);
            row("stress ratio at 10⁵ cycles", sr5, "–", &src);
            if let Some(s) = strength {
                row(
                    "stress at 10⁵ cycles",
                    sr5 * s,
                    "MPa",
                    &format!("{src} × mean strength"),
                );
            }
            row(
                "fatigue-life scatter σ(log10 N) about the line",
                fit.s_log10_n,
                "decades",
                &src,
            );
        } else {
            notes.push(
                "Stress-ratio form not fitted: fewer than 3 failures, or one stress ratio only."
                    .into(),
            );
        }
        let strain_pts: Vec<(f64, f64)> = failures
            .iter()
            .filter_map(|t| {
                let e = t.strain_micro.or_else(|| match (strength, modulus) {
                    (Some(s), Some(e)) if e > 0.0 => Some(t.test.stress_ratio * s / e * 1e6),
                    _ => None,
                })?;
                Some((e, t.test.cycles))
            })
            .collect();
        if let Some(fit) = fit_strain_form(&strain_pts) {
            row("strain form N = (K/με)^n: K", fit.k_micro, "µε", &src);
            row("strain form: n", fit.n, "–", &src);
            row("strain at 10⁵ cycles", fit.strain_at(1e5), "µε", &src);
        } else {
            notes.push("Strain form not fitted: fewer than 3 failures with a strain, or one strain level only.".into());
        }
    } else {
        notes.push("No fatigue input: the laboratory fatigue relationships are left out.".into());
    }
    let mut allowable = Vec::new();
    if let Some(e) = modulus.filter(|e| *e > 0.0) {
        row(
            "presumptive K(E) = 113000/E^0.804 + 191",
            k_strain(e),
            "µε",
            PRESUMPTIVE,
        );
        for r in rf {
            allowable.push(AllowableRow {
                reliability_pct: r.reliability_pct,
                rf: r.rf,
                strain_micro: [1e5, 1e6, 1e7].map(|n| allowable_strain(e, n, r.rf)),
            });
        }
        notes.push("The presumptive relation was set up for in-service design moduli of real cemented layers (2000–20000 MPa); applied to a modulus outside that range it is an extrapolation.".into());
    }
    DesignTable {
        material: material.into(),
        rows,
        allowable,
        notes,
    }
}

fn fmt(v: f64) -> String {
    if !v.is_finite() {
        "n/a".into()
    } else if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The table's files as (name, text): `design.md`, `design.csv`, `design_allowable.csv`,
/// `design.html` and `design.json`.
pub fn render(t: &DesignTable) -> Result<Vec<(&'static str, String)>> {
    let mut md = format!(
        "# Design parameters — {}\n\n| quantity | value | unit | source |\n|---|---|---|---|\n",
        t.material
    );
    let mut csv = String::from("quantity,value,unit,source\n");
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Design parameters — {m}</title>\
         <style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:4px 8px}}</style></head><body>\
         <h1>Design parameters — {m}</h1><table id=\"design\"><tr><th>quantity</th><th>value</th><th>unit</th><th>source</th></tr>\n",
        m = html_escape(&t.material)
    );
    for r in &t.rows {
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            r.quantity,
            fmt(r.value),
            r.unit,
            r.source
        ));
        // A value that is not available is an empty cell.
        csv.push_str(&format!(
            "\"{}\",{},\"{}\",\"{}\"\n",
            r.quantity,
            if r.value.is_finite() {
                r.value.to_string()
            } else {
                String::new()
            },
            r.unit,
            r.source.replace('"', "'")
        ));
        html.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            html_escape(&r.quantity),
            fmt(r.value),
            html_escape(&r.unit),
            html_escape(&r.source)
        ));
    }
    html.push_str("</table>\n");
    let mut acsv = String::from(
        "project_reliability_pct,rf,strain_1e5_micro,strain_1e6_micro,strain_1e7_micro\n",
    );
    if !t.allowable.is_empty() {
        md.push_str(&format!("\n## Allowable strain (µε), {PRESUMPTIVE}; reliability factors from data/austroads/reliability_factors.csv (recalled, not verified)\n\n| project reliability | RF | 10⁵ | 10⁶ | 10⁷ |\n|---|---|---|---|---|\n"));
        html.push_str(&format!("<h2>Allowable strain (µε)</h2><p>{}; reliability factors recalled, not verified.</p><table id=\"allowable\"><tr><th>project reliability</th><th>RF</th><th>10⁵</th><th>10⁶</th><th>10⁷</th></tr>\n", html_escape(PRESUMPTIVE)));
        for a in &t.allowable {
            let [s5, s6, s7] = a.strain_micro;
            md.push_str(&format!(
                "| {} % | {} | {:.1} | {:.1} | {:.1} |\n",
                a.reliability_pct, a.rf, s5, s6, s7
            ));
            acsv.push_str(&format!("{},{},{s5},{s6},{s7}\n", a.reliability_pct, a.rf));
            html.push_str(&format!(
                "<tr><td>{} %</td><td>{}</td><td>{s5:.1}</td><td>{s6:.1}</td><td>{s7:.1}</td></tr>\n",
                a.reliability_pct, a.rf
            ));
        }
        html.push_str("</table>\n");
    }
    if !t.notes.is_empty() {
        md.push_str("\n## Notes\n\n");
        html.push_str("<h2>Notes</h2><ul>\n");
        for n in &t.notes {
            md.push_str(&format!("- {n}\n"));
            html.push_str(&format!("<li>{}</li>\n", html_escape(n)));
        }
        html.push_str("</ul>\n");
    }
    html.push_str("</body></html>\n");
    Ok(vec![
        ("design.md", md),
        ("design.csv", csv),
        ("design_allowable.csv", acsv),
        ("design.html", html),
        ("design.json", serde_json::to_string_pretty(t)?),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_value_is_an_empty_cell_and_n_a_never_nan() {
        let t = DesignTable {
            material: "m".into(),
            rows: vec![
                Row {
                    quantity: "flexural strength, mean".into(),
                    value: f64::NAN,
                    unit: "MPa".into(),
                    source: "s".into(),
                },
                Row {
                    quantity: "flexural modulus, mean".into(),
                    value: 9000.0,
                    unit: "MPa".into(),
                    source: "s".into(),
                },
            ],
            allowable: Vec::new(),
            notes: Vec::new(),
        };
        let files = render(&t).unwrap();
        for (name, text) in &files {
            assert!(
                !text.contains("NaN") && !text.contains("nan,"),
                "{name}: {text}"
            );
        }
        let csv = &files.iter().find(|(n, _)| *n == "design.csv").unwrap().1;
        assert!(
            csv.contains("\"flexural strength, mean\",,\"MPa\""),
            "{csv}"
        );
        assert!(
            csv.contains("\"flexural modulus, mean\",9000,\"MPa\""),
            "{csv}"
        );
        let md = &files.iter().find(|(n, _)| *n == "design.md").unwrap().1;
        assert!(md.contains("| flexural strength, mean | n/a |"), "{md}");
    }
}
