//! Bad input gives one clear message (file, line, field, value, allowed range), exit code 2,
//! and no output directory.

use std::path::PathBuf;
use std::process::Command;

fn base_scene() -> String {
    let grading = std::fs::canonicalize("data/gradings/crushed_rock_20mm.csv").unwrap();
    std::fs::read_to_string("tests/data/tiny_monotonic.toml")
        .unwrap()
        .replace(
            "../../data/gradings/crushed_rock_20mm.csv",
            grading.to_str().unwrap(),
        )
}

/// Writes the scene, runs `cemdem run`, returns (exit code, stderr, scene path, out dir).
fn run_with(name: &str, scene: &str) -> (i32, String, PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("cemdem-bad-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        path,
        out,
    )
}

fn expect_error(name: &str, scene: &str, needles: &[&str]) {
    let (code, err, path, out) = run_with(name, scene);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr: {err}");
    assert_eq!(
        err.lines().count(),
        1,
        "{name}: one line expected, got: {err}"
    );
    assert!(
        err.contains(path.to_str().unwrap()),
        "{name}: file not named: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{name}: `{n}` missing in: {err}");
    }
    assert!(!out.exists(), "{name}: output directory left behind");
    assert!(
        !out.with_file_name("out.partial").exists(),
        "{name}: partial output left behind"
    );
}

fn replace_line(scene: &str, key: &str, new: &str) -> String {
    scene
        .lines()
        .map(|l| {
            if l.trim_start().starts_with(&format!("{key} =")) {
                new.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn unknown_key() {
    let s = base_scene().replace("[specimen]\n", "[specimen]\ncolour = \"red\"\n");
    expect_error("unknown", &s, &[":3", "colour", "unknown field"]);
}

#[test]
fn missing_field() {
    let s = replace_line(&base_scene(), "porosity", "");
    expect_error("missing", &s, &["porosity", "missing field"]);
}

#[test]
fn zero_size() {
    let s = replace_line(&base_scene(), "depth_mm", "depth_mm = 0.0");
    expect_error(
        "zero",
        &s,
        &["specimen.depth_mm", "= 0.0", "must be > 0", ":4"],
    );
}

#[test]
fn negative_stiffness() {
    let s = replace_line(
        &base_scene(),
        "contact_modulus_gpa",
        "contact_modulus_gpa = -1.55",
    );
    expect_error(
        "stiffness",
        &s,
        &["material.contact_modulus_gpa", "-1.55", "must be > 0"],
    );
}

#[test]
fn porosity_out_of_range() {
    for (name, v) in [("porosity-high", "0.6"), ("porosity-zero", "0.0")] {
        let s = replace_line(&base_scene(), "porosity", &format!("porosity = {v}"));
        expect_error(name, &s, &["specimen.porosity", v, "(0, 0.5)"]);
    }
}

#[test]
fn cohesion_below_tension_cap() {
    let s = replace_line(&base_scene(), "cohesion_kpa", "cohesion_kpa = 20.0");
    expect_error(
        "cohesion",
        &s,
        &["material.cohesion_kpa", "20", "must exceed", "26.93"],
    );
}

#[test]
fn dilation_not_positive() {
    let s = replace_line(
        &base_scene(),
        "dilation_angle_deg",
        "dilation_angle_deg = 0.0",
    );
    expect_error(
        "dilation",
        &s,
        &["material.dilation_angle_deg", "= 0", "(0, 90)"],
    );
}

#[test]
fn unreadable_grading_file() {
    let s = replace_line(
        &base_scene(),
        "grading_file",
        "grading_file = \"/nonexistent/grading.csv\"",
    );
    expect_error(
        "grading-missing",
        &s,
        &["grading_file", "/nonexistent/grading.csv", "unreadable"],
    );
}

#[test]
fn grading_file_with_a_bad_cell() {
    let dir = std::env::temp_dir().join(format!("cemdem-bad-{}-gradingcell", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let g = dir.join("grading.csv");
    std::fs::write(&g, "sieve_mm,passing_pct\n19,100\n9.5,seventy\n1,20\n").unwrap();
    let s = replace_line(
        &base_scene(),
        "grading_file",
        &format!("grading_file = \"{}\"", g.display()),
    );
    let (code, err, _, out) = run_with("gradingcell", &s);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{}:3", g.display())), "{err}");
    assert!(
        err.contains("passing_pct") && err.contains("seventy") && err.contains("[0, 100]"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn unknown_key_in_the_test_section_and_unknown_test_kind() {
    let s = base_scene().replace("span_mm = 75.0\n", "span_mm = 75.0\nspeed = 3\n");
    expect_error("unknown-test-key", &s, &["speed", "unknown field"]);
    let s = base_scene().replace("kind = \"monotonic\"", "kind = \"fatigue\"");
    expect_error("unknown-kind", &s, &["fatigue", "unknown variant"]);
}

#[test]
fn cyclic_scene_errors() {
    let grading = std::fs::canonicalize("data/gradings/crushed_rock_20mm.csv").unwrap();
    let cyclic = std::fs::read_to_string("tests/data/tiny_cyclic.toml")
        .unwrap()
        .replace(
            "../../data/gradings/crushed_rock_20mm.csv",
            grading.to_str().unwrap(),
        );
    // Stress ratio outside (0, 1.2].
    let s = replace_line(&cyclic, "stress_ratio", "stress_ratio = 1.5");
    expect_error("sr-high", &s, &["test.stress_ratio", "1.5", "(0, 1.2"]);
    // A cyclic scene needs its fatigue parameters.
    let s =
        cyclic.split("[fatigue]").next().unwrap().to_string() + "[numerics]\nrecord_every = 50\n";
    expect_error("no-fatigue", &s, &["fatigue", "needs a [fatigue] section"]);
    // ω outside (0, 1).
    let s = replace_line(&cyclic, "omega", "omega = 1.4");
    expect_error("omega", &s, &["fatigue.omega", "1.4", "(0, 1)"]);
    // A fatigue form that does not exist, and an initial crack outside (0, 1).
    let s = replace_line(&cyclic, "omega", "omega = 0.84\ndisplacement = \"bogus\"");
    expect_error("form", &s, &["bogus", "damage_only", "force_preserving"]);
    let s = replace_line(&cyclic, "omega", "omega = 0.84\ninitial_crack = 1.5");
    expect_error("crack", &s, &["fatigue.initial_crack", "1.5", "(0, 1)"]);
    let s = replace_line(&cyclic, "omega", "omega = 0.84\ntransition_damage = -0.1");
    expect_error(
        "transition",
        &s,
        &["fatigue.transition_damage", "-0.1", "[0, 1]"],
    );
    // A crossing slack outside [0, 10).
    let s = replace_line(
        &cyclic,
        "stress_ratio",
        "stress_ratio = 0.85\njump_crossing_slack = -1",
    );
    expect_error("slack", &s, &["test.jump_crossing_slack", "-1", "[0, 10)"]);
}

#[test]
fn sn_rejects_bad_stress_ratios_and_samples_nothing() {
    let dir = std::env::temp_dir().join(format!("cemdem-bad-{}-sn", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out");
    for bad in ["0.7,1.5", "0,0.8", "-0.2"] {
        let o = Command::new(env!("CARGO_BIN_EXE_cemdem"))
            .args([
                "sn",
                "tests/data/tiny_cyclic.toml",
                "--stress-ratios",
                bad,
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("--stress-ratios") && err.contains("(0, 1.2]"),
            "{bad}: {err}"
        );
        assert!(!out.exists());
    }
}
