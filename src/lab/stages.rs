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
//! * **Cracks.** Cracked (D ≥ 0.5) and broken bonds at a given step, and the tallest
//!   connected crack that starts at the beam's bottom. Two cracked bonds are connected when
//!   their contact points lie within r_a + r_b + r_c + r_d of each other, r_a … r_d the
//!   radii of their four discs (two disc diameters for equal discs), and no bond still
//!   intact (D < 0.5) crosses the straight link between them, whether or not they share a
//!   disc: a crack runs from bond to bond round a disc or across a pore, and an intact bond
//!   across it bridges it. A crack
//!   starts at the bottom when one of its discs reaches within 10 % of the depth from the
//!   bottom face, so that a crack between two large discs of the bottom row counts. It is a
//!   macro-crack when its highest contact point reaches at least half the depth.
//!
//! * **Recoverable loss.** How much of the eq.-16 modulus loss is permanent deflection and how
//!   much stiffness ([`RecoverableLoss`]).

use serde::Serialize;

use super::{CycleRecord, Rig};
use crate::solver::{BondLaw, Solver};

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

/// A cracked bond, for the crack criteria.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrackedBond {
    /// First disc.
    pub i: u32,
    /// Second disc.
    pub j: u32,
    /// Contact point (m).
    pub x: f64,
    /// Contact point (m).
    pub y: f64,
    /// Lowest point of its two discs, min(y − r) (m).
    pub low: f64,
    /// Step at which the bond cracked.
    pub cracked_step: u32,
    /// Step at which it broke (`u32::MAX` if intact).
    pub broken_step: u32,
}

/// The cracked bonds of a solver, with the disc radii and the beam's bottom face.
#[derive(Debug, Clone, Default)]
pub struct CrackRecord {
    /// Cracked bonds.
    pub bonds: Vec<CrackedBond>,
    /// Disc radii (m).
    pub radius: Vec<f64>,
    /// y of the beam's bottom face (m).
    pub bottom: f64,
    /// Beam depth (m).
    pub depth: f64,
    /// x range between the loading rollers (m).
    pub loading: (f64, f64),
    /// Every bond as the segment between its disc centres (m), with the step at which it
    /// cracked (`u32::MAX` if it did not): the bonds still intact at a step bridge the
    /// cracks across them.
    pub segments: Vec<BondSegment>,
}

/// A bond as the segment between its disc centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondSegment {
    /// Centre of the first disc (m).
    pub a: (f64, f64),
    /// Centre of the second disc (m).
    pub b: (f64, f64),
    /// Step at which the bond cracked (`u32::MAX` if it did not).
    pub cracked_step: u32,
}

