//! Rigid rollers (supports and loading rollers) driven kinematically.
//!
//! A roller bears on the beam through its apex tangent: a flat, frictionless bearing strip of
//! width 2 × radius centred under (or over) the roller axis, pushing vertically on every disc
//! whose centre lies within the strip. A laboratory beam has a flat moulded face, while the DEM
//! beam face is bumpy at the scale of the roller; a curved frictionless roller touching a disc
//! on its flank would push the beam sideways, and the beam would drift and rock (zero-stiffness
//! rig modes). With vertical forces only, horizontal momentum is conserved exactly.

use super::particles::Particles;

/// A rigid roller acting through a flat bearing strip.
#[derive(Debug, Clone)]
pub struct Roller {
    /// Axis x (m).
    pub x: f64,
    /// Axis y (m).
    pub y: f64,
    /// Radius (m); the strip is at y ± radius and 2 × radius wide.
    pub radius: f64,
    /// +1 if the roller is below the beam (a support), −1 if above (a loading roller).
    pub side: f64,
    /// Prescribed velocity y (m/s).
    pub vy: f64,
    /// Normal contact stiffness (N/m).
    pub stiffness: f64,
    /// Force exerted by the discs on the roller in the last step, y (N).
    pub reaction_y: f64,
    /// Discs whose centre lies over the strip (fixed: beam discs move microns, not mm).
    candidates: Vec<u32>,
}

impl Roller {
    /// A roller with axis at (x, y); `below` for a support.
    pub fn new(x: f64, y: f64, radius: f64, stiffness: f64, below: bool) -> Self {
        Self {
            x,
            y,
            radius,
            side: if below { 1.0 } else { -1.0 },
            vy: 0.0,
            stiffness,
            reaction_y: 0.0,
            candidates: Vec::new(),
        }
    }

    /// Selects the discs over the strip.
    pub fn select(&mut self, p: &Particles) {
        self.candidates = (0..p.len())
            .filter(|&k| (p.x[k] - self.x).abs() <= self.radius)
            .map(|k| k as u32)
            .collect();
    }

    /// The discs over the strip (see [`Roller::select`]).
    pub fn candidates(&self) -> &[u32] {
        &self.candidates
    }

    /// The strip surface y (m).
    pub fn surface(&self) -> f64 {
        self.y + self.side * self.radius
    }

    /// Zeroes the external-force entries of the candidate discs (call for every roller before
    /// any `apply`, so the array holds exactly this step's roller forces).
    pub fn clear(&self, ext_fy: &mut [f64]) {
        for &k in &self.candidates {
            ext_fy[k as usize] = 0.0;
        }
    }

    /// Adds the vertical contact forces to `ext_fy` and records the reaction.
    pub fn apply(&mut self, p: &Particles, ext_fy: &mut [f64]) {
        let surface = self.surface();
        let mut ry = 0.0;
        for &k in &self.candidates {
            let k = k as usize;
            // Overlap of the disc's lowest (support) or highest (loading) point with the strip.
            let overlap = self.side * (surface - p.y[k]) + p.radius[k];
            if overlap > 0.0 {
                let f = self.side * self.stiffness * overlap;
                ext_fy[k] += f;
                ry -= f;
            }
        }
        self.reaction_y = ry;
    }

    /// Elastic energy of this roller's contacts (J).
    pub fn spring_energy(&self, p: &Particles) -> f64 {
        let surface = self.surface();
        self.candidates
            .iter()
            .map(|&k| {
                let k = k as usize;
                let overlap = (self.side * (surface - p.y[k]) + p.radius[k]).max(0.0);
                0.5 * self.stiffness * overlap * overlap
            })
            .sum()
    }

    /// Advances the prescribed motion by one step.
    pub fn advance(&mut self, dt: f64) {
        self.y += self.vy * dt;
    }
}
