//! QEMU's `mps2-an386`: Cortex-M4 with FPU, CMSDK APB UART0 at 0x4000_4000 on interrupts
//! 0 (RX) and 1 (TX), and the core's SysTick.
//!
//! UART0 is driven by interrupts in both directions: the RX handler moves bytes into a queue the
//! main loop drains; [`write`] queues bytes and pends the TX handler, which feeds the
//! transmitter. Both queues are lock-free single-producer single-consumer rings
//! ([`crate::spsc::ByteQueue`]): each has exactly one writer and one reader context, so neither
//! side takes a lock or a borrow that could fail (no `RefCell`, no panic path in a handler).
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{NVIC, SYST, syst::SystClkSource};

use crate::spsc::ByteQueue;

/// Core clock of the AN386 image (Hz). SysTick counts at this rate on the real board; in QEMU
/// under `-icount shift=0` it advances deterministically with the instruction count.
pub const SYSCLK_HZ: u32 = 25_000_000;

const UART0: usize = 0x4000_4000;
const DATA: usize = 0x000;
const STATE: usize = 0x004;
const CTRL: usize = 0x008;
const INTSTATUS: usize = 0x00C;
const BAUDDIV: usize = 0x010;

const STATE_TXFULL: u32 = 1 << 0;
const STATE_RXFULL: u32 = 1 << 1;
const CTRL_TXEN: u32 = 1 << 0;
const CTRL_RXEN: u32 = 1 << 1;
const CTRL_TXINTEN: u32 = 1 << 2;
const CTRL_RXINTEN: u32 = 1 << 3;
const INT_TX: u32 = 1 << 0;
const INT_RX: u32 = 1 << 1;

/// Bytes buffered in each direction (a power of two). A received frame is at most 263 bytes;
/// three fit.
const QUEUE: usize = 1024;

/// Received bytes: produced only by [`UART0RX`], consumed only by [`read_bytes`] (main loop).
static RX: ByteQueue<QUEUE> = ByteQueue::new();
/// Bytes to send: produced only by [`write`] (main loop), consumed only by [`UART0TX`].
static TX: ByteQueue<QUEUE> = ByteQueue::new();
/// Written only by [`UART0RX`].
static RX_OVERRUN: AtomicU32 = AtomicU32::new(0);

fn read(off: usize) -> u32 {
    // SAFETY: UART0's registers are at fixed, aligned addresses of this board.
    unsafe { core::ptr::read_volatile((UART0 + off) as *const u32) }
}

fn write_reg(off: usize, v: u32) {
    // SAFETY: as in `read`.
    unsafe { core::ptr::write_volatile((UART0 + off) as *mut u32, v) }
}

/// The interrupt lines of the AN386 that the firmware uses.
#[derive(Clone, Copy)]
#[repr(u16)]
enum Irq {
    Uart0Rx = 0,
    Uart0Tx = 1,
}

// SAFETY: the numbers are the AN386's NVIC lines for UART0.
unsafe impl cortex_m::interrupt::InterruptNumber for Irq {
    fn number(self) -> u16 {
        self as u16
    }
}

/// Sets up UART0 (interrupts in both directions) and SysTick as a free-running 24-bit counter
/// (the firmware steps when the host's trigger comes; SysTick only measures).
pub fn init(mut syst: SYST) {
    // 115,200 baud from the 25 MHz APB clock; QEMU ignores the rate but refuses a divider < 16.
    write_reg(BAUDDIV, SYSCLK_HZ / 115_200);
    write_reg(CTRL, CTRL_TXEN | CTRL_RXEN | CTRL_TXINTEN | CTRL_RXINTEN);
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.disable_interrupt();
    syst.clear_current();
    syst.enable_counter();
    // SAFETY: the handlers below only touch the lock-free queues, each in its one role.
    unsafe {
        NVIC::unmask(Irq::Uart0Rx);
        NVIC::unmask(Irq::Uart0Tx);
    }
}

/// The free-running SysTick value (counts down, 24 bits).
pub fn systick_now() -> u32 {
    SYST::get_current()
}

/// Ticks elapsed between two [`systick_now`] readings, allowing one wrap of the 24-bit counter.
pub fn systick_elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00FF_FFFF
}

/// Whether the core runs in thread mode (the main loop), not in an exception handler: the
/// ICSR's VECTACTIVE field is 0.
fn in_thread_mode() -> bool {
    const ICSR: usize = 0xE000_ED04;
    // SAFETY: the SCB's ICSR is a fixed, aligned, always readable core register.
    unsafe { core::ptr::read_volatile(ICSR as *const u32) & 0x1FF == 0 }
}

