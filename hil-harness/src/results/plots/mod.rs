//! PNG figures drawn with `plotters`, with an embedded DejaVu Sans font so that no system fonts
//! are needed (the font and its licence are in `hil-harness/assets/`).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::{FontFamily, register_font};

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// A plotting failure, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    /// The file.
    pub path: String,
    /// Why.
    pub message: String,
}

fn ensure_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // Registering an embedded, valid font cannot fail except on a corrupt asset, which the
        // tests would show; ignore the Result so plotting never panics.
        let _ = register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// A temporary PNG file beside `path` to draw into; [`persist_png`] renames it to `path`, so a
/// reader never sees half a figure and a failed drawing leaves no file (as
/// [`crate::results::output::atomic_write`] does for text).
fn temp_png(path: &Path) -> Result<tempfile::NamedTempFile, PlotError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    tempfile::Builder::new()
        .prefix(".")
        .suffix(".png")
        .tempfile_in(dir)
        .map_err(|e| PlotError { path: path.display().to_string(), message: e.to_string() })
}

/// Moves the drawn `tmp` to `path`, readable by everyone like the other outputs.
fn persist_png(tmp: tempfile::NamedTempFile, path: &Path) -> Result<(), PlotError> {
    use std::os::unix::fs::PermissionsExt;
    let perr =
        |e: std::io::Error| PlotError { path: path.display().to_string(), message: e.to_string() };
    tmp.as_file().set_permissions(std::fs::Permissions::from_mode(0o644)).map_err(perr)?;
    tmp.persist(path).map_err(|e| perr(e.error))?;
    Ok(())
}

/// One curve: its legend name and (x, y) points.
pub struct Series<'a> {
    /// Legend text.
    pub name: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure: a title, axis labels and its curves.
pub struct Panel<'a> {
    /// Panel title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Curves.
    pub series: Vec<Series<'a>>,
}

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-9);
    ((x0, x1), (y0 - pad, y1 + pad))
}

/// Draws panels stacked vertically into one PNG of `width` × (`panel_height` × panels) pixels.
pub fn line_panels(
    path: &Path,
    panels: &[Panel],
    width: u32,
    panel_height: u32,
) -> Result<(), PlotError> {
    ensure_font();
    let perr = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let height = panel_height * panels.len().max(1) as u32;
    let tmp = temp_png(path)?;
    let drawn = tmp.path().to_path_buf();
    let root = BitMapBackend::new(&drawn, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| perr(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let ((x0, x1), (y0, y1)) = bounds(panel);
        let mut chart = ChartBuilder::on(area)
            .caption(panel.title, (FontFamily::Name(FAMILY), 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| perr(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label)
            .label_style((FontFamily::Name(FAMILY), 14))
            .draw()
            .map_err(|e| perr(&e))?;
        for (i, s) in panel.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                // one-pixel strokes: plotters draws a wider line as a polygon with mitred
                // joins, and on a dense, jagged record the joins shoot far out of the axes
                .draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(1)))
                .map_err(|e| perr(&e))?
                .label(s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        if panel.series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FontFamily::Name(FAMILY), 14))
                .draw()
                .map_err(|e| perr(&e))?;
        }
    }
    root.present().map_err(|e| perr(&e))?;
    persist_png(tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_steps_keep_at_most_ten_rings_on_round_values() {
        for (vmax, step) in [
            (0.0, 1.0),
            (5.0, 1.0),
            (10.0, 1.0),
            (20.0, 2.0),
            (35.0, 5.0),
            (46.4, 5.0),
            (294.3, 50.0),
        ] {
            assert_eq!(ring_step(vmax), step, "vmax {vmax}");
        }
        assert_eq!(ring_step(f64::NAN), 1.0);
    }

    #[test]
    fn draws_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let panel = Panel {
            title: "offset",
            x_label: "t (s)",
            y_label: "m",
            series: vec![
                Series {
                    name: "a",
                    points: (0..100).map(|i| (f64::from(i), f64::from(i).sin())).collect(),
                },
                Series { name: "b", points: vec![] },
            ],
        };
        line_panels(&p, &[panel], 400, 300).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
}

/// One curve of a polar plot: its legend name and (angle in degrees, radius) points.
pub struct PolarSeries<'a> {
    /// Legend text.
    pub name: &'a str,
    /// (angle deg, radius) points, drawn as a line in the given order.
    pub points: Vec<(f64, f64)>,
}

