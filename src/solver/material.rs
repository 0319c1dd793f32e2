//! Contact-level material parameters in SI units, with the derived constants of the
//! damage–plasticity yield surface.
//!
//! The field names at the scene-file edge carry units (`tensile_strength_kpa`, …); this struct is
//! the SI form used inside the solver. See `docs/model.md` for which choices are proposals.

/// Damage–plasticity bond parameters (SI) and the derived yield-surface constants.
///
/// Yield surface (hyperbolic Mohr–Coulomb, root form; contact_model.md §4.3):
/// `F = sqrt(τ² + a(D)²) − (C(D) − σ tanφ)`, with `C(D) = (1−D) C0`, `a(D) = (1−D) a0`,
/// `a0 = C0 − σt0 tanφ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohesiveParams {
    /// Contact Young's modulus E0 (Pa); normal stiffness per area is `E0 / (Ri + Rj)`.
    pub contact_modulus: f64,
    /// Ratio of normal to shear stiffness kn/ks (–).
    pub stiffness_ratio: f64,
    /// Intact tensile strength σt0 (Pa).
    pub tensile_strength: f64,
    /// Intact cohesion C0 (Pa), the intercept of the Mohr–Coulomb asymptote.
    pub cohesion: f64,
    /// tan of the friction angle φ (–).
    pub tan_friction: f64,
    /// tan of the dilation angle ψ (–), > 0.
    pub tan_dilation: f64,
    /// Mode-I characteristic plastic opening u_n^c (m).
    pub softening_normal: f64,
    /// Mode-II characteristic plastic slip u_s^c (m).
    pub softening_shear: f64,
    /// Damage at which a bond is declared broken and becomes a frictional contact (–).
    pub break_damage: f64,
    /// Coulomb friction coefficient of broken bonds and of new contacts (–).
    pub friction_coefficient: f64,
    /// Derived: hyperbola parameter a0 = C0 − σt0 tanφ (Pa).
    pub a0: f64,
    /// Derived: ks/kn = 1 / stiffness_ratio (a product in the hot loop, not a division).
    pub shear_to_normal: f64,
}

impl CohesiveParams {
    /// Builds the parameter set; returns a message naming the violated condition if the
    /// combination is not admissible (the scene loader adds file and field names).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        contact_modulus: f64,
        stiffness_ratio: f64,
        tensile_strength: f64,
        cohesion: f64,
        friction_angle_rad: f64,
        dilation_angle_rad: f64,
        softening_normal: f64,
        softening_shear: f64,
    ) -> Result<Self, String> {
        let tan_friction = friction_angle_rad.tan();
        let a0 = cohesion - tensile_strength * tan_friction;
        if a0 <= 0.0 {
            return Err(format!(
                "cohesion C0 = {cohesion} Pa must exceed σt0·tanφ = {} Pa",
                tensile_strength * tan_friction
            ));
        }
        Ok(Self {
            contact_modulus,
            stiffness_ratio,
            tensile_strength,
            cohesion,
            tan_friction,
            tan_dilation: dilation_angle_rad.tan(),
            softening_normal,
            softening_shear,
            break_damage: 0.99,
            friction_coefficient: tan_friction,
            a0,
            shear_to_normal: 1.0 / stiffness_ratio,
        })
    }

    /// Parameters of the seed paper (Nguyen et al. 2018 symposium, §3.1).
    pub fn seed_paper() -> Self {
        Self::new(
            1.55e9,
            2.4,
            74e3,
            74e3,
            20f64.to_radians(),
            10f64.to_radians(),
            2e-5,
            2e-5,
        )
        .expect("seed-paper parameters are admissible")
    }

    /// Intact shear strength at zero normal stress, τ0 = sqrt(C0² − a0²) (Pa).
    pub fn shear_strength_at_zero_normal(&self) -> f64 {
        (self.cohesion * self.cohesion - self.a0 * self.a0).sqrt()
    }

    /// Yield function F(σ, τ, D) in the root form (Pa); F ≤ 0 is admissible.
    pub fn yield_function(&self, sigma: f64, tau: f64, damage: f64) -> f64 {
        let s = 1.0 - damage;
        (tau * tau + (s * self.a0).powi(2)).sqrt() - (s * self.cohesion - sigma * self.tan_friction)
    }

    /// Normal stiffness per unit bond area for a pair of radii, kn0 = E0/(Ri+Rj) (Pa/m).
    pub fn normal_stiffness(&self, ri: f64, rj: f64) -> f64 {
        self.contact_modulus / (ri + rj)
    }
}
