//! The figures of one run: offset and heading error, demanded force and thrust, motions, the
//! footprint and the spectra. The time histories show the statistics window (the
//! initialisation left out, its start-up transient would set the scales) beside a zoom on its
//! last [`ZOOM_S`] seconds; a run no longer than its initialisation shows all of it.

use std::path::Path;

use crate::dp::plant_side::DpPlant;
use crate::results::metrics::Sample;
use crate::results::plots::{Footprint, Panel, PlotError, Series, footprint, line_grid};
use crate::results::spectra::{SpectrumError, welch};
use crate::results::verdict::Criterion;

/// The figures' file names: offset and heading error; demanded force and thrust; roll, pitch,
/// heave and position; the footprint; the spectra.
pub const RUN_PLOTS: [&str; 5] =
    ["offset.png", "thrust.png", "motions.png", "footprint.png", "spectra.png"];

/// The length of the zoom panels: the last this many seconds of the run (s).
pub const ZOOM_S: f64 = 600.0;

/// The time windows of a run's histories: the statistics window and the zoom on its end, with
/// the words their titles carry.
struct Windows {
    from_s: f64,
    to_s: f64,
    zoom_from_s: f64,
    whole: String,
    zoom: String,
}

impl Windows {
    fn of(samples: &[Sample], statistics_from_s: f64) -> Windows {
        let first = samples.first().map_or(0.0, |s| s.t_s);
        let to_s = samples.last().map_or(1.0, |s| s.t_s);
        let from_s = if statistics_from_s < to_s { statistics_from_s.max(first) } else { first };
        let zoom_from_s = (to_s - ZOOM_S).max(from_s);
        let whole = if from_s > first {
            format!("t ≥ {from_s:.0} s (initialisation left out)")
        } else {
            "whole run".to_string()
        };
        let zoom = format!("last {:.0} s", to_s - zoom_from_s);
        Windows { from_s, to_s, zoom_from_s, whole, zoom }
    }
}

/// Draws the figures of what `plant` ran into `dir`; `criterion` is the verdict's, drawn on the
/// footprint.
pub fn draw_run_plots(dir: &Path, plant: &DpPlant, criterion: &Criterion) -> Result<(), PlotError> {
    let s = &plant.samples;
    let w = Windows::of(s, plant.scenario().statistics_from_s());
    let pts = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        s.iter().map(|x| (x.t_s, f(x))).collect()
    };
    // (title, y label, series) drawn over the window and again over the zoom, side by side
    type Quantity<'a> = (&'a str, &'a str, Vec<(&'a str, Vec<(f64, f64)>)>);
    let pairs = |qs: &[Quantity]| -> Vec<String> {
        qs.iter()
            .flat_map(|q| [format!("{}, {}", q.0, w.whole), format!("{}, {}", q.0, w.zoom)])
            .collect()
    };
    let draw_pairs = |file: &str, qs: &[Quantity], titles: &[String], height: u32| {
        let panels: Vec<Panel> = qs
            .iter()
            .zip(titles.chunks(2))
            .flat_map(|(q, t)| {
                let series =
                    || q.2.iter().map(|(name, p)| Series { name, points: p.clone() }).collect();
                [
                    Panel::new(&t[0], "t (s)", q.1, series()).x_range(w.from_s, w.to_s),
                    Panel::new(&t[1], "t (s)", q.1, series()).x_range(w.zoom_from_s, w.to_s),
                ]
            })
            .collect();
        line_grid(&dir.join(file), &panels, 2, 1500, height)
    };
    let offset: [Quantity; 2] = [
        (
            "Offset radius from the reference",
            "offset (m)",
            vec![("offset", pts(&|x| x.offset_m()))],
        ),
        (
            "Heading error",
            "heading error (deg)",
            vec![("heading error", pts(&|x| x.heading_error_rad().to_degrees()))],
        ),
    ];
    draw_pairs(RUN_PLOTS[0], &offset, &pairs(&offset), 330)?;
    draw_thrust(dir, s, &w)?;
    // one quantity a panel: two bands of a long record in one panel hide each other
    let motions: [Quantity; 5] = [
        ("Roll", "roll (deg)", vec![("roll", pts(&|x| x.eta[3].to_degrees()))]),
        ("Pitch", "pitch (deg)", vec![("pitch", pts(&|x| x.eta[4].to_degrees()))]),
        ("Heave (down) of the CoG", "heave (m)", vec![("heave", pts(&|x| x.eta[2]))]),
        ("North position of the CoG", "north (m)", vec![("north", pts(&|x| x.eta[0]))]),
        ("East position of the CoG", "east (m)", vec![("east", pts(&|x| x.eta[1]))]),
    ];
    draw_pairs(RUN_PLOTS[2], &motions, &pairs(&motions), 260)?;
    draw_footprint(dir, s, &w, criterion)?;
    draw_spectra(dir, plant, &w)
}

