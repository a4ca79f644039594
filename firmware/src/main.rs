//! The firmware binary: handshake, then one controller step per step trigger from the host
//! (see [`firmware::app`]), over UART0.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::entry;
use firmware::app::App;
use firmware::board::active as board;
use firmware::link::{Link, send_blocking};
use protocol::{ActuatorCommand, StepTime, ToPlant, alarm, status};

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else { fail_safe(alarm::INTERNAL_FAULT) };
    // A configuration that fails its own check is a build defect: refuse to run DP with it.
    let Ok(mut app) = App::new() else { fail_safe(alarm::INTERNAL_FAULT) };
    board::init(cp.SYST);
    let mut link = Link::new();
    loop {
        match link.poll() {
            Some(Ok(msg)) => {
                if let Some(now_us) = app.on_message(msg, &mut link) {
                    // The step's own time, from its trigger to its command queued on the UART,
                    // follows the command: under QEMU's -icount it counts instructions, which is
                    // what a real-time run shows as this computer's compute time.
                    let start = board::systick_now();
                    app.step(now_us, &mut link);
                    let clock_ticks = board::systick_elapsed(start, board::systick_now());
                    link.send(&ToPlant::StepTime(StepTime { tick_us: now_us, clock_ticks }));
                }
            }
            // Bad frames are counted by the link; the controller's input checks see the gap.
            Some(Err(_)) => {}
            None => board::idle(),
        }
    }
}

/// Sends the declared fail-safe command (zero thrust, thrusters left at their azimuth, see
/// `protocol::status::FAIL_SAFE`) and halts with interrupts off.
fn fail_safe(alarms: u32) -> ! {
    cortex_m::interrupt::disable();
    send_blocking(&ToPlant::Command(ActuatorCommand {
        seq: u32::MAX,
        tick_us: 0,
        answers_seq: 0,
        tau: [0.0; 3],
        thrusters: heapless::Vec::new(),
        status: status::FAIL_SAFE,
        alarms,
        post_failure_utilisation: heapless::Vec::new(),
    }));
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    fail_safe(alarm::INTERNAL_FAULT)
}
