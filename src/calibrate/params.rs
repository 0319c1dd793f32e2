//! Free parameters of a calibration: which scene field each one sets, its bounds and scale,
//! and the map between the unit cube (where designs and surrogates live) and physical values.

use serde::{Deserialize, Serialize};

use crate::scene::SceneFile;

/// How a parameter is spread over its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Uniform in the value.
    Linear,
    /// Uniform in the logarithm (for C, u_c, E0: quantities known to an order of magnitude).
    Log,
}

/// The scene fields a calibration may set (names as in the scene file).
pub const MATERIAL_FIELDS: &[&str] = &[
    "contact_modulus_gpa",
    "stiffness_ratio",
    "tensile_strength_kpa",
    "cohesion_kpa",
    "softening_normal_mm",
    "softening_shear_mm",
    "friction_angle_deg",
    "dilation_angle_deg",
];

/// The fatigue fields a calibration may set.
pub const FATIGUE_FIELDS: &[&str] = &["paris_c", "paris_m", "omega"];

/// The fields whose stage-1 bounds may be left out, to be derived from the data
/// (`bounds.rs`).
pub const DERIVABLE: [&str; 3] = [
    "contact_modulus_gpa",
    "tensile_strength_kpa",
    "cohesion_kpa",
];

/// Whether a parameter's bounds are left out (to be derived).
pub fn is_unset(lower: f64, upper: f64) -> bool {
    lower.is_nan() && upper.is_nan()
}

/// What the derivation found, for the summary.
#[derive(Debug, Clone, Serialize)]
pub struct DerivedBounds {
    /// Features of the lab data's mean curve.
    pub data: super::misfit::CurveFeatures,
    /// Features of the reference run.
    pub reference_run: super::misfit::CurveFeatures,
    /// Each derived parameter: name, starting value, lower and upper bound.
    pub parameters: Vec<(String, f64, f64, f64)>,
}

/// One free parameter (a `[[<stage>.parameters]]` table of a campaign).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Scene field it sets (see [`MATERIAL_FIELDS`], [`FATIGUE_FIELDS`]).
    pub name: String,
    /// Lower bound (scene-file units). Stage 1's E0, σt0 and C0 may leave out both bounds:
    /// they are then derived from the data (`bounds.rs`; NaN until then).
    #[serde(default = "unset")]
    pub lower: f64,
    /// Upper bound (scene-file units); left out with `lower`.
    #[serde(default = "unset")]
    pub upper: f64,
    /// Spread over the bounds.
    #[serde(default = "linear")]
    pub scale: Scale,
    /// Further fields that take the same value (e.g. `softening_shear_mm` with
    /// `softening_normal_mm`, or `cohesion_kpa` with `tensile_strength_kpa`).
    #[serde(default)]
    pub also: Vec<String>,
    /// For twin data only: the value the data were generated with (reported beside the
    /// fitted value, never used by the fit).
    #[serde(default)]
    pub truth: Option<f64>,
}

fn linear() -> Scale {
    Scale::Linear
}

fn unset() -> f64 {
    f64::NAN
}

impl Parameter {
    /// Physical value at unit coordinate `u` ∈ [0, 1].
    pub fn value(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self.scale {
            Scale::Linear => self.lower + u * (self.upper - self.lower),
            Scale::Log => (self.lower.ln() + u * (self.upper / self.lower).ln()).exp(),
        }
    }