/// A polar plot (angle measured from the top, clockwise, as a heading) of one quantity.
pub fn polar(
    path: &Path,
    title: &str,
    unit: &str,
    series: &[PolarSeries],
    size: u32,
) -> Result<(), PlotError> {
    ensure_font();
    let perr = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let rmax = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|r| r.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-12)
        * 1.1;
    let tmp = temp_png(path)?;
    let drawn = tmp.path().to_path_buf();
    let root = BitMapBackend::new(&drawn, (size, size)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| perr(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title} ({unit})"), (FontFamily::Name(FAMILY), 20))
        .margin(20)
        .build_cartesian_2d(-rmax..rmax, -rmax..rmax)
        .map_err(|e| perr(&e))?;
    let xy = |deg: f64, r: f64| {
        let a = deg.to_radians();
        (r * a.sin(), r * a.cos())
    };
    let grid = RGBColor(200, 200, 200);
    for k in 1..=4 {
        let r = rmax / 1.1 * f64::from(k) / 4.0;
        let ring: Vec<(f64, f64)> = (0..=72).map(|i| xy(f64::from(i) * 5.0, r)).collect();
        chart.draw_series(LineSeries::new(ring, grid.stroke_width(1))).map_err(|e| perr(&e))?;
        let (lx, ly) = xy(0.0, r);
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{:.3}", r),
                (lx, ly),
                (FontFamily::Name(FAMILY), 12).into_font().color(&BLACK.mix(0.6)),
            )))
            .map_err(|e| perr(&e))?;
    }
    for deg in (0..360).step_by(45) {
        let d = f64::from(deg);
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), xy(d, rmax / 1.1)], grid.stroke_width(1)))
            .map_err(|e| perr(&e))?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{deg}°"),
                xy(d, rmax * 1.02),
                (FontFamily::Name(FAMILY), 13).into_font(),
            )))
            .map_err(|e| perr(&e))?;
    }
    for (i, s) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let pts: Vec<(f64, f64)> = s.points.iter().map(|&(a, r)| xy(a, r)).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|e| perr(&e))?
            .label(s.name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
            .map_err(|e| perr(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FontFamily::Name(FAMILY), 13))
        .draw()
        .map_err(|e| perr(&e))?;
    root.present().map_err(|e| perr(&e))?;
    persist_png(tmp, path)
}

/// Colours of the capability plots' cases, distinct on white and in print.
const CASE_COLOURS: [RGBColor; 6] = [
    RGBColor(200, 30, 45),
    RGBColor(30, 100, 200),
    RGBColor(40, 150, 60),
    RGBColor(230, 120, 0),
    RGBColor(120, 60, 170),
    RGBColor(90, 90, 90),
];

fn case_colour(i: usize) -> RGBColor {
    CASE_COLOURS.get(i % CASE_COLOURS.len()).copied().unwrap_or(BLACK)
}

/// The spacing of a polar plot's rings for values up to `vmax`: the smallest of 1, 2 or 5 × 10^k
/// (k ≥ 0) that needs at most [`MAX_RINGS`] rings, so the ring labels never crowd each other.
fn ring_step(vmax: f64) -> f64 {
    let mut scale = 1.0;
    loop {
        for m in [1.0, 2.0, 5.0] {
            let step = m * scale;
            if vmax.is_nan() || vmax / step <= MAX_RINGS {
                return step;
            }
        }
        scale *= 10.0;
    }
}

/// The most rings a polar plot draws.
const MAX_RINGS: f64 = 10.0;

/// One curve of a capability plot: (heading deg, radius) points at the computed headings.
pub struct Ring<'a> {
    /// Legend text.
    pub name: &'a str,
    /// (heading deg, radius) points, in heading order.
    pub points: Vec<(f64, f64)>,
    /// Whether the points are every heading of the grid: then they are joined and closed all
    /// round; else each is a marker alone, so that no line suggests a value between headings
    /// that were never computed.
    pub joined: bool,
    /// Dashed with hollow triangles (a failure case) or solid with filled circles.
    pub dashed: bool,
    /// (heading deg, lowest, highest): a radial bar per heading for a spread (over seeds);
    /// empty for none.
    pub spread: Vec<(f64, f64, f64)>,
    /// Index into the palette, so a case keeps its colour from plot to plot.
    pub colour: usize,
}

