//! No panic and no hang from any numeric command-line value: every subcommand, given a zero,
//! a negative, a NaN and absurdly large values of each numeric argument, does what the case
//! says that value must give — success for the values in range (within a few seconds), and
//! for every other value exit code 2 with one line that names the argument and no output
//! folder — never a panic (101), another failure, or a run of more than a few seconds.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The values tried for every numeric argument.
const VALUES: [&str; 5] = ["0", "-1", "NaN", "1e30", "100000000000"];

/// Longest a case may run (the valid ones run the tiny scenes).
const LIMIT: Duration = Duration::from_secs(20);

struct Case {
    /// The invocation, with `{}` where the value goes and `OUT` for a fresh output folder.
    args: Vec<&'static str>,
    /// The argument the value is given to (named in a refusal).
    arg: &'static str,
    /// A refusal of the rest of the invocation that shows the value was accepted (the
    /// calibration cases stop at `--resume` without a run database, so that an accepted value
    /// does not start a campaign).
    accepted: Option<&'static str>,
    /// The values of [`VALUES`] in range for this argument: accepted; every other one must be
    /// refused.
    valid: &'static [&'static str],
}

fn case(args: &[&'static str], arg: &'static str) -> Case {
    Case {
        args: args.to_vec(),
        arg,
        accepted: None,
        valid: &[],
    }
}

impl Case {
    fn valid(mut self, values: &'static [&'static str]) -> Self {
        self.valid = values;
        self
    }
}

fn cases() -> Vec<Case> {
    const MONO: &str = "tests/data/tiny_monotonic.toml";
    const CYC: &str = "tests/data/tiny_cyclic_one.toml";
    let run = ["run", MONO, "--out", "OUT", "--quiet"];
    let bench = [
        "bench",
        MONO,
        "--steps",
        "20",
        "--repeats",
        "1",
        "--threads",
        "1",
    ];
    let study = [
        "study",
        "time-step",
        MONO,
        "--settings",
        "0.9",
        "--reference",
        "0.7",
        "--out",
        "OUT",
        "--threads",
        "1",
    ];
    let calibrate = [
        "calibrate",
        "calibrations/twin_small_monotonic.toml",
        "--out",
        "OUT",
        "--resume",
    ];
    let twin = [
        "twin",
        MONO,
        "--seeds",
        "1",
        "--out",
        "OUT",
        "--threads",
        "1",
    ];
    let with = |base: &[&'static str], extra: &[&'static str], arg| {
        let mut v = base.to_vec();
        // An argument the extra part gives is not given twice.
        if let Some(k) = v
            .iter()
            .position(|a| *a == extra[0] && extra[0] == "--threads")
        {
            v.drain(k..k + 2);
        }
        v.extend_from_slice(extra);
        let mut c = case(&v, arg);
        if base[0] == "calibrate" {
            c.accepted = Some("field `--resume`");
        }
        c
    };
    vec![
        with(&run, &["--seed", "{}"], "--seed").valid(&["0", "100000000000"]),
        with(&run, &["--threads", "{}"], "--threads").valid(&["0"]),
        with(&bench, &["--steps", "{}"], "--steps"),
        with(&bench, &["--repeats", "{}"], "--repeats"),
        with(&bench, &["--threads", "{}"], "--threads").valid(&["0"]),
        with(&bench, &["--discs", "{}"], "--discs"),
        with(&bench, &["--bond-factor", "{}"], "--bond-factor"),
        with(&bench, &["--static", "--repeats", "{}"], "--repeats"),
        with(&bench, &["--static", "--discs", "{}"], "--discs"),
        case(
            &[
                "sn",
                CYC,
                "--stress-ratios",
                "{}",
                "--out",
                "OUT",
                "--threads",
                "1",
            ],
            "--stress-ratios",
        ),
        case(
            &[
                "sn",
                CYC,
                "--stress-ratios",
                "0.8",
                "--out",
                "OUT",
                "--threads",
                "{}",
            ],
            "--threads",
        )
        .valid(&["0"]),
        with(&study, &["--settings", "{}"], "--settings"),
        with(&study, &["--reference", "{}"], "--reference"),
        with(&study, &["--samples", "{}"], "--samples"),
        with(&study, &["--threads", "{}"], "--threads").valid(&["0"]),
        case(
            &[
                "study",
                "resolution",
                MONO,
                "--settings",
                "{}",
                "--out",
                "OUT",
            ],
            "--settings",
        ),
        case(
            &["study", "damping", MONO, "--settings", "{}", "--out", "OUT"],
            "--settings",
        )
        .valid(&["0"]),
        case(
            &[
                "study",
                "cycle-jump",
                CYC,
                "--tolerances",
                "{}",
                "--out",
                "OUT",
            ],
            "--tolerances",
        ),
        case(
            &[
                "ensemble",
                MONO,
                "--samples",
                "{}",
                "--out",
                "OUT",
                "--threads",
                "1",
            ],
            "--samples",
        ),
        case(
            &[
                "ensemble",
                MONO,
                "--samples",
                "1",
                "--out",
                "OUT",
                "--threads",
                "{}",
            ],
            "--threads",
        )
        .valid(&["0"]),
        case(
            &[
                "ensemble",
                CYC,
                "--samples",
                "1",
                "--stress-ratios",
                "{}",
                "--out",
                "OUT",
            ],
            "--stress-ratios",
        ),
        with(&calibrate, &["--threads", "{}"], "--threads").valid(&["0"]),
        with(&calibrate, &["--target", "{}"], "--target"),
        with(&calibrate, &["--fatigue-target", "{}"], "--fatigue-target"),
        with(&calibrate, &["--direct-starts", "{}"], "--direct-starts"),
        with(&calibrate, &["--direct-budget", "{}"], "--direct-budget"),
        with(&twin, &["--threads", "{}"], "--threads").valid(&["0"]),
        case(
            &[
                "twin",
                MONO,
                "--seeds",
                "{}",
                "--out",
                "OUT",
                "--threads",
                "1",
            ],
            "--seeds",
        )
        .valid(&["0", "100000000000"]),
        with(&twin, &["--set", "contact_modulus_gpa={}"], "--set"),
        with(&twin, &["--set", "dilation_angle_deg={}"], "--set"),
        case(
            &[
                "twin",
                CYC,
                "--seeds",
                "1",
                "--stress-ratios",
                "{}",
                "--out",
                "OUT",
            ],
            "--stress-ratios",
        ),
    ]
}

