//! Picture of the beam: discs, rollers, and broken bonds coloured by failure mode.

use plotters::prelude::*;

use super::plot_err;
use crate::error::Result;
use crate::lab::{BeamPicture, CrackMode};

/// Writes `cracks.svg`: x and y in mm, discs grey; cracked bonds (D ≥ 0.5) as thin marks and
/// broken bonds as thick ones, red for tension and blue for shear.
///
/// Long because plotters' builder chain for discs, rollers, four crack classes and the legend.
pub fn cracks_svg(pic: &BeamPicture, title: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let (lmm, hmm) = (pic.length * 1e3, pic.depth * 1e3);
        let margin_mm = 12.0;
        // Room above the beam for the rollers and the legend, so that it covers no disc.
        let top_mm = margin_mm + 22.0;
        let width_px = 1200u32;
        let plot_w = width_px as f64 - 90.0;
        let scale = plot_w / (lmm + 2.0 * margin_mm);
        let height_px = ((hmm + margin_mm + top_mm) * scale + 110.0) as u32;
        let root = SVGBackend::with_string(&mut svg, (width_px, height_px)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-margin_mm..lmm + margin_mm, -margin_mm..hmm + top_mm)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (mm)")
            .y_desc("y (mm)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        let px = |r: f64| ((r * 1e3 * scale).round() as i32).max(1);
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(
                pic.discs
                    .iter()
                    .map(|&(x, y, r)| Circle::new((x * 1e3, y * 1e3), px(r), grey.stroke_width(1))),
            )
            .map_err(plot_err)?;
        chart
            .draw_series(
                pic.rollers
                    .iter()
                    .map(|&(x, y, r)| Circle::new((x * 1e3, y * 1e3), px(r), BLACK.filled())),
            )
            .map_err(plot_err)?;
        let tension = RGBColor(220, 30, 30);
        let shear = RGBColor(30, 60, 220);
        let series = |mode: CrackMode, broken: bool| {
            pic.cracks
                .iter()
                .filter(move |c| c.mode == mode && c.broken == broken)
                .map(|c| {
                    // A short segment across the contact, perpendicular to the bond axis.
                    let (dx, dy) = (c.xj - c.xi, c.yj - c.yi);
                    let l = (dx * dx + dy * dy).sqrt().max(1e-12);
                    let half = 0.35 * l * 1e3;
                    let (tx, ty) = (-dy / l * half, dx / l * half);
                    let (x, y) = (c.x * 1e3, c.y * 1e3);
                    ((x - tx, y - ty), (x + tx, y + ty))
                })
        };
        for (mode, broken, colour, width, label) in [
            (
                CrackMode::Tension,
                false,
                tension,
                1,
                "cracked in tension (D ≥ 0.5)",
            ),
            (
                CrackMode::Shear,
                false,
                shear,
                1,
                "cracked in shear (D ≥ 0.5)",
            ),
            (
                CrackMode::Tension,
                true,
                tension,
                4,
                "broken in tension (D ≥ 0.99)",
            ),
            (
                CrackMode::Shear,
                true,
                shear,
                4,
                "broken in shear (D ≥ 0.99)",
            ),
        ] {
            chart
                .draw_series(
                    series(mode, broken).map(move |(a, b)| {
                        PathElement::new(vec![a, b], colour.stroke_width(width))
                    }),
                )
                .map_err(plot_err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
