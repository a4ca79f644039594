//! The figure tests: every kind of figure drawn from synthetic data with spikes, gaps and values
//! beyond the drawn ranges into a backend that records each pixel of a data colour and each
//! text, then checked: no data pixel outside the plot areas (or the legends' swatches), and
//! every bar under a label of its category.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};

use super::bars::{draw_bars, draw_histogram};
use super::footprint::draw_footprint;
use super::lines::{clip_segment, draw_grid, envelope};
use super::polar::draw_capability_polar;
use super::*;

/// A backend that keeps the pixels drawn in a data colour ([`SERIES_COLOURS`]) and the texts.
struct Recorder {
    size: (u32, u32),
    /// (x, y, colour index) of every data-coloured pixel drawn.
    data: Vec<(i32, i32, usize)>,
    /// (text, anchor point) of every text drawn.
    texts: Vec<(String, BackendCoord)>,
}

impl DrawingBackend for Recorder {
    type ErrorType = std::io::Error;
    fn get_size(&self) -> (u32, u32) {
        self.size
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<std::io::Error>> {
        Ok(())
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<std::io::Error>> {
        Ok(())
    }
    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> Result<(), DrawingErrorKind<std::io::Error>> {
        let (r, g, b) = c.rgb;
        match SERIES_COLOURS.iter().position(|s| *s == RGBColor(r, g, b)) {
            Some(k) if c.alpha > 0.0 => self.data.push((p.0, p.1, k)),
            _ => {}
        }
        Ok(())
    }
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        _style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<std::io::Error>> {
        self.texts.push((text.to_string(), pos));
        Ok(())
    }
}

/// What a recorder kept: the data pixels, the texts, and the figure's layout.
type Recorded = (Vec<(i32, i32, usize)>, Vec<(String, BackendCoord)>, Layout);

/// Draws with `draw` on a recorder of `size`; returns its pixels, texts and the layout.
fn record(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<Recorder, Shift>) -> Result<Layout, String>,
) -> Recorded {
    ensure_font();
    let rec = std::rc::Rc::new(std::cell::RefCell::new(Recorder {
        size,
        data: Vec::new(),
        texts: Vec::new(),
    }));
    let root: DrawingArea<Recorder, Shift> = DrawingArea::from(&rec);
    root.fill(&WHITE).unwrap();
    let layout = draw(&root).unwrap();
    drop(root);
    let rec = std::rc::Rc::try_unwrap(rec).ok().unwrap().into_inner();
    (rec.data, rec.texts, layout)
}

/// Asserts that every data pixel is in a plot area or a legend, and that each plot area holds
/// some (so that a figure which drew nothing does not pass).
fn assert_inside(what: &str, data: &[(i32, i32, usize)], layout: &Layout) {
    assert!(!layout.plot_areas.is_empty(), "{what}: no plot area");
    let outside: Vec<_> = data
        .iter()
        .filter(|&&(x, y, _)| {
            !layout.plot_areas.iter().chain(&layout.legends).any(|r| r.contains(x, y))
        })
        .collect();
    assert!(
        outside.is_empty(),
        "{what}: {} data pixels outside the plot areas, e.g. {:?}; areas {:?}",
        outside.len(),
        &outside[..outside.len().min(5)],
        layout.plot_areas
    );
    for (k, a) in layout.plot_areas.iter().enumerate() {
        assert!(data.iter().any(|&(x, y, _)| a.contains(x, y)), "{what}: plot area {k} is empty");
    }
}

/// A long record with spikes far beyond its level, a gap, and a step: 11,400 s at 10 Hz.
fn spiky_record() -> Vec<(f64, f64)> {
    (0..114_000)
        .map(|i| {
            let t = f64::from(i) * 0.1;
            let y = match i {
                5_000 => 80.0,
                5_001 => -60.0,
                50_000..=50_100 => f64::NAN,
                113_500 => 40.0,
                _ => {
                    0.3 * (0.7 * t).sin()
                        + 0.2 * (3.1 * t).sin()
                        + if t > 8000.0 { 1.0 } else { 0.0 }
                }
            };
            (t, y)
        })
        .collect()
}

#[test]
fn line_panels_keep_every_data_pixel_in_their_plot_areas() {
    let rec = spiky_record();
    let positive: Vec<(f64, f64)> = rec.iter().map(|&(t, y)| (t, y.abs() + 1e-3)).collect();
    let sparse: Vec<(f64, f64)> =
        (0..30).map(|i| (f64::from(i), if i == 12 { 1e3 } else { f64::from(i % 5) })).collect();
    let series = |name, points: &Vec<(f64, f64)>| Series { name, points: points.clone() };
    let panels = vec![
        Panel::new("whole record", "t (s)", "m", vec![series("a", &rec), series("b", &positive)]),
        Panel::new("statistics window, clipped", "t (s)", "m", vec![series("a", &rec)])
            .x_range(600.0, 11_400.0)
            .y_range(-0.5, 0.5),
        Panel::new("zoom on the last 600 s", "t (s)", "m", vec![series("a", &rec)])
            .x_range(10_800.0, 11_400.0),
        Panel::new("log axis", "t (s)", "m", vec![series("b", &positive)]).log_y(),
        Panel::new(
            "sparse, clipped in y, with a title long enough to push the legend under it",
            "x",
            "y",
            vec![series("sparse one", &sparse), series("sparse two", &sparse)],
        )
        .y_range(0.5, 3.5),
        Panel::new("sparse, x range inside the data", "x", "y", vec![series("s", &sparse)])
            .x_range(5.0, 20.0),
    ];
    let (data, _, layout) = record((1000, 1050), |root| draw_grid(root, &panels, 2));
    assert_eq!(layout.plot_areas.len(), panels.len());
    assert_inside("line panels", &data, &layout);
}

#[test]
fn the_envelope_keeps_every_spike_and_joins_its_columns() {
    let rec = spiky_record();
    let env = envelope(&rec, (0.0, 11_400.0), 900);
    let hi = env.iter().map(|e| e.2).fold(f64::MIN, f64::max);
    let lo = env.iter().map(|e| e.1).fold(f64::MAX, f64::min);
    assert_eq!((lo, hi), (-60.0, 80.0));
    // a continuous record of many points a column has every column, each overlapping the next
    let smooth: Vec<(f64, f64)> = (0..10_000).map(|i| (f64::from(i), f64::from(i).sin())).collect();
    let env = envelope(&smooth, (0.0, 9_999.0), 100);
    assert_eq!(env.len(), 100);
    for w in env.windows(2) {
        assert!(w[1].1 <= w[0].2 && w[0].1 <= w[1].2, "columns {w:?} do not touch");
    }
}

#[test]
fn a_clipped_segment_stays_on_its_line_inside_the_box() {
    let b = (0.0, 10.0, 0.0, 1.0);
    assert_eq!(clip_segment((5.0, 0.5), (6.0, 0.6), b), Some(((5.0, 0.5), (6.0, 0.6))));
    assert_eq!(clip_segment((0.0, 0.0), (10.0, 2.0), b), Some(((0.0, 0.0), (5.0, 1.0))));
    assert_eq!(clip_segment((0.0, 2.0), (10.0, 3.0), b), None);
    assert_eq!(clip_segment((-5.0, 0.5), (-1.0, 0.5), b), None);
}

#[test]
fn every_bar_is_in_its_plot_area_under_the_label_of_its_category() {
    let cats: Vec<String> = ["0°", "45°", "90°", "135°", "180°"].map(String::from).to_vec();
    let series = [
        ("bow entry", vec![1.0, 2.5, 40.0, 0.2, 3.0]),
        ("stern entry", vec![1.5, f64::NAN, 0.7, 2.0, 0.05]),
        ("third", vec![0.4, 0.8, 1.2, 1.6, 2.0]),
    ];
    let (data, texts, layout) = record((800, 450), |root| {
        draw_bars(root, "a title", "wave heading β", "m", &cats, &series)
    });
    assert_inside("bars", &data, &layout);
    let plot = layout.plot_areas[0];
    // each category's label once, under the plot area
    let labels: Vec<(usize, i32)> = cats
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let at: Vec<_> = texts.iter().filter(|t| &t.0 == c).collect();
            assert_eq!(at.len(), 1, "label {c}: {at:?}");
            assert!(at[0].1.1 > plot.y1, "label {c} is not under the plot area");
            (i, at[0].1.0)
        })
        .collect();
    // the bars: runs of columns of one colour inside the plot area
    let slot = f64::from(plot.x1 - plot.x0) / cats.len() as f64;
    let mut bars_seen = 0;
    for (k, (_, values)) in series.iter().enumerate() {
        let mut cols: Vec<i32> =
            data.iter().filter(|&&(x, y, c)| c == k && plot.contains(x, y)).map(|p| p.0).collect();
        cols.sort_unstable();
        cols.dedup();
        let mut runs: Vec<(i32, i32)> = Vec::new();
        for x in cols {
            match runs.last_mut() {
                Some(r) if r.1 + 1 == x => r.1 = x,
                _ => runs.push((x, x)),
            }
        }
        let expected = values.iter().filter(|v| v.is_finite()).count();
        assert_eq!(runs.len(), expected, "series {k}: bars {runs:?}");
        for (a, b) in runs {
            let centre = f64::from(a + b) / 2.0;
            let (i, lx) = *labels
                .iter()
                .min_by(|p, q| {
                    (f64::from(p.1) - centre).abs().total_cmp(&(f64::from(q.1) - centre).abs())
                })
                .unwrap();
            assert!(
                (f64::from(lx) - centre).abs() < slot / 2.0,
                "bar {a}..{b} of series {k} is {} px from the nearest label ({})",
                (f64::from(lx) - centre).abs(),
                cats[i]
            );
            bars_seen += 1;
        }
    }
    assert_eq!(bars_seen, 14);
    assert!(texts.iter().any(|t| t.0 == "n/a"), "the missing value is not marked");
}

