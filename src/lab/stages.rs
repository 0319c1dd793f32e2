//! The seed paper's fatigue behaviours as measured criteria of one cyclic test (Nguyen et al.
//! 2019, §3.3): the stages of modulus loss, and the crack picture at the end of each stage.
//!
//! * **Stages.** A three-segment least-squares fit of the modulus ratio E/E₀ against N/N_end.
//!   The curve is first resampled at 101 evenly spaced points of N/N_end by linear
//!   interpolation between the recorded cycles, so that stretches of dense records do not
//!   outweigh long jumps. Every segment spans at least 5 % of the life. The test shows three
//!   stages when the first segment falls faster than the middle one and the last falls at
//!   least [`STAGE3_FACTOR`] times faster than the middle one, each of the two losing at
//!   least [`MIN_STAGE_LOSS`] of the initial modulus (so that noise on a flat curve is no
//!   stage).
//! * **Cracks.** The crack picture at the end of each stage ([`super::crack_path`]).
//! * **Recoverable loss.** How much of the eq.-16 modulus loss is permanent deflection and how
//!   much stiffness ([`RecoverableLoss`]).

use serde::Serialize;

use super::CycleRecord;
pub use super::crack_path::{BondSegment, CrackRecord, CrackState, CrackedBond};

/// How many times faster than the middle stage the last one must fall to count as stage 3.
pub const STAGE3_FACTOR: f64 = 3.0;
/// Modulus ratio that stages 1 and 3 must each lose to count.
pub const MIN_STAGE_LOSS: f64 = 0.02;
/// Resampling points of the degradation curve.
const GRID: usize = 101;
/// Smallest segment, in grid intervals (5 % of the life).
const MIN_SEGMENT: usize = 5;

/// The three-segment fit of a degradation curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageFit {
    /// Ends of stage 1 and stage 2, as fractions N/N_end.
    pub boundaries: [f64; 2],
    /// The same in cycles.
    pub boundary_cycles: [f64; 2],
    /// Slopes d(E/E₀)/d(N/N_end) of the three segments.
    pub slopes: [f64; 3],
    /// Modulus ratio lost in each stage, from the fitted lines at their ends.
    pub losses: [f64; 3],
    /// Recorded (solved) cycles within each stage: a final stage of one or two records is a
    /// collapse rather than a resolved unstable stage.
    pub records: [usize; 3],
    /// Root-mean-square residual of the fit (modulus ratio).
    pub rms: f64,
    /// Stage 1 falls faster than stage 2 and loses at least [`MIN_STAGE_LOSS`].
    pub fast_initial_stage: bool,
    /// The last stage falls at least [`STAGE3_FACTOR`] times faster than the middle one and
    /// loses at least [`MIN_STAGE_LOSS`].
    pub unstable_final_stage: bool,
    /// Both: the curve has the seed's three stages.
    pub three_stages: bool,
}

/// Least-squares line sums over a range of points.
#[derive(Clone, Copy, Default)]
struct Sums {
    n: f64,
    x: f64,
    y: f64,
    xx: f64,
    xy: f64,
    yy: f64,
}

impl Sums {
    fn minus(&self, o: &Sums) -> Sums {
        Sums {
            n: self.n - o.n,
            x: self.x - o.x,
            y: self.y - o.y,
            xx: self.xx - o.xx,
            xy: self.xy - o.xy,
            yy: self.yy - o.yy,
        }
    }

    /// (slope, intercept, sum of squared residuals) of the least-squares line.
    fn line(&self) -> (f64, f64, f64) {
        let sxx = self.xx - self.x * self.x / self.n;
        let sxy = self.xy - self.x * self.y / self.n;
        let syy = self.yy - self.y * self.y / self.n;
        let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
        let icpt = (self.y - slope * self.x) / self.n;
        (slope, icpt, (syy - slope * sxy).max(0.0))
    }
}

/// Linear interpolation of `(x, y)` points (x ascending) at `x`, clamped at the ends.
fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    let k = points.partition_point(|p| p.0 <= x);
    if k == 0 {
        return points[0].1;
    }
    if k == points.len() {
        return points[k - 1].1;
    }
    let (a, b) = (points[k - 1], points[k]);
    if b.0 > a.0 {
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    } else {
        b.1
    }
}

