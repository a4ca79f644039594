//! Puts memory.x and device.x where the linker finds them.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    for f in ["memory.x", "device.x"] {
        if let Ok(bytes) = fs::read(f) {
            let _ = fs::write(out.join(f), bytes);
        }
        println!("cargo:rerun-if-changed={f}");
    }
    println!("cargo:rustc-link-search={}", out.display());
}
