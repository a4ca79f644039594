//! The `hil` binary: the front door of the DP hardware-in-the-loop rig.

fn main() {
    println!("hil {}", env!("CARGO_PKG_VERSION"));
}
