//! Calibrates SysTick against instructions under QEMU `-icount shift=0`: runs loops of known
//! instruction counts and prints the ticks they took over semihosting. Run by `hil firmware
//! perf`; not for a real board.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use firmware::board::active as board;

/// A loop of `4 * n` instructions (subs, nop, nop, bne per iteration) plus a few of call overhead.
#[inline(never)]
fn spin(n: u32) {
    // SAFETY: a register-only countdown loop with no memory access.
    #[allow(unsafe_code)]
    unsafe {
        core::arch::asm!(
            "1:",
            "subs {0}, {0}, #1",
            "nop",
            "nop",
            "bne 1b",
            inout(reg) n => _,
            options(nomem, nostack)
        );
    }
}

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::wfi();
        }
    };
    board::init(cp.SYST);
    for n in [1_000u32, 10_000, 100_000] {
        let t0 = board::systick_now();
        spin(n);
        let t1 = board::systick_now();
        hprintln!("loop {} instructions {} ticks", 4 * n, board::systick_elapsed(t0, t1));
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
