//! An output folder is the program's own. Every command that writes refuses, before any work
//! and with exit code 2, an `--out` that is the working directory, one of its ancestors, the
//! home directory, a filesystem root or an existing folder cemdem did not write; the user's
//! files are still there byte for byte afterwards, and nothing was added beside them. With
//! `--overwrite` a command writes into a user's folder and leaves every other file alone, and
//! a rerun into a folder cemdem wrote replaces only what the last run wrote.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn abs(rel: &str) -> String {
    format!("{ROOT}/{rel}")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cemdem-own-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A user's folder: files with names cemdem writes too, and others, one level down as well.
fn user_folder(at: &Path) -> PathBuf {
    let d = at.join("user");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("summary.json"), b"{\"mine\": true}\n").unwrap();
    std::fs::write(d.join("index.html"), b"<html>my page</html>\n").unwrap();
    std::fs::write(d.join("thesis.tex"), b"\\section{Results}\n").unwrap();
    std::fs::write(d.join("sub/data.bin"), [0u8, 1, 2, 255]).unwrap();
    d
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

fn cemdem(args: &[String], cwd: &Path, home: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args(args)
        .current_dir(cwd)
        .env("HOME", home)
        .output()
        .unwrap()
}

/// Every writing command, with `OUT` where its output folder (or file) goes.
fn commands() -> Vec<(&'static str, Vec<String>)> {
    let mono = abs("tests/data/tiny_monotonic.toml");
    let cyc = abs("tests/data/tiny_cyclic_one.toml");
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        ("run", s(&["run", &mono, "--out", "OUT", "--quiet"])),
        (
            "sn",
            s(&[
                "sn",
                &cyc,
                "--stress-ratios",
                "0.8",
                "--out",
                "OUT",
                "--threads",
                "1",
            ]),
        ),
        (
            "ensemble",
            s(&[
                "ensemble",
                &mono,
                "--samples",
                "1",
                "--out",
                "OUT",
                "--threads",
                "1",
            ]),
        ),
        (
            "calibrate",
            s(&[
                "calibrate",
                &abs("calibrations/twin_small_monotonic.toml"),
                "--out",
                "OUT",
                "--threads",
                "1",
            ]),
        ),
        (
            "twin",
            s(&[
                "twin",
                &mono,
                "--seeds",
                "1",
                "--out",
                "OUT",
                "--threads",
                "1",
            ]),
        ),
        (
            "design",
            s(&[
                "design",
                &abs("reports/ensembles/four_point_monotonic_16"),
                "--out",
                "OUT",
            ]),
        ),
        (
            "study",
            s(&[
                "study",
                "time-step",
                &mono,
                "--settings",
                "0.9",
                "--reference",
                "0.7",
                "--out",
                "OUT",
                "--threads",
                "1",
            ]),
        ),
    ]
}

fn with_out(args: &[String], out: &str) -> Vec<String> {
    args.iter()
        .map(|a| {
            if a == "OUT" {
                out.to_string()
            } else {
                a.clone()
            }
        })
        .collect()
}

fn assert_refused(what: &str, o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{what}: {err}");
    assert_eq!(err.lines().count(), 1, "{what}: {err}");
    assert!(
        err.contains("--out") && err.contains(needle),
        "{what}: {err}"
    );
}