#[test]
fn polar_plots_keep_their_data_in_the_polar_area_and_the_legend_outside_it() {
    let markers: Vec<(f64, f64)> =
        [0.0, 45.0, 90.0, 135.0, 180.0].iter().map(|&a| (a, 0.2 + a / 400.0)).collect();
    let full: Vec<(f64, f64)> =
        (0..36).map(|i| (f64::from(i) * 10.0, 20.0 + f64::from(i % 7))).collect();
    let rings = [
        Ring {
            name: "computed headings",
            points: markers.clone(),
            joined: false,
            dashed: false,
            spread: vec![],
            colour: 0,
        },
        Ring {
            name: "all round",
            points: full.clone(),
            joined: true,
            dashed: false,
            spread: vec![(30.0, 15.0, 27.0)],
            colour: 1,
        },
        Ring {
            name: "failure",
            points: full.iter().map(|p| (p.0, p.1 * 0.5)).collect(),
            joined: true,
            dashed: true,
            spread: vec![],
            colour: 2,
        },
    ];
    let outline = [(-0.1, -0.3), (0.1, -0.3), (0.1, 0.3), (-0.1, 0.3)];
    for (what, rs) in [("markers alone", &rings[..1]), ("capability", &rings[..])] {
        let (data, _, layout) = record((1160, 820), |root| {
            draw_capability_polar(root, "t", "m", "convention", rs, &outline)
        });
        assert_inside(what, &data, &layout);
        assert!(!layout.legends[0].overlaps(&layout.plot_areas[0]), "{what}: legend on the data");
    }
}

