//! The parameters both FMUs share: the scenario they build, through the harness's scenario
//! layer, and the hydrodynamic database they read.

use std::path::{Path, PathBuf};

use hil_harness::dp::scenario::{Actuation, Law, Preset, Scenario};
use plant::HydroDatabase;

/// The database's file name in the FMU's `resources/` folder (a copy of the committed
/// `data/tu-barge/tu_barge.db.json`, put there by the bundler).
pub const DB_RESOURCE: &str = "tu_barge.db.json";

/// The values of `actuation`: 0 the generalised force τ on the hull (`--actuation paper`),
/// 1 the thruster models (`--actuation thrusters`).
pub fn actuation(code: i32) -> Result<Actuation, String> {
    match code {
        0 => Ok(Actuation::Paper),
        1 => Ok(Actuation::Thrusters),
        _ => Err(format!("actuation = {code}: 0 (τ on the hull) or 1 (thrusters)")),
    }
}

/// The values of `law`: 0 the OBRC, 1 the PID.
pub fn law(code: i32) -> Result<Law, String> {
    match code {
        0 => Ok(Law::Obrc),
        1 => Ok(Law::Pid),
        _ => Err(format!("law = {code}: 0 (OBRC) or 1 (PID)")),
    }
}

/// The environment parameters of the plant (the conventions of `Scenario::environment`:
/// headings are where the load goes, relative to the barge's initial heading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvParams {
    /// `hs_m`: significant wave height (m).
    pub hs_m: f64,
    /// `tp_s`: peak period (s).
    pub tp_s: f64,
    /// `wave_heading_deg`: wave propagation heading (deg).
    pub wave_heading_deg: f64,
    /// `wind_mps`: mean wind speed at 10 m (m/s).
    pub wind_mps: f64,
    /// `wind_heading_deg`: heading the wind blows towards (deg).
    pub wind_heading_deg: f64,
    /// `current_mps`: current speed (m/s).
    pub current_mps: f64,
    /// `current_heading_deg`: heading the current sets towards (deg).
    pub current_heading_deg: f64,
}

/// The standby preset of `hil run` (what `hil run --preset standby` runs) with `actuation` and
/// `law`, and with `env` and `seed` when given (the plant; the controller's configuration does
/// not depend on them). Every value is checked first with the FMU variable's name, then by the
/// scenario's own check.
pub fn scenario(
    actuation_code: i32,
    law_code: i32,
    env: Option<(&EnvParams, u64)>,
) -> Result<Scenario, String> {
    let mut s = Scenario::preset(Preset::Standby);
    s.actuation = actuation(actuation_code)?;
    s.controller = law(law_code)?;
    if let Some((e, seed)) = env {
        let finite = |name: &str, x: f64| {
            if x.is_finite() { Ok(x) } else { Err(format!("{name} = {x} is not finite")) }
        };
        let non_negative = |name: &str, x: f64| {
            finite(name, x).and_then(|x| {
                if x >= 0.0 { Ok(x) } else { Err(format!("{name} = {x} is negative")) }
            })
        };
        let v = &mut s.environment;
        v.hs_m = non_negative("hs_m", e.hs_m)?;
        v.tp_s = finite("tp_s", e.tp_s)?;
        if v.tp_s <= 0.0 {
            return Err(format!("tp_s = {} is not positive", e.tp_s));
        }
        v.heading_deg = finite("wave_heading_deg", e.wave_heading_deg)?;
        v.wind_ms = non_negative("wind_mps", e.wind_mps)?;
        v.wind_heading_deg = Some(finite("wind_heading_deg", e.wind_heading_deg)?);
        v.current_ms = non_negative("current_mps", e.current_mps)?;
        v.current_heading_deg = Some(finite("current_heading_deg", e.current_heading_deg)?);
        s.seed = seed;
    }
    s.validate().map_err(|e| format!("the scenario: {e}"))?;
    Ok(s)
}

/// The database file of the `database` parameter: the path given, or (empty) the copy in the
/// FMU's `resources/` folder.
pub fn database_path(param: &str, resources: &Path) -> PathBuf {
    if param.is_empty() { resources.join(DB_RESOURCE) } else { PathBuf::from(param) }
}

/// Loads the database of the `database` parameter; the error names the parameter and the file.
pub fn database(param: &str, resources: &Path) -> Result<HydroDatabase, String> {
    let path = database_path(param, resources);
    HydroDatabase::load(&path).map_err(|e| format!("database = {param:?}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env() -> EnvParams {
        EnvParams {
            hs_m: 2.0,
            tp_s: 7.0,
            wave_heading_deg: 90.0,
            wind_mps: 15.0,
            wind_heading_deg: 90.0,
            current_mps: 1.0,
            current_heading_deg: 90.0,
        }
    }

    /// The parameters' start values are the standby preset: the scenario they build is the one
    /// `hil run --preset standby` resolves.
    #[test]
    fn the_start_values_are_the_standby_preset() {
        let s = scenario(0, 0, Some((&env(), 1))).unwrap();
        let mut want = Scenario::preset(Preset::Standby);
        want.environment.wind_heading_deg = Some(90.0);
        want.environment.current_heading_deg = Some(90.0);
        assert_eq!(s, want);
        assert_eq!(
            s.environment.wind_heading_deg(),
            Scenario::preset(Preset::Standby).environment.wind_heading_deg()
        );
    }

    #[test]
    fn bad_values_name_their_variable() {
        let bad = |f: &dyn Fn(&mut EnvParams)| {
            let mut e = env();
            f(&mut e);
            scenario(0, 0, Some((&e, 1))).unwrap_err()
        };
        assert!(bad(&|e| e.hs_m = f64::NAN).starts_with("hs_m = NaN"));
        assert!(bad(&|e| e.tp_s = 0.0).starts_with("tp_s = 0"));
        assert!(bad(&|e| e.wind_mps = -1.0).starts_with("wind_mps = -1"));
        assert!(bad(&|e| e.current_heading_deg = f64::INFINITY).starts_with("current_heading_deg"));
        assert!(scenario(2, 0, None).unwrap_err().starts_with("actuation = 2"));
        assert!(scenario(0, -1, None).unwrap_err().starts_with("law = -1"));
        let e = database("/no/such.json", Path::new("/")).unwrap_err();
        assert!(e.starts_with("database = \"/no/such.json\""), "{e}");
    }
}
