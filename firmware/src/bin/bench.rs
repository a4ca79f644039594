//! Instructions per controller step on the target, for docs/PERFORMANCE.md. Runs the built-in
//! configuration with each law over a synthetic slowly moving barge, times every step with
//! SysTick, prints over semihosting and exits. Run under QEMU with `-icount shift=N`: one
//! SysTick tick is then 40 / 2^N instructions (the calibrate binary checks this), so the
//! counts are exact and repeatable. `hil firmware perf` runs it.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use firmware::board::active as board;
use firmware::vessel;
use protocol::{
    ControlLaw, SensorSample, Setpoint, ThrusterFeedback, ThrusterState, ThrusterStatus,
    ToController, valid,
};

const STEPS: u32 = 2000;

fn halt(code: debug::ExitStatus) -> ! {
    debug::exit(code);
    loop {
        cortex_m::asm::wfi();
    }
}

fn sample(k: u32) -> SensorSample {
    // A 1 m, 120 s surge/sway oscillation and a 1° heading swing: every term of the laws works.
    let t = k as f32 * 0.1;
    let w = 2.0 * core::f32::consts::PI / 120.0;
    SensorSample {
        seq: k,
        tick_us: u64::from(k) * 100_000,
        north_m: libm::sinf(w * t),
        east_m: 0.5 * libm::cosf(w * t),
        down_m: 0.0,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        heading_rad: 0.017 * libm::sinf(0.5 * w * t),
        body_velocity: None,
        yaw_rate_radps: None,
        wind_speed_mps: 15.0,
        wind_from_rad: 1.5,
        valid: valid::POSITION_NE | valid::HEADING | valid::WIND,
    }
}

fn run(name: &str, law: ControlLaw) {
    let mut cfg = vessel::config();
    cfg.law = law;
    let Ok(mut ctl) = cfg.try_build::<f32>() else { halt(debug::EXIT_FAILURE) };
    let sp = ToController::Setpoint(Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: 0.0 });
    let _ = ctl.step(0, &[sp]);
    let (mut total, mut max) = (0u64, 0u32);
    for k in 1..=STEPS {
        let inbox = [ToController::Sensor(sample(k))];
        let t0 = board::systick_now();
        let cmd = ctl.step(u64::from(k) * 100_000, &inbox);
        let t1 = board::systick_now();
        core::hint::black_box(&cmd);
        let d = board::systick_elapsed(t0, t1);
        total += u64::from(d);
        max = max.max(d);
    }
    hprintln!("{} steps {} ticks_total {} ticks_max {}", name, STEPS, total, max);
}

/// The tuned OBRC on the default six azimuths with the default redundancy groups, so that the
/// consequence analysis runs every step. `stern_lost`: the stern pair (group A) tripped and the
/// barge held 30 m off in sway, so that every step saturates and the constrained allocation runs
/// (the worst case of the step); otherwise all six available near the setpoint (the fast path).
/// `barred`: barred zones on four of the six (the stern pair's wash kept off each other, the
/// midship pair clear of the side astern), so that the allocation's second pass runs.
fn run_thrusters(name: &str, stern_lost: bool, barred: bool) {
    let mut cfg = controller::ControllerConfig::with_thrusters(
        vessel::MASS,
        vessel::DAMPING,
        ControlLaw::Obrc,
        controller::default_layout(86.422, 0.0),
    );
    cfg.redundancy_groups = controller::default_groups();
    if barred {
        let deg = core::f64::consts::PI / 180.0;
        let arcs = [[-60.0, 240.0], [-240.0, 60.0], [-90.0, 60.0], [-60.0, 90.0]];
        for (t, [from, to]) in cfg.thrusters.iter_mut().zip(arcs) {
            if let controller::ThrusterKind::Azimuth { arc_rad, .. } = &mut t.kind {
                *arc_rad = Some([from * deg, to * deg]);
            }
        }
    }
    cfg.obrc.stiffness_weight = [0.01, 0.01, 0.008];
    cfg.obrc.rho1_max_per_s = Some(0.05);
    let Ok(mut ctl) = cfg.try_build::<f32>() else { halt(debug::EXIT_FAILURE) };
    let sp = ToController::Setpoint(Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: 0.0 });
    let _ = ctl.step(0, &[sp]);
    let (mut total, mut max, mut saturated) = (0u64, 0u32, 0u32);
    let mut fb = ThrusterFeedback { seq: 0, tick_us: 0, thrusters: heapless::Vec::new() };
    for i in 0..6 {
        let status =
            if stern_lost && i < 2 { ThrusterStatus::Tripped } else { ThrusterStatus::Available };
        let _ = fb.thrusters.push(ThrusterState { thrust_n: 0.0, azimuth_rad: 0.0, status });
    }
    for k in 1..=STEPS {
        let mut s = sample(k);
        if stern_lost {
            s.east_m += 30.0;
        }
        fb.seq = k;
        fb.tick_us = u64::from(k) * 100_000;
        let inbox = [ToController::Sensor(s), ToController::Thrusters(fb.clone())];
        let t0 = board::systick_now();
        let cmd = ctl.step(u64::from(k) * 100_000, &inbox);
        let t1 = board::systick_now();
        saturated += u32::from(cmd.status & protocol::status::SATURATED != 0);
        // The available thrusters report what they were told, so the monitor keeps them.
        for (st, c) in fb.thrusters.iter_mut().zip(cmd.thrusters.iter()) {
            if st.status == ThrusterStatus::Available {
                st.thrust_n = c.thrust_n;
                st.azimuth_rad = c.azimuth_rad;
            }
        }
        core::hint::black_box(&cmd);
        let d = board::systick_elapsed(t0, t1);
        total += u64::from(d);
        max = max.max(d);
    }
    hprintln!(
        "{} steps {} ticks_total {} ticks_max {} saturated {}",
        name,
        STEPS,
        total,
        max,
        saturated
    );
}

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else { halt(debug::EXIT_FAILURE) };
    board::init(cp.SYST);
    run("obrc", ControlLaw::Obrc);
    run("pid", ControlLaw::Pid);
    run_thrusters("obrc_thrusters", false, false);
    run_thrusters("obrc_thrusters_saturated_stern_pair_lost", true, false);
    run_thrusters("obrc_thrusters_saturated_barred_zones", true, true);
    halt(debug::EXIT_SUCCESS)
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    halt(debug::EXIT_FAILURE)
}
