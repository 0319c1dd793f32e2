//! Ensemble figures: empirical distribution functions of an output, the P–S–N diagram with
//! its median line, confidence band and survival curves, and the overlaid degradation curves.

use plotters::prelude::*;

use super::plot_err;
use crate::ensemble::Member;
use crate::ensemble::summary::{EnsembleSummary, life};
use crate::error::Result;

const FONT: &str = "sans-serif";

/// Writes the ECDF of `values` (one step per member).
pub fn ecdf_svg(values: &[f64], x_desc: &str, title: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let (lo, hi) = match (v.first(), v.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => (0.0, 1.0),
        };
        let pad = ((hi - lo) * 0.1).max(1e-9 * hi.abs().max(1.0));
        let root = SVGBackend::with_string(&mut svg, (720, 460)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..1.0)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("cumulative fraction of members (–)")
            .label_style((FONT, 14))
            .draw()
            .map_err(plot_err)?;
        let n = v.len().max(1) as f64;
        let mut steps = vec![(lo - pad, 0.0)];
        for (k, x) in v.iter().enumerate() {
            steps.push((*x, k as f64 / n));
            steps.push((*x, (k + 1) as f64 / n));
        }
        steps.push((hi + pad, 1.0));
        chart
            .draw_series(LineSeries::new(steps, BLUE.stroke_width(2)))
            .map_err(plot_err)?;
        chart
            .draw_series(
                v.iter()
                    .enumerate()
                    .map(|(k, x)| Circle::new((*x, (k + 1) as f64 / n), 3, BLUE.filled())),
            )
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Writes the P–S–N diagram: members (runouts hollow), the E739 median line, its 95 %
/// confidence band and the 10 % and 90 % survival curves.
///
/// Long because the P–S–N figure draws the band, three lines, failures, runouts and the legend.
pub fn psn_svg(members: &[Member], s: &EnsembleSummary) -> Result<String> {
    let mut svg = String::new();
    {
        let pts: Vec<(f64, f64, bool)> = members
            .iter()
            .filter_map(|m| {
                let l = life(m)?;
                Some((l.cycles.max(1.0), m.stress_ratio?, l.runout))
            })
            .collect();
        let nmin = pts
            .iter()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min)
            .min(1e9)
            / 3.0;
        let nmax = pts.iter().map(|p| p.0).fold(10.0, f64::max) * 3.0;
        let smin = pts.iter().map(|p| p.1).fold(1.0, f64::min) - 0.05;
        let smax = pts.iter().map(|p| p.1).fold(0.0, f64::max) + 0.05;
        let root = SVGBackend::with_string(&mut svg, (820, 540)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("P–S–N: fatigue life of the ensemble", (FONT, 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(super::log_axis(nmin.max(0.3), nmax), smin..smax)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("cycles to failure N_f (log)")
            .y_desc("stress ratio P_max / P_ult (–)")
            .x_label_formatter(&super::log_tick_label)
            .label_style((FONT, 14))
            .draw()
            .map_err(plot_err)?;
        if let Some(f) = &s.e739 {
            let (lo, hi) = f.sr_range;
            let grid: Vec<f64> = (0..=40).map(|k| lo + (hi - lo) * k as f64 / 40.0).collect();
            let clamp = |y: f64| 10f64.powf(y).clamp(nmin.max(0.3), nmax);
            let band: Vec<(f64, f64)> = grid
                .iter()
                .map(|&sr| (clamp(f.band(sr, 0.95).0), sr))
                .chain(grid.iter().rev().map(|&sr| (clamp(f.band(sr, 0.95).1), sr)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.15))))
                .map_err(plot_err)?
                .label("95 % confidence band of the median")
                .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.15)));
            chart
                .draw_series(LineSeries::new(
                    grid.iter().map(|&sr| (clamp(f.log10_median(sr)), sr)),
                    BLUE.stroke_width(2),
                ))
                .map_err(plot_err)?
                .label("median (E739 line, 50 % survival)")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
            for (p, colour) in [(0.9, RED), (0.1, GREEN)] {
                chart
                    .draw_series(LineSeries::new(
                        grid.iter()
                            .filter_map(|&sr| Some((clamp(f.survival_life(sr, p)?), sr))),
                        colour.stroke_width(1),
                    ))
                    .map_err(plot_err)?
                    .label(format!("{:.0} % survival", p * 100.0))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour));
            }
        }
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| !p.2)
                    .map(|p| Circle::new((p.0, p.1), 5, BLACK.filled())),
            )
            .map_err(plot_err)?
            .label("member, failed")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.2)
                    .map(|p| Circle::new((p.0, p.1), 5, BLACK.stroke_width(2))),
            )
            .map_err(plot_err)?
            .label("member, runout")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Writes the modulus-ratio curves of all cyclic members on one log-cycle axis.
pub fn degradation_overlay_svg(members: &[Member]) -> Result<String> {
    let mut svg = String::new();
    {
        let nmax = members
            .iter()
            .flat_map(|m| m.degradation.iter().map(|p| p.0))
            .fold(10.0, f64::max)
            * 1.5;
        let root = SVGBackend::with_string(&mut svg, (820, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Modulus degradation of every member", (FONT, 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(super::log_axis(1.0, nmax), 0.0..1.3)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_label_formatter(&super::log_tick_label)
            .x_desc("cycles N (log)")
            .y_desc("flexural modulus / initial modulus (–)")
            .label_style((FONT, 14))
            .draw()
            .map_err(plot_err)?;
        for (k, m) in members.iter().enumerate() {
            let colour = Palette99::pick(k).stroke_width(1);
            chart
                .draw_series(LineSeries::new(
                    m.degradation
                        .iter()
                        .map(|&(n, r)| (n.max(1.0), r.clamp(0.0, 1.3))),
                    colour,
                ))
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
