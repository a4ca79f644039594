//! Curves against x in panels: a record longer than its plot is wide is drawn as its min/max
//! envelope, one vertical stroke per pixel column from the lowest to the highest value in the
//! column (extended to the last value of the column before, so the band is unbroken), which
//! shows every spike at its true height and no aliasing; a sparser one as one-pixel lines. Both
//! are clipped to the panel's ranges before `plotters` sees them.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Layout, PixelRect, PlotError, err, font, legend_row, legend_width, render_png, series_colour,
    tick,
};

/// One curve: its legend name and (x, y) points; a non-finite y is a gap.
pub struct Series<'a> {
    /// Legend text.
    pub name: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure: a title, axis labels, its curves and the ranges drawn.
pub struct Panel<'a> {
    /// Panel title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Curves.
    pub series: Vec<Series<'a>>,
    /// The x range drawn (e.g. the statistics window, or a zoom); `None`: all the data.
    pub x_range: Option<(f64, f64)>,
    /// The y range drawn; `None`: the data in the x range, with a margin.
    pub y_range: Option<(f64, f64)>,
    /// A logarithmic y axis (values ≤ 0 are gaps).
    pub log_y: bool,
}

impl<'a> Panel<'a> {
    /// A panel of all the data of `series` on linear axes.
    pub fn new(
        title: &'a str,
        x_label: &'a str,
        y_label: &'a str,
        series: Vec<Series<'a>>,
    ) -> Panel<'a> {
        Panel { title, x_label, y_label, series, x_range: None, y_range: None, log_y: false }
    }

    /// The same, drawing x from `from` to `to` only.
    pub fn x_range(mut self, from: f64, to: f64) -> Self {
        self.x_range = Some((from, to));
        self
    }

    /// The same, drawing y from `from` to `to` only.
    pub fn y_range(mut self, from: f64, to: f64) -> Self {
        self.y_range = Some((from, to));
        self
    }

    /// The same on a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
}

/// The finite extent `(lo, hi)` of `values`, if any.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// `points` as drawn on the panel's y axis (log10 on a log axis).
fn on_axis(panel: &Panel, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if panel.log_y {
        points.iter().map(|&(x, y)| (x, if y > 0.0 { y.log10() } else { f64::NAN })).collect()
    } else {
        points.to_vec()
    }
}

/// The ranges a panel draws: the requested ones, else the data's (y with 5 % margins).
fn ranges(panel: &Panel, drawn: &[Vec<(f64, f64)>]) -> ((f64, f64), (f64, f64)) {
    let all = || drawn.iter().flat_map(|s| s.iter().copied());
    let (x0, mut x1) = panel
        .x_range
        .or_else(|| extent(all().filter(|p| p.1.is_finite()).map(|p| p.0)))
        .unwrap_or((0.0, 1.0));
    if (x1 - x0).partial_cmp(&1e-12) != Some(std::cmp::Ordering::Greater) {
        x1 = x0 + 1.0;
    }
    let (y0, y1) = match panel.y_range {
        Some((a, b)) if panel.log_y => (a.log10(), b.log10()),
        Some(r) => r,
        None => {
            let (lo, hi) =
                extent(all().filter(|p| p.0 >= x0 && p.0 <= x1).map(|p| p.1)).unwrap_or((0.0, 1.0));
            let pad = ((hi - lo) * 0.05).max(1e-9);
            // data that is never negative (a radius, a count) starts at 0, not below it
            let floor = if lo >= 0.0 && !panel.log_y { 0.0 } else { f64::NEG_INFINITY };
            ((lo - pad).max(floor), hi + pad)
        }
    };
    let (y0, y1) =
        if y1 - y0 > 1e-12 && y0.is_finite() && y1.is_finite() { (y0, y1) } else { (0.0, 1.0) };
    ((x0, x1), (y0, y1))
}

