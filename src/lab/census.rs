//! The bond census of an explicit load cycle: how many bonds tired, reached their yield
//! surface, left the fatigue criterion, cracked and broke. Written per cycle to
//! `degradation.csv`, it shows which populations carry each stage of the modulus loss: a fast
//! first stage needs bonds that tire and then arrest (leave the criterion as load moves
//! away from them), an unstable final stage bonds that tire faster as they yield and break.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::solver::{CycleRate, DamagePlasticFatigue, Solver};

/// Bond counts of one explicit cycle, taken in the end-of-cycle pass before the jump.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BondCensus {
    /// Intact bonds that got a Paris rate in the cycle (tiring).
    pub tiring: u32,
    /// Intact bonds whose return mapping was active in the cycle (on their yield surface).
    pub yielding: u32,
    /// Intact bonds whose peak loading level was at or above the fatigue criterion in the
    /// previous explicit cycle and is below it in this one (they stopped tiring).
    pub left_criterion: u32,
    /// Bonds whose damage has reached 0.5 (cracked, including broken).
    pub cracked: u32,
    /// Broken bonds.
    pub broken: u32,
}

impl BondCensus {
    fn add(self, o: Self) -> Self {
        Self {
            tiring: self.tiring + o.tiring,
            yielding: self.yielding + o.yielding,
            left_criterion: self.left_criterion + o.left_criterion,
            cracked: self.cracked + o.cracked,
            broken: self.broken + o.broken,
        }
    }
}

/// Counts the bonds of `s` at the end of an explicit cycle whose end-of-cycle rates are
/// `rates` (one per bond, from the same pass). Integer sums, so the counts do not depend on
/// how the threads split the bonds.
pub fn census(s: &Solver<DamagePlasticFatigue>, rates: &[CycleRate]) -> BondCensus {
    let law = s.law;
    let omega = law.fatigue.omega;
    let form = law.fatigue.form;
    s.bonds
        .par_iter()
        .zip(s.extras.par_iter())
        .zip(rates.par_iter())
        .map(|((b, f), c)| {
            let cracked = u32::from(b.cracked_step != u32::MAX);
            if !b.is_intact() {
                return BondCensus {
                    cracked,
                    broken: 1,
                    ..BondCensus::default()
                };
            }
            let threshold = form.threshold(omega, f.fatigue_damage);
            let (previous_level, _) = f.previous_level;
            BondCensus {
                tiring: u32::from(c.rate > 0.0),
                yielding: u32::from(f.yielded),
                left_criterion: u32::from(previous_level >= threshold && f.r_max < threshold),
                cracked,
                broken: 0,
            }
        })
        .reduce(BondCensus::default, BondCensus::add)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{CohesiveParams, FatigueParams, Numerics, Particles};

    const R: f64 = 2.5e-3;

    /// Five touching discs in a row, four bonds, the seed paper's fatigue law (ω 0.84).
    fn row() -> Solver<DamagePlasticFatigue> {
        let x: Vec<f64> = (0..5).map(|k| R + 2.0 * R * f64::from(k)).collect();
        let p = Particles::from_discs(&x, &[R; 5], &[R; 5], 2400.0, 0.05);
        let law = DamagePlasticFatigue {
            params: CohesiveParams::seed_paper(),
            fatigue: FatigueParams::seed_paper(),
        };
        let numerics = Numerics {
            damping: 0.7,
            dt: 1e-7,
            thickness: 0.05,
            bond_width_ratio: 1.0,
            bond_bending: true,
        };
        Solver::new(law, p, &[(0, 1), (1, 2), (2, 3), (3, 4)], numerics)
    }

    fn rate(r: f64) -> CycleRate {
        CycleRate {
            rate: r,
            ..CycleRate::none()
        }
    }

    #[test]
    fn counts_each_population_once() {
        let mut s = row();
        assert_eq!(s.bonds.len(), 4);
        // Bond 0 tires and yields; bond 1 was above ω in the previous explicit cycle and is
        // below it now; bond 2 stays below ω; bond 3 cracked and then broke.
        s.extras[0].r_max = 0.95;
        s.extras[0].yielded = true;
        s.extras[1].previous_level = (0.9, 3.0);
        s.extras[1].r_max = 0.8;
        s.extras[2].previous_level = (0.7, 1.0);
        s.extras[2].r_max = 0.6;
        s.bonds[3].cracked_step = 10;
        s.bonds[3].break_now(12);
        let rates = [rate(1e-4), rate(0.0), rate(0.0), CycleRate::none()];
        let c = census(&s, &rates);
        assert_eq!(
            c,
            BondCensus {
                tiring: 1,
                yielding: 1,
                left_criterion: 1,
                cracked: 1,
                broken: 1,
            }
        );
    }

    #[test]
    fn a_bond_still_above_the_criterion_has_not_left_it() {
        let mut s = row();
        s.extras[0].previous_level = (0.9, 1.0);
        s.extras[0].r_max = 0.86;
        let rates = [rate(1e-5), rate(0.0), rate(0.0), rate(0.0)];
        let c = census(&s, &rates);
        assert_eq!((c.tiring, c.left_criterion, c.cracked), (1, 0, 0));
    }
}
