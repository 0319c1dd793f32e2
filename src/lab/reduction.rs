//! Data reduction of third-point four-point bending (seed paper eqs 14–16).
//!
//! Elastic beam theory, bending deflection only (shear deflection neglected, as in the
//! laboratory convention); `L` span, `W` width, `H` depth, `P` total load, `δ` mid-span
//! deflection.

/// Beam and span dimensions (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamDims {
    /// Support span L (m).
    pub span: f64,
    /// Width W (m) = model thickness.
    pub width: f64,
    /// Depth H (m).
    pub depth: f64,
}

impl BeamDims {
    /// Eq. (14): flexural stress FS = P L / (W H²) (Pa).
    pub fn flexural_stress(&self, load: f64) -> f64 {
        load * self.span / (self.width * self.depth * self.depth)
    }

    /// Eq. (15): flexural strain ε = 108 H δ / (23 L²) (–).
    pub fn flexural_strain(&self, deflection: f64) -> f64 {
        108.0 * self.depth * deflection / (23.0 * self.span * self.span)
    }

    /// Eq. (16): flexural modulus E = 23 P L³ / (108 δ W H³) (Pa).
    pub fn flexural_modulus(&self, load: f64, deflection: f64) -> f64 {
        23.0 * load * self.span.powi(3) / (108.0 * deflection * self.width * self.depth.powi(3))
    }

    /// Load per mid-span deflection (N/m) of a beam of flexural modulus `e` (Pa): eq. 16
    /// solved for P/δ.
    pub fn stiffness_of_modulus(&self, e: f64) -> f64 {
        e * 108.0 * self.width * self.depth.powi(3) / (23.0 * self.span.powi(3))
    }

    /// The same from Euler–Bernoulli third-point bending, P/δ = 1296 E I / (23 L³) with
    /// I = W H³ / 12 and E = `fraction` × `e0` (the servo's first guess before any cycle
    /// measured it).
    pub fn beam_theory_stiffness(&self, fraction: f64, e0: f64) -> f64 {
        let i = self.width * self.depth.powi(3) / 12.0;
        1296.0 * fraction * e0 * i / (23.0 * self.span.powi(3))
    }
}

/// Least-squares slope (through the origin) of `load` against `deflection` for the points
/// whose load lies in `[lo, hi]`; `None` if fewer than two points qualify.
pub fn chord_stiffness(deflection: &[f64], load: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let (mut sxy, mut sxx, mut n) = (0.0, 0.0, 0);
    for (&d, &p) in deflection.iter().zip(load) {
        if p >= lo && p <= hi {
            sxy += d * p;
            sxx += d * d;
            n += 1;
        }
    }
    (n >= 2 && sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Euler–Bernoulli third-point bending: mid-span deflection δ = 23 P L³ / (1296 E I),
    /// I = W H³ / 12, so eq. (16) must return E exactly, and FS / ε = E.
    #[test]
    fn equations_match_elastic_beam_theory() {
        let b = BeamDims {
            span: 0.15,
            width: 0.05,
            depth: 0.05,
        };
        let e = 3.0e9;
        let p = 1200.0;
        let i = b.width * b.depth.powi(3) / 12.0;
        let delta = 23.0 * p * b.span.powi(3) / (1296.0 * e * i);
        assert!((b.flexural_modulus(p, delta) / e - 1.0).abs() < 1e-12);
        let ratio = b.flexural_stress(p) / b.flexural_strain(delta);
        assert!((ratio / e - 1.0).abs() < 1e-12);
        // Extreme-fibre stress from M = P L / 6 and σ = M (H/2) / I.
        let sigma = p * b.span / 6.0 * (b.depth / 2.0) / i;
        assert!((b.flexural_stress(p) / sigma - 1.0).abs() < 1e-12);
    }

    #[test]
    fn chord_stiffness_of_a_line() {
        let d: Vec<f64> = (0..20).map(|k| k as f64 * 1e-6).collect();
        let p: Vec<f64> = d.iter().map(|d| 2e7 * d).collect();
        let k = chord_stiffness(&d, &p, 10.0, 200.0).unwrap();
        assert!((k / 2e7 - 1.0).abs() < 1e-12);
    }
}
