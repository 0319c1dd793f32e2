//! Frictional contacts between discs that are not bonded (§3.8): a Verlet list of candidate
//! pairs within a skin, rebuilt only when some disc has moved more than half of it.

use super::grid::pairs_within;
use super::particles::Particles;

/// Candidate pairs and their shear history.
#[derive(Debug, Clone, Default)]
pub struct Contacts {
    /// Candidate pairs (i < j), sorted; never a bonded pair.
    pub pairs: Vec<(u32, u32)>,
    /// Total shear displacement of each pair while listed (m).
    pub shear: Vec<f64>,
    /// Frictional slip of each pair (m).
    pub slip: Vec<f64>,
    /// Skin (m).
    pub skin: f64,
    /// Positions at the last rebuild.
    ref_x: Vec<f64>,
    ref_y: Vec<f64>,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
}

impl Contacts {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
    }

    /// Bytes held by the list's arrays (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.pairs.capacity() * std::mem::size_of::<(u32, u32)>()
            + (self.shear.capacity()
                + self.slip.capacity()
                + self.ref_x.capacity()
                + self.ref_y.capacity())
                * std::mem::size_of::<f64>()
    }

    /// True if some disc moved more than 0.4 skin since the last rebuild.
    pub fn needs_rebuild(&self, p: &Particles) -> bool {
        if self.ref_x.len() != p.len() {
            return true;
        }
        let lim = (0.4 * self.skin).powi(2);
        (0..p.len()).any(|k| {
            let (dx, dy) = (p.x[k] - self.ref_x[k], p.y[k] - self.ref_y[k]);
            dx * dx + dy * dy > lim
        })
    }

    /// Rebuilds the candidate list, excluding `bonded` pairs (sorted), keeping the shear
    /// history of pairs that stay listed.
    pub fn rebuild(&mut self, p: &Particles, bonded: &[(u32, u32)]) {
        let fresh: Vec<(u32, u32)> = pairs_within(&p.x, &p.y, &p.radius, self.skin)
            .into_iter()
            .filter(|pair| bonded.binary_search(pair).is_err())
            .collect();
        let mut shear = vec![0.0; fresh.len()];
        let mut slip = vec![0.0; fresh.len()];
        let mut old = 0;
        for (k, pair) in fresh.iter().enumerate() {
            while old < self.pairs.len() && self.pairs[old] < *pair {
                old += 1;
            }
            if old < self.pairs.len() && self.pairs[old] == *pair {
                shear[k] = self.shear[old];
                slip[k] = self.slip[old];
            }
        }
        self.pairs = fresh;
        self.shear = shear;
        self.slip = slip;
        self.ref_x = p.x.clone();
        self.ref_y = p.y.clone();
        self.rebuilds += 1;
    }
}
