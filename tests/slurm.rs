//! `--backend slurm` on a real Slurm: an ensemble and an S–N run through a job array give the
//! local run's files; a failed task, a cancelled task and a killed driver are recorded, and
//! `--resume` completes the run without recomputing anything finished.
//!
//! These tests need a Slurm the commands reach (`scripts/local-slurm.sh start`, then
//! `SLURM_CONF` set). Without one they are skipped, unless `CEMDEM_REQUIRE_SLURM` is set (as
//! CI sets it), when they fail.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

const MONO: &str = "tests/data/tiny_monotonic.toml";
const CYC: &str = "tests/data/tiny_cyclic_one.toml";

fn have_slurm() -> bool {
    let ok = Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !ok {
        assert!(
            std::env::var_os("CEMDEM_REQUIRE_SLURM").is_none(),
            "CEMDEM_REQUIRE_SLURM is set but no Slurm answers `sinfo` (SLURM_CONF = {:?})",
            std::env::var_os("SLURM_CONF")
        );
        eprintln!("no Slurm: skipped (scripts/local-slurm.sh start, then set SLURM_CONF)");
    }
    ok
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cemdem-slurm-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cemdem(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cemdem"));
    c.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    c.env_remove("CEMDEM_FAULT_TASK");
    c
}

fn ok(o: Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn ensemble(out: &Path, extra: &[&str]) -> Command {
    let mut a = vec![
        "ensemble",
        MONO,
        "--samples",
        "4",
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    a.extend_from_slice(extra);
    cemdem(&a)
}

const SLURM: [&str; 4] = ["--backend", "slurm", "--poll-s", "0.2"];

/// `summary.json` without wall times (they differ from run to run; nothing else may).
fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    if let Some(o) = v.as_object_mut() {
        o.remove("wall_s");
        o.remove("member_wall_s");
    }
    v
}

fn read(p: impl AsRef<Path>) -> String {
    std::fs::read_to_string(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

fn submissions(out: &Path) -> Vec<serde_json::Value> {
    let text = read(out.join("slurm/submissions.json"));
    serde_json::from_str::<Vec<serde_json::Value>>(&text).unwrap()
}

fn tasks_of(s: &serde_json::Value) -> Vec<u64> {
    s["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap())
        .collect()
}

fn member(out: &Path, k: usize) -> PathBuf {
    out.join(format!("members/{k:04}.json"))
}

/// (modification time, contents) of the member files that exist.
fn stamps(out: &Path) -> Vec<(usize, SystemTime, String)> {
    (0..4)
        .filter(|&k| member(out, k).exists())
        .map(|k| {
            let p = member(out, k);
            (
                k,
                std::fs::metadata(&p).unwrap().modified().unwrap(),
                read(&p),
            )
        })
        .collect()
}

fn local_ensemble(name: &str) -> PathBuf {
    let local = out_dir(&format!("{name}-local"));
    ok(ensemble(&local, &[]).output().unwrap());
    local
}

fn same_as_local(out: &Path, local: &Path) {
    assert_eq!(
        read(out.join("ensemble.csv")),
        read(local.join("ensemble.csv"))
    );
    assert_eq!(summary(out), summary(local));
}

#[test]
fn an_ensemble_through_slurm_gives_the_local_files() {
    if !have_slurm() {
        return;
    }
    let local = local_ensemble("ens");
    let out = out_dir("ens");
    ok(ensemble(&out, &SLURM).output().unwrap());
    same_as_local(&out, &local);
    let subs = submissions(&out);
    assert_eq!(subs.len(), 1);
    assert_eq!(tasks_of(&subs[0]), [0, 1, 2, 3]);
    assert!(!out.join("slurm/status.json").exists());
}

#[test]
fn an_sn_run_through_slurm_gives_the_local_files() {
    if !have_slurm() {
        return;
    }
    let (local, out) = (out_dir("sn-local"), out_dir("sn"));
    let args = |o: &Path| {
        vec![
            "sn".to_string(),
            CYC.into(),
            "--stress-ratios".into(),
            "0.8,0.9,1.0".into(),
            "--threads".into(),
            "1".into(),
            "--out".into(),
            o.display().to_string(),
        ]
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        ok(cemdem(&a).output().unwrap())
    };
    run(args(&local));
    let mut a = args(&out);
    a.extend(SLURM.iter().map(|s| s.to_string()));
    run(a);
    for f in ["sn.csv", "summary.json", "sn.svg"] {
        assert_eq!(read(out.join(f)), read(local.join(f)), "{f}");
    }
    assert_eq!(tasks_of(&submissions(&out)[0]), [0, 1, 2]);
}

#[test]
fn a_failed_task_is_recorded_and_resume_submits_only_it() {
    if !have_slurm() {
        return;
    }
    let local = local_ensemble("fail");
    let out = out_dir("fail");
    fails_at_task_2(
        ensemble(&out, &SLURM),
        "task 2 (member 2) failed with exit status 1",
    );
    let status: serde_json::Value =
        serde_json::from_str(&read(out.join("slurm/status.json"))).unwrap();
    assert_eq!(status[0]["task"], 2);
    assert_eq!(status[0]["outcome"]["state"], "failed");
    assert!(!member(&out, 2).exists());
    let before = stamps(&out);
    assert_eq!(before.len(), 3);

    ok(ensemble(&out, &[&SLURM[..], &["--resume"]].concat())
        .output()
        .unwrap());
    let subs = submissions(&out);
    assert_eq!(subs.len(), 2);
    assert_eq!(tasks_of(&subs[1]), [2]);
    let after = stamps(&out);
    for b in &before {
        assert!(after.contains(b), "member {} was recomputed", b.0);
    }
    assert!(!out.join("slurm/status.json").exists());
    same_as_local(&out, &local);
}

/// Runs `c` with task 2 failing on its "bad node" (the variable reaches the tasks through
/// sbatch's default --export=ALL); asserts that the driver fails and names it with `says`.
fn fails_at_task_2(mut c: Command, says: &str) {
    let o = c.env("CEMDEM_FAULT_TASK", "2").output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(says), "{err}");
}

/// Polls until `f` holds (or panics after a minute).
fn until(what: &str, f: impl Fn() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "timed out: {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_cancelled_task_and_a_killed_driver_resume_without_recomputing() {
    if !have_slurm() {
        return;
    }
    let local = local_ensemble("cancel");
    let out = out_dir("cancel");
    // One task at a time: each takes every CPU of the node, so the last one is still pending
    // when it is cancelled.
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpus = cpus.to_string();
    let mut driver = ensemble(&out, &[&SLURM[..], &["--cpus-per-task", &cpus]].concat())
        .spawn()
        .unwrap();
    let subs = out.join("slurm/submissions.json");
    until("the array is submitted", || subs.exists());
    let job = submissions(&out)[0]["job_id"].as_str().unwrap().to_string();
    let c = Command::new("scancel")
        .arg(format!("{job}_3"))
        .output()
        .unwrap();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    // The driver dies while it waits; the array goes on without it.
    driver.kill().unwrap();
    let _ = driver.wait();

    // The resumed driver waits for the array it finds still running, then submits only the
    // cancelled task.
    let o = ensemble(&out, &[&SLURM[..], &["--resume"]].concat())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(o);
    assert!(
        err.contains(&format!("waiting for array {job} submitted earlier")),
        "{err}"
    );
    let subs = submissions(&out);
    assert_eq!(subs.len(), 2, "{subs:?}");
    assert_eq!(tasks_of(&subs[1]), [3]);
    assert_eq!(subs[0]["job_id"].as_str().unwrap(), job);
    same_as_local(&out, &local);
}

#[test]
fn a_dry_run_writes_the_script_and_submits_nothing() {
    // No Slurm needed: nothing is submitted.
    let out = out_dir("dry");
    ok(ensemble(
        &out,
        &[
            "--backend",
            "slurm",
            "--dry-run",
            "--partition",
            "short",
            "--time-limit",
            "0:30:00",
            "--cpus-per-task",
            "2",
            "--sbatch-line",
            "--account=civil",
        ],
    )
    .output()
    .unwrap());
    let script = read(out.join("slurm/ensemble_0.sbatch"));
    for line in [
        "#SBATCH --array=0-3",
        "#SBATCH --partition=short",
        "#SBATCH --time=0:30:00",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --account=civil",
        " ensemble ",
        " --threads 2 --task \"$task\"",
    ] {
        assert!(script.contains(line), "missing {line:?}:\n{script}");
    }
    assert!(!out.join("slurm/submissions.json").exists());
    assert!(!out.join("ensemble.csv").exists());
}

#[test]
fn bad_slurm_options_are_refused_before_anything_is_submitted() {
    let out = out_dir("bad");
    for (arg, value) in [
        ("--time-limit", "two hours"),
        ("--cpus-per-task", "0"),
        ("--poll-s", "0"),
    ] {
        let o = ensemble(&out, &["--backend", "slurm", "--dry-run", arg, value])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{arg} {value}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(arg), "{err}");
    }
}

/// A one-parameter campaign on the tiny beam, on twin data made here.
fn tiny_campaign(d: &Path) -> PathBuf {
    std::fs::create_dir_all(d).unwrap();
    let data = d.join("data");
    ok(cemdem(&[
        "twin",
        MONO,
        "--seeds",
        "101,102",
        "--out",
        data.to_str().unwrap(),
        "--set",
        "contact_modulus_gpa=2.0",
    ])
    .output()
    .unwrap());
    let scene = std::fs::canonicalize(MONO).unwrap();
    let text = format!(
        r#"name = "slurm_test"
seed = 5
fidelity = "screening"

[monotonic]
scene = "{}"
curves = ["{}", "{}"]
specimens = 1
initial_points = 4
infill_points = 2
confirm_specimens = 1

[[monotonic.parameters]]
name = "contact_modulus_gpa"
lower = 0.5
upper = 5.0
scale = "log"
"#,
        scene.display(),
        data.join("beam_101.csv").display(),
        data.join("beam_102.csv").display()
    );
    let p = d.join("campaign.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A calibration `summary.json` without anything timed.
fn calibration_summary(out: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(o) => {
                o.retain(|k, _| !k.contains("wall"));
                o.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_str(&read(out.join("summary.json"))).unwrap();
    strip(&mut v);
    v
}

fn calibrate(camp: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut a = vec![
        "calibrate",
        camp.to_str().unwrap(),
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    a.extend_from_slice(extra);
    cemdem(&a)
}

#[test]
fn a_calibration_through_slurm_gives_the_local_summary_and_resumes_a_failed_batch() {
    if !have_slurm() {
        return;
    }
    let d = out_dir("cal");
    let camp = tiny_campaign(&d);
    let local = d.join("local");
    ok(calibrate(&camp, &local, &[]).output().unwrap());

    // Point 2 of the design batch fails: the campaign stops, the other points' records are
    // kept, and the resumed campaign submits only that point, then goes on batch by batch.
    let out = d.join("slurm");
    fails_at_task_2(
        calibrate(&camp, &out, &SLURM),
        "task 2 (monotonic point, Design) failed",
    );
    assert_eq!(tasks_of(&submissions(&out)[0]), [0, 1, 2, 3]);
    ok(
        calibrate(&camp, &out, &[&SLURM[..], &["--resume"]].concat())
            .output()
            .unwrap(),
    );
    let subs = submissions(&out);
    assert_eq!(tasks_of(&subs[1]), [2]);
    // Design, two infill points, the optimum and its confirmation: one array each.
    assert_eq!(subs.len(), 6, "{subs:?}");
    assert_eq!(calibration_summary(&out), calibration_summary(&local));
}