/// The segment length of the spectra (s): resolves 2π / 512 ≈ 0.012 rad/s, narrower than a
/// JONSWAP peak (Tp of 5 to 10 s), with some 40 segments averaged in a 3 h window.
const SPECTRUM_SEGMENT_S: f64 = 512.0;

/// The highest frequency the spectra show (rad/s): past the wave components (2 rad/s).
const SPECTRUM_OMEGA_MAX: f64 = 2.5;

/// A spectrum panel: ω up to [`SPECTRUM_OMEGA_MAX`], a log axis five decades down from the
/// highest density (a record's noise floor far below would set the scale otherwise).
fn spectrum_panel(p: Panel<'_>) -> Panel<'_> {
    let top = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let p = p.x_range(0.0, SPECTRUM_OMEGA_MAX).log_y();
    if top > 0.0 { p.y_range(top * 1e-5, top * 2.0) } else { p }
}

/// Seven spectra, each (ω, S).
type Spectra = [Vec<(f64, f64)>; 7];

/// The spectra of [`draw_spectra`], each (ω, S) up to [`SPECTRUM_OMEGA_MAX`]: the wave
/// elevation, surge, sway, yaw, τ X, Y, N; and the realised Hs (4√m0).
fn run_spectra(picked: &[(&Sample, f64)]) -> Result<(Spectra, f64), SpectrumError> {
    let dt = match picked {
        [a, b, ..] => b.0.t_s - a.0.t_s,
        _ => 1.0,
    };
    let body = |s: &Sample| {
        let (dn, de) = (s.eta[0] - s.reference[0], s.eta[1] - s.reference[1]);
        let (sn, cs) = s.eta[5].sin_cos();
        (cs * dn + sn * de, -sn * dn + cs * de)
    };
    type Pick<'a> = (&'a str, &'a dyn Fn(&Sample, f64) -> f64);
    let picks: [Pick; 7] = [
        ("wave elevation", &|_, z| z),
        ("surge", &|s, _| body(s).0),
        ("sway", &|s, _| body(s).1),
        ("yaw", &|s, _| s.heading_error_rad().to_degrees()),
        ("tau X", &|s, _| s.tau[0] * 1e-6),
        ("tau Y", &|s, _| s.tau[1] * 1e-6),
        ("tau N", &|s, _| s.tau[2] * 1e-6),
    ];
    let mut out: Spectra = Default::default();
    let mut hs = 0.0;
    for (k, (what, f)) in picks.iter().enumerate() {
        let x: Vec<f64> = picked.iter().map(|&(s, z)| f(s, z)).collect();
        let sp = welch(what, &x, dt, SPECTRUM_SEGMENT_S)?;
        if k == 0 {
            hs = 4.0 * sp.variance().sqrt();
        }
        out[k] = sp
            .omega
            .into_iter()
            .zip(sp.density)
            .filter(|p| p.0 > 0.0 && p.0 <= SPECTRUM_OMEGA_MAX)
            .collect();
    }
    Ok((out, hs))
}

/// `spectra.png`: Welch spectra over the statistics window of the realised wave elevation
/// against the JONSWAP target, of the motions in surge, sway and yaw (the position error in
/// body axes and the heading error), and of the demanded τ. A window too short for a spectrum,
/// or a record that is not finite (a diverged plant), gives one empty panel saying so.
fn draw_spectra(dir: &Path, plant: &DpPlant, w: &Windows) -> Result<(), PlotError> {
    let picked: Vec<(&Sample, f64)> = plant
        .samples
        .iter()
        .zip(plant.wave_elevation_m.iter().copied())
        .filter(|(x, _)| x.t_s >= w.from_s)
        .collect();
    let file = dir.join(RUN_PLOTS[4]);
    let ([wave, surge, sway, yaw, tx, ty, tn], hs) = match run_spectra(&picked) {
        Ok(r) => r,
        Err(e) => {
            let title = format!("No spectra of this run: {e}");
            return line_grid(&file, &[Panel::new(&title, "ω (rad/s)", "S", vec![])], 1, 1500, 330);
        }
    };
    let env = &plant.scenario().environment;
    let target: Vec<(f64, f64)> = (1..=250)
        .map(|k| {
            let om = f64::from(k) * SPECTRUM_OMEGA_MAX / 250.0;
            (om, plant::env::waves::jonswap(om, env.hs_m, env.tp_s, env.gamma))
        })
        .collect();
    let t_wave = format!(
        "Wave elevation at the hull's reference point: Hs {hs:.2} m realised (4√m0), {:.2} m \
         target",
        env.hs_m
    );
    let t_motion = format!("Surge and sway (position error, body axes), {}", w.whole);
    let t_yaw = format!("Yaw (heading error), {}", w.whole);
    let t_force = format!("Demanded force X, Y, {}", w.whole);
    let t_moment = format!("Demanded moment N, {}", w.whole);
    let x_label = "ω (rad/s)";
    let one = |name, points| vec![Series { name, points }];
    let two = |a, pa, b, pb| vec![Series { name: a, points: pa }, Series { name: b, points: pb }];
    let panels = [
        Panel::new(
            &t_wave,
            x_label,
            "S (m²·s/rad)",
            two("realised (Welch)", wave, "JONSWAP target", target),
        ),
        Panel::new(&t_motion, x_label, "S (m²·s/rad)", two("surge", surge, "sway", sway)),
        Panel::new(&t_yaw, x_label, "S (deg²·s/rad)", one("yaw", yaw)),
        Panel::new(&t_force, x_label, "S (MN²·s/rad)", two("X", tx, "Y", ty)),
        Panel::new(&t_moment, x_label, "S ((MN·m)²·s/rad)", one("N", tn)),
    ]
    .map(spectrum_panel);
    line_grid(&file, &panels, 2, 1500, 330)
}

/// `thrust.png`: the demanded generalised force, one panel per component, and the delivered
/// thrust, one panel per thruster, over the statistics window.
fn draw_thrust(dir: &Path, s: &[Sample], w: &Windows) -> Result<(), PlotError> {
    let pts = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        s.iter().map(|x| (x.t_s, f(x))).collect()
    };
    let n_thr = s.iter().map(|x| x.thrusters.len()).max().unwrap_or(0);
    let mut titles: Vec<String> = ["X (surge)", "Y (sway)", "N (yaw)"]
        .iter()
        .map(|c| format!("Demanded force {c}, {}", w.whole))
        .collect();
    titles.extend((1..=n_thr).map(|k| format!("Thruster {k}, delivered thrust, {}", w.whole)));
    let tau = |k: usize| pts(&|x: &Sample| x.tau[k] * 1e-6);
    let mut panels = vec![
        Panel::new(&titles[0], "t (s)", "X (MN)", vec![Series { name: "X", points: tau(0) }]),
        Panel::new(&titles[1], "t (s)", "Y (MN)", vec![Series { name: "Y", points: tau(1) }]),
        Panel::new(&titles[2], "t (s)", "N (MN·m)", vec![Series { name: "N", points: tau(2) }]),
    ];
    for k in 0..n_thr {
        let delivered =
            pts(&|x: &Sample| x.thrusters.get(k).map_or(f64::NAN, |t| t.thrust_n * 1e-3));
        panels.push(Panel::new(
            &titles[3 + k],
            "t (s)",
            "thrust (kN)",
            vec![Series { name: "delivered", points: delivered }],
        ));
    }
    let panels: Vec<Panel> = panels.into_iter().map(|p| p.x_range(w.from_s, w.to_s)).collect();
    line_grid(&dir.join(RUN_PLOTS[1]), &panels, 3, 1500, 260)
}