/// A DP capability plot in the practice of the industry: the limiting value per heading as a
/// closed curve per case with markers at the computed headings (markers alone where only some
/// headings were computed, with the spread over seeds as radial bars), heading 0° at the top (the
/// bow) running clockwise, rings with their values, the vessel's `outline` (points in units of
/// the ring radius: x to starboard, y forward) in the middle, the legend to the right of the
/// polar area and `convention` (how a heading is read) under it.
// Long because the rings, the spokes and their labels, the outline, the curves and the legend
// are drawn in sequence on two areas; it is drawn once per figure.
pub fn capability_polar(
    path: &Path,
    title: &str,
    radius_label: &str,
    convention: &str,
    rings: &[Ring],
    outline: &[(f64, f64)],
) -> Result<(), PlotError> {
    ensure_font();
    let perr = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let vmax = rings
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|r| r.is_finite())
        .fold(0.0f64, f64::max);
    let step = ring_step(vmax);
    let rtop = ((vmax / step).ceil().max(1.0)) * step;
    let lim = rtop * 1.18;
    let tmp = temp_png(path)?;
    let drawn = tmp.path().to_path_buf();
    let root = BitMapBackend::new(&drawn, (1160, 820)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| perr(&e))?;
    let (left, right) = root.split_horizontally(800);
    let mut chart = ChartBuilder::on(&left)
        .caption(title, (FontFamily::Name(FAMILY), 20))
        .margin(10)
        .build_cartesian_2d(-lim..lim, -lim..lim)
        .map_err(|e| perr(&e))?;
    let xy = |deg: f64, r: f64| {
        let a = deg.to_radians();
        (r * a.sin(), r * a.cos())
    };
    let grid = RGBColor(200, 200, 200);
    let font = |px: u32| (FontFamily::Name(FAMILY), px).into_font();
    let mut r = step;
    while r <= rtop + 1e-9 {
        let ring: Vec<(f64, f64)> = (0..=120).map(|i| xy(f64::from(i) * 3.0, r)).collect();
        chart.draw_series(LineSeries::new(ring, grid.stroke_width(1))).map_err(|e| perr(&e))?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{r:.0}"),
                xy(15.0, r),
                font(12).color(&BLACK.mix(0.7)),
            )))
            .map_err(|e| perr(&e))?;
        r += step;
    }
    for deg in (0..360).step_by(30) {
        let d = f64::from(deg);
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), xy(d, rtop)], grid.stroke_width(1)))
            .map_err(|e| perr(&e))?;
        let (x, y) = xy(d, rtop * 1.09);
        let label = format!("{deg}°");
        let (w, h) = left.estimate_text_size(&label, &font(14).into()).unwrap_or((30, 14));
        let (px, py) = chart.backend_coord(&(x, y));
        left.draw(&Text::new(label, (px - w as i32 / 2, py - h as i32 / 2), font(14)))
            .map_err(|e| perr(&e))?;
    }
    if !outline.is_empty() {
        let pts: Vec<(f64, f64)> = outline.iter().map(|&(x, y)| (x * rtop, y * rtop)).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                pts.clone(),
                RGBColor(225, 225, 225).filled(),
            )))
            .map_err(|e| perr(&e))?;
        chart.draw_series(LineSeries::new(pts, BLACK.stroke_width(1))).map_err(|e| perr(&e))?;
    }
    for s in rings {
        let color = case_colour(s.colour);
        for &(deg, lo, hi) in &s.spread {
            chart
                .draw_series(LineSeries::new(vec![xy(deg, lo), xy(deg, hi)], color.stroke_width(2)))
                .map_err(|e| perr(&e))?;
        }
        let mut pts: Vec<(f64, f64)> = s.points.iter().map(|&(a, r)| xy(a, r)).collect();
        if s.joined {
            if let Some(&p) = pts.first() {
                pts.push(p);
            }
            let style = color.stroke_width(if s.dashed { 2 } else { 3 });
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))
                    .map_err(|e| perr(&e))?;
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style)).map_err(|e| perr(&e))?;
            }
        }
        let size = if s.joined { 3 } else { 6 };
        if s.dashed {
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| TriangleMarker::new(p, size + 2, color.stroke_width(2))),
                )
                .map_err(|e| perr(&e))?;
        } else {
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, size, color.filled())))
                .map_err(|e| perr(&e))?;
        }
    }
    // the legend, outside the polar area
    let mut y = 60;
    right
        .draw(&Text::new(radius_label.to_string(), (10, y - 30), font(15)))
        .map_err(|e| perr(&e))?;
    for s in rings {
        let color = case_colour(s.colour);
        let seg = vec![(10, y + 7), (50, y + 7)];
        if s.dashed {
            right
                .draw(&plotters::element::DashedPathElement::new(seg, 8, 5, color.stroke_width(2)))
                .map_err(|e| perr(&e))?;
        } else {
            right.draw(&PathElement::new(seg, color.stroke_width(3))).map_err(|e| perr(&e))?;
        }
        if s.dashed {
            right
                .draw(&TriangleMarker::new((30, y + 7), 5, color.stroke_width(2)))
                .map_err(|e| perr(&e))?;
        } else {
            right.draw(&Circle::new((30, y + 7), 4, color.filled())).map_err(|e| perr(&e))?;
        }
        right.draw(&Text::new(s.name.to_string(), (58, y), font(14))).map_err(|e| perr(&e))?;
        y += 26;
    }
    y += 20;
    for line in convention.lines() {
        right.draw(&Text::new(line.to_string(), (10, y), font(13))).map_err(|e| perr(&e))?;
        y += 19;
    }
    root.present().map_err(|e| perr(&e))?;
    persist_png(tmp, path)
}

