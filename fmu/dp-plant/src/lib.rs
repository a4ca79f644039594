//! The plant FMU's shared library: the FMI 3.0 functions of `dp_fmu::plant::PlantFmu`.
//! Bundled into `dp_plant.fmu` by `dp-fmu-bundle` (docs/FMI.md).

// The FMI interface is C: the generated functions are `extern "C"` with `#[unsafe(export_name)]`
// and dereference the host's pointers, which is what an FMU is. Nothing else is in this crate.
#![allow(unsafe_code)]
// The generated functions are the FMI standard's; their documentation is the standard.
#![allow(missing_docs)]
// The macro marks its functions for fmi-export's own coverage builds (`cfg(coverage_nightly)`).
#![allow(unexpected_cfgs)]

fmi_export::export_fmu!(dp_fmu::plant::PlantFmu);