/// `footprint.png`: the track of the CoG about the set point over the statistics window, with
/// the verdict's position and heading criterion.
fn draw_footprint(dir: &Path, s: &[Sample], w: &Windows, c: &Criterion) -> Result<(), PlotError> {
    let window: Vec<&Sample> = s.iter().filter(|x| x.t_s >= w.from_s).collect();
    let errors = window.iter().map(|x| x.heading_error_rad().to_degrees());
    let lo = errors.clone().fold(f64::INFINITY, f64::min);
    let hi = errors.fold(f64::NEG_INFINITY, f64::max);
    let title = format!("Footprint about the set point, {}", w.whole);
    let name = format!("CoG track, {} samples", window.len());
    footprint(
        &dir.join(RUN_PLOTS[3]),
        &Footprint {
            title: &title,
            track_name: &name,
            track: window
                .iter()
                .map(|x| (x.eta[1] - x.reference[1], x.eta[0] - x.reference[0]))
                .collect(),
            radius_m: c.radius_m,
            heading_ref_deg: window.last().map_or(0.0, |x| x.reference[2].to_degrees()),
            heading_criterion_deg: c.heading_deg,
            heading_error_range_deg: (lo, hi),
        },
    )
}

/// The figures of a real-time run: the latency histogram and the period jitter.
pub const TIMING_PLOTS: [&str; 2] = ["latency_histogram.png", "period_jitter.png"];

