//! Stage 2 of a calibration end to end on the tiny beams: P_ult runs, cyclic DEM runs at the
//! data's stress ratio, the S–N misfit, the posterior with its noise scale from the data's
//! own scatter, a calibrated cyclic scene that `cemdem run` accepts (at the preset stage 2 ran
//! at), and a rerun that finds every DEM run in the run database. Stage 1 is pinned (bounds
//! ±0.1 %), so the test is about the fatigue stage's plumbing, not about recovery (that is
//! `calibration.rs` for stage 1 and README, "The shipped campaign", for stage 2).

mod common;

use common::{cemdem, summary};
use std::path::{Path, PathBuf};

fn abs(p: &str) -> PathBuf {
    std::fs::canonicalize(p).unwrap()
}

/// A campaign on one generated monotonic curve and two S–N lives at SR 0.95, fitting Paris
/// C alone over a range where the tiny beam fails within tens of cycles.
fn campaign(d: &Path) -> PathBuf {
    let o = cemdem(&[
        "twin",
        "tests/data/tiny_monotonic.toml",
        "--seeds",
        "11",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Lives 12 and 30 at one stress ratio: a pooled sd of log10(30/12)/√2 decades.
    let sn = d.join("sn.csv");
    std::fs::write(
        &sn,
        "stress_ratio,cycles_to_failure,runout\n0.95,12,0\n0.95,30,0\n",
    )
    .unwrap();
    let text = format!(
        r#"name = "fatigue_plumbing"
seed = 5
fidelity = "screening"

[monotonic]
scene = "{mono}"
curves = ["{curve}"]
specimens = 1
initial_points = 3
infill_points = 0
confirm_specimens = 1

[[monotonic.parameters]]
name = "contact_modulus_gpa"
lower = 1.5485
upper = 1.5515

# With the strengths free too, stage 1 fits the stress scale, and stage 2 runs at the
# reference stiffness with Paris C × λ^m.
[[monotonic.parameters]]
name = "tensile_strength_kpa"
also = ["cohesion_kpa"]
lower = 73.9
upper = 74.1

[fatigue]
scene = "{cyc}"
sn = "{sn}"
specimens = 1
initial_points = 3
infill_points = 0
confirm_specimens = 1
life_cap = 3
fidelity = "standard"

[[fatigue.parameters]]
name = "paris_c"
lower = 5e-10
upper = 5e-9
scale = "log"
"#,
        mono = abs("tests/data/tiny_monotonic.toml").display(),
        curve = d.join("beam_11.csv").display(),
        cyc = abs("tests/data/tiny_cyclic.toml").display(),
        sn = sn.display(),
    );
    let p = d.join("campaign.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn fatigue_stage_runs_end_to_end_with_its_noise_from_the_data_scatter() {
    let d = std::env::temp_dir().join(format!("cemdem-cal2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let camp = campaign(&d);
    let out = d.join("out");
    let args = [
        "calibrate",
        camp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o = cemdem(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    let f = &s["fatigue"];
    // Stage 2 ran at the reference stiffness, λ from stage 1 (within the bounds' 0.1 %); the
    // calibrated cyclic scene holds the physical material and the searched Paris C.
    let lambda = s["fatigue_stress_scale"]
        .as_f64()
        .expect("stage 2 at the reference");
    assert!((lambda - 1.0).abs() < 2e-3, "λ {lambda}");
    let cyclic = std::fs::read_to_string(out.join("calibrated_cyclic.toml")).unwrap();
    let value = |key: &str| -> f64 {
        cyclic
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{key} = ")))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {key} in\n{cyclic}"))
    };
    let e0 = s["monotonic"]["parameters"][0]["value"].as_f64().unwrap();
    assert!((value("contact_modulus_gpa") / e0 - 1.0).abs() < 1e-6);

    // The data's scatter, as pooled from the S–N file, and the noise scale built on it.
    let sigma = (30f64 / 12.0).log10() / 2f64.sqrt();
    let measured = s["fatigue_data_scatter"]["sn_decades"].as_f64().unwrap();
    assert!((measured - sigma).abs() < 1e-12, "{measured} vs {sigma}");
    let expected = f["expected_misfit"].as_f64().unwrap();
    assert!((expected - sigma * 2f64.sqrt()).abs() < 1e-12, "{expected}");
    let noise = f["noise_scale"].as_f64().unwrap();
    let misfit = f["misfit_calibration_packings"].as_f64().unwrap();
    assert_eq!(noise, expected.max(misfit).max(0.05));

    // The reported misfits are the S–N misfit of the lives the run database recorded for the
    // calibrated point (RMS of log10 N_model − log10 N_lab over the lab lives 12 and 30).
    let records: Vec<serde_json::Value> = std::fs::read_to_string(out.join("evaluations.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let record = |purpose: &str| {
        records
            .iter()
            .rfind(|r| r["stage"] == "fatigue" && r["purpose"] == purpose)
            .unwrap_or_else(|| panic!("no {purpose} record"))
    };
    let sn_misfit = |r: &serde_json::Value| {
        let n = r["lives"][0]["cycles"].as_f64().unwrap();
        (((n / 12.0).log10().powi(2) + (n / 30.0).log10().powi(2)) / 2.0).sqrt()
    };
    // The calibrated point is the surrogate optimum's run, or the best evaluated point when
    // its DEM misfit is lower (`choice`).
    let chosen = if f["choice"] == "surrogate_optimum" {
        record("optimum")
    } else {
        records
            .iter()
            .filter(|r| r["stage"] == "fatigue" && r["purpose"] != "confirm")
            .filter(|r| r["misfit"].is_number())
            .min_by(|a, b| {
                a["misfit"]
                    .as_f64()
                    .unwrap()
                    .total_cmp(&b["misfit"].as_f64().unwrap())
            })
            .unwrap()
    };
    for (field, r) in [
        ("misfit_calibration_packings", chosen),
        ("misfit_surrogate_optimum", record("optimum")),
        ("misfit_fresh_packings", record("confirm")),
    ] {
        let reported = f[field].as_f64().unwrap();
        let recomputed = sn_misfit(r);
        assert!(
            (reported - recomputed).abs() < 1e-12,
            "{field}: {reported} vs {recomputed}"
        );
    }

    // One free Paris parameter: no C–m pivot. The calibrated value is the point the chosen
    // record ran, and its precision is the posterior sd of ln C: the unit-cube sd times the
    // log range of the bounds.
    assert!(f["paris_pivot"].is_null());
    let c = &f["parameters"][0];
    assert_eq!(c["name"], "paris_c");
    let value = c["value"].as_f64().unwrap();
    assert_eq!(chosen["params"][0][1].as_f64(), Some(value));
    let (sd_unit, rel_sd) = (
        c["sd_unit"].as_f64().unwrap(),
        c["relative_sd"].as_f64().unwrap(),
    );
    assert!(
        (rel_sd - sd_unit * (5e-9f64 / 5e-10).ln()).abs() < 1e-9,
        "{rel_sd} vs {sd_unit}"
    );
    let range = c["range95"].as_array().unwrap();
    let mean = c["posterior_mean"].as_f64().unwrap();
    assert!(range[0].as_f64().unwrap() < mean && mean < range[1].as_f64().unwrap());

    // The calibrated cyclic scene carries the fitted C and is one `cemdem run` accepts.
    let cyclic = out.join("calibrated_cyclic.toml");
    let text = std::fs::read_to_string(&cyclic).unwrap();
    let table: toml::Table = text.parse().unwrap();
    let written = table["fatigue"]["paris_c"].as_float().unwrap();
    assert!(
        (written / value - 1.0).abs() < 1e-12,
        "{written} vs {value}"
    );
    // Each calibrated scene names the preset its stage ran at.
    assert_eq!(table["fidelity"]["preset"].as_str(), Some("standard"));
    let mono: toml::Table = std::fs::read_to_string(out.join("calibrated.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(mono["fidelity"]["preset"].as_str(), Some("screening"));
    let run = d.join("run");
    let o = cemdem(&[
        "run",
        cyclic.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // A rerun finds every DEM run (P_ult and cyclic included) in the run database.
    let o = cemdem(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = summary(&out);
    assert_eq!(again["dem_evaluations_reused"], again["dem_evaluations"]);
    assert_eq!(again["fatigue"]["parameters"][0]["value"], c["value"]);
}
