//! The one direction convention of every environmental load: waves (first order and drift),
//! wind and current.
//!
//! An environmental heading β is the direction in which the load *goes* — the waves propagate,
//! the wind blows, the current sets — relative to the barge's initial heading ψ₀, in the
//! convention of the hydrodynamic database (WAMIT and Capytaine: counter-clockwise seen from
//! above, with y to port). β = 0° goes the way the bow points (following sea), 90° crosses from
//! starboard to port (beam sea), 180° comes from ahead (head sea), 270° crosses from port to
//! starboard. In the NED earth frame (headings clockwise from north, y to starboard) a load of
//! heading β therefore goes towards `ψ₀ − β` ([`towards_rad`]); every load of the plant converts
//! through that function, so no caller can choose another sense.
//!
//! Verified through the harness's scenario builder at every heading in steps of 15°
//! (`hil-harness/tests/environment.rs`): the mean wind, current and wave-drift forces each lie
//! in the quadrant of `ψ₀ − β`.

/// Earth-frame direction (rad, NED, clockwise from north) towards which a load of environment
/// heading `heading_rad` (β, module docs) goes, for the barge's initial heading
/// `initial_heading_rad` (ψ₀).
pub fn towards_rad(initial_heading_rad: f64, heading_rad: f64) -> f64 {
    initial_heading_rad - heading_rad
}

/// The (north, east) unit vector of [`towards_rad`].
pub fn towards_unit_ne(initial_heading_rad: f64, heading_rad: f64) -> [f64; 2] {
    let (s, c) = towards_rad(initial_heading_rad, heading_rad).sin_cos();
    [c, s]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn beam_heading_goes_from_starboard_to_port() {
        // barge heading north: port is west
        let [n, e] = towards_unit_ne(0.0, FRAC_PI_2);
        assert!(n.abs() < 1e-15 && (e + 1.0).abs() < 1e-15);
        // barge heading east: port is north
        let [n, e] = towards_unit_ne(FRAC_PI_2, FRAC_PI_2);
        assert!((n - 1.0).abs() < 1e-15 && e.abs() < 1e-15);
        // following sea goes the way the bow points
        let [n, e] = towards_unit_ne(0.3, 0.0);
        assert!((n - 0.3f64.cos()).abs() < 1e-15 && (e - 0.3f64.sin()).abs() < 1e-15);
    }
}
