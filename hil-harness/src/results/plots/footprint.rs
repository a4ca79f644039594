//! The footprint plot of DP practice: the track of the vessel about its set point, north up and
//! east to the right on equal scales, with the position criterion as a circle about the set
//! point and the heading criterion as a wedge about the reference heading, beside the range of
//! headings the vessel took.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::lines::clipped_polylines;
use super::{Layout, PixelRect, PlotError, err, font, render_png, series_colour};

/// What a footprint plot shows.
pub struct Footprint<'a> {
    /// Title.
    pub title: &'a str,
    /// Legend text of the track (e.g. its time window).
    pub track_name: &'a str,
    /// (east, north) of the CoG from the set point (m), in time order.
    pub track: Vec<(f64, f64)>,
    /// The position criterion's radius (m).
    pub radius_m: f64,
    /// The reference heading (deg).
    pub heading_ref_deg: f64,
    /// The heading criterion: the largest heading error allowed (deg).
    pub heading_criterion_deg: f64,
    /// The lowest and highest heading error reached (deg), over the track's time.
    pub heading_error_range_deg: (f64, f64),
}

/// Draws the footprint plot `fp` into a PNG at `path`.
pub fn footprint(path: &Path, fp: &Footprint) -> Result<(), PlotError> {
    render_png(path, (1060, 800), |root| draw_footprint(root, fp))
}

/// The (x east, y north) of the point `r` from the origin towards heading `deg`.
fn towards(deg: f64, r: f64) -> (f64, f64) {
    let a = deg.to_radians();
    (r * a.sin(), r * a.cos())
}

/// Draws [`footprint`] on `root`.
pub fn draw_footprint<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fp: &Footprint,
) -> Result<Layout, String> {
    let (w, h) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(h.min(w));
    let (head, body) = left.split_vertically(32);
    head.draw(&Text::new(fp.title.to_string(), (15, 8), font(18))).map_err(err)?;
    let reach = fp
        .track
        .iter()
        .map(|&(x, y)| x.hypot(y))
        .filter(|r| r.is_finite())
        .fold(fp.radius_m, f64::max);
    let lim = reach * 1.12;
    // equal scales: the half-range in x is that in y times the plot area's aspect
    let (margin, x_area, y_area) = (12u32, 45u32, 62u32);
    let (bw, bh) = body.dim_in_pixel();
    let pw = f64::from(bw.saturating_sub(2 * margin + y_area).max(1));
    let ph = f64::from(bh.saturating_sub(2 * margin + x_area).max(1));
    let xlim = lim * pw / ph;
    let mut chart = ChartBuilder::on(&body)
        .margin(margin)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(-xlim..xlim, -lim..lim)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc("east of the set point (m)")
        .y_desc("north of the set point (m)")
        .label_style(font(14))
        .x_label_formatter(&super::tick)
        .y_label_formatter(&super::tick)
        .draw()
        .map_err(err)?;
    let plot = PixelRect::of_chart(&chart);
    let bounds = (-xlim, xlim, -lim, lim);
    let grey = RGBColor(110, 110, 110);
    // the heading criterion: rays at the reference ± the criterion
    for side in [-1.0, 1.0] {
        let ray = vec![
            (0.0, 0.0),
            towards(fp.heading_ref_deg + side * fp.heading_criterion_deg, fp.radius_m),
        ];
        chart
            .draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                ray,
                6,
                4,
                grey.stroke_width(1),
            )))
            .map_err(err)?;
    }
    let (e_lo, e_hi) = fp.heading_error_range_deg;
    if e_lo.is_finite() && e_hi.is_finite() {
        let mut wedge = vec![(0.0, 0.0)];
        let n = 24;
        for k in 0..=n {
            let e = e_lo + (e_hi - e_lo) * f64::from(k) / f64::from(n);
            wedge.push(towards(fp.heading_ref_deg + e, fp.radius_m * 0.9));
        }
        chart
            .draw_series(std::iter::once(Polygon::new(wedge, series_colour(1).mix(0.5).filled())))
            .map_err(err)?;
    }
    // the position criterion
    let circle: Vec<(f64, f64)> =
        (0..=180).map(|i| towards(f64::from(i) * 2.0, fp.radius_m)).collect();
    for line in clipped_polylines(&circle, bounds) {
        chart
            .draw_series(std::iter::once(PathElement::new(line, BLACK.stroke_width(1))))
            .map_err(err)?;
    }
    for line in clipped_polylines(&fp.track, bounds) {
        chart
            .draw_series(std::iter::once(PathElement::new(line, series_colour(0).stroke_width(1))))
            .map_err(err)?;
    }
    for seg in [[(-0.03 * lim, 0.0), (0.03 * lim, 0.0)], [(0.0, -0.03 * lim), (0.0, 0.03 * lim)]] {
        chart
            .draw_series(std::iter::once(PathElement::new(seg.to_vec(), BLACK.stroke_width(1))))
            .map_err(err)?;
    }
    // the legend, beside the plot
    let max_offset =
        fp.track.iter().map(|&(x, y)| x.hypot(y)).filter(|r| r.is_finite()).fold(0.0, f64::max);
    let lines: [(Option<RGBColor>, String); 6] = [
        (Some(series_colour(0)), fp.track_name.to_string()),
        (None, format!("max offset {max_offset:.2} m (of these)")),
        (Some(BLACK), format!("position criterion {:.1} m", fp.radius_m)),
        (Some(series_colour(1)), format!("heading error {e_lo:+.2}° to {e_hi:+.2}°")),
        (
            Some(grey),
            format!(
                "heading {:.0}° ± {:.1}° allowed",
                fp.heading_ref_deg, fp.heading_criterion_deg
            ),
        ),
        (None, "+ set point; north up".to_string()),
    ];
    let mut y = 60;
    for (colour, text) in lines {
        if let Some(c) = colour {
            right.draw(&Rectangle::new([(5, y + 4), (25, y + 12)], c.filled())).map_err(err)?;
        }
        right.draw(&Text::new(text, (32, y), font(13))).map_err(err)?;
        y += 24;
    }
    let (rx, ry) = right.get_base_pixel();
    let (rw, rh) = right.dim_in_pixel();
    let legend = PixelRect { x0: rx, y0: ry, x1: rx + rw as i32 - 1, y1: ry + rh as i32 - 1 };
    Ok(Layout { plot_areas: vec![plot], legends: vec![legend] })
}
