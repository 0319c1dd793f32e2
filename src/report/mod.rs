//! SVG figures. They only read results; text uses the generic `sans-serif` family, so any
//! browser renders it without system fonts being installed.

pub mod calibration_svg;
pub mod cracks_svg;
pub mod curve_svg;
pub mod degradation_svg;
pub mod ensemble_svg;
pub mod error_svg;
pub mod sn_svg;

pub use cracks_svg::cracks_svg;
pub use curve_svg::stress_strain_svg;
pub use degradation_svg::degradation_svg;
pub use sn_svg::sn_svg;

use crate::error::Error;

/// Converts a plotters error to the library error (used by every figure writer).
pub fn plot_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::Plot(format!("{e:?}"))
}

use plotters::coord::Shift;
use plotters::prelude::*;

/// Label of a log-axis tick: the 1, 2 and 5 of every decade, written compactly (`0.5`, `20`,
/// `1e5`); the other ticks get no label, so every decade is labelled and labels never crowd.
pub fn log_tick_label(v: &f64) -> String {
    let v = *v;
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let decade = 10f64.powf(v.log10().floor());
    let mantissa = v / decade;
    let near = |m: f64| (mantissa - m).abs() < 1e-6 * m;
    if !(near(1.0) || near(2.0) || near(5.0) || near(10.0)) {
        return String::new();
    }
    compact_number(v)
}

/// A number in at most four significant digits, scientific outside 10⁻³–10⁵.
pub fn compact_number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() < 1e-3 || v.abs() >= 1e5 {
        let t = format!("{v:.1e}");
        return t.replace(".0e", "e");
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let t = format!("{v:.digits$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line segment.
    Line,
    /// A filled circle.
    Dot,
    /// A hollow circle.
    Hollow,
    /// A filled triangle.
    Triangle,
}

/// One legend entry.
#[derive(Debug, Clone)]
pub struct LegendEntry {
    /// Text.
    pub label: String,
    /// Colour of the mark.
    pub colour: RGBColor,
    /// The mark.
    pub mark: Mark,
}

/// Height (px) of a legend strip of `n` entries in two columns.
pub fn legend_height(n: usize) -> u32 {
    (n.div_ceil(2) as u32) * 20 + 12
}

/// Draws a legend in two columns across `area`, a strip below a chart, so that it can never
/// cover the data.
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> Result<(), Error> {
    let (w, _) = area.dim_in_pixel();
    let col = (w as i32 - 80) / 2;
    for (k, e) in entries.iter().enumerate() {
        let x = 70 + (k as i32 % 2) * col;
        let y = 8 + (k as i32 / 2) * 20;
        let c = e.colour;
        match e.mark {
            Mark::Line => area
                .draw(&PathElement::new(
                    vec![(x, y + 6), (x + 22, y + 6)],
                    c.stroke_width(2),
                ))
                .map_err(plot_err)?,
            Mark::Dot => area
                .draw(&Circle::new((x + 11, y + 6), 5, c.filled()))
                .map_err(plot_err)?,
            Mark::Hollow => area
                .draw(&Circle::new((x + 11, y + 6), 5, c.stroke_width(2)))
                .map_err(plot_err)?,
            Mark::Triangle => area
                .draw(&TriangleMarker::new((x + 11, y + 6), 6, c.filled()))
                .map_err(plot_err)?,
        }
        area.draw(&Text::new(
            e.label.clone(),
            (x + 30, y),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))
        .map_err(plot_err)?;
    }
    Ok(())
}

/// A log axis over `[lo, hi]` (both > 0) whose labelled ticks are the 1, 2 and 5 of every
/// decade in range and whose light grid lines are the other integers of each decade.
/// (The log coordinate's own ticks leave short ranges with one or two labels.)
pub fn log_axis(
    lo: f64,
    hi: f64,
) -> plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>> {
    use plotters::coord::combinators::BindKeyPoints;
    let (lo, hi) = if lo > 0.0 && hi > lo {
        (lo, hi)
    } else {
        (1.0, 10.0)
    };
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for m in 1..10 {
            let v = decade * m as f64;
            if v >= lo && v <= hi {
                if [1, 2, 5].contains(&m) {
                    bold.push(v);
                } else {
                    light.push(v);
                }
            }
        }
        decade *= 10.0;
    }
    (lo..hi)
        .log_scale()
        .with_key_points(bold)
        .with_light_points(light)
}
