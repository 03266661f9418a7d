//! Cross-sections of a workspace map as SVG: the cells of one grid slice, coloured by
//! membership or by a metric.

use std::path::Path;

use cdpr_kinematics::workspace::{Axis, Metric, WorkspaceMap};
use plotters::prelude::*;

use super::PlotError;

/// The plane of a cross-section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Horizontal, x to the right, y up.
    Xy,
    /// Vertical, x to the right, z up.
    Xz,
    /// Vertical, y to the right, z up.
    Yz,
}

impl Plane {
    /// The plane through the two grid axes with the most points (ties: xy, then xz);
    /// always xy for planar robots.
    pub fn auto(map: &WorkspaceMap) -> Plane {
        if map.pattern.is_planar() {
            return Plane::Xy;
        }
        let [x, y, z] = map.grid.positions.axes().map(|a| a.count);
        if z <= x.min(y) {
            Plane::Xy
        } else if y <= x {
            Plane::Xz
        } else {
            Plane::Yz
        }
    }

    /// The (horizontal, vertical, normal) axis numbers (0 = x, 1 = y, 2 = z).
    pub fn axes(self) -> (usize, usize, usize) {
        match self {
            Plane::Xy => (0, 1, 2),
            Plane::Xz => (0, 2, 1),
            Plane::Yz => (1, 2, 0),
        }
    }
}

/// What and how to plot in a cross-section.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionPlot {
    /// The plane; `None` picks [`Plane::auto`].
    pub plane: Option<Plane>,
    /// Coordinate of the section along the plane's normal (m); the nearest grid slice is
    /// drawn. `None` takes the middle slice.
    pub level: Option<f64>,
    /// Colour the inside cells by this metric (worst case over the orientations) with a
    /// colour bar; `None` draws membership (inside / outside) with a legend.
    pub metric: Option<Metric>,
    /// Title; `None` writes one from `subject`, the plane and the level.
    pub title: Option<String>,
    /// What the plot shows, for the default title (e.g. "HRPCable static workspace");
    /// `None` writes "Workspace".
    pub subject: Option<String>,
    /// Width of the plotting area in pixels (the height follows the aspect ratio of the
    /// section, so that one metre is as long on both axes).
    pub plot_width: u32,
}

impl Default for SectionPlot {
    fn default() -> Self {
        SectionPlot {
            plane: None,
            level: None,
            metric: None,
            title: None,
            subject: None,
            plot_width: 560,
        }
    }
}

const INSIDE: RGBColor = RGBColor(33, 102, 172);
const OUTSIDE: RGBColor = RGBColor(232, 232, 232);
const NO_VALUE: RGBColor = RGBColor(170, 170, 170);

/// The viridis colour map (matplotlib's, sampled at 9 points and interpolated linearly),
/// `t` in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

fn plot_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Drawing { message: e.to_string() }
}

