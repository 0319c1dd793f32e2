//! Packing statistics of the full-size default specimen.

use std::path::Path;

use cemdem::scene::Scene;
use cemdem::specimen::generate;

#[test]
fn full_size_packing_follows_the_grading_and_porosity() {
    let scene = Scene::load(Path::new("data/scenes/four_point_monotonic.toml")).unwrap();
    let spec = scene.packing_spec();
    let s = generate(&spec, scene.file.specimen.bond_gap_ratio).unwrap();
    let st = &s.stats;
    // Porosity near the target (removed loose discs make it slightly higher).
    assert!(
        st.porosity >= spec.porosity - 0.002 && st.porosity < spec.porosity + 0.02,
        "porosity {}",
        st.porosity
    );
    // The overlap of the discs as placed, measured here over every pair (not the packer's
    // own account of it, which it checks before it returns).
    let (x, y, r) = (&s.packing.x, &s.packing.y, &s.packing.r);
    let mut worst = 0.0f64;
    for a in 0..x.len() {
        for b in a + 1..x.len() {
            let d = (x[b] - x[a]).hypot(y[b] - y[a]);
            worst = worst.max((r[a] + r[b] - d) / r[a].min(r[b]));
        }
    }
    assert!(
        worst <= spec.overlap_tolerance,
        "largest overlap {worst} of the smaller radius, tolerance {}",
        spec.overlap_tolerance
    );
    let total: usize = st.classes.iter().map(|c| c.count).sum();
    assert_eq!(total, st.particles);
    // Filler discs dominate the count; coarse discs up to 19 mm exist.
    assert!(st.classes[0].count > st.particles / 2);
    let coarse = st.classes.iter().find(|c| c.to_mm >= 19.0 - 1e-9).unwrap();
    assert!(coarse.count >= 3);
    // Area fraction of each graded class follows the sieve table within sampling error.
    let solid = (1.0 - spec.porosity) * spec.length * spec.depth;
    let r = &s.packing.r;
    for c in st.classes.iter().skip(1) {
        let area: f64 = r
            .iter()
            .filter(|&&ri| {
                2e3 * ri >= c.from_mm - 1e-9
                    && 2e3 * ri <= c.to_mm + 1e-9
                    && 2e3 * ri > spec.filler_diameter * 1e3 + 1e-9
            })
            .map(|ri| std::f64::consts::PI * ri * ri)
            .sum();
        let target = (spec.grading.passing_at(c.to_mm * 1e-3)
            - spec.grading.passing_at(c.from_mm * 1e-3))
            * solid;
        let biggest = std::f64::consts::PI * (c.to_mm * 5e-4).powi(2);
        // Sampling error is one disc; removing loose discs (mostly small ones) costs a few %.
        assert!(
            (area - target).abs() <= biggest + 0.10 * target,
            "class {}–{} mm: {area} vs {target}",
            c.from_mm,
            c.to_mm
        );
    }
    assert!(st.coordination > 3.0, "coordination {}", st.coordination);
    assert!(st.largest_cluster_fraction > 0.95);
    // Bonds are stress-free at creation and reference valid discs.
    assert!(
        s.bonds
            .iter()
            .all(|&(i, j)| i < j && (j as usize) < st.particles)
    );
}
