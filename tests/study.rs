//! `cemdem study <knob>` on the tiny monotonic scene: the table, the Pareto column and the
//! cached reference.

use std::process::Command;

fn study(out: &std::path::Path) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args([
            "study",
            "time-step",
            "tests/data/tiny_monotonic.toml",
            "--settings",
            "0.9,0.5",
            "--reference",
            "0.2",
            "--threads",
            "1",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn time_step_study_writes_errors_a_pareto_front_and_caches_its_reference() {
    let out = std::env::temp_dir().join(format!("cemdem-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (ok, err) = study(&out);
    assert!(ok, "{err}");
    assert!(err.contains("reference: time_step_factor = 0.2"), "{err}");
    let csv = std::fs::read_to_string(out.join("error_vs_runtime.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert_eq!(rows[0][0], "0.2");
    let num = |r: &[&str], col: usize| -> f64 { r[col].parse().unwrap() };
    // Errors against the reference: strength, modulus, strain at peak, curve. A stable step
    // of 0.5–0.9 of the critical one changes the quasi-static response of this beam by
    // 0.1–0.3 % (measured; the leapfrog error falls with the step), so 1 % bounds it with
    // room, and the smaller step is the more accurate.
    let worst = |r: &[&str]| [4, 6, 8, 11].iter().map(|&c| num(r, c)).fold(0.0, f64::max);
    for r in &rows[1..] {
        for col in [4, 6, 8, 11] {
            let e = num(r, col);
            assert!(e.is_finite() && (0.0..0.01).contains(&e), "{csv}");
        }
    }
    assert_eq!(rows[1][0], "0.9");
    assert!(worst(&rows[2]) < worst(&rows[1]), "{csv}");
    // The Pareto column is the front of (wall time, worst error) over the settings (not the
    // reference), recomputed here from the other columns.
    for (k, r) in rows.iter().enumerate().skip(1) {
        let (w, e) = (num(r, 1), worst(r));
        let dominated = rows[1..].iter().any(|q| {
            let (w2, e2) = (num(q, 1), worst(q));
            w2 <= w && e2 <= e && (w2 < w || e2 < e)
        });
        assert_eq!(r[12], (!dominated).to_string(), "row {k}: {csv}");
    }
    assert_eq!(rows[0][12], "false", "the reference is not a candidate");
    assert!(
        std::fs::metadata(out.join("error_vs_runtime.svg"))
            .unwrap()
            .len()
            > 1000
    );
    // A second study reuses the cached reference.
    let _ = std::fs::remove_dir_all(&out);
    let (ok, err) = study(&out);
    assert!(ok && err.contains("reference from"), "{err}");
}

/// `cemdem study sensitivity`: one row per change of every `[material]` field, and the
/// physics the shape must show on the tiny beam: wider bonds and stronger bonds make a
/// stronger beam, narrower ones and no bond bending a weaker one.
#[test]
fn sensitivity_study_moves_the_peak_the_way_the_bonds_do() {
    let out = std::env::temp_dir().join(format!("cemdem-sens-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args([
            "study",
            "sensitivity",
            "tests/data/tiny_monotonic.toml",
            "--samples",
            "1",
            "--threads",
            "1",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    let peak = |field: &str, change: &str| -> f64 {
        csv.lines()
            .find(|l| l.starts_with(&format!("{field},{change},")))
            .and_then(|l| l.split(',').nth(6))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no row {field} {change} in\n{csv}"))
    };
    assert!(csv.lines().count() >= 1 + 1 + 17, "{csv}");
    assert!(peak("bond_width_ratio", "× 1.5") > 0.2);
    assert!(peak("bond_width_ratio", "× 0.5") < -0.2);
    assert!(peak("tensile_strength_kpa", "× 2") > 0.1);
    assert!(peak("bond_bending", "off") < -0.05);
    assert!(out.join("sensitivity.md").exists());
    let _ = std::fs::remove_dir_all(&out);
}