/// Takes up to `out.len()` received bytes; returns how many. Thread mode (the main loop) is
/// `RX`'s one consumer: called from a handler it takes nothing and returns 0.
pub fn read_bytes(out: &mut [u8]) -> usize {
    if !in_thread_mode() {
        return 0;
    }
    let mut n = 0;
    for slot in out.iter_mut() {
        // SAFETY: thread mode is `RX`'s only consumer (checked above).
        match unsafe { RX.pop() } {
            Some(b) => {
                *slot = b;
                n += 1;
            }
            None => break,
        }
    }
    n
}

/// Whether received bytes are waiting.
pub fn rx_pending() -> bool {
    !RX.is_empty()
}

/// Sleeps until an interrupt unless received bytes are already waiting. Interrupts are masked
/// around the check, so a byte arriving between the check and the sleep still wakes the core.
pub fn idle() {
    cortex_m::interrupt::free(|_| {
        if !rx_pending() {
            cortex_m::asm::wfi();
        }
    });
}

/// Received bytes lost because the queue was full, since start.
pub fn rx_overruns() -> u32 {
    RX_OVERRUN.load(Ordering::Relaxed)
}

/// Queues `bytes` for transmission and pends the TX handler to send them. Returns `false` (and
/// queues nothing) if they do not fit. Thread mode (the main loop) is `TX`'s one producer: called
/// from a handler it queues nothing and returns `false`.
pub fn write(bytes: &[u8]) -> bool {
    if !in_thread_mode() {
        return false;
    }
    // SAFETY: thread mode is `TX`'s only producer (checked above).
    if !unsafe { TX.push_all(bytes) } {
        return false;
    }
    NVIC::pend(Irq::Uart0Tx);
    true
}

/// Feeds the transmitter while it has room. [`UART0TX`] only (the consumer of `TX`).
fn kick() {
    while read(STATE) & STATE_TXFULL == 0 {
        // SAFETY: called only from UART0TX, `TX`'s only consumer.
        match unsafe { TX.pop() } {
            Some(b) => write_reg(DATA, u32::from(b)),
            None => break,
        }
    }
}

/// Writes `bytes` by polling, with interrupts off: for the panic handler only.
pub fn write_blocking(bytes: &[u8]) {
    for &b in bytes {
        while read(STATE) & STATE_TXFULL != 0 {}
        write_reg(DATA, u32::from(b));
    }
}

/// UART0 receive interrupt: move every received byte into the queue.
#[unsafe(no_mangle)]
extern "C" fn UART0RX() {
    write_reg(INTSTATUS, INT_RX);
    while read(STATE) & STATE_RXFULL != 0 {
        let b = (read(DATA) & 0xFF) as u8;
        // SAFETY: this handler is `RX`'s only producer (it does not preempt itself).
        if !unsafe { RX.push(b) } {
            RX_OVERRUN.store(RX_OVERRUN.load(Ordering::Relaxed).wrapping_add(1), Ordering::Relaxed);
        }
    }
}

/// UART0 transmit interrupt: the transmitter has room again, or [`write`] queued bytes.
#[unsafe(no_mangle)]
extern "C" fn UART0TX() {
    write_reg(INTSTATUS, INT_TX);
    kick();
}

/// One entry of the device part of the vector table.
pub union Vector {
    handler: unsafe extern "C" fn(),
    reserved: usize,
}

unsafe extern "C" {
    fn UART1RX();
    fn UART1TX();
    fn UART2RX();
    fn UART2TX();
    fn GPIO0ALL();
    fn GPIO1ALL();
    fn TIMER0();
    fn TIMER1();
    fn DUALTIMER();
    fn SPI0();
    fn UARTOVF();
}

/// The AN386's first 13 interrupt vectors (CMSDK peripherals), placed by cortex-m-rt.
#[unsafe(link_section = ".vector_table.interrupts")]
#[unsafe(no_mangle)]
pub static __INTERRUPTS: [Vector; 13] = [
    Vector { handler: UART0RX },
    Vector { handler: UART0TX },
    Vector { handler: UART1RX },
    Vector { handler: UART1TX },
    Vector { handler: UART2RX },
    Vector { handler: UART2TX },
    Vector { handler: GPIO0ALL },
    Vector { handler: GPIO1ALL },
    Vector { handler: TIMER0 },
    Vector { handler: TIMER1 },
    Vector { handler: DUALTIMER },
    Vector { handler: SPI0 },
    Vector { handler: UARTOVF },
];

/// Silences the "unused" lint for the reserved arm of [`Vector`] on boards without gaps.
pub const VECTOR_RESERVED: Vector = Vector { reserved: 0 };
