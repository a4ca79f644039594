//! DP firmware core: estimators, control laws, thrust allocation and the fixed-step loop.
//!
//! `no_std` and allocation-free. Not yet implemented: this crate only fixes its place in the
//! workspace and its dependency on [`protocol`].
#![cfg_attr(not(any(test, feature = "std")), no_std)]

pub use protocol;