    /// Unit coordinate of a physical value (may fall outside [0, 1] if `v` is out of bounds).
    pub fn unit(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.lower) / (self.upper - self.lower),
            Scale::Log => (v / self.lower).ln() / (self.upper / self.lower).ln(),
        }
    }

    /// Every field this parameter sets.
    pub fn fields(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.name.as_str()).chain(self.also.iter().map(String::as_str))
    }

    /// Checks the bounds and names; the message names the problem and what is allowed.
    pub fn check(&self, fatigue_stage: bool) -> Result<(), String> {
        let allowed = if fatigue_stage {
            FATIGUE_FIELDS
        } else {
            MATERIAL_FIELDS
        };
        for f in self.fields() {
            if !allowed.contains(&f) {
                return Err(format!(
                    "unknown parameter `{f}`; this stage fits one of {}",
                    allowed.join(", ")
                ));
            }
        }
        if is_unset(self.lower, self.upper) {
            if !fatigue_stage && self.fields().all(|f| DERIVABLE.contains(&f)) {
                return Ok(());
            }
            return Err(format!(
                "no bounds: give lower and upper (only stage 1's {} may leave both out, to \
                 have them derived from the data)",
                DERIVABLE.join(", ")
            ));
        }
        if !(self.lower.is_finite() && self.upper.is_finite() && self.lower < self.upper) {
            return Err(format!(
                "bounds {}–{}: need finite lower < upper",
                self.lower, self.upper
            ));
        }
        if self.scale == Scale::Log && self.lower <= 0.0 {
            return Err(format!("log scale needs lower > 0 (got {})", self.lower));
        }
        Ok(())
    }
}

/// Current value of a scene field (`None` if the scene has no such field, e.g. no
/// `[fatigue]`).
pub fn get(file: &SceneFile, field: &str) -> Option<f64> {
    let m = &file.material;
    Some(match field {
        "contact_modulus_gpa" => m.contact_modulus_gpa,
        "stiffness_ratio" => m.stiffness_ratio,
        "tensile_strength_kpa" => m.tensile_strength_kpa,
        "cohesion_kpa" => m.cohesion_kpa,
        "softening_normal_mm" => m.softening_normal_mm,
        "softening_shear_mm" => m.softening_shear_mm,
        "friction_angle_deg" => m.friction_angle_deg,
        "dilation_angle_deg" => m.dilation_angle_deg,
        "paris_c" => file.fatigue.as_ref()?.paris_c,
        "paris_m" => file.fatigue.as_ref()?.paris_m,
        "omega" => file.fatigue.as_ref()?.omega,
        _ => return None,
    })
}

/// Sets a scene field; false if the field does not exist in this scene.
pub fn set(file: &mut SceneFile, field: &str, v: f64) -> bool {
    let m = &mut file.material;
    let slot = match field {
        "contact_modulus_gpa" => &mut m.contact_modulus_gpa,
        "stiffness_ratio" => &mut m.stiffness_ratio,
        "tensile_strength_kpa" => &mut m.tensile_strength_kpa,
        "cohesion_kpa" => &mut m.cohesion_kpa,
        "softening_normal_mm" => &mut m.softening_normal_mm,
        "softening_shear_mm" => &mut m.softening_shear_mm,
        "friction_angle_deg" => &mut m.friction_angle_deg,
        "dilation_angle_deg" => &mut m.dilation_angle_deg,
        _ => {
            let Some(f) = file.fatigue.as_mut() else {
                return false;
            };
            match field {
                "paris_c" => &mut f.paris_c,
                "paris_m" => &mut f.paris_m,
                "omega" => &mut f.omega,
                _ => return false,
            }
        }
    };
    *slot = v;
    true
}

/// Sets every parameter at unit point `u`; returns the physical values by name.
pub fn apply(file: &mut SceneFile, params: &[Parameter], u: &[f64]) -> Vec<(String, f64)> {
    params
        .iter()
        .zip(u)
        .map(|(p, &ui)| {
            let v = p.value(ui);
            for f in p.fields() {
                set(file, f, v);
            }
            (p.name.clone(), v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_maps_round_trip_on_both_scales() {
        for scale in [Scale::Linear, Scale::Log] {
            let p = Parameter {
                name: "paris_c".into(),
                lower: 1e-12,
                upper: 1e-9,
                scale,
                also: vec![],
                truth: None,
            };
            for u in [0.0, 0.3, 1.0] {
                assert!((p.unit(p.value(u)) - u).abs() < 1e-12);
            }
        }
        let p = Parameter {
            name: "paris_c".into(),
            lower: 1e-12,
            upper: 1e-10,
            scale: Scale::Log,
            also: vec![],
            truth: None,
        };
        assert!((p.value(0.5) / 1e-11 - 1.0).abs() < 1e-12);
        assert!(p.check(true).is_ok());
        assert!(p.check(false).is_err());
    }
}
