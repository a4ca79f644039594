//! The board layer: everything that touches registers. The rest of the firmware sees only
//! the active board's byte I/O and its tick counter, so adding a board (an STM32F4, say) means adding
//! one module here that provides the same functions.

pub mod mps2_an386;

pub use mps2_an386 as active;
