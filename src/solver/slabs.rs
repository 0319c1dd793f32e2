//! Two-colour slab decomposition for deterministic parallel force accumulation.
//!
//! Discs are numbered in spatial (column) order, so a slab is a contiguous range of disc
//! indices `[start[s], start[s+1])`. The ranges are chosen so that every pair (i < j) whose
//! first disc lies in slab s has its second disc in slab s or s + 1. Then the pairs of all even
//! slabs can be processed at once (slab s writes only to discs of slabs s and s + 1), followed
//! by all odd slabs. Each disc receives its contributions in the same order (even phase, then
//! odd phase, pairs in list order) whatever the number of threads, so sums are bit-identical
//! for 1 or N threads, and no force buffer or per-disc gather is needed.

/// Slab boundaries in disc-index space and the matching pair ranges.
#[derive(Debug, Clone, Default)]
pub struct Slabs {
    /// Disc index where each slab starts, plus the disc count at the end.
    pub start: Vec<usize>,
    /// Bond index where each slab's bonds start (bonds sorted by i), plus the bond count.
    pub bonds: Vec<usize>,
    /// Contact index where each slab's contacts start, plus the contact count.
    pub contacts: Vec<usize>,
}

/// Smallest slab, in discs. Fixed (not derived from the thread count) so the decomposition,
/// and therefore the summation order, is the same for any number of threads.
const MIN_SLAB: usize = 256;

impl Slabs {
    /// Bytes held by the boundary arrays (capacity).
    pub fn heap_bytes(&self) -> usize {
        (self.start.capacity() + self.bonds.capacity() + self.contacts.capacity())
            * std::mem::size_of::<usize>()
    }

    /// Builds slabs for `n` discs and pair lists sorted by (i, j) with i < j.
    pub fn build(n: usize, bonds: &[(u32, u32)], contacts: &[(u32, u32)]) -> Self {
        let mut reach: Vec<usize> = (0..n).collect();
        for &(i, j) in bonds.iter().chain(contacts) {
            let (i, j) = (i as usize, j as usize);
            reach[i] = reach[i].max(j);
        }
        let mut start = vec![0usize];
        if n > 0 {
            start.push(MIN_SLAB.min(n));
        }
        while *start.last().unwrap_or(&0) < n {
            let k = start.len();
            let (a, b) = (start[k - 2], start[k - 1]);
            let furthest = reach[a..b].iter().cloned().max().unwrap_or(b);
            start.push((b + MIN_SLAB).max(furthest + 1).min(n));
        }
        let part = |pairs: &[(u32, u32)]| -> Vec<usize> {
            start
                .iter()
                .map(|&s| pairs.partition_point(|&(i, _)| (i as usize) < s))
                .collect()
        };
        Self {
            bonds: part(bonds),
            contacts: part(contacts),
            start,
        }
    }

    /// Number of slabs.
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// True if there are no slabs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pair_ends_in_its_slab_or_the_next() {
        // A chain with long-range pairs.
        let n = 5000;
        let mut pairs: Vec<(u32, u32)> = (0..n as u32 - 1).map(|i| (i, i + 1)).collect();
        pairs.extend((0..n as u32 - 700).step_by(7).map(|i| (i, i + 700)));
        pairs.sort_unstable();
        let s = Slabs::build(n, &pairs, &[]);
        assert_eq!(*s.start.last().unwrap(), n);
        let slab_of = |d: usize| s.start.partition_point(|&a| a <= d) - 1;
        for &(i, j) in &pairs {
            let (si, sj) = (slab_of(i as usize), slab_of(j as usize));
            assert!(
                sj == si || sj == si + 1,
                "pair ({i}, {j}) spans slabs {si}..{sj}"
            );
        }
        for w in s.bonds.windows(2) {
            assert!(w[0] <= w[1]);
        }
        assert_eq!(*s.bonds.last().unwrap(), pairs.len());
    }
}
