//! `dp-fmu-bundle [OUT_DIR]`: writes `dp_plant.fmu` and `dp_controller.fmu` into `OUT_DIR`
//! (default `target/fmu`), building their shared libraries first (docs/FMI.md).

fn main() -> std::process::ExitCode {
    let out = std::env::args_os()
        .nth(1)
        .map_or_else(|| dp_fmu::bundle::target_dir().join("fmu"), std::path::PathBuf::from);
    match dp_fmu::bundle::build_all(&out) {
        Ok(files) => {
            for f in files {
                println!("{}", f.display());
            }
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("dp-fmu-bundle: {e}");
            std::process::ExitCode::from(1)
        }
    }
}