/// The part of segment `a`–`b` inside `[x0, x1] × [y0, y1]` (Liang–Barsky), if any.
pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| ((a.0 + t * dx).clamp(x0, x1), (a.1 + t * dy).clamp(y0, y1));
    Some((at(t0), at(t1)))
}

/// `points` as polylines clipped to `bounds` (x0, x1, y0, y1), broken at non-finite points and
/// wherever the curve leaves the box.
pub(super) fn clipped_polylines(
    points: &[(f64, f64)],
    bounds: (f64, f64, f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let clipped =
            (finite(w[0]) && finite(w[1])).then(|| clip_segment(w[0], w[1], bounds)).flatten();
        match clipped {
            Some((p, q)) => {
                if cur.last() != Some(&p) && !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                if cur.is_empty() {
                    cur.push(p);
                }
                cur.push(q);
            }
            None if !cur.is_empty() => out.push(std::mem::take(&mut cur)),
            None => {}
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The min/max envelope of `points` (x ascending) over `columns` equal columns of `[x0, x1]`:
/// per column that holds points, its centre and the lowest and highest y of the curve across
/// it, the segment from the column before included; non-finite y breaks the curve.
pub(super) fn envelope(
    points: &[(f64, f64)],
    (x0, x1): (f64, f64),
    columns: usize,
) -> Vec<(f64, f64, f64)> {
    let n = columns.max(1);
    let dx = (x1 - x0) / n as f64;
    let centre = |c: usize| x0 + (c as f64 + 0.5) * dx;
    let mut out = Vec::new();
    let mut cur: Option<(usize, f64, f64)> = None;
    let mut prev: Option<f64> = None;
    for &(x, y) in points {
        if !(x >= x0 && x <= x1) {
            continue;
        }
        if !y.is_finite() {
            prev = None;
            continue;
        }
        let c = (((x - x0) / dx) as usize).min(n - 1);
        cur = match cur {
            Some((cc, lo, hi)) if cc == c => Some((c, lo.min(y), hi.max(y))),
            other => {
                if let Some((cc, lo, hi)) = other {
                    out.push((centre(cc), lo, hi));
                }
                let p = prev.unwrap_or(y);
                Some((c, p.min(y), p.max(y)))
            }
        };
        prev = Some(y);
    }
    if let Some((cc, lo, hi)) = cur {
        out.push((centre(cc), lo, hi));
    }
    out
}

/// Draws panels stacked vertically into one PNG of `width` × (`panel_height` × panels) pixels.
pub fn line_panels(
    path: &Path,
    panels: &[Panel],
    width: u32,
    panel_height: u32,
) -> Result<(), PlotError> {
    line_grid(path, panels, 1, width, panel_height)
}

/// Draws panels in rows of `columns` into one PNG `width` wide, each row `panel_height` high.
pub fn line_grid(
    path: &Path,
    panels: &[Panel],
    columns: usize,
    width: u32,
    panel_height: u32,
) -> Result<(), PlotError> {
    let rows = panels.len().div_ceil(columns.max(1)).max(1) as u32;
    render_png(path, (width, panel_height * rows), |root| draw_grid(root, panels, columns))
}

/// Draws `panels` in rows of `columns` on `root`.
pub fn draw_grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    columns: usize,
) -> Result<Layout, String> {
    let cols = columns.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    let mut layout = Layout::default();
    for (panel, area) in panels.iter().zip(areas.iter()) {
        draw_panel(area, panel, &mut layout)?;
    }
    Ok(layout)
}

/// The y-axis tick text of a log axis: the value 10^v.
fn log_tick(v: &f64) -> String {
    let x = 10f64.powf(*v);
    if (v - v.round()).abs() < 1e-9 { format!("1e{}", v.round()) } else { format!("{x:.1e}") }
}

/// A series drawn as its envelope: its index, the band's total height (data units × columns)
/// and its (x, lowest, highest) strokes.
type Band = (usize, f64, Vec<(f64, f64, f64)>);

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    layout: &mut Layout,
) -> Result<(), String> {
    let entries: Vec<(&str, RGBColor)> = if panel.series.len() > 1 {
        panel.series.iter().enumerate().map(|(i, s)| (s.name, series_colour(i))).collect()
    } else {
        Vec::new()
    };
    // the legend right of the title, or under it when both do not fit on one line
    let width = area.dim_in_pixel().0 as i32;
    let title_w = super::text_width(area, panel.title, &font(17));
    let fits = 12 + title_w + 30 + legend_width(area, &entries) <= width - 15;
    let (head, body) = area.split_vertically(if fits { 28 } else { 48 });
    head.draw(&Text::new(panel.title.to_string(), (12, 6), font(17))).map_err(err)?;
    legend_row(&head, &entries, width - 15, if fits { 6 } else { 27 }, layout)?;
    let drawn: Vec<Vec<(f64, f64)>> =
        panel.series.iter().map(|s| on_axis(panel, &s.points)).collect();
    let ((x0, x1), (y0, y1)) = ranges(panel, &drawn);
    let mut chart = ChartBuilder::on(&body)
        .margin_left(10)
        .margin_right(15)
        .margin_bottom(4)
        .x_label_area_size(38)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let log_fmt = |v: &f64| log_tick(v);
    let lin_fmt = |v: &f64| tick(v);
    // about one x label per 110 pixels, so that they never run into each other
    let x_labels = (body.dim_in_pixel().0 as usize / 110).clamp(2, 10);
    let mut mesh = chart.configure_mesh();
    // the major grid only: the minor one crowds a small panel and triples the file
    mesh.light_line_style(TRANSPARENT)
        .x_desc(panel.x_label)
        .y_desc(panel.y_label)
        .label_style(font(14))
        .x_labels(x_labels)
        .x_label_formatter(&lin_fmt)
        .y_label_formatter(&lin_fmt);
    if panel.log_y {
        mesh.y_label_formatter(&log_fmt);
    }
    mesh.draw().map_err(err)?;
    let rect = PixelRect::of_chart(&chart);
    layout.plot_areas.push(rect);
    let columns = (rect.x1 - rect.x0).max(1) as usize;
    // Each series as its envelope (a long record) or as clipped lines; bands are drawn widest
    // first, so that a narrow band is not hidden under a wide one.
    let mut bands: Vec<Band> = Vec::new();
    for (i, points) in drawn.iter().enumerate() {
        let in_range = points.iter().filter(|p| p.0 >= x0 && p.0 <= x1).count();
        let ascending = points
            .windows(2)
            .all(|w| w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Less));
        if ascending && in_range > 2 * columns {
            let env: Vec<(f64, f64, f64)> = envelope(points, (x0, x1), columns)
                .into_iter()
                .filter(|&(_, lo, hi)| hi >= y0 && lo <= y1)
                .map(|(x, lo, hi)| (x, lo.max(y0), hi.min(y1)))
                .collect();
            let spread = env.iter().map(|e| e.2 - e.1).sum();
            bands.push((i, spread, env));
        }
    }
    bands.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (i, _, env) in &bands {
        let colour = series_colour(*i);
        let strokes = env.iter().map(|&(x, lo, hi)| vec![(x, lo), (x, hi)]);
        chart
            .draw_series(strokes.map(|s| PathElement::new(s, colour.stroke_width(1))))
            .map_err(err)?;
    }
    for (i, points) in drawn.iter().enumerate() {
        if bands.iter().any(|b| b.0 == i) {
            continue;
        }
        let colour = series_colour(i);
        for line in clipped_polylines(points, (x0, x1, y0, y1)) {
            chart
                .draw_series(std::iter::once(PathElement::new(line, colour.stroke_width(1))))
                .map_err(err)?;
        }
    }
    Ok(())
}