/// Fits three stages to a degradation curve given as (cycle, modulus ratio) points in cycle
/// order, over the life `n_end` (the last cycle). `None` with fewer than 4 points or no life.
pub fn fit_stages(curve: &[(f64, f64)], n_end: f64) -> Option<StageFit> {
    let pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|&(n, r)| (n / n_end, r))
        .collect();
    if pts.len() < 4 || n_end.is_nan() || n_end <= 0.0 {
        return None;
    }
    let grid: Vec<(f64, f64)> = (0..GRID)
        .map(|k| {
            let x = k as f64 / (GRID - 1) as f64;
            (x, interpolate(&pts, x))
        })
        .collect();
    // prefix[k] sums the points before k.
    let mut prefix = vec![Sums::default(); GRID + 1];
    for (k, &(x, y)) in grid.iter().enumerate() {
        let p = prefix[k];
        prefix[k + 1] = Sums {
            n: p.n + 1.0,
            x: p.x + x,
            y: p.y + y,
            xx: p.xx + x * x,
            xy: p.xy + x * y,
            yy: p.yy + y * y,
        };
    }
    let seg = |a: usize, b: usize| prefix[b].minus(&prefix[a]).line();
    // Segments [0, i], [i, j], [j, GRID − 1] share their boundary points (a continuous
    // partition of the life).
    let mut best: Option<(f64, usize, usize)> = None;
    for i in MIN_SEGMENT..GRID - 2 * MIN_SEGMENT {
        for j in i + MIN_SEGMENT..GRID - MIN_SEGMENT {
            let sse = seg(0, i + 1).2 + seg(i, j + 1).2 + seg(j, GRID).2;
            if best.is_none_or(|b| sse < b.0) {
                best = Some((sse, i, j));
            }
        }
    }
    let (sse, i, j) = best?;
    let lines = [seg(0, i + 1), seg(i, j + 1), seg(j, GRID)];
    let xs = [(0.0, grid[i].0), (grid[i].0, grid[j].0), (grid[j].0, 1.0)];
    let slopes = [lines[0].0, lines[1].0, lines[2].0];
    let losses = [0, 1, 2].map(|k| -(slopes[k] * (xs[k].1 - xs[k].0)));
    let fast_initial_stage = slopes[0] < slopes[1] && losses[0] >= MIN_STAGE_LOSS;
    let unstable_final_stage =
        -slopes[2] >= STAGE3_FACTOR * slopes[1].abs() && losses[2] >= MIN_STAGE_LOSS;
    let (b1, b2) = (grid[i].0, grid[j].0);
    let records = [
        pts.iter().filter(|p| p.0 <= b1).count(),
        pts.iter().filter(|p| p.0 > b1 && p.0 <= b2).count(),
        pts.iter().filter(|p| p.0 > b2).count(),
    ];
    Some(StageFit {
        records,
        boundaries: [grid[i].0, grid[j].0],
        boundary_cycles: [grid[i].0 * n_end, grid[j].0 * n_end],
        slopes,
        losses,
        rms: (sse / (GRID + 2) as f64).sqrt(),
        fast_initial_stage,
        unstable_final_stage,
        three_stages: fast_initial_stage && unstable_final_stage,
    })
}

/// The seed's fatigue behaviours measured on one cyclic test.
#[derive(Debug, Clone, Serialize)]
pub struct FatigueBehaviour {
    /// The beam failed (modulus drop or collapse) within 10⁶ cycles.
    pub fails_within_1e6: bool,
    /// Three-stage fit of the degradation curve (absent with fewer than 4 records). A runout
    /// is fitted up to its last solved cycle (its shake-down).
    pub stages: Option<StageFit>,
    /// The seed's degradation: a failure within 10⁶ cycles through three stages.
    pub fails_through_three_stages: bool,
    /// The crack picture at the end of stage 1, stage 2 and the test (only the end of the
    /// test without a stage fit).
    pub cracks: Vec<CrackState>,
    /// The seed's picture: no macro-crack at the end of stage 2 and a macro-crack between
    /// the loading rollers at the end of the test.
    pub diffuse_then_macro_crack: bool,
    /// How much of the modulus loss is stiffness and how much permanent deflection (absent
    /// when the records carry no unloading secant).
    pub recoverable: Option<RecoverableLoss>,
}

