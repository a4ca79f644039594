//! What a run prints when it ends: the toy run's frame counts, the DP run's statistics.

use crate::cli::error::CliError;
use crate::engine::run::RunSummary;

/// Prints the toy run's counts and digest.
pub fn print_summary(s: &RunSummary) {
    println!("end tick          {} µs", s.end_us);
    println!("controller steps  {}", s.controller_steps);
    println!("frames in/out     {} / {}", s.frames_to_controller, s.frames_to_plant);
    println!(
        "decode errors     controller {}, plant {}",
        s.decode_errors_at_controller, s.decode_errors_at_plant
    );
    println!("sensor link       {:?}", s.sensor_link);
    println!("command link      {:?}", s.command_link);
    println!("digest            {:#018x}", s.digest);
}

/// The statistics lines of a run that did not diverge.
fn print_stats(
    st: &crate::results::metrics::StatsSummary,
    point: &crate::dp::plant_side::ResolvedPoint,
) {
    println!("offset          max {:.3} m   rms {:.3} m", st.max_offset_m, st.rms_offset_m);
    println!(
        "  low / wave fr. max {:.3} / {:.3} m   rms {:.3} / {:.3} m",
        st.max_lf_offset_m, st.max_wf_offset_m, st.rms_lf_offset_m, st.rms_wf_offset_m
    );
    println!(
        "heading error   max {:.3}°   rms {:.3}°",
        st.max_heading_error_deg, st.rms_heading_error_deg
    );
    println!(
        "acceleration    surge {:.3}  sway {:.3}  heave {:.3} m/s² (max, CoG)",
        st.max_surge_acc_ms2, st.max_sway_acc_ms2, st.max_heave_acc_ms2
    );
    let r = point.from_cog_m;
    println!(
        "  felt at {}    surge {:.3}  sway {:.3}  heave {:.3} m/s² (max, gravity included; {:.1}, {:.1}, {:.1} m from the CoG)",
        point.source,
        st.max_point_surge_acc_ms2,
        st.max_point_sway_acc_ms2,
        st.max_point_heave_acc_ms2,
        r[0],
        r[1],
        r[2]
    );
    println!("roll / pitch    {:.3}° / {:.3}° (max)", st.max_roll_deg, st.max_pitch_deg);
    if let (Some(m), Some(r)) = (st.max_path_error_m, st.rms_path_error_m) {
        println!("path error      max {m:.3} m   rms {r:.3} m (against the ideal path)");
    }
    if let (Some(m), Some(r)) = (st.max_model_path_error_m, st.rms_model_path_error_m) {
        println!("                max {m:.3} m   rms {r:.3} m (against the reference model)");
    }
    let [x, y, n] = st.max_abs_tau;
    print!(
        "tau demanded    max X {:.2} MN  Y {:.2} MN  N {:.1} MN·m",
        x * 1e-6,
        y * 1e-6,
        n * 1e-6
    );
    match st.tau_above_installed_fraction {
        Some(f) => println!(
            "; |(X, Y)| above the installed {:.2} MN {:.1} % of the time",
            st.installed_thrust_n * 1e-6,
            100.0 * f
        ),
        None => println!(),
    }
    if let Some(u) = st.max_thrust_utilisation {
        println!("thrust          max utilisation {:.1} %", 100.0 * u);
    }
}

