//! The figures of one run: offset and heading error, demanded force and thrust, motions.

use std::path::Path;

use crate::dp::plant_side::DpPlant;
use crate::results::plots::{Panel, PlotError, Series, line_panels};

/// The figures' file names: offset and heading error; demanded force and thrust; roll, pitch,
/// heave and position.
pub const RUN_PLOTS: [&str; 3] = ["offset.png", "thrust.png", "motions.png"];

/// Draws the figures of what `plant` ran into `dir`.
pub fn draw_run_plots(dir: &Path, plant: &DpPlant) -> Result<(), PlotError> {
    let s = &plant.samples;
    let pts = |f: &dyn Fn(&crate::results::metrics::Sample) -> f64| -> Vec<(f64, f64)> {
        s.iter().map(|x| (x.t_s, f(x))).collect()
    };
    line_panels(
        &dir.join(RUN_PLOTS[0]),
        &[
            Panel {
                title: "Offset radius from the reference",
                x_label: "t (s)",
                y_label: "offset (m)",
                series: vec![Series { name: "offset", points: pts(&|x| x.offset_m()) }],
            },
            Panel {
                title: "Heading error",
                x_label: "t (s)",
                y_label: "heading error (deg)",
                series: vec![Series {
                    name: "heading error",
                    points: pts(&|x| x.heading_error_rad().to_degrees()),
                }],
            },
        ],
        1000,
        350,
    )?;
    let n_thr = s.iter().map(|x| x.thrusters.len()).max().unwrap_or(0);
    let names: Vec<String> = (1..=n_thr).map(|k| format!("thruster {k}")).collect();
    let mut thrust_panels = vec![Panel {
        title: "Demanded generalised force",
        x_label: "t (s)",
        y_label: "X, Y (MN); N (100 MN·m)",
        series: vec![
            Series { name: "X", points: pts(&|x| x.tau[0] * 1e-6) },
            Series { name: "Y", points: pts(&|x| x.tau[1] * 1e-6) },
            Series { name: "N", points: pts(&|x| x.tau[2] * 1e-8) },
        ],
    }];
    if n_thr > 0 {
        thrust_panels.push(Panel {
            title: "Delivered thrust per thruster",
            x_label: "t (s)",
            y_label: "thrust (kN)",
            series: names
                .iter()
                .enumerate()
                .map(|(k, name)| Series {
                    name,
                    points: pts(&|x| x.thrusters.get(k).map_or(0.0, |t| t.thrust_n * 1e-3)),
                })
                .collect(),
        });
    }
    line_panels(&dir.join(RUN_PLOTS[1]), &thrust_panels, 1000, 350)?;
    line_panels(
        &dir.join(RUN_PLOTS[2]),
        &[
            Panel {
                title: "Roll and pitch",
                x_label: "t (s)",
                y_label: "angle (deg)",
                series: vec![
                    Series { name: "roll", points: pts(&|x| x.eta[3].to_degrees()) },
                    Series { name: "pitch", points: pts(&|x| x.eta[4].to_degrees()) },
                ],
            },
            Panel {
                title: "Heave (down) of the CoG",
                x_label: "t (s)",
                y_label: "heave (m)",
                series: vec![Series { name: "heave", points: pts(&|x| x.eta[2]) }],
            },
            Panel {
                title: "Horizontal position of the CoG",
                x_label: "t (s)",
                y_label: "m",
                series: vec![
                    Series { name: "north", points: pts(&|x| x.eta[0]) },
                    Series { name: "east", points: pts(&|x| x.eta[1]) },
                ],
            },
        ],
        1000,
        300,
    )?;
    Ok(())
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
    let mut panels = vec![Panel {
        title: "Plant step wake-up lateness against the ideal grid",
        x_label: "t (s of the run)",
        y_label: "lateness (µs, wall clock)",
        series: vec![Series {
            name: "plant step",
            points: series(&rt.plant_wake_values, 0, rt.plant_step_us),
        }],
    }];
    let controller_title = if rt.controller_wake_values.is_empty() {
        "Controller period lateness: in another process (percentiles in summary.json)"
    } else {
        "Controller period wake-up lateness against the ideal grid"
    };
    panels.push(Panel {
        title: controller_title,
        x_label: "t (s of the run)",
        y_label: "lateness (µs, wall clock)",
        series: vec![Series {
            name: "controller period",
            points: series(
                &rt.controller_wake_values,
                rt.controller_phase_us,
                rt.controller_period_us,
            ),
        }],
    });
    line_panels(&dir.join(TIMING_PLOTS[1]), &panels, 1000, 350)
}
