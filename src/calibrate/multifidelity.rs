//! Mixed packing fidelity in stage 1: the initial design may run on the first few of the
//! calibration packings only (`design_specimens`), the later points on all of them.
//!
//! The curve emulator is then fitted to the *low-fidelity* curve — the mean over the first
//! packings — which every point has (the later points record each packing's curve). The
//! high-fidelity curve, the mean over all packings that the misfit is defined on, is linked to
//! it by one factor per grid point, `high ≈ ρ ⊙ low` (Kennedy & O'Hagan 2000's
//! autoregressive link, without a discrepancy term), with ρ fitted by least squares over the
//! points that have both. The calibration packings are the same at every point (common random
//! numbers), so the packings' offset from their mean is a smooth function of the parameters,
//! and mostly a matter of level: a stronger packing is stronger at every parameter point.
//! Before any point has both, ρ = 1 and the search follows the low-fidelity curve.

use super::database::Evaluation;

/// Training data of a mixed-fidelity curve emulator (stresses in MPa).
#[derive(Debug, Clone)]
pub struct MixedCurves {
    /// Unit coordinates of the points.
    pub x: Vec<Vec<f64>>,
    /// The low-fidelity curve of each point.
    pub low: Vec<Vec<f64>>,
    /// ρ, one factor per grid point.
    pub scale: Vec<f64>,
    /// Points with both fidelities that ρ was fitted on.
    pub linked: usize,
}

/// The most packings any evaluation ran on: the full fidelity, the only one whose misfit is
/// the stage's (points run on fewer packings have the misfit of another curve).
pub fn full_packings(evals: &[Evaluation]) -> usize {
    evals.iter().map(|e| e.seeds.len()).max().unwrap_or(0)
}

/// Assembles the low-fidelity curves (mean over the first `low` packings) of the evaluations
/// with a misfit and a curve of `grid` points, and fits ρ on the points run on more packings.
/// Points whose packings are not all recorded are left out.
pub fn assemble(evals: &[Evaluation], low: usize, grid: usize) -> MixedCurves {
    let mpa = |v: f64| v * 1e-6;
    let mut out = MixedCurves {
        x: vec![],
        low: vec![],
        scale: vec![1.0; grid],
        linked: 0,
    };
    let (mut num, mut den) = (vec![0.0; grid], vec![0.0; grid]);
    for e in evals {
        if e.misfit.is_none() || e.curve.len() != grid || low == 0 {
            continue;
        }
        let lo: Vec<f64> = if e.seeds.len() == low {
            e.curve.iter().map(|p| mpa(p.1)).collect()
        } else if e.seeds.len() > low
            && e.packing_curves.len() == e.seeds.len()
            && e.packing_curves.iter().all(|c| c.len() == grid)
        {
            // The same arithmetic as the mean curve of a point run on `low` packings.
            let lo: Vec<f64> = (0..grid)
                .map(
                    |j| mpa(e.packing_curves[..low].iter().map(|c| c[j]).sum::<f64>() / low as f64),
                )
                .collect();
            for (j, (l, h)) in lo.iter().zip(&e.curve).enumerate() {
                num[j] += mpa(h.1) * l;
                den[j] += l * l;
            }
            out.linked += 1;
            lo
        } else {
            continue;
        };
        out.x.push(e.unit.clone());
        out.low.push(lo);
    }
    for (s, (n, d)) in out.scale.iter_mut().zip(num.iter().zip(&den)) {
        if *d > 0.0 {
            *s = n / d;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(seeds: usize, packings: &[Vec<f64>]) -> Evaluation {
        let n = packings.len() as f64;
        let mean: Vec<f64> = (0..packings[0].len())
            .map(|j| packings.iter().map(|c| c[j]).sum::<f64>() / n)
            .collect();
        Evaluation {
            seeds: (0..seeds as u64).collect(),
            misfit: Some(0.1),
            curve: mean
                .iter()
                .enumerate()
                .map(|(j, v)| (j as f64, *v))
                .collect(),
            packing_curves: if seeds > 1 { packings.to_vec() } else { vec![] },
            ..Default::default()
        }
    }

    #[test]
    fn the_link_recovers_a_level_offset_of_the_first_packing() {
        // Packing 0 is 20 % weaker than packings 1 and 2 at every point: the mean over all
        // three is 1.1/0.8 of packing 0's curve.
        let shape = |a: f64| vec![0.0, a * 1e6, a * 2e6, a * 1.5e6];
        let three = |a: f64| {
            let w: Vec<f64> = shape(a).iter().map(|v| 0.8 * v).collect();
            vec![w, shape(a), shape(a)]
        };
        let evals = vec![
            eval(1, &three(1.0)[..1]),
            eval(1, &three(2.0)[..1]),
            eval(3, &three(1.5)),
            eval(3, &three(0.7)),
        ];
        let m = assemble(&evals, 1, 4);
        assert_eq!(m.x.len(), 4);
        assert_eq!(m.linked, 2);
        assert_eq!(m.scale[0], 1.0, "no information at zero stress");
        for s in &m.scale[1..] {
            assert!((s - 2.8 / 2.4).abs() < 1e-12, "{s}");
        }
        // The later points' low curves are their first packing's.
        assert!((m.low[2][1] - 0.8 * 1.5).abs() < 1e-12);
    }

    #[test]
    fn without_linked_points_the_factor_is_one() {
        let evals = vec![eval(1, &[vec![0.0, 1e6]]), eval(1, &[vec![0.0, 2e6]])];
        let m = assemble(&evals, 1, 2);
        assert_eq!(m.linked, 0);
        assert_eq!(m.scale, vec![1.0, 1.0]);
    }
}