/// The eq.-16 modulus E = k P/δ takes the total mid-span deflection, so a beam that ratchets
/// (its permanent deflection grows) loses "modulus" without losing stiffness. The unloading
/// secant E_r = k ΔP/Δδ of each cycle ([`CycleRecord::range_modulus`]) does not see the
/// permanent deflection, and 1/E − 1/E_r is the permanent deflection per unit peak load (in
/// the units of 1/E). From the reference cycle (the one the initial modulus is taken at) to
/// the last solved cycle:
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RecoverableLoss {
    /// E_r of the last solved cycle over E_r of the reference cycle.
    pub range_modulus_ratio: f64,
    /// Share of the rise of 1/E that is the rise of 1/E − 1/E_r, the permanent deflection
    /// (absent if 1/E did not rise). 1 means all of the loss is permanent deflection, 0 that
    /// all of it is stiffness.
    pub permanent_share: Option<f64>,
}

/// [`RecoverableLoss`] of a cyclic test's records; `initial_modulus` picks the reference
/// cycle (the first record with that modulus, else the first with a secant).
pub fn recoverable_loss(cycles: &[CycleRecord], initial_modulus: f64) -> Option<RecoverableLoss> {
    let reference = cycles
        .iter()
        .find(|c| c.modulus == initial_modulus && c.range_modulus.is_some())
        .or_else(|| cycles.iter().find(|c| c.range_modulus.is_some()))?;
    let last = cycles.iter().rev().find(|c| c.range_modulus.is_some())?;
    let (e0, er0) = (reference.modulus, reference.range_modulus?);
    let (e1, er1) = (last.modulus, last.range_modulus?);
    let rise = 1.0 / e1 - 1.0 / e0;
    let permanent = (1.0 / e1 - 1.0 / er1) - (1.0 / e0 - 1.0 / er0);
    Some(RecoverableLoss {
        range_modulus_ratio: er1 / er0,
        permanent_share: (rise > 0.0 && rise.is_finite()).then(|| permanent / rise),
    })
}

