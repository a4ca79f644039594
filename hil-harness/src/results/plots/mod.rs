//! PNG figures drawn with `plotters`, with an embedded DejaVu Sans font so that no system fonts
//! are needed (the font and its licence are in `hil-harness/assets/`).
//!
//! `plotters` does not clip a line to a chart's axes: it moves each point beyond them onto the
//! edge, which bends the segment to it (a spike becomes a slope that was never there), and its
//! strokes wider than one pixel are polygons whose mitred joins and ends reach past the axes. So
//! every figure here draws its data already clipped to the plotted ranges, in one-pixel lines:
//! clipped segment by segment (each keeps its slope up to the edge), and a record denser than
//! the plot's pixel columns as its min/max envelope, one vertical stroke per column (see
//! [`lines`]). Each drawing function is
//! generic over the `plotters` backend and returns the pixel rectangles of its plot areas and
//! legends ([`Layout`]), which the figure tests check every data pixel against.
//!
//! - [`lines`]: time histories and curves in stacked or gridded panels.
//! - [`bars`](mod@bars): grouped bar charts with a label under every group, and histograms.
//! - [`polar`](mod@polar): polar plots of values per heading, markers at the computed headings.
//! - [`footprint`](mod@footprint): the north–east track about the set point with the position and heading
//!   criterion.

pub mod bars;
pub mod footprint;
pub mod lines;
pub mod polar;

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontFamily, register_font};

pub use bars::{bars, histogram};
pub use footprint::{Footprint, footprint};
pub use lines::{Panel, Series, line_grid, line_panels};
pub use polar::{PolarSeries, Ring, capability_polar, polar};

const FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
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

/// The embedded font at `px` pixels.
fn font(px: u32) -> FontDesc<'static> {
    (FontFamily::Name(FAMILY), px).into_font()
}

/// An axis tick's text: no trailing zeros, no "-0", powers of ten for the very large or small.
fn tick(v: &f64) -> String {
    let a = v.abs();
    // a tick computed as 0 by sums of steps comes out a few ulp off it
    if a < 1e-12 {
        return "0".to_string();
    }
    if a >= 1e6 || (a > 0.0 && a < 1e-3) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".to_string() } else { s.to_string() }
}

/// A drawing error as text (the backend's error type differs between PNG and the tests).
fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn ensure_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // Registering an embedded, valid font cannot fail except on a corrupt asset, which the
        // tests would show; ignore the Result so plotting never panics.
        let _ = register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// The colours of data series, distinct on white and in print, and used for nothing else (axes,
/// grids and annotations are black or grey), so that a figure's data pixels can be told apart.
pub const SERIES_COLOURS: [RGBColor; 8] = [
    RGBColor(200, 30, 45),
    RGBColor(30, 100, 200),
    RGBColor(40, 150, 60),
    RGBColor(230, 120, 0),
    RGBColor(120, 60, 170),
    RGBColor(0, 160, 170),
    RGBColor(170, 110, 40),
    RGBColor(220, 60, 170),
];

/// The colour of series `i`, repeating after [`SERIES_COLOURS`].
pub fn series_colour(i: usize) -> RGBColor {
    SERIES_COLOURS[i % SERIES_COLOURS.len()]
}

/// A rectangle of pixels, both ends included: `x0..=x1`, `y0..=y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// Left.
    pub x0: i32,
    /// Top.
    pub y0: i32,
    /// Right.
    pub x1: i32,
    /// Bottom.
    pub y1: i32,
}

impl PixelRect {
    /// Whether `(x, y)` is inside.
    pub fn contains(&self, x: i32, y: i32) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    /// Whether the two share a pixel.
    pub fn overlaps(&self, o: &PixelRect) -> bool {
        self.x0 <= o.x1 && o.x0 <= self.x1 && self.y0 <= o.y1 && o.y0 <= self.y1
    }

    /// The plot area of a chart: the pixels its coordinate ranges map onto. `plotters` maps the
    /// upper end of each range to the end of the area's half-open pixel range, so the end pixel
    /// is included.
    fn of_chart<DB: DrawingBackend, X: Ranged, Y: Ranged>(
        chart: &ChartContext<DB, Cartesian2d<X, Y>>,
    ) -> PixelRect {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        PixelRect { x0: xr.start, y0: yr.start, x1: xr.end, y1: yr.end }
    }
}

/// Where a figure put its data: the plot area of every chart and every legend's box.
#[derive(Debug, Clone, Default)]
pub struct Layout {
    /// The plot areas, in which all data is drawn.
    pub plot_areas: Vec<PixelRect>,
    /// The legends (their colour swatches are the only series-coloured pixels outside).
    pub legends: Vec<PixelRect>,
}

/// The width of `text` in `f` on `area` (pixels), estimated from its length if the font
/// cannot say.
pub(super) fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    f: &FontDesc,
) -> i32 {
    area.estimate_text_size(text, &TextStyle::from(f.clone()))
        .map_or(8 * text.len() as i32, |s| s.0 as i32)
}

/// The width of a [`legend_row`] of `entries` (pixels).
fn legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&str, RGBColor)],
) -> i32 {
    entries.iter().map(|(name, _)| text_width(area, name, &font(14)) + 34).sum()
}

/// A legend as one row of (swatch, name) entries ending at `right` on the line at `top`, both
/// in `area`'s own pixels; its box (in the backend's pixels) goes into `layout`.
fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&str, RGBColor)],
    right: i32,
    top: i32,
    layout: &mut Layout,
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let f = font(14);
    let widths: Vec<i32> = entries.iter().map(|(name, _)| text_width(area, name, &f)).collect();
    let total = legend_width(area, entries);
    let mut x = right - total;
    let left = x;
    for ((name, colour), w) in entries.iter().zip(&widths) {
        area.draw(&Rectangle::new([(x, top + 4), (x + 20, top + 12)], colour.filled()))
            .map_err(err)?;
        area.draw(&Text::new(name.to_string(), (x + 25, top), f.clone())).map_err(err)?;
        x += w + 34;
    }
    let (bx, by) = area.get_base_pixel();
    layout.legends.push(PixelRect { x0: bx + left, y0: by + top, x1: bx + x, y1: by + top + 18 });
    Ok(())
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

/// Draws a `size` PNG at `path` with `draw` on a white background, encoded at the best
/// compression with adaptive filters.
fn render_png(
    path: &Path,
    size: (u32, u32),
    draw: impl for<'b> FnOnce(&DrawingArea<BitMapBackend<'b>, Shift>) -> Result<Layout, String>,
) -> Result<(), PlotError> {
    ensure_font();
    let perr = |message: String| PlotError { path: path.display().to_string(), message };
    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(err(e)))?;
        draw(&root).map_err(perr)?;
        root.present().map_err(|e| perr(err(e)))?;
    }
    let tmp = temp_png(path)?;
    {
        let mut enc = png::Encoder::new(tmp.as_file(), size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = enc.write_header().map_err(|e| perr(err(e)))?;
        writer.write_image_data(&rgb).map_err(|e| perr(err(e)))?;
        writer.finish().map_err(|e| perr(err(e)))?;
    }
    persist_png(tmp, path)
}

#[cfg(test)]
mod figure_tests;
