//! The engine of a run: virtual time, the two seams a run drives, and the loops that drive them.
//! It knows neither the plant nor the controller, only [`sides::PlantSide`] and
//! [`sides::ControllerSide`] and the links of [`crate::link`].
//!
//! - [`clock`]: the lockstep virtual clock and the real-time pacer with its timing statistics.
//! - [`rng`]: the seeded generator behind every random draw of the harness.
//! - [`sides`]: the seams the loop calls.
//! - [`run`]: what fixes a run, why it stops and what it reports, for every loop.
//! - [`tick`]: the plant half and the controller half of a tick, which every loop calls.
//! - [`impair`]: seeded delay, jitter, drops, bursts, duplicates, reordering and frozen frames,
//!   applied in virtual time in front of any transport.
//! - [`lockstep`]: the deterministic loop that drives the two sides over impaired links.
//! - [`realtime`]: the wall-clock paced loop, the controller in its own thread, timing measured.
//! - [`session`]: one run in two processes (`hil plant`, `hil controller`) over iceoryx2: start
//!   handshake, lockstep by tick barriers, the controller's report, lost-peer detection.
//! - [`replay`]: feeds recorded frames to a controller and names the first differing command.
//! - [`rt`]: the real-time conditions of a loop (SCHED_FIFO, mlockall, CPU affinity), asked
//!   for, granted or refused, and reported with the machine.
//! - [`stop`]: the request to end every run of the process at its next tick (Ctrl-C, SIGTERM).
//! - [`config`]: the harness's own TOML configuration of a toy run (seed, timing, impairments).
//! - [`fixture`]: a toy plant and controller that exercise the engine without the real ones.

pub mod clock;
pub mod config;
pub mod fixture;
pub mod impair;
pub mod lockstep;
pub mod realtime;
pub mod replay;
pub mod rng;
pub mod rt;
pub mod run;
pub mod session;
pub mod sides;
pub mod stop;
pub mod tick;
