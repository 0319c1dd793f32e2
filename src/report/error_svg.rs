//! The frame shared by the error-against-run-time figures of the fidelity studies: log wall
//! time against log relative error.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{LegendEntry, Mark, draw_legend, legend_height, log_axis, log_tick_label, plot_err};
use crate::error::Result;
use crate::study::MonotonicStudy;
use crate::study::cycle_jump::{CycleJumpStudy, JumpRow};

/// The chart type of an error-against-run-time figure.
pub type ErrorChart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogAxis, LogAxis>>;

/// A log axis with 1-2-5 ticks ([`super::log_axis`]).
pub type LogAxis = plotters::coord::combinators::WithKeyPoints<LogCoord<f64>>;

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
            log_axis(wmin.max(1e-3), wmax.max(1e-2)),
            log_axis(floor, emax),
        )
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_label_formatter(&log_tick_label)
        .y_label_formatter(&log_tick_label)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// The monotonic study's figure of `scene`: each error of each setting against its wall
/// time, with the Pareto front of the worst error; the legend below the chart.
///
/// Long because plotters' builder chain for four error series, the front, labels and legend.
pub fn monotonic_study_svg(s: &MonotonicStudy, scene: &str) -> Result<String> {
    let series = [
        ("flexural strength", BLUE),
        ("flexural modulus", RED),
        ("strain at peak", GREEN),
        ("stress–strain curve (RMS / strength)", BLACK),
    ];
    let mut legend: Vec<LegendEntry> = series
        .iter()
        .map(|(label, c)| LegendEntry {
            label: (*label).into(),
            colour: *c,
            mark: Mark::Dot,
        })
        .collect();
    legend.push(LegendEntry {
        label: "Pareto front (worst error)".into(),
        colour: RGBColor(128, 128, 128),
        mark: Mark::Line,
    });
    let (w, h) = (820u32, 540u32);
    let mut svg = String::new();
    {
        let floor = 1e-4;
        let pts: Vec<(f64, [f64; 4])> = s
            .rows
            .iter()
            .map(|(o, e)| {
                (
                    o.wall_s,
                    [e.rel[0], e.rel[1], e.rel[2], e.curve].map(|v| v.max(floor)),
                )
            })
            .collect();
        let ref_wall = s.reference.wall_s;
        let wmin = pts.iter().map(|p| p.0).fold(ref_wall, f64::min) / 2.0;
        let wmax = pts.iter().map(|p| p.0).fold(ref_wall, f64::max) * 2.0;
        let emax = pts
            .iter()
            .flat_map(|p| p.1)
            .filter(|v| v.is_finite())
            .fold(0.01, f64::max)
            * 2.0;
        let root = SVGBackend::with_string(&mut svg, (w, h + legend_height(legend.len())))
            .into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, bottom) = root.split_vertically(h);
        let mut chart = error_chart(
            &top,
            &format!(
                "{}: error against wall time — {scene}",
                s.knob.setting_name()
            ),
            (wmin, wmax),
            (floor, emax),
            "wall time per run (s, log)",
            "relative error against the reference (–, log)",
        )?;
        for (k, (_, colour)) in series.into_iter().enumerate() {
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.1[k].is_finite())
                        .map(|p| Circle::new((p.0, p.1[k]), 5, colour.filled())),
                )
                .map_err(plot_err)?;
        }
        // Pareto front of (wall time, worst error).
        let mut f: Vec<(f64, f64)> = pts
            .iter()
            .zip(&s.front)
            .filter(|(_, p)| **p)
            .map(|(p, _)| (p.0, p.1.iter().cloned().fold(floor, f64::max)))
            .collect();
        f.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(f, BLACK.mix(0.5).stroke_width(2)))
            .map_err(plot_err)?;
        // Setting labels above the worst error, alternately higher, so that neighbours in
        // wall time do not overprint.
        for (k, ((o, _), p)) in s.rows.iter().zip(&pts).enumerate() {
            let worst = p.1.iter().cloned().fold(floor, f64::max);
            let lift = if k % 2 == 0 { 1.35 } else { 1.8 };
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{}", o.setting),
                    (o.wall_s, worst * lift),
                    ("sans-serif", 12),
                )))
                .map_err(plot_err)?;
        }
        draw_legend(&bottom, &legend)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// The cycle-jump study's figure: the N_f error and the curve error of each tolerance against
/// its wall time; the legend below the chart.
pub fn cycle_jump_svg(s: &CycleJumpStudy, scene: &str) -> Result<String> {
    let legend = [
        LegendEntry {
            label: "relative error of N_f".into(),
            colour: BLUE,
            mark: Mark::Dot,
        },
        LegendEntry {
            label: "RMS error of the modulus-ratio curve".into(),
            colour: RED,
            mark: Mark::Triangle,
        },
    ];
    let (w, h) = (800u32, 520u32);
    let mut svg = String::new();
    {
        let rows = &s.rows;
        let floor = 1e-4;
        let wmin = rows.iter().map(|r| r.wall_s).fold(f64::INFINITY, f64::min) / 2.0;
        let wmax = rows.iter().map(|r| r.wall_s).fold(0.0, f64::max) * 2.0;
        let emax = rows.iter().map(JumpRow::worst).fold(0.01, f64::max) * 2.0;
        let root = SVGBackend::with_string(&mut svg, (w, h + legend_height(legend.len())))
            .into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, bottom) = root.split_vertically(h);
        let mut chart = error_chart(
            &top,
            &format!("Cycle jumping: error against wall time — {scene}"),
            (wmin, wmax),
            (floor, emax),
            "wall time (s, log)",
            "error against ΔN = 1 (–, log)",
        )?;
        let nf: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r.wall_s, r.error_cycles_to_failure.max(floor)))
            .collect();
        let cv: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r.wall_s, r.error_curve.max(floor)))
            .collect();
        chart
            .draw_series(nf.iter().map(|&p| Circle::new(p, 6, BLUE.filled())))
            .map_err(plot_err)?;
        chart
            .draw_series(cv.iter().map(|&p| TriangleMarker::new(p, 7, RED.filled())))
            .map_err(plot_err)?;
        // Tolerance labels, alternately above and below the N_f point.
        for (k, r) in rows.iter().enumerate() {
            let y = r.error_cycles_to_failure.max(floor);
            let y = if k % 2 == 0 { y * 1.35 } else { y / 1.6 };
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("tol {}", r.tolerance),
                    (r.wall_s, y),
                    ("sans-serif", 12),
                )))
                .map_err(plot_err)?;
        }
        draw_legend(&bottom, &legend)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
