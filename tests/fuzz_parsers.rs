//! Property tests of the two input parsers: scene files (TOML) and lab data (CSV). Any text —
//! shipped files mutated byte by byte, token by token and line by line, and plain random
//! text — is either accepted or refused with an input error; the parsers never panic.
//!
//! Each property runs 10⁵ cases (about 30 s for the four in the test profile) from a fixed
//! seed; `PROPTEST_CASES` and `PROPTEST_RNG_SEED` set another count and seed. The case that
//! first found a panic (an empty modulus column after a duplicated header) is kept below.

use std::path::Path;

use cemdem::scene::Scene;
use cemdem::scene::lab_data::{parse_degradation, parse_flexural_curve, parse_sn};
use proptest::prelude::*;

/// Tokens that stress a parser: numbers at the edges of f64, signs, quotes, brackets, keys.
const TOKENS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "1e-320",
    "NaN",
    "inf",
    "-inf",
    "nan",
    "1e999",
    "\"",
    "'",
    "[",
    "]",
    "[[",
    "=",
    ",",
    "\n",
    "#",
    " ",
    "true",
    "\u{feff}",
    "é",
    "\0",
    "0x10",
    "1_000",
    "+",
    "seed",
    "kind",
    "cyclic",
    "monotonic",
    "grading_file",
    "[test]",
    "[fatigue]",
];

/// One edit of a text: replace a byte range by a token, delete a range, duplicate a line.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, usize, usize),
    Delete(usize, usize),
    DuplicateLine(usize),
    Byte(usize, u8),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        (any::<usize>(), 0usize..8, 0..TOKENS.len()).prop_map(|(a, n, t)| Edit::Replace(a, n, t)),
        (any::<usize>(), 0usize..40).prop_map(|(a, n)| Edit::Delete(a, n)),
        any::<usize>().prop_map(Edit::DuplicateLine),
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Edit::Byte(a, b)),
    ];
    prop::collection::vec(edit, 1..6)
}

/// Applies the edits to `text` (positions wrap around its length; bytes that break UTF-8 are
/// replaced, as a reader of the file would see them).
fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut b = text.as_bytes().to_vec();
    for e in edits {
        let n = b.len().max(1);
        match *e {
            Edit::Replace(at, len, t) => {
                let at = at % n;
                let end = (at + len).min(b.len());
                b.splice(at.min(b.len())..end, TOKENS[t].bytes());
            }
            Edit::Delete(at, len) => {
                let at = (at % n).min(b.len());
                let end = (at + len).min(b.len());
                b.drain(at..end);
            }
            Edit::DuplicateLine(k) => {
                let s = String::from_utf8_lossy(&b).into_owned();
                let lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let k = k % lines.len();
                    let mut out: Vec<&str> = lines.clone();
                    out.insert(k, lines[k]);
                    b = out.join("\n").into_bytes();
                }
            }
            Edit::Byte(at, v) => {
                if !b.is_empty() {
                    let at = at % b.len();
                    b[at] = v;
                }
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    // A fixed seed: every run tries the same cases, so a failure in CI reproduces locally
    // (`PROPTEST_RNG_SEED` tries others).
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_261_218);
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

const DEGRADATION: &str = "cycle,flexural_modulus_mpa\n1,500\n10,480\n100,400\n1000,250\n";

const SCENES: &[&str] = &[
    "data/scenes/quick_monotonic.toml",
    "data/scenes/four_point_cyclic.toml",
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_scene_parser_never_panics(k in 0..SCENES.len(), e in edits()) {
        let path = Path::new(SCENES[k]);
        let text = std::fs::read_to_string(path).unwrap();
        // Parsed in the scene's own folder, so that the grading file resolves.
        let _ = Scene::parse(&mutate(&text, &e), path);
    }

    #[test]
    fn the_scene_parser_never_panics_on_random_text(t in "\\PC{0,200}") {
        let _ = Scene::parse(&t, Path::new(SCENES[0]));
    }

    #[test]
    fn the_lab_data_parsers_never_panic(k in 0..3usize, e in edits()) {
        let (file, text) = [
            ("curve.csv", "# generated\nflexural_strain,flexural_stress_mpa\n0,0\n1e-5,0.01\n2e-5,0.019\n4e-5,0.03\n"),
            ("deg.csv", DEGRADATION),
            ("sn.csv", "stress_ratio,cycles_to_failure,runout\n0.85,2589,0\n0.77,1e6,1\n0.9,1251,false\n"),
        ][k];
        let t = mutate(text, &e);
        match k {
            0 => { let _ = parse_flexural_curve(&t, file); }
            1 => { let _ = parse_degradation(&t, file); }
            _ => { let _ = parse_sn(&t, file); }
        }
    }

    #[test]
    fn the_lab_data_parsers_never_panic_on_random_text(t in "\\PC{0,200}") {
        let _ = parse_flexural_curve(&t, "x.csv");
        let _ = parse_degradation(&t, "x.csv");
        let _ = parse_sn(&t, "x.csv");
    }
}

/// The first panic the properties found (an index into an empty modulus column), kept as a
/// fixed case.
#[test]
fn the_first_found_panic_stays_fixed() {
    let edits = [
        Edit::DuplicateLine(15409890419209010510),
        Edit::Replace(11414355784682288906, 7, 10),
    ];
    let t = mutate(DEGRADATION, &edits);
    let _ = parse_degradation(&t, "deg.csv");
}
