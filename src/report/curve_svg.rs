//! Flexural stress–strain curve of a monotonic test.

use plotters::prelude::*;

use super::plot_err;
use crate::error::Result;
use crate::lab::{BeamDims, MonotonicResult};

/// Writes `report.svg`: flexural stress (MPa) against flexural strain (µε), peak marked.
pub fn stress_strain_svg(r: &MonotonicResult, dims: &BeamDims, title: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let pts: Vec<(f64, f64)> = r
            .curve
            .iter()
            .map(|c| {
                (
                    dims.flexural_strain(c.deflection) * 1e6,
                    dims.flexural_stress(c.load) * 1e-6,
                )
            })
            .collect();
        let xmax = pts.iter().map(|p| p.0).fold(1e-9, f64::max) * 1.05;
        let ymax = pts.iter().map(|p| p.1).fold(1e-9, f64::max) * 1.15;
        let xmin = pts.iter().map(|p| p.0).fold(0.0, f64::min);
        let ymin = pts.iter().map(|p| p.1).fold(0.0, f64::min);
        let root = SVGBackend::with_string(&mut svg, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(xmin..xmax, ymin..ymax)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("flexural strain (µε), seed eq. 15")
            .y_desc("flexural stress (MPa), seed eq. 14")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), BLUE.stroke_width(2)))
            .map_err(plot_err)?
            .label("DEM beam")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        if let Some(&pk) = pts.get(r.peak_index) {
            chart
                .draw_series(std::iter::once(Circle::new(pk, 5, RED.filled())))
                .map_err(plot_err)?
                .label(format!(
                    "peak: {:.4} MPa at {:.0} µε; E_f = {:.0} MPa",
                    pk.1,
                    pk.0,
                    r.flexural_modulus * 1e-6
                ))
                .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