/// The criteria of a finished cyclic test, from its cycle records (with the solver step at
/// the end of each) and its cracked bonds.
pub fn behaviour(
    cycles: &[CycleRecord],
    initial_modulus: f64,
    cycles_to_failure: f64,
    failed: bool,
    cracks: &CrackRecord,
) -> FatigueBehaviour {
    let curve: Vec<(f64, f64)> = cycles
        .iter()
        .map(|c| (c.cycle, c.modulus / initial_modulus))
        .collect();
    let n_end = cycles.last().map_or(f64::NAN, |c| c.cycle);
    let stages = fit_stages(&curve, n_end);
    // The step of the last record at or before a cycle.
    let step_at = |n: f64| {
        cycles
            .iter()
            .take_while(|c| c.cycle <= n)
            .last()
            .map_or(0, |c| c.step)
    };
    let mut ends: Vec<f64> = stages.map_or_else(Vec::new, |s| s.boundary_cycles.to_vec());
    ends.push(n_end);
    let states: Vec<CrackState> = ends
        .iter()
        .filter(|n| n.is_finite())
        .map(|&n| cracks.at(n, step_at(n)))
        .collect();
    let diffuse_then_macro_crack = states.len() == 3
        && !states[1].macro_crack
        && states[2].macro_crack
        && states[2].between_loading_rollers;
    let fails_within_1e6 = failed && cycles_to_failure <= 1e6;
    FatigueBehaviour {
        recoverable: recoverable_loss(cycles, initial_modulus),
        fails_within_1e6,
        stages,
        fails_through_three_stages: fails_within_1e6 && stages.is_some_and(|s| s.three_stages),
        cracks: states,
        diffuse_then_macro_crack,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab::JumpLimit;

    /// A constructed three-stage curve: −0.2 over the first 10 %, −0.05 over the middle,
    /// −0.25 over the last 10 %.
    fn three_stage_curve() -> Vec<(f64, f64)> {
        (0..=200)
            .map(|k| {
                let x = k as f64 / 200.0;
                let y = if x < 0.1 {
                    1.0 - 2.0 * x
                } else if x < 0.9 {
                    0.8 - 0.0625 * (x - 0.1)
                } else {
                    0.75 - 2.5 * (x - 0.9)
                };
                (1000.0 * x, y)
            })
            .collect()
    }

    #[test]
    fn a_three_stage_curve_is_found_with_its_boundaries_and_slopes() {
        let s = fit_stages(&three_stage_curve(), 1000.0).expect("fit");
        assert!((s.boundaries[0] - 0.1).abs() < 0.011, "{:?}", s.boundaries);
        assert!((s.boundaries[1] - 0.9).abs() < 0.011, "{:?}", s.boundaries);
        assert!((s.boundary_cycles[1] - 900.0).abs() < 11.0);
        assert!((s.slopes[0] + 2.0).abs() < 0.05, "{:?}", s.slopes);
        assert!((s.slopes[1] + 0.0625).abs() < 0.005, "{:?}", s.slopes);
        assert!((s.slopes[2] + 2.5).abs() < 0.05, "{:?}", s.slopes);
        assert!(s.three_stages && s.rms < 1e-3);
        assert_eq!(s.records.iter().sum::<usize>(), 201);
        assert!((s.records[2] as i64 - 20).abs() <= 2, "{:?}", s.records);
    }

    #[test]
    fn a_curve_that_levels_off_has_no_third_stage() {
        // Fast drop, then flat: shake-down.
        let curve: Vec<(f64, f64)> = (0..=100)
            .map(|k| {
                let x = k as f64 / 100.0;
                (x * 1e6, 0.93 + 0.07 * (-30.0 * x).exp())
            })
            .collect();
        let s = fit_stages(&curve, 1e6).expect("fit");
        assert!(s.fast_initial_stage);
        assert!(!s.unstable_final_stage && !s.three_stages, "{s:?}");
    }

    #[test]
    fn a_steady_decline_or_noise_is_not_three_stages() {
        let curve: Vec<(f64, f64)> = (0..=50)
            .map(|k| (k as f64, 1.0 - 0.01 * k as f64))
            .collect();
        let s = fit_stages(&curve, 50.0).expect("fit");
        assert!(!s.three_stages, "{s:?}");
        assert!(fit_stages(&curve[..3], 2.0).is_none());
        // A flat curve with a last wiggle 10× steeper than the middle, losing 0.5 %.
        let curve: Vec<(f64, f64)> = (0..=100)
            .map(|k| {
                let x = k as f64 / 100.0;
                (
                    x,
                    1.0 - 0.001 * x - if x > 0.9 { 0.05 * (x - 0.9) } else { 0.0 },
                )
            })
            .collect();
        let s = fit_stages(&curve, 1.0).expect("fit");
        assert!(!s.unstable_final_stage, "{s:?}");
    }

    /// A record of a linear beam of recoverable compliance `c_r` (1/E_r) with permanent
    /// deflection `c_p` per unit peak load: E = 1/(c_r + c_p).
    fn ratcheting(cycle: f64, c_r: f64, c_p: f64) -> CycleRecord {
        CycleRecord {
            cycle,
            modulus: 1.0 / (c_r + c_p),
            max_deflection: 0.0,
            peak_load: 1.0,
            range_modulus: Some(1.0 / c_r),
            trough_deflection: 0.0,
            jump: 1.0,
            limit: JumpLimit::default(),
            step: 0,
            census: Default::default(),
        }
    }

    #[test]
    fn the_recoverable_loss_tells_permanent_deflection_from_stiffness() {
        // From c = 1.0 + 0.1 to 1.2 + 0.9: the compliance rises by 1.0, of which 0.8 is
        // permanent deflection and 0.2 stiffness.
        let cycles = [
            ratcheting(1.0, 1.0, 0.05),
            ratcheting(2.0, 1.0, 0.1),
            ratcheting(50.0, 1.1, 0.5),
            ratcheting(100.0, 1.2, 0.9),
        ];
        let r = recoverable_loss(&cycles, cycles[1].modulus).expect("secants");
        assert!((r.range_modulus_ratio - 1.0 / 1.2).abs() < 1e-12, "{r:?}");
        let share = r.permanent_share.expect("the compliance rose");
        assert!((share - 0.8).abs() < 1e-12, "{share}");
        // A beam that only loses stiffness has no permanent share.
        let stiffness = [ratcheting(1.0, 1.0, 0.1), ratcheting(9.0, 2.0, 0.1)];
        let r = recoverable_loss(&stiffness, stiffness[0].modulus).expect("secants");
        assert!(r.permanent_share.expect("rose").abs() < 1e-12);
        assert!((r.range_modulus_ratio - 0.5).abs() < 1e-12);
        // Records without secants (older runs) give none.
        let old = [CycleRecord {
            range_modulus: None,
            ..ratcheting(1.0, 1.0, 0.0)
        }];
        assert!(recoverable_loss(&old, old[0].modulus).is_none());
    }
}