#[test]
fn the_footprint_keeps_its_track_in_the_plot() {
    let track: Vec<(f64, f64)> = (0..20_000)
        .map(|i| {
            let t = f64::from(i) * 0.1;
            if i == 7_000 {
                (9.0, -12.0)
            } else {
                (0.8 * (0.05 * t).sin(), 0.5 * (0.031 * t).cos())
            }
        })
        .collect();
    let fp = Footprint {
        title: "footprint",
        track_name: "t ≥ 600 s",
        track,
        radius_m: 5.0,
        heading_ref_deg: 90.0,
        heading_criterion_deg: 3.0,
        heading_error_range_deg: (-0.4, 0.6),
    };
    let (data, _, layout) = record((1060, 800), |root| draw_footprint(root, &fp));
    assert_inside("footprint", &data, &layout);
    assert!(!layout.legends[0].overlaps(&layout.plot_areas[0]));
}

#[test]
fn the_histogram_keeps_its_bins_in_the_plot() {
    let bins = [(10.0, 1), (12.0, 5000), (14.0, 30), (40.0, 1)];
    let (data, _, layout) =
        record((900, 500), |root| draw_histogram(root, "latency", "µs", 2.0, &bins));
    assert_inside("histogram", &data, &layout);
}

#[test]
fn draws_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.png");
    let panel = Panel::new(
        "offset",
        "t (s)",
        "m",
        vec![
            Series {
                name: "a",
                points: (0..100).map(|i| (f64::from(i), f64::from(i).sin())).collect(),
            },
            Series { name: "b", points: vec![] },
        ],
    );
    line_panels(&p, &[panel], 400, 300).unwrap();
    assert_eq!(&std::fs::read(&p).unwrap()[1..4], b"PNG");
}