#[test]
fn every_writing_command_refuses_a_folder_it_does_not_own_and_touches_nothing() {
    let base = tmp("refuse");
    let user = user_folder(&base);
    let before = snapshot(&base);
    let home = base.join("home");
    std::fs::create_dir_all(&home).unwrap();
    std::fs::write(home.join(".profile"), b"# mine\n").unwrap();
    let home_before = snapshot(&home);
    for (name, args) in commands() {
        // An existing folder cemdem did not write.
        let o = cemdem(&with_out(&args, user.to_str().unwrap()), &base, &home);
        assert_refused(name, &o, "--overwrite");
        // The working directory, and its parent, from inside the user's folder.
        let o = cemdem(&with_out(&args, "."), &user, &home);
        assert_refused(&format!("{name} --out ."), &o, "working directory");
        let o = cemdem(&with_out(&args, ".."), &user.join("sub"), &home);
        assert_refused(&format!("{name} --out .."), &o, "working directory");
        // The home directory and a filesystem root, even with --overwrite.
        let mut a = with_out(&args, home.to_str().unwrap());
        a.push("--overwrite".into());
        let o = cemdem(&a, &base, &home);
        assert_refused(&format!("{name} --out $HOME"), &o, "home directory");
        let mut a = with_out(&args, "/");
        a.push("--overwrite".into());
        let o = cemdem(&a, &base, &home);
        assert_refused(&format!("{name} --out /"), &o, "root");
        assert_eq!(
            snapshot(&base.join("home")),
            home_before,
            "{name}: home changed"
        );
        let mut now = snapshot(&base);
        now.retain(|p, _| !p.starts_with("home"));
        assert_eq!(now, before, "{name} changed the user's files");
        let names: Vec<_> = std::fs::read_dir(&base)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            names.len(),
            2,
            "{name} left something beside them: {names:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn report_and_bench_replace_no_file_they_did_not_write() {
    let base = tmp("files");
    let user = user_folder(&base);
    let before = snapshot(&user);
    let home = base.clone();
    // `report` into a folder whose index.html is the user's.
    let o = cemdem(&["report".into(), user.display().to_string()], &base, &home);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("index.html") && err.contains("--overwrite"),
        "{err}"
    );
    // `bench --csv` onto a user's file.
    let o = cemdem(
        &[
            "bench".into(),
            abs("tests/data/tiny_monotonic.toml"),
            "--steps".into(),
            "20".into(),
            "--repeats".into(),
            "1".into(),
            "--threads".into(),
            "1".into(),
            "--csv".into(),
            user.join("thesis.tex").display().to_string(),
        ],
        &base,
        &home,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("thesis.tex"), "{err}");
    assert_eq!(snapshot(&user), before);
    // `report` on a folder without an index.html adds that one file.
    std::fs::remove_file(user.join("index.html")).unwrap();
    let mut expected = snapshot(&user);
    let o = cemdem(&["report".into(), user.display().to_string()], &base, &home);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after = snapshot(&user);
    expected.insert(
        PathBuf::from("index.html"),
        after[Path::new("index.html")].clone(),
    );
    assert_eq!(after, expected);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn overwrite_writes_beside_the_users_files_and_a_rerun_replaces_only_its_own() {
    let base = tmp("adopt");
    let d = base.join("user");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("thesis.tex"), b"\\section{Results}\n").unwrap();
    std::fs::write(d.join("sub/data.bin"), [9u8, 8, 7]).unwrap();
    let mine = snapshot(&d);
    let mut args = with_out(&commands()[0].1, d.to_str().unwrap());
    args.push("--overwrite".into());
    let o = cemdem(&args, &base, &base);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after = snapshot(&d);
    for (p, bytes) in &mine {
        assert_eq!(after.get(p), Some(bytes), "{p:?} changed");
    }
    assert!(after.contains_key(Path::new("summary.json")));
    assert!(after.contains_key(Path::new(".cemdem-output")));
    // The folder is now cemdem's: a rerun needs no --overwrite, a file the user added since
    // stays, and the run's own files are replaced by the new run's (the same bytes but the
    // wall time).
    std::fs::write(d.join("notes.txt"), b"added later\n").unwrap();
    std::fs::write(d.join("curve.csv"), b"edited by hand\n").unwrap();
    let o = cemdem(
        &with_out(&commands()[0].1, d.to_str().unwrap()),
        &base,
        &base,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = snapshot(&d);
    assert_eq!(again[Path::new("notes.txt")], b"added later\n");
    assert_eq!(again[Path::new("curve.csv")], after[Path::new("curve.csv")]);
    for (p, bytes) in &mine {
        assert_eq!(again.get(p), Some(bytes), "{p:?} changed");
    }
    assert!(!base.join("user.partial").exists());
    let _ = std::fs::remove_dir_all(&base);
}
