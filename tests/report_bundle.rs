//! The report bundle and its companions: `index.html` opened in headless Chromium with every
//! figure loaded (screenshot kept in the test's output folder), the design table from
//! ensemble outputs against the Austroads relation, and VTK files read back with meshio.
//!
//! Needs `/usr/bin/chromium` and Python's `meshio`; `scripts/test.sh` installs both.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cemdem-bundle-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cemdem(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_cemdem"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn chromium() -> PathBuf {
    let p = PathBuf::from(
        std::env::var("CEMDEM_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into()),
    );
    assert!(
        p.exists(),
        "headless Chromium not found at {}: `apt-get install chromium` (scripts/test.sh \
         installs it)",
        p.display()
    );
    p
}

fn chromium_args(profile: &Path) -> Vec<String> {
    [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--virtual-time-budget=10000",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(std::iter::once(format!(
        "--user-data-dir={}",
        profile.display()
    )))
    .collect()
}

#[test]
fn index_html_loads_every_figure_in_headless_chromium() {
    let out = dir("run");
    cemdem(&[
        "run",
        "data/scenes/small_monotonic.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    // A design table from the shipped ensembles goes into the same bundle.
    let design = out.join("design");
    cemdem(&[
        "design",
        "reports/ensembles/four_point_monotonic_16",
        "reports/ensembles/quick_cyclic_psn",
        "--out",
        design.to_str().unwrap(),
    ]);
    cemdem(&["report", out.to_str().unwrap()]);
    let index = out.join("index.html");
    let html = std::fs::read_to_string(&index).unwrap();
    let figures: usize = html
        .split("data-figures=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(figures >= 2, "index lists {figures} figures");
    // Every figure has content: text and drawn elements.
    for line in html.lines().filter(|l| l.contains("<img src=")) {
        let rel = line
            .split("src=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let svg = std::fs::read_to_string(out.join(rel)).unwrap();
        assert!(
            svg.contains("<text")
                && (svg.contains("<polyline") || svg.contains("<circle") || svg.contains("<path")),
            "{rel} is empty"
        );
    }
    let profile = out.join("chromium-profile");
    let dom = Command::new(chromium())
        .args(chromium_args(&profile))
        .arg("--dump-dom")
        .arg(format!(
            "file://{}",
            std::fs::canonicalize(&index).unwrap().display()
        ))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    let loaded: usize = dom
        .split("data-figures-loaded=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            panic!(
                "the page did not report its figures: {}",
                &dom[..dom.len().min(400)]
            )
        });
    assert_eq!(
        loaded, figures,
        "only {loaded} of {figures} figures loaded in Chromium"
    );
    let shot = out.join("index.png");
    let o = Command::new(chromium())
        .args(chromium_args(&profile))
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1100,2400")
        .arg(format!(
            "file://{}",
            std::fs::canonicalize(&index).unwrap().display()
        ))
        .output()
        .unwrap();
    assert!(
        shot.exists(),
        "no screenshot: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        std::fs::metadata(&shot).unwrap().len() > 20_000,
        "screenshot nearly empty"
    );
    eprintln!("screenshot: {}", shot.display());
}

#[test]
fn design_table_uses_the_austroads_relation_at_the_material_modulus() {
    let out = dir("design");
    cemdem(&[
        "design",
        "reports/ensembles/four_point_monotonic_16",
        "--out",
        out.to_str().unwrap(),
    ]);
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("design.json")).unwrap()).unwrap();
    let value = |q: &str| -> f64 {
        table["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["quantity"].as_str().unwrap().starts_with(q))
            .unwrap_or_else(|| panic!("{q} missing"))["value"]
            .as_f64()
            .unwrap()
    };
    assert!(
        std::fs::read_to_string(out.join("design.csv"))
            .unwrap()
            .contains("presumptive K(E)")
    );
    let e = value("flexural modulus, mean");
    let k = value("presumptive K(E)");
    assert!((k - (113000.0 / e.powf(0.804) + 191.0)).abs() < 1e-9);
    let allow = std::fs::read_to_string(out.join("design_allowable.csv")).unwrap();
    let row95: Vec<f64> = allow
        .lines()
        .find(|l| l.starts_with("95,"))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    // RF = 1: allowable strain at 10⁶ = K / 10^(1/2).
    assert!((row95[3] - k / 10f64.sqrt()).abs() < 1e-9);
    // Without a fatigue input the table says so rather than inventing fits.
    let md = std::fs::read_to_string(out.join("design.md")).unwrap();
    assert!(md.contains("No fatigue input"));
}

#[test]
fn vtk_files_read_back_with_meshio() {
    let out = dir("vtk");
    cemdem(&[
        "run",
        "tests/data/tiny_vtk.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "vtk"))
        .collect();
    files.sort();
    let every = 2000;
    let expected = steps / every + u64::from(!steps.is_multiple_of(every));
    assert_eq!(
        files.len() as u64,
        expected,
        "one file per {every} steps and the last"
    );
    let script = format!(
        r#"
import sys, meshio, numpy as np
m = meshio.read(r"{}")
verts = sum(len(c.data) for c in m.cells if c.type == "vertex")
lines = sum(len(c.data) for c in m.cells if c.type == "line")
r = m.point_data["radius"]; d = m.point_data["damage"]; v = m.point_data["velocity"]
D = np.concatenate([np.ravel(c) for c in m.cell_data["D"]])
modes = set(int(x) for x in np.concatenate([np.ravel(c) for c in m.cell_data["failure_mode"]]))
assert len(m.points) == verts == len(r) == len(d) == len(v), "disc counts"
assert (r > 0).all() and (d >= 0).all() and (d <= 1).all()
assert ((D >= 0) & (D <= 1)).all() and modes <= {{-1, 0, 1, 2}}
print(verts, lines)
"#,
        files.last().unwrap().display()
    );
    let have = Command::new("python3")
        .args(["-c", "import meshio"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        have,
        "Python's meshio is not installed: `python3 -m pip install meshio` (scripts/test.sh \
         installs it)"
    );
    let o = Command::new("python3")
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "reading the VTK file with meshio failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let counts: Vec<u64> = String::from_utf8_lossy(&o.stdout)
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(counts[0], summary["particles"].as_u64().unwrap());
    assert_eq!(counts[1], summary["bonds"].as_u64().unwrap());
}

/// Every SVG under `reports/`, rendered by Chromium into a canvas: each must decode, have its
/// stated size, and draw on a good share of its area in more than one colour (a blank, a
/// broken or an all-legend figure fails). The figures are passed as data URLs, so the canvas
/// may read their pixels.
#[test]
fn every_shipped_figure_renders_with_content() {
    let mut svgs = Vec::new();
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap().filter_map(|e| e.ok()) {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "svg") {
                out.push(p);
            }
        }
    }
    walk(Path::new("reports"), &mut svgs);
    svgs.sort();
    assert!(svgs.len() >= 20, "only {} shipped figures", svgs.len());
    let b64 = |bytes: &[u8]| -> String {
        const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::with_capacity(bytes.len() * 4 / 3 + 4);
        for c in bytes.chunks(3) {
            let n = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            for k in 0..4 {
                if k <= c.len() {
                    s.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    s.push('=');
                }
            }
        }
        s
    };
    let mut html = String::from("<!DOCTYPE html><html><body><script>\nconst figs = [\n");
    for p in &svgs {
        html.push_str(&format!(
            "['{}', 'data:image/svg+xml;base64,{}'],\n",
            p.display(),
            b64(&std::fs::read(p).unwrap())
        ));
    }
    html.push_str(
        r#"];
let done = 0; const rows = [];
for (const [name, url] of figs) {
  const img = new Image();
  img.onload = () => {
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.fillStyle = '#fff'; g.fillRect(0, 0, c.width, c.height); g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let ink = 0; const colours = new Set();
    for (let i = 0; i < d.length; i += 16) {
      if (d[i] < 245 || d[i+1] < 245 || d[i+2] < 245) ink++;
      colours.add((d[i] >> 5) * 64 + (d[i+1] >> 5) * 8 + (d[i+2] >> 5));
    }
    rows.push(name + ' ' + c.width + ' ' + c.height + ' ' + (ink / (d.length / 16)).toFixed(4) + ' ' + colours.size);
    if (++done === figs.length) { const p = document.createElement('pre'); p.id = 'r'; p.textContent = rows.join('\n'); document.body.appendChild(p); }
  };
  img.onerror = () => { rows.push(name + ' 0 0 0 0'); if (++done === figs.length) { const p = document.createElement('pre'); p.id = 'r'; p.textContent = rows.join('\n'); document.body.appendChild(p); } };
  img.src = url;
}
</script></body></html>"#,
    );
    let out = dir("render");
    std::fs::create_dir_all(&out).unwrap();
    let page = out.join("render.html");
    std::fs::write(&page, html).unwrap();
    let dom = Command::new(chromium())
        .args(chromium_args(&out.join("profile")))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    let report = dom
        .split("<pre id=\"r\">")
        .nth(1)
        .and_then(|s| s.split("</pre>").next())
        .unwrap_or_else(|| panic!("the render page reported nothing"));
    let mut seen = 0;
    for line in report.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (w, h, ink, colours): (u32, u32, f64, u32) = (
            f[1].parse().unwrap(),
            f[2].parse().unwrap(),
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
        );
        assert!(w >= 400 && h >= 300, "{}: not decoded ({w} × {h})", f[0]);
        assert!(
            ink > 0.02 && colours >= 3,
            "{}: looks blank (ink {ink}, {colours} colours)",
            f[0]
        );
        seen += 1;
    }
    assert_eq!(seen, svgs.len(), "not every figure reported");
}
