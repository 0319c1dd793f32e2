//! Rigid, frictionless circular rollers (supports and loading rollers) driven kinematically.

use super::particles::Particles;

/// A rigid roller. Supports have zero velocity; loading rollers are driven by the lab test.
#[derive(Debug, Clone)]
pub struct Roller {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub radius: f64,
    /// Prescribed velocity y (m/s).
    pub vy: f64,
    /// Normal contact stiffness (N/m).
    pub stiffness: f64,
    /// Force exerted by the discs on the roller in the last step, y (N).
    pub reaction_y: f64,
    /// Force exerted by the discs on the roller in the last step, x (N).
    pub reaction_x: f64,
    /// Discs close enough to touch before the next list rebuild.
    candidates: Vec<u32>,
    /// Roller y when the candidate list was built (m).
    list_y: f64,
    /// Skin of the candidate list (m).
    skin: f64,
}

impl Roller {
    /// A roller at (x, y) with the given radius, normal stiffness and candidate skin.
    pub fn new(x: f64, y: f64, radius: f64, stiffness: f64, skin: f64) -> Self {
        Self {
            x,
            y,
            radius,
            vy: 0.0,
            stiffness,
            reaction_y: 0.0,
            reaction_x: 0.0,
            candidates: Vec::new(),
            list_y: f64::NAN,
            skin,
        }
    }

    /// Rebuilds the candidate list if the roller moved more than half the skin (discs in a
    /// bending beam move far less than the skin between rebuilds of the beam's own lists).
    fn refresh(&mut self, p: &Particles) {
        if (self.y - self.list_y).abs() <= 0.5 * self.skin {
            return;
        }
        self.candidates.clear();
        for k in 0..p.len() {
            let (dx, dy) = (p.x[k] - self.x, p.y[k] - self.y);
            let lim = self.radius + p.radius[k] + self.skin;
            if dx * dx + dy * dy <= lim * lim {
                self.candidates.push(k as u32);
            }
        }
        self.list_y = self.y;
    }

    /// Adds the roller's contact forces to the disc force arrays and records the reaction.
    pub fn apply(&mut self, p: &Particles, fx: &mut [f64], fy: &mut [f64]) {
        self.refresh(p);
        let (mut rx, mut ry) = (0.0, 0.0);
        for &k in &self.candidates {
            let k = k as usize;
            let (dx, dy) = (p.x[k] - self.x, p.y[k] - self.y);
            let d = (dx * dx + dy * dy).sqrt();
            let overlap = self.radius + p.radius[k] - d;
            if overlap > 0.0 {
                let f = self.stiffness * overlap / d;
                fx[k] += f * dx;
                fy[k] += f * dy;
                rx -= f * dx;
                ry -= f * dy;
            }
        }
        self.reaction_x = rx;
        self.reaction_y = ry;
    }

    /// Advances the prescribed motion by one step.
    pub fn advance(&mut self, dt: f64) {
        self.y += self.vy * dt;
    }
}
