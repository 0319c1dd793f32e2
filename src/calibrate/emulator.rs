//! Emulator of the whole model curve (GPMSA-style): the model's mean stress on the misfit
//! grid is reduced by principal components (SVD on nalgebra), each retained component score
//! gets its own GP, and the misfit of any parameter point follows from the predicted curve.
//!
//! Why: the curve is a smooth, nearly monotone function of the log parameters, while the
//! misfit is a folded (|·|-like) function of them with its minimum where the surrogate must
//! be most accurate. Emulating the curve and computing the misfit from it puts the
//! surrogate's effort where it is smooth.

use nalgebra::DMatrix;

use super::gp::Gp;
use super::misfit::{best_scale, relative_rms};

/// Cumulative variance fraction the retained components must explain.
const EXPLAINED: f64 = 0.9995;
/// At most this many components.
const MAX_COMPONENTS: usize = 6;

/// The admissible range of the stress scale λ at a unit point.
pub type RangeAt<'a> = dyn Fn(&[f64]) -> (f64, f64) + Sync + 'a;

/// Relative RMS of `c` against `data`, at the best λ in `range` if there is one.
fn profiled(c: &[f64], data: &[f64], range: Option<(f64, f64)>) -> f64 {
    match range {
        None => relative_rms(c, data),
        Some(r) => super::misfit::scaled_relative_rms(c, data, r).0,
    }
}

/// A fitted curve emulator.
#[derive(Debug, Clone)]
pub struct CurveEmulator {
    mean: Vec<f64>,
    /// Retained components (each of grid length, unit norm).
    basis: Vec<Vec<f64>>,
    /// One GP per component score.
    pub gps: Vec<Gp>,
    scores: Vec<Vec<f64>>,
    x: Vec<Vec<f64>>,
    /// Factor on each grid value of the emulated curve (all 1 unless set by
    /// [`CurveEmulator::with_scale`]).
    scale: Vec<f64>,
}

