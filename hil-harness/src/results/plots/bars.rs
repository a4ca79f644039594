//! Grouped bar charts, each group named under its bars, and histograms.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Layout, PixelRect, PlotError, err, font, legend_row, legend_width, render_png, series_colour,
};

/// Grouped bars: one group per category (named under the axis, `x_label` describing them), one
/// bar per series in each group; a value that is not finite has no bar and "n/a" in its place.
pub fn bars(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: &[String],
    series: &[(&str, Vec<f64>)],
    size: (u32, u32),
) -> Result<(), PlotError> {
    render_png(path, size, |root| draw_bars(root, title, x_label, y_label, categories, series))
}

/// Draws [`bars`] on `root`.
pub fn draw_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: &[String],
    series: &[(&str, Vec<f64>)],
) -> Result<Layout, String> {
    let mut layout = Layout::default();
    let values = || series.iter().flat_map(|s| s.1.iter()).copied().filter(|v| v.is_finite());
    let ymax = values().fold(0.0f64, f64::max).max(1e-12) * 1.1;
    let ymin = values().fold(0.0f64, f64::min) * 1.1;
    let n = categories.len().max(1);
    // the title, and the legend on its own line beside it or under it: above the plot, so that
    // it never covers a bar
    let entries: Vec<(&str, RGBColor)> =
        series.iter().enumerate().map(|(j, s)| (s.0, series_colour(j))).collect();
    let width = root.dim_in_pixel().0 as i32;
    let title_w = super::text_width(root, title, &font(20));
    let fits = 15 + title_w + 30 + legend_width(root, &entries) <= width - 15;
    let (head, body) = root.split_vertically(if fits { 36 } else { 60 });
    head.draw(&Text::new(title.to_string(), (15, 8), font(20))).map_err(err)?;
    legend_row(&head, &entries, width - 15, if fits { 11 } else { 36 }, &mut layout)?;
    let mut chart = ChartBuilder::on(&body)
        .margin(15)
        .x_label_area_size(52)
        .y_label_area_size(70)
        // category i is centred on x = i
        .build_cartesian_2d(-0.5..n as f64 - 0.5, ymin..ymax)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .disable_x_mesh()
        .x_labels(0)
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(font(14))
        .draw()
        .map_err(err)?;
    let rect = PixelRect::of_chart(&chart);
    layout.plot_areas.push(rect);
    let k = series.len().max(1) as f64;
    let w = 0.8 / k;
    let (bx, by) = body.get_base_pixel();
    let centred = |px: u32| TextStyle::from(font(px)).pos(Pos::new(HPos::Center, VPos::Top));
    for (j, (_, vals)) in series.iter().enumerate() {
        let colour = series_colour(j);
        for (i, &v) in vals.iter().enumerate().take(n) {
            let x0 = i as f64 - 0.4 + j as f64 * w;
            if v.is_finite() {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, 0.0), (x0 + w * 0.9, v)],
                        colour.filled(),
                    )))
                    .map_err(err)?;
            } else {
                let (px, py) = chart.backend_coord(&(x0 + w * 0.45, 0.0));
                body.draw(&Text::new("n/a", (px - bx, py - by - 18), centred(11))).map_err(err)?;
            }
        }
    }
    // the category names under their groups, drawn here rather than as plotters' axis labels,
    // which it puts on its own round key points and not necessarily on the categories
    for (i, name) in categories.iter().enumerate() {
        let (px, _) = chart.backend_coord(&(i as f64, 0.0));
        body.draw(&Text::new(name.clone(), (px - bx, rect.y1 - by + 6), centred(14)))
            .map_err(err)?;
    }
    Ok(layout)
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
    render_png(path, size, |root| draw_histogram(root, title, x_label, width, bins))
}

/// Draws [`histogram`] on `root`.
pub fn draw_histogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    width: f64,
    bins: &[(f64, u64)],
) -> Result<Layout, String> {
    let x0 = bins.iter().map(|b| b.0).fold(f64::INFINITY, f64::min);
    let x1 = bins.iter().map(|b| b.0 + width).fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1) = if x0 < x1 { (x0 - width, x1 + width) } else { (0.0, 1.0) };
    let ymax = bins.iter().map(|b| b.1).max().unwrap_or(1).max(1) as f64 * 2.0;
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (0.5..ymax).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc(x_label)
        .y_desc("samples per bin (log)")
        .label_style(font(14))
        .draw()
        .map_err(err)?;
    let colour = series_colour(0);
    chart
        .draw_series(bins.iter().filter(|b| b.1 > 0).map(|&(from, n)| {
            Rectangle::new([(from, 0.5), (from + width, n as f64)], colour.filled())
        }))
        .map_err(err)?;
    Ok(Layout { plot_areas: vec![PixelRect::of_chart(&chart)], legends: Vec::new() })
}