/// Runs one invocation; returns (exit code, stderr, wall time). Killed past [`LIMIT`].
fn invoke(args: &[String]) -> (Option<i32>, String, Duration) {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > LIMIT {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        t0.elapsed(),
    )
}

#[test]
fn every_numeric_argument_is_refused_or_accepted_never_a_panic_or_a_hang() {
    let root = std::env::temp_dir().join(format!("cemdem-args-{}", std::process::id()));
    type Job = (
        String,
        Vec<String>,
        &'static str,
        Option<&'static str>,
        bool,
        PathBuf,
    );
    let jobs: Vec<Job> = cases()
        .iter()
        .enumerate()
        .flat_map(|(k, c)| {
            let root = root.clone();
            VALUES.iter().enumerate().map(move |(j, v)| {
                let out: PathBuf = root.join(format!("{k}-{j}"));
                let args: Vec<String> = c
                    .args
                    .iter()
                    .map(|a| match *a {
                        "OUT" => out.display().to_string(),
                        a if a.contains("{}") => a.replace("{}", v),
                        a => a.to_string(),
                    })
                    .collect();
                let valid = c.valid.contains(v);
                (args.join(" "), args, c.arg, c.accepted, valid, out)
            })
        })
        .collect();
    // Two workers: most cases are refused at once, the accepted ones run tiny scenes.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((line, args, arg, accepted, valid, out)) = jobs.get(k) else {
                        break;
                    };
                    let (code, err, wall) = invoke(args);
                    let one_line = err.lines().count() == 1;
                    let ok = match (valid, accepted, code) {
                        // In range: the command runs (a calibration stops at `--resume`).
                        (true, None, Some(0)) => wall < LIMIT,
                        (true, Some(a), Some(2)) => one_line && err.contains(a),
                        // Out of range: refused, naming the argument, with no output folder.
                        (false, _, Some(2)) => one_line && err.contains(arg) && !out.exists(),
                        _ => false,
                    };
                    if !ok {
                        failures.lock().unwrap().push(format!(
                            "cemdem {line}: exit {code:?} after {:.1} s: {err}",
                            wall.as_secs_f64()
                        ));
                    }
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&root);
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} invocations:\n{}",
        failures.len(),
        jobs.len(),
        failures.join("\n")
    );
}

