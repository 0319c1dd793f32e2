//! Figures of a calibration: data against the calibrated model, misfit against DEM
//! evaluations, and parameter traces.

use plotters::prelude::*;

use super::{LegendEntry, Mark, draw_legend, legend_height, log_axis, log_tick_label, plot_err};
use crate::error::Result;

/// One series of points.
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette.
    pub colour: usize,
    /// Draw as a line (else as markers).
    pub line: bool,
    /// Hollow markers (runouts).
    pub hollow: bool,
}

fn colour(k: usize) -> RGBColor {
    const P: [RGBColor; 6] = [
        RGBColor(150, 150, 150),
        RGBColor(0, 0, 0),
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
    ];
    P[k % P.len()]
}

/// Compact tick label: up to 4 significant digits, scientific outside 10⁻³–10⁵.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() < 1e-3 || v.abs() >= 1e5 {
        return format!("{v:.2e}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let t = format!("{v:.digits$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// An x–y figure of several series, with optional log axes.
///
/// Long because the ranges and the four linear/log axis combinations of plotters' typed charts.
pub fn xy_svg(
    title: &str,
    (x_desc, y_desc): (&str, &str),
    (log_x, log_y): (bool, bool),
    series: &[Series],
) -> Result<String> {
    let mut svg = String::new();
    {
        let all: Vec<(f64, f64)> = series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let range = |v: &mut dyn Iterator<Item = f64>, log: bool| {
            let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
            for x in v {
                if !log || x > 0.0 {
                    a = a.min(x);
                    b = b.max(x);
                }
            }
            if !a.is_finite() {
                return (if log { 1.0 } else { 0.0 }, 1.0);
            }
            if log {
                (a / 1.5, b * 1.5)
            } else {
                let pad = 0.06 * (b - a).max(1e-12);
                // Start at zero unless the data sit in a narrow band far from it (stress ratios).
                let lo = if a > 0.0 && a > 0.3 * b {
                    a - pad
                } else {
                    (a - pad).min(0.0)
                };
                (lo, b + pad)
            }
        };
        let (x0, x1) = range(&mut all.iter().map(|p| p.0), log_x);
        let (y0, y1) = range(&mut all.iter().map(|p| p.1), log_y);
        let legend: Vec<LegendEntry> = series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| LegendEntry {
                label: s.label.clone(),
                colour: colour(s.colour),
                mark: match (s.line, s.hollow) {
                    (true, _) => Mark::Line,
                    (false, true) => Mark::Hollow,
                    (false, false) => Mark::Dot,
                },
            })
            .collect();
        let h = 520u32;
        let full = SVGBackend::with_string(&mut svg, (820, h + legend_height(legend.len())))
            .into_drawing_area();
        full.fill(&WHITE).map_err(plot_err)?;
        let (root, strip) = full.split_vertically(h);
        let builder = |root| {
            let mut b = ChartBuilder::on(root);
            b.caption(title, ("sans-serif", 18))
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(70);
            b
        };
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                // Log axes get more ticks, labelled at 1, 2 and 5 of every decade.
                let lx = |v: &f64| if log_x { log_tick_label(v) } else { tick(*v) };
                let ly = |v: &f64| if log_y { log_tick_label(v) } else { tick(*v) };
                chart
                    .configure_mesh()
                    .x_label_formatter(&lx)
                    .y_label_formatter(&ly)
                    .x_desc(x_desc)
                    .y_desc(y_desc)
                    .label_style(("sans-serif", 13))
                    .draw()
                    .map_err(plot_err)?;
                for s in series {
                    let c = colour(s.colour);
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|p| (!log_x || p.0 > 0.0) && (!log_y || p.1 > 0.0))
                        .collect();
                    if s.line {
                        chart
                            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                            .map_err(plot_err)?;
                    } else {
                        let style = if s.hollow {
                            c.stroke_width(2)
                        } else {
                            c.filled()
                        };
                        chart
                            .draw_series(pts.into_iter().map(move |p| Circle::new(p, 4, style)))
                            .map_err(plot_err)?;
                    }
                }
            }};
        }
        match (log_x, log_y) {
            (false, false) => draw!(
                builder(&root)
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(plot_err)?
            ),
            (true, false) => draw!(
                builder(&root)
                    .build_cartesian_2d(log_axis(x0, x1), y0..y1)
                    .map_err(plot_err)?
            ),
            (false, true) => draw!(
                builder(&root)
                    .build_cartesian_2d(x0..x1, log_axis(y0, y1))
                    .map_err(plot_err)?
            ),
            (true, true) => draw!(
                builder(&root)
                    .build_cartesian_2d(log_axis(x0, x1), log_axis(y0, y1))
                    .map_err(plot_err)?
            ),
        }
        draw_legend(&strip, &legend)?;
        full.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Misfit against DEM evaluation, with the running best and the target.
pub fn convergence_svg(
    title: &str,
    misfits: &[(f64, Option<f64>)],
    target: f64,
    extra: &[Series],
) -> Result<String> {
    let pts: Vec<(f64, f64)> = misfits
        .iter()
        .filter_map(|(x, m)| m.map(|m| (*x, m)))
        .collect();
    let mut best = f64::INFINITY;
    let running: Vec<(f64, f64)> = pts
        .iter()
        .map(|&(x, m)| {
            best = best.min(m);
            (x, best)
        })
        .collect();
    let xmax = misfits.last().map_or(1.0, |p| p.0);
    let mut series = vec![
        Series {
            label: "evaluated point".into(),
            points: pts,
            colour: 2,
            line: false,
            hollow: false,
        },
        Series {
            label: "best so far".into(),
            points: running,
            colour: 3,
            line: true,
            hollow: false,
        },
        Series {
            label: format!("target {target}"),
            points: vec![(1.0, target), (xmax, target)],
            colour: 0,
            line: true,
            hollow: false,
        },
    ];
    for s in extra {
        series.push(Series {
            label: s.label.clone(),
            points: s.points.clone(),
            colour: s.colour,
            line: s.line,
            hollow: s.hollow,
        });
    }
    xy_svg(
        title,
        ("DEM runs so far", "misfit (log)"),
        (false, true),
        &series,
    )
}