/// Prints a DP run's summary to stdout and says how the command ends: a stopped run ends with
/// the signal's code (130, 143), a run with problems other than a loss of position with 1, a
/// failed verdict with 3 when `fail_on_loss`, else 0.
pub fn print_run_summary(
    summary: &crate::studies::run::RunSummaryFile,
    out: Option<&std::path::Path>,
    fail_on_loss: bool,
) -> Result<(), CliError> {
    let s = summary;
    let st = &s.stats;
    println!(
        "{} {} β = {}° Hs = {} m Tp = {} s, {} s simulated",
        s.preset, s.controller, s.heading_deg, s.hs_m, s.tp_s, s.duration_s
    );
    if st.diverged {
        println!(
            "statistics      none: the plant diverged at t = {:.1} s",
            s.diverged_at_s.unwrap_or(f64::NAN)
        );
    } else {
        print_stats(st, &s.measurement_point);
    }
    for e in &st.exceedances {
        println!("LIMIT EXCEEDED  {e}");
    }
    for al in &s.alarms {
        println!("alarm           {} from t = {:.1} s", al.alarm, al.first_t_s);
    }
    let lost = |d: &crate::results::metrics::DirectionDrops| {
        format!("{} (random {}, burst {}, link-loss {})", d.total, d.random, d.burst, d.link_loss)
    };
    let fd = &s.frames_dropped;
    if fd.plant_to_controller.total + fd.controller_to_plant.total > 0 {
        println!(
            "frames lost     plant→controller {}; controller→plant {}",
            lost(&fd.plant_to_controller),
            lost(&fd.controller_to_plant)
        );
    }
    for p in &s.problems {
        println!("problem         {p}");
    }
    for w in &s.warnings {
        println!("warning         {w}");
    }
    if let Some(rt) = &s.realtime {
        let f = |t: &Option<crate::studies::run_realtime::TimingFile>| {
            t.as_ref().map_or("-".to_string(), |t| {
                format!("p50 {:.0} µs  p99 {:.0} µs  max {:.0} µs", t.p50_us, t.p99_us, t.max_us)
            })
        };
        match &rt.latency {
            Some(l) => println!(
                "latency         p50 {:.0} µs  p90 {:.0} µs  p99 {:.0} µs  p99.9 {:.0} µs  max \
                 {:.0} µs (sample → command applied; phase {} ms)",
                l.p50_us, l.p90_us, l.p99_us, l.p999_us, l.max_us, rt.controller_phase_ms
            ),
            None => println!("latency         no sample answered"),
        }
        println!(
            "answered        {} of {} samples",
            rt.latency.as_ref().map_or(0, |l| l.count),
            rt.samples
        );
        println!("period jitter   {}", f(&rt.controller_jitter));
        println!("compute         {}", f(&rt.controller_compute));
        if let Some(fw) = &rt.firmware_step {
            println!(
                "firmware step   p50 {:.0}  p99 {:.0}  max {:.0} instructions = {:.1} / {:.1} / {:.1} \
                 µs at {:.0} MHz; {} of {} steps answered later than the chip would have; UART \
                 {:.0} + {:.0} B a step ({:.1} ms at 115,200 baud)",
                fw.instructions_p50,
                fw.instructions_p99,
                fw.instructions_max,
                fw.chip_p50_us,
                fw.chip_p99_us,
                fw.chip_max_us,
                fw.chip_hz / 1e6,
                fw.emulation_late,
                fw.steps,
                fw.uart_bytes_in_per_step,
                fw.uart_bytes_out_per_step,
                fw.serial_115200_ms
            );
        }
        println!("deadline misses {}", rt.deadline_misses);
        let c = &rt.conditions;
        let show = |t: &crate::results::timing::ThreadFile| {
            let prio = if t.priority > 0 { format!(" {}", t.priority) } else { String::new() };
            let locked = if t.memory_locked { ", memory locked" } else { "" };
            format!("{}{prio}, CPUs {:?}{locked}", t.policy, t.cpus)
        };
        println!("plant loop      {}", show(&c.plant));
        if let Some(t) = &c.controller {
            println!("controller loop {}", show(t));
        }
        println!(
            "machine         {}, kernel {}, load average {:.2} {:.2} {:.2} at the start",
            c.cpu_model, c.kernel, c.load_average[0], c.load_average[1], c.load_average[2]
        );
    }
    let digest = match s.realtime {
        None => format!("digest {}", s.digest),
        // The digest of this run's controller boundary, what its `--record` log holds: another
        // real-time run repeats it only if every frame made the same controller period.
        Some(_) => format!("digest {} (of this real-time run's frames)", s.digest),
    };
    println!(
        "steps {}  wall {:.2} s  ×{:.0} real time  {digest}",
        s.steps, s.wall_time_s, s.realtime_factor
    );
    let v = &s.verdict;
    println!("verdict         {}: {}", if v.pass { "PASS" } else { "FAIL" }, v.reason);
    if let Some(dir) = out {
        println!("results in {}", dir.display());
    }
    if let Some(t) = s.stopped_at_s {
        let kept = match out {
            Some(dir) => format!(
                "the partial run (to t = {t:.1} s) is in {} (summary.json with \"completed\": \
                 false)",
                dir.display()
            ),
            None => format!("the run ended at t = {t:.1} s (no --out: nothing written)"),
        };
        return Err(CliError::stopped(kept));
    }
    let loss = crate::results::verdict::LOSS_OF_POSITION;
    if s.problems.iter().any(|p| !p.starts_with(loss)) {
        return Err(CliError::failed("the run had problems (listed above)".to_string()));
    }
    if fail_on_loss && !v.pass {
        return Err(CliError {
            code: 3,
            message: format!("the verdict failed (--fail-on-loss): {}", v.reason),
        });
    }
    Ok(())
}