/// A cross-section of the map as an SVG document: the cells of one grid slice, axes in
/// metres, a title, and a legend (membership) or a colour bar (metric). Text is written as
/// SVG `<text>` (sans-serif), so no font files are needed.
///
/// # Errors
/// [`PlotError::Plane`] for a plane that the grid cannot show (xz or yz for a planar
/// robot), [`PlotError::Drawing`] for a drawing error.
pub fn section_svg(map: &WorkspaceMap, plot: &SectionPlot) -> Result<String, PlotError> {
    let plane = plot.plane.unwrap_or_else(|| Plane::auto(map));
    if map.pattern.is_planar() && plane != Plane::Xy {
        return Err(PlotError::Plane { plane });
    }
    let axes = map.grid.positions.axes();
    let (ih, iv, inormal) = plane.axes();
    let (ah, av, an) = (axes[ih], axes[iv], axes[inormal]);
    let slice = match plot.level {
        Some(level) => (0..an.count)
            .min_by(|&a, &b| {
                (an.coordinate(a) - level).abs().total_cmp(&(an.coordinate(b) - level).abs())
            })
            .unwrap_or(0),
        None => an.count / 2,
    };
    let names = ["x", "y", "z"];
    let title = plot.title.clone().unwrap_or_else(|| {
        let subject = plot.subject.as_deref().unwrap_or("Workspace");
        if map.pattern.is_planar() {
            format!("{subject} (planar)")
        } else {
            format!("{subject}, section {} = {:.3} m", names[inormal], an.coordinate(slice))
        }
    });
    // Cell rectangles in the section, with their value.
    let span = |a: &Axis| {
        let w = a.max - a.min;
        if w > 0.0 { (a.min, a.max, a.cell_width()) } else { (a.min - 0.05, a.min + 0.05, 0.1) }
    };
    let (h0, h1, dh) = span(&ah);
    let (v0, v1, dv) = span(&av);
    struct Cell {
        jh: usize,
        jv: usize,
        inside: bool,
        value: Option<f64>,
    }
    let mut cells = Vec::with_capacity(ah.count * av.count);
    for jv in 0..av.count {
        for jh in 0..ah.count {
            let mut idx = [0usize; 3];
            idx[ih] = jh;
            idx[iv] = jv;
            idx[inormal] = slice;
            let index = map.grid.positions.index(idx[0], idx[1], idx[2]);
            cells.push(Cell {
                jh,
                jv,
                inside: map.inside[index],
                value: plot.metric.and_then(|m| map.position_metric(index, m)),
            });
        }
    }
    let range = plot.metric.map(|_| {
        let vals = cells.iter().filter(|c| c.inside).filter_map(|c| c.value);
        let (lo, hi) =
            vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        if !lo.is_finite() || !hi.is_finite() {
            (0.0, 1.0)
        } else if hi - lo <= 1e-12 * (1.0 + hi.abs()) {
            (lo - 0.5 * (1.0 + lo.abs()) * 1e-3, hi + 0.5 * (1.0 + hi.abs()) * 1e-3)
        } else {
            (lo, hi)
        }
    });
    // Equal aspect: pixels per metre the same on both axes.
    let mut pw = plot.plot_width.max(100) as f64;
    let mut ph = pw * (v1 - v0) / (h1 - h0);
    if ph > 900.0 {
        pw *= 900.0 / ph;
        ph = 900.0;
    } else if ph < 120.0 {
        pw *= 120.0 / ph;
        ph = 120.0;
    }
    let (left, bottom, margin, bar) =
        (70u32, 50u32, 15u32, if range.is_some() { 120u32 } else { 0 });
    let caption = ("sans-serif", 20);
    // The chart's own layout decides the plotting area; measure its overhead once at a
    // trial size and size the image so that the plotting area is pw x ph.
    let (trial_w, trial_h) = (1000u32, 1000u32);
    let (ow, oh) = {
        let mut scratch = String::new();
        let root = SVGBackend::with_string(&mut scratch, (trial_w, trial_h)).into_drawing_area();
        let (main, _) = root.split_horizontally(trial_w - bar);
        let chart = ChartBuilder::on(&main)
            .caption(&title, caption)
            .margin(margin)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(h0..h1, v0..v1)
            .map_err(plot_err)?;
        let (w, h) = chart.plotting_area().dim_in_pixel();
        (trial_w - w, trial_h - h)
    };
    let width = pw.round() as u32 + ow;
    let height = ph.round() as u32 + oh;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (main, bar_area) = root.split_horizontally(width - bar);
        let mut chart = ChartBuilder::on(&main)
            .caption(&title, caption)
            .margin(margin)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(h0..h1, v0..v1)
            .map_err(plot_err)?;
        let top = height - bottom - margin - chart.plotting_area().dim_in_pixel().1;
        let hdesc = format!("{} (m)", names[ih]);
        let vdesc = format!("{} (m)", names[iv]);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(hdesc)
            .y_desc(vdesc)
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        // Edges from the cell indices, so that neighbours share them exactly (no seams).
        let rect = |c: &Cell, color: RGBColor| {
            let (x0, y0) = (h0 + c.jh as f64 * dh, v0 + c.jv as f64 * dv);
            Rectangle::new([(x0, y0), (x0 + dh, y0 + dv)], color.filled())
        };
        match range {
            None => {
                chart
                    .draw_series(cells.iter().filter(|c| !c.inside).map(|c| rect(c, OUTSIDE)))
                    .map_err(plot_err)?
                    .label("outside")
                    .legend(|(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 12, y + 6)], OUTSIDE.filled())
                    });
                chart
                    .draw_series(cells.iter().filter(|c| c.inside).map(|c| rect(c, INSIDE)))
                    .map_err(plot_err)?
                    .label("inside")
                    .legend(|(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 12, y + 6)], INSIDE.filled())
                    });
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 14))
                    .draw()
                    .map_err(plot_err)?;
            }
            Some((lo, hi)) => {
                let color =
                    |v: Option<f64>| v.map(|v| viridis((v - lo) / (hi - lo))).unwrap_or(NO_VALUE);
                chart
                    .draw_series(cells.iter().filter(|c| !c.inside).map(|c| rect(c, OUTSIDE)))
                    .map_err(plot_err)?
                    .label("outside")
                    .legend(|(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 12, y + 6)], OUTSIDE.filled())
                    });
                chart
                    .draw_series(cells.iter().filter(|c| c.inside).map(|c| rect(c, color(c.value))))
                    .map_err(plot_err)?;
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 14))
                    .draw()
                    .map_err(plot_err)?;
                let mut cb = ChartBuilder::on(&bar_area)
                    .margin_top(top)
                    .margin_bottom(margin + bottom)
                    .margin_left(10)
                    .margin_right(10)
                    .set_label_area_size(LabelAreaPosition::Right, 80)
                    .build_cartesian_2d(0.0..1.0, lo..hi)
                    .map_err(plot_err)?;
                let label = plot.metric.map(Metric::label).unwrap_or_default();
                cb.configure_mesh()
                    .disable_mesh()
                    .disable_x_axis()
                    .y_desc(label)
                    .axis_desc_style(("sans-serif", 14))
                    .label_style(("sans-serif", 12))
                    .draw()
                    .map_err(plot_err)?;
                let steps = 128;
                cb.draw_series((0..steps).map(|k| {
                    let a = lo + (hi - lo) * k as f64 / steps as f64;
                    let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
                    Rectangle::new(
                        [(0.0, a), (1.0, b)],
                        viridis((k as f64 + 0.5) / steps as f64).filled(),
                    )
                }))
                .map_err(plot_err)?;
            }
        }
        root.present().map_err(plot_err)?;
    }
    // Adjacent cells would show hairline seams in anti-aliasing renderers.
    Ok(svg.replacen("<svg ", "<svg shape-rendering=\"crispEdges\" ", 1))
}

/// Writes [`section_svg`] to `path`.
///
/// # Errors
/// As [`section_svg`], and [`PlotError::Io`] when the file cannot be written.
pub fn write_svg(map: &WorkspaceMap, plot: &SectionPlot, path: &Path) -> Result<(), PlotError> {
    let svg = section_svg(map, plot)?;
    std::fs::write(path, svg).map_err(|source| PlotError::Io { path: path.to_path_buf(), source })
}