/// Draws the figures of the real-time measurements `rt` into `dir`: the histogram of the
/// end-to-end latency, and the wake-up lateness of every plant step and (when the controller
/// ran in this process) of every controller period against the ideal grid.
pub fn draw_timing_plots(
    dir: &Path,
    rt: &crate::engine::realtime::RealtimeSummary,
) -> Result<(), PlotError> {
    let latency = crate::results::timing::LatencyFile::of(&rt.latency_values, rt.samples);
    let bins: Vec<(f64, u64)> = latency
        .as_ref()
        .map(|l| l.histogram.bins.iter().map(|b| (b.from_us, b.count)).collect())
        .unwrap_or_default();
    let title = match &latency {
        Some(l) => format!(
            "Latency sample → command applied: {} answered, {} not; phase {} ms",
            l.count,
            l.unanswered,
            rt.controller_phase_us as f64 * 1e-3
        ),
        None => "Latency sample → command applied: no sample answered".into(),
    };
    crate::results::plots::histogram(
        &dir.join(TIMING_PLOTS[0]),
        &title,
        "latency (µs)",
        latency.as_ref().map_or(1.0, |l| l.histogram.bin_width_us),
        &bins,
        (900, 500),
    )?;
    // Lateness (µs of wall time) against the run's time (s) of each wake-up.
    let series = |values: &[std::time::Duration],
                  first_us: u64,
                  every_us: u64|
     -> Vec<(f64, f64)> {
        values
            .iter()
            .enumerate()
            .map(|(k, d)| ((first_us + k as u64 * every_us) as f64 * 1e-6, d.as_secs_f64() * 1e6))
            .collect()
    };
    let mut panels = vec![Panel::new(
        "Plant step wake-up lateness against the ideal grid",
        "t (s of the run)",
        "lateness (µs, wall clock)",
        vec![Series {
            name: "plant step",
            points: series(&rt.plant_wake_values, 0, rt.plant_step_us),
        }],
    )];
    let controller_title = if rt.controller_wake_values.is_empty() {
        "Controller period lateness: in another process (percentiles in summary.json)"
    } else {
        "Controller period wake-up lateness against the ideal grid"
    };
    panels.push(Panel::new(
        controller_title,
        "t (s of the run)",
        "lateness (µs, wall clock)",
        vec![Series {
            name: "controller period",
            points: series(
                &rt.controller_wake_values,
                rt.controller_phase_us,
                rt.controller_period_us,
            ),
        }],
    ));
    crate::results::plots::line_panels(&dir.join(TIMING_PLOTS[1]), &panels, 1000, 350)
}
