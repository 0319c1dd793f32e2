//! Disc state as a structure of arrays (one contiguous `Vec<f64>` per quantity).

/// Rigid discs of the 2D model. All vectors have the same length; index = disc id.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Centre x (m).
    pub x: Vec<f64>,
    /// Centre y (m).
    pub y: Vec<f64>,
    /// Velocity x at the last half step (m/s).
    pub vx: Vec<f64>,
    /// Velocity y at the last half step (m/s).
    pub vy: Vec<f64>,
    /// Angular velocity, counter-clockwise positive (rad/s).
    pub omega: Vec<f64>,
    /// Rotation angle (rad), seed eq. (8).
    pub theta: Vec<f64>,
    /// Radius (m).
    pub radius: Vec<f64>,
    /// Mass (kg) for the model thickness.
    pub mass: Vec<f64>,
    /// Moment of inertia about the centre (kg m²), m r² / 2.
    pub inertia: Vec<f64>,
    /// 1 / mass (1/kg), kept in step with `mass`.
    pub inv_mass: Vec<f64>,
    /// 1 / inertia (1/(kg m²)), kept in step with `inertia`.
    pub inv_inertia: Vec<f64>,
    /// Reference x at the start of the test (m), for displacement output.
    pub x0: Vec<f64>,
    /// Reference y at the start of the test (m).
    pub y0: Vec<f64>,
}

impl Particles {
    /// Discs at rest from centres and radii; `density` (kg/m³) and `thickness` (m) give masses.
    pub fn from_discs(x: &[f64], y: &[f64], radius: &[f64], density: f64, thickness: f64) -> Self {
        let n = x.len();
        let mass: Vec<f64> = radius
            .iter()
            .map(|r| density * std::f64::consts::PI * r * r * thickness)
            .collect();
        let inertia: Vec<f64> = mass
            .iter()
            .zip(radius)
            .map(|(m, r)| 0.5 * m * r * r)
            .collect();
        Self {
            inv_mass: mass.iter().map(|m| 1.0 / m).collect(),
            inv_inertia: inertia.iter().map(|i| 1.0 / i).collect(),
            x: x.to_vec(),
            y: y.to_vec(),
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            omega: vec![0.0; n],
            theta: vec![0.0; n],
            radius: radius.to_vec(),
            mass,
            inertia,
            x0: x.to_vec(),
            y0: y.to_vec(),
        }
    }

    /// Number of discs.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True if there are no discs.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Kinetic energy, translational plus rotational (J), from the half-step velocities.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for k in 0..self.len() {
            e += 0.5 * self.mass[k] * (self.vx[k] * self.vx[k] + self.vy[k] * self.vy[k])
                + 0.5 * self.inertia[k] * self.omega[k] * self.omega[k];
        }
        e
    }

    /// Selective mass scaling: every disc smaller than `r_floor` (m) gets the mass of a disc of
    /// radius `r_floor` at the same density, and the inertia m r² / 2 of that mass at its own
    /// radius. In 2D a disc's own critical time step grows with its radius (bond stiffness is
    /// nearly size-independent, mass ∝ r²), so this lifts the time step set by the filler
    /// discs. Returns the mass added as a fraction of the total mass before scaling.
    pub fn floor_mass(&mut self, r_floor: f64) -> f64 {
        let total: f64 = self.mass.iter().sum();
        let mut added = 0.0;
        for k in 0..self.len() {
            let r = self.radius[k];
            if r < r_floor && r > 0.0 {
                let m = self.mass[k] * (r_floor / r) * (r_floor / r);
                added += m - self.mass[k];
                self.mass[k] = m;
                self.inertia[k] = 0.5 * m * r * r;
                self.inv_mass[k] = 1.0 / m;
                self.inv_inertia[k] = 1.0 / self.inertia[k];
            }
        }
        if total > 0.0 { added / total } else { 0.0 }
    }

    /// Multiplies every mass and inertia by `factor` (density scaling).
    pub fn scale_mass(&mut self, factor: f64) {
        self.mass.iter_mut().for_each(|m| *m *= factor);
        self.inertia.iter_mut().for_each(|i| *i *= factor);
        self.inv_mass = self.mass.iter().map(|m| 1.0 / m).collect();
        self.inv_inertia = self.inertia.iter().map(|i| 1.0 / i).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_floor_raises_only_the_small_discs() {
        let (r_small, r_big) = (0.5e-3, 2e-3);
        let mut p =
            Particles::from_discs(&[0.0, 1.0], &[0.0, 0.0], &[r_small, r_big], 2000.0, 0.05);
        let (m0, m1) = (p.mass[0], p.mass[1]);
        let added = p.floor_mass(1e-3);
        assert!((p.mass[0] / m0 - 4.0).abs() < 1e-12);
        assert_eq!(p.mass[1], m1);
        assert!((p.inertia[0] - 0.5 * p.mass[0] * r_small * r_small).abs() < 1e-24);
        assert!((p.inv_mass[0] * p.mass[0] - 1.0).abs() < 1e-12);
        assert!((added - 3.0 * m0 / (m0 + m1)).abs() < 1e-12);
        // Off: nothing changes.
        let before = p.mass.clone();
        assert_eq!(p.floor_mass(0.0), 0.0);
        assert_eq!(p.mass, before);
    }
}
