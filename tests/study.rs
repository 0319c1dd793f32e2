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
    for r in &rows[1..] {
        for col in [4, 6, 8, 11] {
            let e: f64 = r[col].parse().unwrap();
            assert!(e.is_finite() && (0.0..0.5).contains(&e), "{csv}");
        }
    }
    assert!(rows[1..].iter().any(|r| r[12] == "true"), "{csv}");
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
