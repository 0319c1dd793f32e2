//! The connected cracks of a beam: which cracked bonds form one crack, whether it starts at
//! the bottom, and how high it reaches (the crack criteria of [`super::stages`]).
//!
//! Cracked (D ≥ 0.5) and broken bonds at a given step, and the tallest connected crack that
//! starts at the beam's bottom. Two cracked bonds are connected when their contact points
//! lie within r_a + r_b + r_c + r_d of each other, r_a … r_d the radii of their four discs
//! (two disc diameters for equal discs), and no bond still intact (D < 0.5) crosses the
//! straight link between them, whether or not they share a disc: a crack runs from bond to
//! bond round a disc or across a pore, and an intact bond across it bridges it. A crack
//! starts at the bottom when one of its discs reaches within 10 % of the depth from the
//! bottom face, so that a crack between two large discs of the bottom row counts. It is a
//! macro-crack when its highest contact point reaches at least half the depth.

use serde::Serialize;

use super::Rig;
use crate::solver::{BondLaw, Solver};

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

#[cfg(test)]
mod tests {
    use super::*;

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
