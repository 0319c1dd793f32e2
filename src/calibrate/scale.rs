//! The stress-scale reduction of stage 1.
//!
//! Multiplying E0, σt0 and C0 (and every stiffness that follows E0) by λ leaves a monotonic
//! test's displacement response unchanged and multiplies every stress by λ, in the
//! quasi-static limit. With the disc density unchanged, the explicit run at λ·E0 and roller
//! speed √λ·v takes the same steps as the run at E0 and v, its forces times λ (equal to
//! round-off; `cemdem study stress-scale`). So when a stage frees E0, σt0 and C0 together,
//! the search needs only the strengths relative to the stiffness: every DEM run is made at
//! the scene's own E0 (the reference), and λ is fitted in closed form to each run's curve
//! (least squares, [`super::misfit::best_scale`]). The strength parameters are searched as
//! their values at the reference stiffness, over the bounds that the campaign's bounds of
//! E0 and of the strength allow; a point whose admissible range of λ is empty lies outside
//! the campaign's box and is infeasible. Every DEM run then costs what a run of the scene
//! costs, whatever stiffness the data want, and is as quasi-static as the scene's own
//! (its dimensionless loading rate v/√E0 is the scene's).

use serde::{Deserialize, Serialize};

use super::params::Parameter;
use crate::scene::SceneFile;

/// The E0 field.
pub const MODULUS: &str = "contact_modulus_gpa";
/// The strength fields that scale with E0.
pub const STRENGTHS: [&str; 2] = ["tensile_strength_kpa", "cohesion_kpa"];

/// How a campaign's stage 1 treats the stress scale (`[monotonic] stress_scale`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressScaleMode {
    /// Fit λ in closed form whenever E0, σt0 and C0 are all free (the default).
    #[default]
    Fit,
    /// Search every parameter with the DEM as given.
    Off,
}

/// The reduction of one stage's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StressScale {
    /// E0 of every DEM run (GPa): the scene's.
    pub reference_modulus_gpa: f64,
    /// The campaign's parameters, in its order.
    pub original: Vec<Parameter>,
    /// The searched parameters: the original ones without E0, the strengths as values at the
    /// reference stiffness.
    pub reduced: Vec<Parameter>,
    /// For each original parameter, its index among the reduced ones (`None`: E0).
    pub map: Vec<Option<usize>>,
    /// λ fixed instead of fitted (the confirmation of a calibrated point).
    pub fixed: Option<f64>,
}

impl StressScale {
    /// The reduction of `params` on `scene`, if they free E0 alone and every strength field
    /// (each through a parameter that sets strengths only), all with bounds above 0.
    pub fn new(params: &[Parameter], scene: &SceneFile) -> Option<Self> {
        let e_ref = scene.material.contact_modulus_gpa;
        let modulus = params.iter().position(|p| p.name == MODULUS)?;
        let e = &params[modulus];
        let positive = e_ref > 0.0;
        if !e.also.is_empty() || e.lower <= 0.0 || !positive {
            return None;
        }
        let is_strength = |p: &Parameter| p.fields().all(|f| STRENGTHS.contains(&f));
        for field in STRENGTHS {
            let setters: Vec<&Parameter> = params
                .iter()
                .filter(|p| p.fields().any(|f| f == field))
                .collect();
            if setters.len() != 1 || !is_strength(setters[0]) || setters[0].lower <= 0.0 {
                return None;
            }
        }
        let mut reduced = Vec::new();
        let mut map = Vec::new();
        for (k, p) in params.iter().enumerate() {
            if k == modulus {
                map.push(None);
                continue;
            }
            let mut q = p.clone();
            if is_strength(p) {
                q.lower = p.lower * e_ref / e.upper;
                q.upper = p.upper * e_ref / e.lower;
                q.truth = p.truth.zip(e.truth).map(|(t, te)| t * e_ref / te);
            }
            map.push(Some(reduced.len()));
            reduced.push(q);
        }
        Some(Self {
            reference_modulus_gpa: e_ref,
            original: params.to_vec(),
            reduced,
            map,
            fixed: None,
        })
    }

    /// The same reduction with λ fixed at `lambda`.
    pub fn with_fixed(&self, lambda: f64) -> Self {
        Self {
            fixed: Some(lambda),
            ..self.clone()
        }
    }

    /// The range of λ that keeps E0 and every strength at reduced point `u` inside the
    /// campaign's bounds (empty, lower > upper, if none does).
    pub fn lambda_range(&self, u: &[f64]) -> (f64, f64) {
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        for (p, slot) in self.original.iter().zip(&self.map) {
            let at_reference = match slot {
                None => self.reference_modulus_gpa,
                Some(k) if self.is_strength(*k) => self.reduced[*k].value(u[*k]),
                Some(_) => continue,
            };
            lo = lo.max(p.lower / at_reference);
            hi = hi.min(p.upper / at_reference);
        }
        match self.fixed {
            // A fixed λ still has to keep the point inside the bounds.
            Some(l) if l >= lo * (1.0 - 1e-9) && l <= hi * (1.0 + 1e-9) => (l, l),
            Some(_) => (1.0, 0.0),
            None => (lo, hi),
        }
    }

    fn is_strength(&self, k: usize) -> bool {
        self.reduced[k].fields().all(|f| STRENGTHS.contains(&f))
    }

