//! Frame changes of the step: Euler-angle kinematics, flows into body axes, the waves' heading
//! relative to the barge.

use super::FlowConfig;
use crate::hydro::database::wrap_pi;
use crate::loads::drag_load_body;

/// The load (body axes, CoG) of `flow` going at `flow_ne` (earth north, east; m/s) on a barge
/// moving at `barge_ne` with heading (sin ψ, cos ψ) = (`spsi`, `cpsi`): both velocities in
/// body axes, and each part takes its own relative flow (its share of the wind profile minus
/// the barge, `drag_load_body`).
pub(super) fn flow_load(
    flow: &FlowConfig,
    flow_ne: [f64; 2],
    barge_ne: [f64; 2],
    spsi: f64,
    cpsi: f64,
) -> [f64; 6] {
    let to_body = |[n, e]: [f64; 2]| [cpsi * n + spsi * e, -spsi * n + cpsi * e];
    drag_load_body(&flow.parts, flow.rho_kg_m3, to_body(flow_ne), to_body(barge_ne))
}

/// The waves' heading relative to the barge at heading `psi_rad`, `β − (ψ − ψ₀)` wrapped (rad).
pub(super) fn relative_heading(beta_rad: f64, psi_rad: f64, psi0_rad: f64) -> f64 {
    wrap_pi(beta_rad - (psi_rad - psi0_rad))
}

/// Euler-angle kinematics `J(η)`: body velocities → (NED position rates, Euler angle rates).
pub fn kinematics(eta: &[f64], nu: &[f64], out: &mut [f64]) {
    kinematics_sc(eta, nu, out);
}

/// [`kinematics`], returning `(sin ψ, cos ψ)` as well.
pub(super) fn kinematics_sc(eta: &[f64], nu: &[f64], out: &mut [f64]) -> (f64, f64) {
    let (sphi, cphi) = eta[3].sin_cos();
    let (sth, cth) = eta[4].sin_cos();
    let (spsi, cpsi) = eta[5].sin_cos();
    let (u, v, w, p, q, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
    out[0] = cpsi * cth * u
        + (cpsi * sth * sphi - spsi * cphi) * v
        + (cpsi * cphi * sth + spsi * sphi) * w;
    out[1] = spsi * cth * u
        + (spsi * sth * sphi + cpsi * cphi) * v
        + (spsi * sth * cphi - cpsi * sphi) * w;
    out[2] = -sth * u + cth * sphi * v + cth * cphi * w;
    let cth = if cth.abs() < 1e-6 { 1e-6f64.copysign(cth) } else { cth };
    let tth = sth / cth;
    out[3] = p + sphi * tth * q + cphi * tth * r;
    out[4] = cphi * q - sphi * r;
    out[5] = sphi / cth * q + cphi / cth * r;
    (spsi, cpsi)
}
