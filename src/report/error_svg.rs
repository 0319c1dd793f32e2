//! The frame shared by the error-against-run-time figures of the fidelity studies: log wall
//! time against log relative error.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plot_err;
use crate::error::Result;

/// The chart type of an error-against-run-time figure.
pub type ErrorChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// Draws the axes of an error-against-run-time figure on `root` (already filled) for wall
/// times in `[wmin, wmax]` and errors in `[floor, emax]`, and returns the chart.
pub fn error_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
    (wmin, wmax): (f64, f64),
    (floor, emax): (f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> Result<ErrorChart<'a, 'b>> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(
            (wmin.max(1e-3)..wmax.max(1e-2)).log_scale(),
            (floor..emax).log_scale(),
        )
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}