    /// The campaign's parameter values (its order) at reduced point `u` and scale `lambda`.
    pub fn physical(&self, u: &[f64], lambda: f64) -> Vec<(String, f64)> {
        self.original
            .iter()
            .zip(&self.map)
            .map(|(p, slot)| {
                let v = match slot {
                    None => lambda * self.reference_modulus_gpa,
                    Some(k) if self.is_strength(*k) => lambda * self.reduced[*k].value(u[*k]),
                    Some(k) => self.reduced[*k].value(u[*k]),
                };
                (p.name.clone(), v)
            })
            .collect()
    }

    /// The reference material of calibrated `values` (the campaign's parameters by name) at
    /// scale `lambda`: E0 the reference's, the strengths divided by λ, the rest as they are.
    pub fn reference_values(&self, values: &[(String, f64)], lambda: f64) -> Vec<(String, f64)> {
        values
            .iter()
            .map(|(name, v)| {
                let slot = self
                    .original
                    .iter()
                    .position(|p| &p.name == name)
                    .map(|k| self.map[k]);
                let v = match slot {
                    Some(None) => self.reference_modulus_gpa,
                    Some(Some(k)) if self.is_strength(k) => v / lambda,
                    _ => *v,
                };
                (name.clone(), v)
            })
            .collect()
    }

    /// The campaign's unit coordinates (its order) of reduced point `u` at scale `lambda`.
    pub fn original_unit(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        self.original
            .iter()
            .zip(self.physical(u, lambda))
            .map(|(p, (_, v))| p.unit(v))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::params::Scale;

    fn param(name: &str, lower: f64, upper: f64, truth: f64) -> Parameter {
        Parameter {
            name: name.into(),
            lower,
            upper,
            scale: Scale::Log,
            also: vec![],
            truth: Some(truth),
        }
    }

    fn scene() -> SceneFile {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/data/scenes/small_monotonic.toml"
        );
        crate::scene::Scene::load(std::path::Path::new(path))
            .expect("scene")
            .file
    }

    #[test]
    fn the_reduction_keeps_the_campaign_box() {
        let params = vec![
            param(MODULUS, 0.5, 5.0, 2.0),
            param("tensile_strength_kpa", 30.0, 300.0, 90.0),
            param("cohesion_kpa", 30.0, 300.0, 90.0),
            param("softening_normal_mm", 0.005, 0.1, 0.03),
        ];
        let s = StressScale::new(&params, &scene()).expect("applies");
        let e_ref = s.reference_modulus_gpa;
        assert_eq!(s.reduced.len(), 3);
        assert_eq!(s.map, vec![None, Some(0), Some(1), Some(2)]);
        // σt0 at the reference: 30·E_ref/5 to 300·E_ref/0.5; the truth 90·E_ref/2.
        let t = &s.reduced[0];
        assert!((t.lower - 30.0 * e_ref / 5.0).abs() < 1e-12);
        assert!((t.upper - 300.0 * e_ref / 0.5).abs() < 1e-9);
        assert!((t.truth.unwrap() - 45.0 * e_ref).abs() < 1e-9);
        // The truth in reduced coordinates, with λ = 2/E_ref, gives back the campaign's truth.
        let u: Vec<f64> = s.reduced.iter().map(|p| p.unit(p.truth.unwrap())).collect();
        let lambda = 2.0 / e_ref;
        let (lo, hi) = s.lambda_range(&u);
        assert!(lo <= lambda && lambda <= hi, "{lo} {lambda} {hi}");
        let phys = s.physical(&u, lambda);
        for ((name, v), p) in phys.iter().zip(&params) {
            assert!((v / p.truth.unwrap() - 1.0).abs() < 1e-12, "{name} {v}");
        }
        // A strength at the reference so low that even E0 = 5 GPa leaves it below 30 kPa
        // admits no λ.
        let mut far = u.clone();
        far[0] = 0.0;
        far[1] = 1.0;
        let (lo, hi) = s.lambda_range(&far);
        assert!(lo > hi, "{lo} {hi}");
        // The reference material of the physical values: back to u at the reference.
        let reference = s.reference_values(&phys, lambda);
        assert!((reference[0].1 - e_ref).abs() < 1e-12);
        assert!((reference[1].1 / s.reduced[0].value(u[0]) - 1.0).abs() < 1e-12);
        assert_eq!(reference[3].1, phys[3].1);
        // Fixed λ: the range is that λ, or empty outside the bounds.
        assert_eq!(s.with_fixed(lambda).lambda_range(&u), (lambda, lambda));
        let (lo, hi) = s.with_fixed(100.0).lambda_range(&u);
        assert!(lo > hi);
    }

    #[test]
    fn the_reduction_needs_every_strength_free() {
        let sc = scene();
        let e = param(MODULUS, 0.5, 5.0, 2.0);
        let t = param("tensile_strength_kpa", 30.0, 300.0, 90.0);
        assert!(StressScale::new(&[e.clone(), t.clone()], &sc).is_none());
        // Tied strengths count as both.
        let tied = Parameter {
            also: vec!["cohesion_kpa".into()],
            ..t.clone()
        };
        let s = StressScale::new(&[e.clone(), tied], &sc).expect("applies");
        assert_eq!(s.reduced.len(), 1);
        // A parameter that sets a strength and a length does not scale as a stress.
        let mixed = Parameter {
            also: vec!["cohesion_kpa".into(), "softening_normal_mm".into()],
            ..t
        };
        assert!(StressScale::new(&[e.clone(), mixed], &sc).is_none());
        // Without E0 free there is nothing to fit.
        assert!(StressScale::new(&[param("cohesion_kpa", 30.0, 300.0, 90.0)], &sc).is_none());
    }
}