#[test]
fn the_static_benchmark_reports_a_factorisation_and_an_iteration_cost() {
    let out = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args([
            "bench",
            "tests/data/tiny_monotonic.toml",
            "--static",
            "--repeats",
            "3",
        ])
        .output()
        .expect("cemdem runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let row = text.lines().last().expect("a row");
    let cols: Vec<f64> = row
        .split('|')
        .map(|c| c.trim().parse::<f64>().expect("a number"))
        .collect();
    // discs, bonds, unknowns = 3 discs + 1, factor entries ≥ unknowns, costs > 0.
    assert_eq!(cols[2], 3.0 * cols[0] + 1.0, "{row}");
    assert!(cols[3] >= cols[2], "{row}");
    assert!(cols[4] > 0.0 && cols[5] > 0.0, "{row}");
}

/// Runs cemdem in `cwd`; returns (exit code, stderr).
fn run_in(args: &[&str], cwd: &std::path::Path) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_backend_options_and_repeated_values_are_refused_with_no_output() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mono = format!("{root}/tests/data/tiny_monotonic.toml");
    let cyc = format!("{root}/tests/data/tiny_cyclic_one.toml");
    let campaign = format!("{root}/calibrations/twin_small_monotonic.toml");
    let tmp = std::env::temp_dir().join(format!("cemdem-backend-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let out = tmp.join("out");
    let o = out.to_str().unwrap();
    let commands: Vec<Vec<&str>> = vec![
        vec!["sn", &cyc, "--stress-ratios", "0.8", "--out", o],
        vec!["ensemble", &mono, "--samples", "1", "--out", o],
        vec!["calibrate", &campaign, "--out", o],
    ];
    let options: [(&str, &str); 6] = [
        ("--poll-s", "0"),
        ("--poll-s", "NaN"),
        ("--cpus-per-task", "0"),
        ("--time-limit", "two hours"),
        ("--sbatch-line", "--account=x\n#SBATCH --mem=1T"),
        ("--partition", "a\nb"),
    ];
    let mut failures = Vec::new();
    for c in &commands {
        for (opt, value) in options {
            let mut args = c.clone();
            args.extend(["--backend", "slurm", opt, value]);
            let (code, err) = run_in(&args, &tmp);
            if !(code == Some(2) && err.lines().count() == 1 && err.contains(opt) && !out.exists())
            {
                failures.push(format!("{args:?}: exit {code:?}, {err}"));
            }
            let _ = std::fs::remove_dir_all(&out);
        }
    }
    // The same stress ratio or seed twice would count one run twice.
    for args in [
        vec!["sn", &cyc, "--stress-ratios", "0.8,0.8", "--out", o],
        vec![
            "ensemble",
            &cyc,
            "--samples",
            "1",
            "--stress-ratios",
            "0.8,0.8",
            "--out",
            o,
        ],
        vec!["twin", &mono, "--seeds", "3,3", "--out", o],
    ] {
        let (code, err) = run_in(&args, &tmp);
        if !(code == Some(2) && err.contains("twice") && !out.exists()) {
            failures.push(format!("{args:?}: exit {code:?}, {err}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn design_needs_no_file_beside_the_binary_or_the_source_tree() {
    // The default reliability factors are built in: from a folder far from the sources, with
    // no --reliability-factors, the table is written.
    let root = env!("CARGO_MANIFEST_DIR");
    let tmp = std::env::temp_dir().join(format!("cemdem-design-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let input = format!("{root}/reports/ensembles/four_point_monotonic_16");
    let (code, err) = run_in(&["design", &input, "--out", "table"], &tmp);
    assert_eq!(code, Some(0), "{err}");
    let csv = std::fs::read_to_string(tmp.join("table/design_allowable.csv")).unwrap();
    assert!(csv.lines().count() > 2, "{csv}");
    let _ = std::fs::remove_dir_all(&tmp);
}
