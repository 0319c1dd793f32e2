//! Fidelity presets: named sets of the numerical settings whose error and cost the fidelity
//! studies measured (`docs/fidelity.md`, `reports/fidelity/`).

use serde::{Deserialize, Serialize};

/// A fidelity preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// Fast runs for screening and surrogate training.
    Screening,
    /// The default trade-off.
    Standard,
    /// The finest settings, for reference runs.
    Reference,
}

/// The settings a preset fixes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetSettings {
    /// `numerics.time_step_factor`.
    pub time_step_factor: f64,
    /// `numerics.damping`.
    pub damping: f64,
    /// Multiplier of the scene's roller speed (monotonic `roller_speed_mm_s`, cyclic
    /// `ultimate_roller_speed_mm_s`).
    pub roller_speed_multiplier: f64,
    /// Cyclic `jump_damage` (0 = every cycle explicit).
    pub jump_damage: f64,
}

impl Preset {
    /// The settings of the preset, chosen from the studies of `reports/fidelity/`:
    /// the loading rate dominates the error (modulus 15 % off at twice the scene's speed,
    /// 4.8 % at its speed, 1.3 % at half of it, against a quarter of it), damping 0.3–0.5 is
    /// closer to the quasi-static answer than 0.7 or 0.9 at the same cost, and the time-step
    /// factor costs little accuracy up to 0.9.
    pub fn settings(self) -> PresetSettings {
        match self {
            Self::Screening => PresetSettings {
                time_step_factor: 0.9,
                damping: 0.5,
                roller_speed_multiplier: 2.0,
                jump_damage: 0.1,
            },
            Self::Standard => PresetSettings {
                time_step_factor: 0.7,
                damping: 0.5,
                roller_speed_multiplier: 1.0,
                jump_damage: 0.05,
            },
            Self::Reference => PresetSettings {
                time_step_factor: 0.25,
                damping: 0.5,
                roller_speed_multiplier: 0.25,
                jump_damage: 0.01,
            },
        }
    }

    /// The preset of a name as written in scene files and on the command line.
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "screening" => Ok(Self::Screening),
            "standard" => Ok(Self::Standard),
            "reference" => Ok(Self::Reference),
            _ => Err(format!(
                "unknown preset `{name}`: screening, standard or reference"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Scene, TestSection};
    use std::path::Path;

    /// The roller speed the lab will load with (as written, times the preset's factor).
    fn speed(s: &Scene) -> f64 {
        let written = match &s.file.test {
            TestSection::Monotonic(t) => t.roller_speed_mm_s,
            TestSection::Cyclic(t) => t.ultimate_roller_speed_mm_s,
        };
        written * s.roller_speed_multiplier()
    }

    #[test]
    fn presets_set_their_values_and_do_not_compound() {
        let path = Path::new("tests/data/tiny_monotonic.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let base = Scene::parse(&text, path).unwrap();
        let s = Scene::parse(
            &format!("{text}\n[fidelity]\npreset = \"screening\"\n"),
            path,
        )
        .unwrap();
        assert_eq!(s.file.numerics.time_step_factor, 0.9);
        assert_eq!(s.file.numerics.damping, 0.5);
        assert_eq!(speed(&s), 2.0 * speed(&base));
        let r = s.with_preset(Preset::Reference);
        assert_eq!(r.file.numerics.time_step_factor, 0.25);
        assert!((speed(&r) - 0.25 * speed(&base)).abs() < 1e-12);
        let bad = Scene::parse(&format!("{text}\n[fidelity]\npreset = \"fast\"\n"), path);
        assert!(bad.is_err());
    }
}