/// True if the open segments p1–p2 and q1–q2 cross (touching or collinear ones do not).
fn segments_cross(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let orient = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let (d1, d2) = (orient(q1, q2, p1), orient(q1, q2, p2));
    let (d3, d4) = (orient(p1, p2, q1), orient(p1, p2, q2));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

impl CrackRecord {
    /// The cracked bonds of `s` at the end of a test in `rig`.
    pub fn of<L: BondLaw>(s: &Solver<L>, rig: &Rig) -> Self {
        let p = &s.particles;
        let bonds = s
            .bonds
            .iter()
            .filter(|b| b.cracked_step != u32::MAX)
            .map(|b| {
                let (i, j) = (b.i as usize, b.j as usize);
                let (x, y) = super::cracks::contact_point(p, i, j);
                CrackedBond {
                    i: b.i,
                    j: b.j,
                    x,
                    y,
                    low: (p.y[i] - p.radius[i]).min(p.y[j] - p.radius[j]),
                    cracked_step: b.cracked_step,
                    broken_step: b.broken_step,
                }
            })
            .collect();
        let bottom = (0..p.len())
            .map(|k| p.y[k] - p.radius[k])
            .fold(f64::INFINITY, f64::min);
        let segments = s
            .bonds
            .iter()
            .map(|b| {
                let (i, j) = (b.i as usize, b.j as usize);
                BondSegment {
                    a: (p.x[i], p.y[i]),
                    b: (p.x[j], p.y[j]),
                    cracked_step: b.cracked_step,
                }
            })
            .collect();
        let (_, load) = rig.roller_x();
        Self {
            bonds,
            radius: p.radius.clone(),
            bottom,
            depth: rig.depth,
            loading: (load[0], load[1]),
            segments,
        }
    }

    /// The crack picture at step `step` (bonds cracked or broken by then), at cycle `cycle`.
    pub fn at(&self, cycle: f64, step: u64) -> CrackState {
        let s32 = step.min(u32::MAX as u64 - 1) as u32;
        let live: Vec<&CrackedBond> = self
            .bonds
            .iter()
            .filter(|b| b.cracked_step <= s32)
            .collect();
        let broken = live.iter().filter(|b| b.broken_step <= s32).count();
        // Union-find over the live cracked bonds, joined where their contact points lie close
        // (with or without a shared disc: a crack also runs from bond to bond across a pore)
        // and no bond intact at this step bridges the straight link between them.
        let intact: Vec<&BondSegment> = self
            .segments
            .iter()
            .filter(|g| g.cracked_step > s32)
            .collect();
        let bridged = |p1: (f64, f64), p2: (f64, f64)| {
            let (x0, x1) = (p1.0.min(p2.0), p1.0.max(p2.0));
            let (y0, y1) = (p1.1.min(p2.1), p1.1.max(p2.1));
            intact.iter().any(|g| {
                g.a.0.max(g.b.0) >= x0
                    && g.a.0.min(g.b.0) <= x1
                    && g.a.1.max(g.b.1) >= y0
                    && g.a.1.min(g.b.1) <= y1
                    && segments_cross(p1, p2, g.a, g.b)
            })
        };
        let mut parent: Vec<usize> = (0..live.len()).collect();
        fn root(parent: &mut [usize], mut k: usize) -> usize {
            while parent[k] != k {
                parent[k] = parent[parent[k]];
                k = parent[k];
            }
            k
        }
        let r = |d: u32| self.radius.get(d as usize).copied().unwrap_or(0.0);
        let size = |b: &CrackedBond| r(b.i) + r(b.j);
        for ka in 0..live.len() {
            for kb in ka + 1..live.len() {
                let (ba, bb) = (live[ka], live[kb]);
                let reach = size(ba) + size(bb);
                let gap = ((ba.x - bb.x).powi(2) + (ba.y - bb.y).powi(2)).sqrt();
                if gap <= reach && !bridged((ba.x, ba.y), (bb.x, bb.y)) {
                    let (ra, rb) = (root(&mut parent, ka), root(&mut parent, kb));
                    if ra != rb {
                        parent[ra.max(rb)] = ra.min(rb);
                    }
                }
            }
        }
        // Per component: its lowest disc point, the x of its lowest contact point, the lowest
        // contact point's y and the highest.
        let mut comps: std::collections::BTreeMap<usize, (f64, f64, f64, f64)> = Default::default();
        for (k, b) in live.iter().enumerate() {
            let c = root(&mut parent, k);
            let e =
                comps
                    .entry(c)
                    .or_insert((f64::INFINITY, 0.0, f64::INFINITY, f64::NEG_INFINITY));
            e.0 = e.0.min(b.low);
            if b.y < e.2 {
                e.2 = b.y;
                e.1 = b.x;
            }
            e.3 = e.3.max(b.y);
        }
        let reach_bottom = self.bottom + 0.1 * self.depth;
        let tallest = comps
            .values()
            .filter(|c| c.0 <= reach_bottom)
            .map(|c| ((c.3 - self.bottom) / self.depth, c.1))
            .fold(None, |best: Option<(f64, f64)>, c| match best {
                Some(b) if b.0 >= c.0 => Some(b),
                _ => Some(c),
            });
        let (height, x) = tallest.map_or((0.0, None), |(h, x)| (h, Some(x)));
        CrackState {
            cycle,
            step,
            cracked: live.len(),
            broken,
            crack_height: height,
            macro_crack: height >= 0.5,
            crack_x_mm: x.map(|x| x * 1e3),
            between_loading_rollers: x.is_some_and(|x| x >= self.loading.0 && x <= self.loading.1),
        }
    }
}

/// The crack picture of a beam at one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CrackState {
    /// Cycle N.
    pub cycle: f64,
    /// Solver step at the end of the explicit cycle the picture is taken at.
    pub step: u64,
    /// Cracked bonds (D ≥ 0.5, including broken ones).
    pub cracked: usize,
    /// Broken bonds.
    pub broken: usize,
    /// Height reached by the tallest connected crack from the bottom, as a fraction of the
    /// depth (0 if no crack reaches the bottom).
    pub crack_height: f64,
    /// That crack reaches half the depth.
    pub macro_crack: bool,
    /// x of its lowest point (mm), if there is one.
    pub crack_x_mm: Option<f64>,
    /// Its lowest point lies between the loading rollers.
    pub between_loading_rollers: bool,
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

    /// A beam 50 mm deep, bottom at y = 0, loading rollers at x = 75–125 mm, discs of 1 mm
    /// radius in a column at x = 100 mm. `cracked` lists (disc below, step).
    /// A vertical crack through fourteen rows of two touching discs (radius 1 mm) side by
    /// side about x = 0.1 m, each row bonded across the crack line at y = 2, 4, …, 28 mm;
    /// `cracked` lists (row, step at which it cracked), the other rows stay intact.
    fn column(cracked: &[(u32, u32)]) -> CrackRecord {
        let r = 1e-3;
        let y = |k: u32| (2 * k + 2) as f64 * r;
        let step = |k: u32| cracked.iter().find(|c| c.0 == k).map_or(u32::MAX, |c| c.1);
        CrackRecord {
            bonds: cracked
                .iter()
                .map(|&(k, step)| CrackedBond {
                    i: 2 * k,
                    j: 2 * k + 1,
                    x: 0.1,
                    y: y(k),
                    low: y(k) - r,
                    cracked_step: step,
                    broken_step: step + 10,
                })
                .collect(),
            radius: vec![r; 40],
            bottom: 0.0,
            depth: 0.05,
            loading: (0.075, 0.125),
            segments: (0..14)
                .map(|k| BondSegment {
                    a: (0.1 - r, y(k)),
                    b: (0.1 + r, y(k)),
                    cracked_step: step(k),
                })
                .collect(),
        }
    }

    #[test]
    fn a_connected_crack_from_the_bottom_past_mid_depth_is_a_macro_crack() {
        // Bonds between discs 0–1, 1–2, …, 13–14: contacts at y = 2, 4, …, 28 mm.
        let all: Vec<(u32, u32)> = (0..14).map(|k| (k, 100 + k)).collect();
        let rec = column(&all);
        let s = rec.at(10.0, 1000);
        assert_eq!((s.cracked, s.broken), (14, 14));
        assert!((s.crack_height - 0.56).abs() < 1e-9, "{}", s.crack_height);
        assert!(s.macro_crack && s.between_loading_rollers);
        assert_eq!(s.crack_x_mm, Some(100.0));
        // Earlier, only the lower half had cracked: no macro-crack.
        let early = rec.at(5.0, 105);
        assert_eq!((early.cracked, early.broken), (6, 0));
        assert!(!early.macro_crack && (early.crack_height - 0.24).abs() < 1e-9);
        // An intact bond in the column (row 3) bridges it: the crack ends at 6 mm.
        let gapped: Vec<(u32, u32)> = all.iter().copied().filter(|b| b.0 != 3).collect();
        let s = column(&gapped).at(10.0, 1000);
        assert!(
            !s.macro_crack && (s.crack_height - 0.12).abs() < 1e-9,
            "{s:?}"
        );
        // A crack that does not start near the bottom counts for nothing.
        let high: Vec<(u32, u32)> = all[5..].to_vec();
        let s = column(&high).at(10.0, 1000);
        assert_eq!(s.crack_height, 0.0);
        assert_eq!(s.crack_x_mm, None);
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

    #[test]
    fn a_crack_across_pores_from_a_large_bottom_disc_is_a_macro_crack() {
        // Ten broken bonds, no two sharing a disc, zig-zagging up from y = 6 mm to 33 mm in
        // steps of 3 mm (discs of radius 2 mm: reach 8 mm). The lowest bond joins two discs
        // of the bottom row whose contact point is above the bottom tenth (5 mm) of the
        // 50 mm depth, but whose discs reach down to 2 mm.
        let zigzag = |k: u32| CrackedBond {
            i: 2 * k,
            j: 2 * k + 1,
            x: 0.1 + if k.is_multiple_of(2) { 1e-3 } else { -1e-3 },
            y: (6 + 3 * k) as f64 * 1e-3,
            low: (2 + 3 * k) as f64 * 1e-3,
            cracked_step: 5,
            broken_step: 5,
        };
        let rec = CrackRecord {
            bonds: (0..10).map(zigzag).collect(),
            radius: vec![2e-3; 20],
            bottom: 0.0,
            depth: 0.05,
            loading: (0.075, 0.125),
            segments: Vec::new(),
        };
        let s = rec.at(1.0, 10);
        assert!((s.crack_height - 0.66).abs() < 1e-9, "{s:?}");
        assert!(s.macro_crack && s.between_loading_rollers);
        // An intact bond lying across the crack between its fifth and sixth bonds (y = 18
        // and 21 mm) bridges it there.
        let bridged = CrackRecord {
            segments: vec![BondSegment {
                a: (0.097, 0.0195),
                b: (0.103, 0.0195),
                cracked_step: u32::MAX,
            }],
            ..rec.clone()
        };
        let s = bridged.at(1.0, 10);
        assert!((s.crack_height - 0.36).abs() < 1e-9, "{s:?}");
        // A bond that cracked by then does not bridge.
        let cracked_across = CrackRecord {
            segments: vec![BondSegment {
                cracked_step: 5,
                ..bridged.segments[0]
            }],
            ..rec.clone()
        };
        assert!(cracked_across.at(1.0, 10).macro_crack);
        // Spread the bonds 9 mm apart and they are separate cracks, none tall.
        let apart = CrackRecord {
            bonds: (0..10)
                .map(|k| CrackedBond {
                    y: (6 + 9 * k) as f64 * 1e-3,
                    low: (2 + 9 * k) as f64 * 1e-3,
                    ..zigzag(k)
                })
                .collect(),
            ..rec.clone()
        };
        let s = apart.at(1.0, 10);
        assert!((s.crack_height - 0.12).abs() < 1e-9, "{s:?}");
        assert!(!s.macro_crack);
    }
}
