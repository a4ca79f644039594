//! Polar plots of a value per heading: heading 0° at the top (the bow), clockwise, rings with
//! their values, markers at the computed headings, the legend beside the polar area.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Layout, PixelRect, PlotError, err, font, render_png, series_colour};

/// One set of values per heading: its legend name and (heading deg, value) points, one per
/// heading that was computed.
pub struct PolarSeries<'a> {
    /// Legend text.
    pub name: &'a str,
    /// (heading deg, value) points.
    pub points: Vec<(f64, f64)>,
}

/// A polar plot of `title` (in `unit`): a marker per computed heading of each series, nothing
/// joining them (the values between headings were never computed), the legend and `convention`
/// (how a heading is read) beside the polar area.
pub fn polar(
    path: &Path,
    title: &str,
    unit: &str,
    convention: &str,
    series: &[PolarSeries],
) -> Result<(), PlotError> {
    let rings: Vec<Ring> = series
        .iter()
        .enumerate()
        .map(|(i, s)| Ring {
            name: s.name,
            points: s.points.clone(),
            joined: false,
            dashed: false,
            spread: Vec::new(),
            colour: i,
        })
        .collect();
    capability_polar(path, title, &format!("radius in {unit}"), convention, &rings, &[])
}

/// The spacing of a polar plot's rings for values up to `vmax`: the smallest of 1, 2 or 5 × 10^k
/// (k ≥ 0) that needs at most [`MAX_RINGS`] rings, so the ring labels never crowd each other;
/// for `vmax` below 1, that of `vmax` × 10^m (the least m that brings it to 1 or more) over 10^m.
fn ring_step(vmax: f64) -> f64 {
    if vmax > 0.0 && vmax < 1.0 {
        return ring_step(vmax * 10.0) / 10.0;
    }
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
pub fn capability_polar(
    path: &Path,
    title: &str,
    radius_label: &str,
    convention: &str,
    rings: &[Ring],
    outline: &[(f64, f64)],
) -> Result<(), PlotError> {
    render_png(path, (1160, 820), |root| {
        draw_capability_polar(root, title, radius_label, convention, rings, outline)
    })
}

/// Draws [`capability_polar`] on `root`.
// Long because the rings, the spokes and their labels, the outline, the curves and the legend
// are drawn in sequence on two areas; it is drawn once per figure.
pub fn draw_capability_polar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    radius_label: &str,
    convention: &str,
    rings: &[Ring],
    outline: &[(f64, f64)],
) -> Result<Layout, String> {
    let perr = err;
    let vmax = rings
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|r| r.is_finite())
        .fold(0.0f64, f64::max);
    let step = ring_step(vmax);
    let rtop = ((vmax / step).ceil().max(1.0)) * step;
    let lim = rtop * 1.18;
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 * 800 / 1160);
    let mut chart = ChartBuilder::on(&left)
        .caption(title, font(20))
        .margin(10)
        .build_cartesian_2d(-lim..lim, -lim..lim)
        .map_err(perr)?;
    let xy = |deg: f64, r: f64| {
        let a = deg.to_radians();
        (r * a.sin(), r * a.cos())
    };
    let grid = RGBColor(200, 200, 200);
    let mut r = step;
    while r <= rtop + 1e-9 {
        let ring: Vec<(f64, f64)> = (0..=120).map(|i| xy(f64::from(i) * 3.0, r)).collect();
        chart.draw_series(LineSeries::new(ring, grid.stroke_width(1))).map_err(perr)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{r:.decimals$}"),
                xy(15.0, r),
                font(12).color(&BLACK.mix(0.7)),
            )))
            .map_err(perr)?;
        r += step;
    }
    for deg in (0..360).step_by(30) {
        let d = f64::from(deg);
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), xy(d, rtop)], grid.stroke_width(1)))
            .map_err(perr)?;
        let (x, y) = xy(d, rtop * 1.09);
        let label = format!("{deg}°");
        let (w, h) = left.estimate_text_size(&label, &font(14).into()).unwrap_or((30, 14));
        let (px, py) = chart.backend_coord(&(x, y));
        left.draw(&Text::new(label, (px - w as i32 / 2, py - h as i32 / 2), font(14)))
            .map_err(perr)?;
    }
    if !outline.is_empty() {
        let pts: Vec<(f64, f64)> = outline.iter().map(|&(x, y)| (x * rtop, y * rtop)).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                pts.clone(),
                RGBColor(225, 225, 225).filled(),
            )))
            .map_err(perr)?;
        chart.draw_series(LineSeries::new(pts, BLACK.stroke_width(1))).map_err(perr)?;
    }
    for s in rings {
        let color = series_colour(s.colour);
        for &(deg, lo, hi) in &s.spread {
            chart
                .draw_series(LineSeries::new(vec![xy(deg, lo), xy(deg, hi)], color.stroke_width(2)))
                .map_err(perr)?;
        }
        let mut pts: Vec<(f64, f64)> = s.points.iter().map(|&(a, r)| xy(a, r)).collect();
        if s.joined {
            if let Some(&p) = pts.first() {
                pts.push(p);
            }
            let style = color.stroke_width(if s.dashed { 2 } else { 3 });
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style)).map_err(perr)?;
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style)).map_err(perr)?;
            }
        }
        let size = if s.joined { 3 } else { 6 };
        if s.dashed {
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| TriangleMarker::new(p, size + 2, color.stroke_width(2))),
                )
                .map_err(perr)?;
        } else {
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, size, color.filled())))
                .map_err(perr)?;
        }
    }
    // the legend, outside the polar area
    let mut y = 60;
    right.draw(&Text::new(radius_label.to_string(), (10, y - 30), font(15))).map_err(perr)?;
    for s in rings {
        let color = series_colour(s.colour);
        // a line only for a curve that is drawn joined
        let seg = vec![(10, y + 7), (50, y + 7)];
        if s.joined && s.dashed {
            right
                .draw(&plotters::element::DashedPathElement::new(seg, 8, 5, color.stroke_width(2)))
                .map_err(perr)?;
        } else if s.joined {
            right.draw(&PathElement::new(seg, color.stroke_width(3))).map_err(perr)?;
        }
        if s.dashed {
            right
                .draw(&TriangleMarker::new((30, y + 7), 5, color.stroke_width(2)))
                .map_err(perr)?;
        } else {
            right.draw(&Circle::new((30, y + 7), 4, color.filled())).map_err(perr)?;
        }
        right.draw(&Text::new(s.name.to_string(), (58, y), font(14))).map_err(perr)?;
        y += 26;
    }
    y += 20;
    for line in convention.lines() {
        right.draw(&Text::new(line.to_string(), (10, y), font(13))).map_err(perr)?;
        y += 19;
    }
    let plot = PixelRect::of_chart(&chart);
    let (rx, ry) = right.get_base_pixel();
    let (rw, rh) = right.dim_in_pixel();
    let legend = PixelRect { x0: rx, y0: ry, x1: rx + rw as i32 - 1, y1: ry + rh as i32 - 1 };
    Ok(Layout { plot_areas: vec![plot], legends: vec![legend] })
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
            (0.75, 0.1),
            (0.035, 0.01),
        ] {
            assert!((ring_step(vmax) - step).abs() < 1e-12, "vmax {vmax}: {}", ring_step(vmax));
        }
        assert_eq!(ring_step(f64::NAN), 1.0);
    }
}