impl CurveEmulator {
    /// Fits the emulator to curves (`curves[i]` at `x[i]`, all of the same length).
    pub fn fit(x: &[Vec<f64>], curves: &[Vec<f64>]) -> Option<Self> {
        let n = curves.len();
        let k = curves.first()?.len();
        if n < 3 || k == 0 || x.len() != n {
            return None;
        }
        let mean: Vec<f64> = (0..k)
            .map(|j| curves.iter().map(|c| c[j]).sum::<f64>() / n as f64)
            .collect();
        let y = DMatrix::from_fn(n, k, |i, j| curves[i][j] - mean[j]);
        let svd = y.clone().svd(false, true);
        let v_t = svd.v_t?;
        let sv = svd.singular_values;
        let total: f64 = sv.iter().map(|s| s * s).sum();
        let mut order: Vec<usize> = (0..sv.len()).collect();
        order.sort_by(|&a, &b| sv[b].total_cmp(&sv[a]));
        let mut basis = Vec::new();
        let mut acc = 0.0;
        for &c in &order {
            if basis.len() >= MAX_COMPONENTS || (total > 0.0 && acc / total >= EXPLAINED) {
                break;
            }
            acc += sv[c] * sv[c];
            basis.push(v_t.row(c).iter().copied().collect::<Vec<f64>>());
        }
        let scores: Vec<Vec<f64>> = basis
            .iter()
            .map(|b| {
                (0..n)
                    .map(|i| (0..k).map(|j| y[(i, j)] * b[j]).sum())
                    .collect()
            })
            .collect();
        let gps = scores
            .iter()
            .map(|z| Gp::fit(x, z))
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            scale: vec![1.0; k],
            mean,
            basis,
            gps,
            scores,
            x: x.to_vec(),
        })
    }

    /// The same emulator with every predicted curve multiplied by `scale` point by point: the
    /// emulator of a low-fidelity curve (the mean over fewer packings) turned into one of the
    /// high-fidelity curve, `high ≈ scale ⊙ low` (a Kennedy–O'Hagan autoregressive link with
    /// one factor per grid point and no discrepancy term).
    pub fn with_scale(mut self, scale: Vec<f64>) -> Self {
        assert_eq!(scale.len(), self.scale.len(), "one factor per grid point");
        self.scale = scale;
        self
    }

    /// Predicted curve and the predictive sd of each component score.
    pub fn predict(&self, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut curve = self.mean.clone();
        let mut sds = Vec::with_capacity(self.gps.len());
        for (gp, b) in self.gps.iter().zip(&self.basis) {
            let (z, sd) = gp.predict(u);
            for (c, bj) in curve.iter_mut().zip(b) {
                *c += z * bj;
            }
            sds.push(sd);
        }
        self.apply_scale(&mut curve);
        (curve, sds)
    }

    fn apply_scale(&self, curve: &mut [f64]) {
        if self.scale.iter().any(|f| *f != 1.0) {
            for (c, f) in curve.iter_mut().zip(&self.scale) {
                *c *= f;
            }
        }
    }

    /// Predicted misfit against `data` and its sd (linearised: the gradient of the relative
    /// RMS with respect to each component score, times that score's sd).
    pub fn misfit(&self, u: &[f64], data: &[f64]) -> (f64, f64) {
        let (m, sd, _) = self.scaled_misfit(u, data, None);
        (m, sd)
    }

    /// [`Self::misfit`] of the predicted curve times the best λ in `range`
    /// ([`best_scale`]; `None`: λ = 1), and that λ. The sd is that of the misfit at that λ
    /// (λ is optimal, so its own change with the curve does not move the misfit to first
    /// order). An empty range gives an infinite misfit.
    pub fn scaled_misfit(
        &self,
        u: &[f64],
        data: &[f64],
        range: Option<(f64, f64)>,
    ) -> (f64, f64, f64) {
        let (mut c, sds) = self.predict(u);
        let lambda = match range {
            None => 1.0,
            Some(r) => match best_scale(&c, data, r) {
                Some(l) => l,
                None => return (f64::INFINITY, 0.0, f64::NAN),
            },
        };
        if lambda != 1.0 {
            for v in &mut c {
                *v *= lambda;
            }
        }
        let m = relative_rms(&c, data);
        let peak = data.iter().copied().fold(0.0, f64::max);
        let k = c.len() as f64;
        if !(m > 0.0 && peak > 0.0) {
            return (m, 0.0, lambda);
        }
        let var: f64 = self
            .basis
            .iter()
            .zip(&sds)
            .map(|(b, sd)| {
                let g: f64 = b
                    .iter()
                    .zip(&self.scale)
                    .zip(c.iter().zip(data))
                    .map(|((bj, fj), (cj, dj))| bj * fj * lambda * (cj - dj))
                    .sum::<f64>()
                    / (k * m * peak * peak);
                (g * sd).powi(2)
            })
            .sum();
        (m, var.sqrt(), lambda)
    }

    /// Leave-one-out misfits of the training points (closed form per component); with
    /// `range`, each curve times its best λ in the range at its point (as
    /// [`Self::scaled_misfit`]).
    pub fn loo_misfits(&self, data: &[f64], range: Option<&RangeAt<'_>>) -> Vec<f64> {
        let loo: Vec<Vec<(f64, f64)>> = self
            .gps
            .iter()
            .zip(&self.scores)
            .map(|(gp, z)| gp.loo_predictions(z))
            .collect();
        (0..self.x.len())
            .map(|i| {
                let mut c = self.mean.clone();
                for (comp, b) in loo.iter().zip(&self.basis) {
                    for (cj, bj) in c.iter_mut().zip(b) {
                        *cj += comp[i].0 * bj;
                    }
                }
                self.apply_scale(&mut c);
                profiled(&c, data, range.map(|r| r(&self.x[i])))
            })
            .collect()
    }

    /// Misfits of the training curves themselves (scaled), against `data`; `range` as in
    /// [`Self::loo_misfits`].
    pub fn training_misfits(&self, data: &[f64], range: Option<&RangeAt<'_>>) -> Vec<f64> {
        (0..self.x.len())
            .map(|i| {
                // In the retained components (which explain EXPLAINED of the variance), like
                // the leave-one-out curves they are compared with.
                let mut c = self.mean.clone();
                for (z, b) in self.scores.iter().zip(&self.basis) {
                    for (cj, bj) in c.iter_mut().zip(b) {
                        *cj += z[i] * bj;
                    }
                }
                self.apply_scale(&mut c);
                profiled(&c, data, range.map(|r| r(&self.x[i])))
            })
            .collect()
    }

    /// Standardised leave-one-out residuals of every component score, pooled.
    pub fn loo_standardised(&self) -> Vec<f64> {
        self.gps
            .iter()
            .zip(&self.scores)
            .flat_map(|(gp, z)| {
                gp.loo_predictions(z)
                    .into_iter()
                    .zip(z.iter())
                    .map(|((p, sd), zi)| if sd > 0.0 { (zi - p) / sd } else { 0.0 })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// Number of retained components.
    pub fn components(&self) -> usize {
        self.basis.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn emulates_a_family_of_softening_curves() {
        // σ(ε) = E ε exp(−ε/ε0): modulus and softening strain as the two parameters.
        let grid: Vec<f64> = (0..40).map(|k| k as f64 * 1e-5).collect();
        let curve = |u: &[f64]| -> Vec<f64> {
            let e = 1e9 * (1.0 + 2.0 * u[0]);
            let e0 = 1e-4 * (1.0 + u[1]);
            grid.iter().map(|x| e * x * (-x / e0).exp()).collect()
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let x: Vec<Vec<f64>> = (0..25).map(|_| vec![rng.random(), rng.random()]).collect();
        let ys: Vec<Vec<f64>> = x.iter().map(|u| curve(u)).collect();
        let em = CurveEmulator::fit(&x, &ys).expect("fits");
        let truth = [0.4, 0.6];
        let data = curve(&truth);
        let (m, _) = em.misfit(&truth, &data);
        assert!(m < 0.01, "misfit of the truth {m}");
        let (far, _) = em.misfit(&[0.9, 0.1], &data);
        assert!(far > 0.1, "misfit far away {far}");
        assert!(em.components() >= 2);
    }
}