/// Grouped bars: one group per category (named under the axis, `x_label` describing them), one
/// bar per series in each group.
pub fn bars(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: &[String],
    series: &[(&str, Vec<f64>)],
    size: (u32, u32),
) -> Result<(), PlotError> {
    ensure_font();
    let perr = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let ymax = series
        .iter()
        .flat_map(|s| s.1.iter())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-12)
        // Headroom above the tallest bar for the legend, which goes there: about 8 % of the
        // plot's height per entry, so that it never covers a bar.
        * (1.15 + 0.08 * series.len() as f64);
    let n = categories.len().max(1);
    let tmp = temp_png(path)?;
    let drawn = tmp.path().to_path_buf();
    let root = BitMapBackend::new(&drawn, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| perr(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FontFamily::Name(FAMILY), 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        // category i is centred on x = i, so that the axis' whole-number key points (where
        // plotters puts its labels) fall on the categories
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..ymax)
        .map_err(|e| perr(&e))?;
    let cats = categories.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&move |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                cats.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FontFamily::Name(FAMILY), 14))
        .draw()
        .map_err(|e| perr(&e))?;
    let k = series.len().max(1) as f64;
    let w = 0.8 / k;
    for (j, (name, vals)) in series.iter().enumerate() {
        let color = Palette99::pick(j).to_rgba();
        chart
            .draw_series(vals.iter().enumerate().map(|(i, &v)| {
                let x0 = i as f64 - 0.4 + j as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w * 0.9, v)], color.filled())
            }))
            .map_err(|e| perr(&e))?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FontFamily::Name(FAMILY), 13))
        .draw()
        .map_err(|e| perr(&e))?;
    root.present().map_err(|e| perr(&e))?;
    persist_png(tmp, path)
}

/// A histogram: one bar per bin of `width` from each `(lower edge, count)` of `bins`, the counts
/// on a logarithmic axis so that a tail of single values shows beside the mode.
pub fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    width: f64,
    bins: &[(f64, u64)],
    size: (u32, u32),
) -> Result<(), PlotError> {
    ensure_font();
    let perr = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let x0 = bins.iter().map(|b| b.0).fold(f64::INFINITY, f64::min);
    let x1 = bins.iter().map(|b| b.0 + width).fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1) = if x0 < x1 { (x0 - width, x1 + width) } else { (0.0, 1.0) };
    let ymax = bins.iter().map(|b| b.1).max().unwrap_or(1).max(1) as f64 * 2.0;
    let tmp = temp_png(path)?;
    let drawn = tmp.path().to_path_buf();
    let root = BitMapBackend::new(&drawn, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| perr(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FontFamily::Name(FAMILY), 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (0.5..ymax).log_scale())
        .map_err(|e| perr(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("samples per bin (log)")
        .label_style((FontFamily::Name(FAMILY), 14))
        .draw()
        .map_err(|e| perr(&e))?;
    let color = Palette99::pick(0).to_rgba();
    chart
        .draw_series(bins.iter().map(|&(from, n)| {
            Rectangle::new([(from, 0.5), (from + width, n as f64)], color.filled())
        }))
        .map_err(|e| perr(&e))?;
    root.present().map_err(|e| perr(&e))?;
    persist_png(tmp, path)
}

#[cfg(test)]
mod more_tests {
    use super::*;

    #[test]
    fn draws_polar_and_bars() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("p.png");
        let s = PolarSeries {
            name: "Tp 7 s",
            points: vec![(0.0, 1.0), (45.0, 2.0), (90.0, 3.0), (135.0, 2.0), (180.0, 1.0)],
        };
        polar(&p, "max offset", "m", &[s], 500).unwrap();
        let b = dir.path().join("b.png");
        bars(
            &b,
            "entry",
            "heading β",
            "m",
            &["0°".into(), "90°".into()],
            &[("bow", vec![1.0, 2.0]), ("stern", vec![1.5, 0.5])],
            (600, 400),
        )
        .unwrap();
        for f in [p, b] {
            assert_eq!(&std::fs::read(&f).unwrap()[1..4], b"PNG");
        }
    }
}
