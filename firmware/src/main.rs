//! The firmware binary: handshake, then one controller step per sensor frame (lockstep) or per
//! SysTick period (`timer` feature), over UART0.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::entry;
use firmware::board::active as board;
use firmware::link::{Link, send_blocking};
use protocol::{
    ActuatorCommand, HandshakeResult, Hello, HelloReply, Role, ToController, ToPlant, alarm, status,
};

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        // Taken twice can only mean a reset loop gone wrong: declare the fail-safe.
        fail_safe(alarm::LINK_LOST)
    };
    board::init(cp.SYST, None);
    let mut link = Link::new();
    loop {
        match link.poll() {
            Some(Ok(ToController::Hello(h))) => {
                let check = h.check(Role::Plant);
                link.send(&ToPlant::HelloReply(HelloReply {
                    hello: Hello::new(Role::Controller),
                    result: HandshakeResult::from_check(check),
                    config_digest: 0,
                }));
            }
            Some(Ok(ToController::Heartbeat(hb))) => {
                link.send(&ToPlant::Heartbeat(protocol::Heartbeat {
                    role: Role::Controller,
                    tick_us: hb.tick_us,
                }));
            }
            Some(_) => {}
            None => board::idle(),
        }
    }
}

/// Sends the declared fail-safe command (zero thrust, thrusters left at their azimuth) and halts.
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
    }));
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    fail_safe(alarm::LINK_LOST)
}
