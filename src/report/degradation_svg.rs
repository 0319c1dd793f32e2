//! Modulus degradation of a cyclic test: modulus ratio against cycles, linear and log axes,
//! with the ends of the fitted stages marked, and the cycle from which a quasi-static test
//! went on by explicit cycles.

use plotters::prelude::*;

use super::plot_err;
use crate::error::Result;
use crate::lab::{CyclicResult, StageFit};

/// Writes the two-panel degradation figure; the ends of stages 1 and 2 of `stages`, if
/// given, are drawn as dashed vertical lines, and a handover to explicit cycles
/// ([`crate::lab::CyclicHandover`]) as a dotted orange one.
pub fn degradation_svg(r: &CyclicResult, stages: Option<&StageFit>, title: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let e0 = r.initial_modulus;
        let pts: Vec<(f64, f64)> = r.cycles.iter().map(|c| (c.cycle, c.modulus / e0)).collect();
        let nmax = pts.iter().map(|p| p.0).fold(1.0, f64::max) * 1.05;
        let ymax = pts.iter().map(|p| p.1).fold(1.0, f64::max).max(1.1);
        let root = SVGBackend::with_string(&mut svg, (1100, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let (left, right) = root.split_horizontally(550);
        // The two panels differ only in the x coordinate type (linear or log), hence a macro.
        macro_rules! panel {
            ($area:expr, $caption:expr, $x_range:expr, $x_desc:expr, $x_labels:expr, $x_fmt:expr) => {{
                let mut chart = ChartBuilder::on(&$area)
                    .margin(14)
                    .x_label_area_size(44)
                    .y_label_area_size(56)
                    .caption($caption, ("sans-serif", 15))
                    .build_cartesian_2d($x_range, 0.0..ymax)
                    .map_err(plot_err)?;
                chart
                    .configure_mesh()
                    .x_labels($x_labels)
                    .x_label_formatter(&$x_fmt)
                    .x_desc($x_desc)
                    .y_desc("flexural modulus / initial (–), seed eq. 16")
                    .label_style(("sans-serif", 13))
                    .draw()
                    .map_err(plot_err)?;
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), BLUE.stroke_width(2)))
                    .map_err(plot_err)?;
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
                    .map_err(plot_err)?;
                let grey = RGBColor(120, 120, 120);
                for (k, n) in stages.iter().flat_map(|s| s.boundary_cycles).enumerate() {
                    let n = n.max(1.0);
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(n, 0.0), (n, ymax)],
                            6,
                            4,
                            grey.stroke_width(1),
                        ))
                        .map_err(plot_err)?;
                    chart
                        .draw_series(std::iter::once(Text::new(
                            format!("end of stage {}", k + 1),
                            (n, 0.06 * ymax),
                            ("sans-serif", 12).into_font().color(&grey),
                        )))
                        .map_err(plot_err)?;
                }
                if let Some(h) = r.handover {
                    let n = h.cycle.max(1.0);
                    let orange = RGBColor(220, 120, 0);
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(n, 0.0), (n, ymax)],
                            2,
                            3,
                            orange.stroke_width(1),
                        ))
                        .map_err(plot_err)?;
                    chart
                        .draw_series(std::iter::once(Text::new(
                            "explicit cycles from here".to_string(),
                            (n, 0.94 * ymax),
                            ("sans-serif", 12).into_font().color(&orange),
                        )))
                        .map_err(plot_err)?;
                }
            }};
        }
        panel!(
            left,
            "linear cycle axis",
            0.0..nmax,
            "cycles N",
            10,
            |v: &f64| super::compact_number(*v)
        );
        panel!(
            right,
            "log cycle axis",
            super::log_axis(1.0, nmax.max(10.0)),
            "cycles N (log)",
            10,
            super::log_tick_label
        );
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
