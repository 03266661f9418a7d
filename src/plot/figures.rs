//! SVG figures in the style of the paper's Figs 3, 5 and 6.
//!
//! Every figure draws the desired trajectory dashed and the actual one solid, labels its
//! axes with units and carries a legend. Inputs are plain series, so the figures serve the
//! example, `cdpr simulate` and user scripts alike.

use std::path::Path;

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::PlotError;

/// The figures' result: the file is written, or why not.
pub type FigureResult = Result<(), PlotError>;

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

/// The backends' error types are not `Send`: keep their message, with the file.
fn failed<E: std::fmt::Display>(path: &Path, e: E) -> PlotError {
    PlotError::Figure { path: path.to_path_buf(), message: e.to_string() }
}

/// The range of all values, padded by 5 % (and at least `min_span`) so lines do not sit on
/// the frame.
fn padded_range<'a>(values: impl Iterator<Item = &'a f64>, min_span: f64) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let mid = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo)).max(0.5 * min_span) * 1.05;
    (mid - half)..(mid + half)
}

/// At most this many points per drawn line: a 38 s run logged at 1 kHz would otherwise
/// make multi-megabyte SVGs that look no different.
const MAX_POINTS: usize = 1500;

/// `(x, y)` pairs of two series, thinned to at most [`MAX_POINTS`] (keeping the last).
fn thinned(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    thin(&x.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>())
}

fn thin(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let stride = points.len().div_ceil(MAX_POINTS).max(1);
    let mut out: Vec<(f64, f64)> = points.iter().step_by(stride).copied().collect();
    if let Some(&last) = points.last()
        && out.last() != Some(&last)
    {
        out.push(last);
    }
    out
}

/// One panel: several named series over time, each desired (dashed) and actual (solid).
pub struct Panel<'a> {
    /// The y-axis label, with its unit.
    pub y_label: &'a str,
    /// `(name, desired, actual)`; `desired` may be empty (then only the solid line).
    pub series: Vec<(String, &'a [f64], &'a [f64])>,
    /// Horizontal lines `(label, value)` drawn dashed in grey (limits).
    pub limits: Vec<(String, f64)>,
    /// The smallest y span shown, so that a near-constant signal is not blown up.
    pub min_span: f64,
}

/// Stacks panels over a common time axis (s) into one SVG.
pub fn time_panels(path: &Path, title: &str, time: &[f64], panels: &[Panel<'_>]) -> FigureResult {
    let height = 260 * panels.len() as u32 + 60;
    let root = SVGBackend::new(path, (960, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| failed(path, e))?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(|e| failed(path, e))?;
    let areas = root.split_evenly((panels.len(), 1));
    let t_end = time.last().copied().unwrap_or(1.0).max(1e-9);
    let t0 = time.first().copied().unwrap_or(0.0);
    for (area, panel) in areas.iter().zip(panels) {
        let values = panel
            .series
            .iter()
            .flat_map(|(_, d, a)| d.iter().chain(a.iter()))
            .chain(panel.limits.iter().map(|(_, v)| v));
        let y_range = padded_range(values, panel.min_span);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t_end, y_range)
            .map_err(|e| failed(path, e))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(panel.y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| failed(path, e))?;
        for (i, (name, desired, actual)) in panel.series.iter().enumerate() {
            let c = color(i);
            if !desired.is_empty() {
                chart
                    .draw_series(DashedLineSeries::new(
                        thinned(time, desired),
                        6,
                        4,
                        c.stroke_width(2),
                    ))
                    .map_err(|e| failed(path, e))?
                    .label(format!("{name} desired"))
                    .legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 20, y)], 4, 3, c.stroke_width(2))
                    });
            }
            chart
                .draw_series(LineSeries::new(thinned(time, actual), c.stroke_width(1)))
                .map_err(|e| failed(path, e))?
                .label(if desired.is_empty() { name.clone() } else { format!("{name} actual") })
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        for (label, value) in &panel.limits {
            let grey = RGBColor(90, 90, 90);
            let v = *value;
            chart
                .draw_series(DashedLineSeries::new(
                    [(t0, v), (t_end, v)],
                    10,
                    6,
                    grey.stroke_width(2),
                ))
                .map_err(|e| failed(path, e))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 20, y)], 5, 3, grey.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| failed(path, e))?;
    }
    root.present().map_err(|e| failed(path, e))
}

/// A side or top view of a path: desired (dashed) against actual (solid), with an optional
/// cloud of feasible points shaded underneath.
pub fn path_view(
    path: &Path,
    title: &str,
    axis_labels: (&str, &str),
    desired: &[(f64, f64)],
    actual: &[(f64, f64)],
    feasible: &[(f64, f64)],
) -> FigureResult {
    let root = SVGBackend::new(path, (900, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| failed(path, e))?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(|e| failed(path, e))?;
    let xs: Vec<f64> = desired.iter().chain(actual).map(|p| p.0).collect();
    let ys: Vec<f64> = desired.iter().chain(actual).map(|p| p.1).collect();
    let x_range = padded_range(xs.iter(), 0.2);
    let y_range = padded_range(ys.iter(), 0.2);
    let mut chart = ChartBuilder::on(&root)
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| failed(path, e))?;
    chart
        .configure_mesh()
        .x_desc(axis_labels.0)
        .y_desc(axis_labels.1)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| failed(path, e))?;
    if !feasible.is_empty() {
        let shade = RGBColor(160, 210, 160);
        chart
            .draw_series(feasible.iter().map(|&(x, y)| Circle::new((x, y), 3, shade.filled())))
            .map_err(|e| failed(path, e))?
            .label("wrench-feasible poses")
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, shade.filled()));
    }
    let blue = color(0);
    let red = color(1);
    chart
        .draw_series(DashedLineSeries::new(thin(desired), 8, 5, blue.stroke_width(2)))
        .map_err(|e| failed(path, e))?
        .label("desired")
        .legend(move |(x, y)| {
            DashedPathElement::new(vec![(x, y), (x + 20, y)], 4, 3, blue.stroke_width(2))
        });
    chart
        .draw_series(LineSeries::new(thin(actual), red.stroke_width(2)))
        .map_err(|e| failed(path, e))?
        .label("actual")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| failed(path, e))?;
    root.present().map_err(|e| failed(path, e))
}
