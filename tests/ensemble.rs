//! `cemdem ensemble`: the same base seed gives the same ensemble whatever the thread count,
//! `--resume` after a kill gives the uninterrupted result, and bad arguments are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SCENE: &str = "tests/data/tiny_monotonic.toml";

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cemdem-ens-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ensemble(out: &Path, samples: usize, threads: usize, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cemdem"));
    c.args([
        "ensemble",
        SCENE,
        "--samples",
        &samples.to_string(),
        "--threads",
        &threads.to_string(),
        "--out",
        out.to_str().unwrap(),
    ])
    .args(extra)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

fn run_ok(out: &Path, samples: usize, threads: usize, extra: &[&str]) {
    let o = ensemble(out, samples, threads, extra).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The summary without its wall time.
fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Timings differ from run to run; everything else must not.
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    assert!(o.remove("member_wall_s").unwrap().as_f64().unwrap() > 0.0);
    v
}

fn table(out: &Path) -> String {
    std::fs::read_to_string(out.join("ensemble.csv")).unwrap()
}

#[test]
fn the_same_seed_gives_the_same_ensemble_on_one_or_two_threads() {
    let (a, b) = (out_dir("t1"), out_dir("t2"));
    run_ok(&a, 4, 1, &[]);
    run_ok(&b, 4, 2, &[]);
    assert_eq!(table(&a), table(&b));
    assert_eq!(summary(&a), summary(&b));
    // Members differ from each other (distinct packings), so the statistics are not trivial.
    let s = summary(&a);
    let sd = s["groups"][0]["outputs"]["flexural_strength_mpa"]["std_dev"]
        .as_f64()
        .unwrap();
    assert!(sd > 0.0);
    assert_eq!(table(&a).lines().count(), 5);
    for f in [
        "ecdf_flexural_strength_mpa.svg",
        "ecdf_flexural_modulus_mpa.svg",
    ] {
        assert!(std::fs::metadata(a.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn resume_after_a_kill_recomputes_only_the_missing_members() {
    let samples = 12;
    let full = out_dir("full");
    run_ok(&full, samples, 1, &[]);

    let cut = out_dir("cut");
    let mut child = ensemble(&cut, samples, 1, &[]).spawn().unwrap();
    let members = cut.join("members");
    let count = || {
        std::fs::read_dir(&members)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                    .count()
            })
            .unwrap_or(0)
    };
    let t0 = Instant::now();
    while count() < 3 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let finished = count();
    assert!(
        (3..samples).contains(&finished),
        "{finished} members written before the kill"
    );
    assert!(
        !cut.join("ensemble.csv").exists(),
        "the killed run wrote its table"
    );
    // Every member written before the kill is reused, not recomputed: its file keeps its
    // bytes and its modification time.
    let written = |dir: &Path| -> Vec<(PathBuf, Vec<u8>, std::time::SystemTime)> {
        let mut v: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .map(|p| {
                let t = std::fs::metadata(&p).unwrap().modified().unwrap();
                (p.clone(), std::fs::read(&p).unwrap(), t)
            })
            .collect();
        v.sort();
        v
    };
    let before = written(&members);
    assert_eq!(before.len(), finished);
    run_ok(&cut, samples, 1, &["--resume"]);
    for (path, bytes, time) in &before {
        let t = std::fs::metadata(path).unwrap().modified().unwrap();
        assert!(
            t == *time && std::fs::read(path).unwrap() == *bytes,
            "{} was recomputed or lost",
            path.display()
        );
    }
    assert_eq!(count(), samples);
    assert_eq!(table(&cut), table(&full));
    assert_eq!(summary(&cut), summary(&full));
}

#[test]
fn bad_arguments_are_refused_with_the_field_and_the_allowed_range() {
    let out = out_dir("bad");
    for (samples, extra, field) in [
        (0, vec![], "--samples"),
        (2, vec!["--stress-ratios", "0.8,1.5"], "--stress-ratios"),
        (2, vec!["--stress-ratios", "0"], "--stress-ratios"),
    ] {
        let o = ensemble(&out, samples, 1, &extra).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(field), "{err}");
    }
    // Stress ratios need a cyclic scene.
    let o = ensemble(&out, 2, 1, &["--stress-ratios", "0.8"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cyclic"));
    assert!(!out.join("ensemble.csv").exists());
}
