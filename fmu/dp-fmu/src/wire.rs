//! What the FMI variables carry of the `protocol` messages, and back.
//!
//! Every value on the wire is an `f32`; the FMUs carry it as a Float64, which holds every `f32`
//! exactly, so the messages a controller FMU rebuilds from its inputs are bit for bit those the
//! plant sent in `hil run`. An input that is not an `f32` value (more precision than the wire
//! has) is rounded to the nearest, as the wire would.

use protocol::ThrusterStatus;

/// The code of a thruster status in `fb_status`: 0 available, 1 tripped, 2 degraded.
pub fn status_code(s: ThrusterStatus) -> i32 {
    match s {
        ThrusterStatus::Available => 0,
        ThrusterStatus::Tripped => 1,
        ThrusterStatus::Degraded => 2,
    }
}

/// The thruster status of a `fb_status` code; the error names the element.
pub fn status_of(code: i32, k: usize) -> Result<ThrusterStatus, String> {
    match code {
        0 => Ok(ThrusterStatus::Available),
        1 => Ok(ThrusterStatus::Tripped),
        2 => Ok(ThrusterStatus::Degraded),
        _ => Err(format!("fb_status[{k}] = {code}: 0 (available), 1 (tripped) or 2 (degraded)")),
    }
}

/// A finite input as the wire's `f32`; the error names the variable.
pub fn finite_f32(name: &str, x: f64) -> Result<f32, String> {
    if x.is_finite() && x.abs() <= f64::from(f32::MAX) {
        Ok(x as f32)
    } else {
        Err(format!("{name} = {x} is not a finite value"))
    }
}

/// Simulated time (s) at a communication point as the harness's integer microseconds, and a
/// check that it is the time the instance is at.
pub fn tick_us(t_s: f64, at_us: u64) -> Result<u64, String> {
    let us = (t_s * 1e6).round();
    if !us.is_finite() || us < 0.0 || us as u64 != at_us {
        return Err(format!(
            "currentCommunicationPoint = {t_s} s, but the instance is at {} s",
            at_us as f64 / 1e6
        ));
    }
    Ok(at_us)
}

/// A communication step (s) as a whole number of `unit_us` steps; the error says why not.
pub fn whole_steps(h_s: f64, unit_us: u64) -> Result<u64, String> {
    let us = h_s * 1e6;
    let n = (us / unit_us as f64).round();
    if !h_s.is_finite() || h_s <= 0.0 || (n * unit_us as f64 - us).abs() > 1e-3 || n < 1.0 {
        return Err(format!(
            "communicationStepSize = {h_s} s is not a positive multiple of {} s",
            unit_us as f64 / 1e6
        ));
    }
    Ok(n as u64)
}

/// Runs `f`, turning a panic into an error: a panic must not unwind into the host (it would
/// abort the host's process), and the instance it leaves is not used again (`poisoned`).
pub fn guarded<T>(poisoned: &mut bool, f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    if *poisoned {
        return Err("the instance failed in an earlier call; free it".into());
    }
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            *poisoned = true;
            let why = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(format!("internal error: {why}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_statuses() {
        assert_eq!(whole_steps(0.1, 50_000), Ok(2));
        assert_eq!(whole_steps(0.05, 50_000), Ok(1));
        assert_eq!(whole_steps(600.0, 50_000), Ok(12_000));
        assert!(whole_steps(0.07, 50_000).unwrap_err().contains("0.07 s"));
        assert!(whole_steps(0.0, 50_000).is_err());
        assert!(whole_steps(f64::NAN, 50_000).is_err());
        assert_eq!(tick_us(0.30000000000000004, 300_000), Ok(300_000));
        assert!(tick_us(0.2, 300_000).is_err());
        for s in [ThrusterStatus::Available, ThrusterStatus::Tripped, ThrusterStatus::Degraded] {
            assert_eq!(status_of(status_code(s), 0), Ok(s));
        }
        assert!(status_of(3, 4).unwrap_err().starts_with("fb_status[4] = 3"));
        assert!(finite_f32("tau_x_n", f64::NAN).unwrap_err().starts_with("tau_x_n = NaN"));
        assert!(finite_f32("tau_x_n", 1e300).is_err());
        assert_eq!(finite_f32("x", f64::from(0.1f32)), Ok(0.1f32));
    }

    #[test]
    fn a_panic_is_an_error_and_poisons_the_instance() {
        let mut poisoned = false;
        assert_eq!(guarded(&mut poisoned, || Ok(1)), Ok(1));
        let e = guarded::<()>(&mut poisoned, || panic!("boom")).unwrap_err();
        assert_eq!(e, "internal error: boom");
        assert!(poisoned);
        assert!(guarded(&mut poisoned, || Ok(1)).unwrap_err().contains("earlier call"));
    }
}
