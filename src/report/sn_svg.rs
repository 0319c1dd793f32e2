//! S–N figure: stress ratio against log10 of cycles to failure; runouts drawn hollow.

use plotters::prelude::*;

use super::plot_err;
use crate::error::Result;
use crate::scene::lab_data::SnPoint;

/// Writes `sn.svg`.
pub fn sn_svg(pts: &[SnPoint], title: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let nmax = pts.iter().map(|p| p.cycles).fold(10.0, f64::max) * 3.0;
        let nmin = pts
            .iter()
            .map(|p| p.cycles)
            .fold(f64::INFINITY, f64::min)
            .max(1.0)
            / 3.0;
        let smin = pts.iter().map(|p| p.stress_ratio).fold(1.0, f64::min) - 0.05;
        let smax = pts.iter().map(|p| p.stress_ratio).fold(0.0, f64::max) + 0.05;
        let root = SVGBackend::with_string(&mut svg, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(super::log_axis(nmin, nmax), smin..smax)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_label_formatter(&super::log_tick_label)
            .x_desc("cycles to failure N_f (log)")
            .y_desc("stress ratio P_max / P_ult (–)")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| !p.runout)
                    .map(|p| Circle::new((p.cycles.max(1.0), p.stress_ratio), 6, BLUE.filled())),
            )
            .map_err(plot_err)?
            .label("failure")
            .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.filled()));
        chart
            .draw_series(
                pts.iter().filter(|p| p.runout).map(|p| {
                    Circle::new((p.cycles.max(1.0), p.stress_ratio), 6, BLUE.stroke_width(2))
                }),
            )
            .map_err(plot_err)?
            .label("runout")
            .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
