//! The verdict of a run: did the vessel keep its position, by a criterion on the statistics
//! window (after the initialisation), and what a run that did not is flagged with.
//!
//! A run passes when it ran to its end, the plant did not diverge, the statistics window holds
//! samples, and over it the largest offset from the set point is within
//! [`Criterion::radius_m`] and the largest heading error within [`Criterion::heading_deg`].

use serde::{Deserialize, Serialize};

use crate::results::metrics::StatsSummary;

/// The position criterion of a held run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Criterion {
    /// Largest distance from the set point (m).
    pub radius_m: f64,
    /// Largest heading error (deg).
    pub heading_deg: f64,
}

impl Default for Criterion {
    /// 5 m and 3°: the DNV-ST-0111 Level 3 acceptance criterion as DPCAP47's README states it
    /// (docs/CAPABILITY.md; the standard's text was not at hand to check it).
    fn default() -> Self {
        Criterion { radius_m: 5.0, heading_deg: 3.0 }
    }
}

impl Criterion {
    /// The criterion of `radius_m` and `heading_deg`, each finite and > 0; the error names
    /// the flag (`radius_flag`, `heading_flag`) that is wrong.
    pub fn new(
        radius_m: f64,
        heading_deg: f64,
        radius_flag: &str,
        heading_flag: &str,
    ) -> Result<Self, String> {
        for (flag, v, unit) in [(radius_flag, radius_m, "m"), (heading_flag, heading_deg, "°")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{flag} {v}: must be a finite number > 0 ({unit})"));
            }
        }
        Ok(Criterion { radius_m, heading_deg })
    }
}

/// The start of the entry in `problems` that flags a loss of position (the only entry there
/// that is the vessel's result rather than the run's failure).
pub const LOSS_OF_POSITION: &str = "loss of position";

/// Whether a run held its position, and why (or why not).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Whether the run held the criterion.
    pub pass: bool,
    /// Why, in words: the margins when it passed, each failed condition when it did not.
    pub reason: String,
    /// The criterion it was judged by.
    pub criterion: Criterion,
}

/// How a run ended, as the verdict needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ending {
    /// When the plant diverged (s), if it did.
    pub diverged_at_s: Option<f64>,
    /// When the run was stopped before its end (s), if it was.
    pub stopped_at_s: Option<f64>,
    /// The scenario's duration (s).
    pub duration_s: f64,
    /// The initialisation excluded from the statistics (s).
    pub init_s: f64,
}

/// The verdict on `stats` by `c`, and the loss-of-position entry for `problems` if the offset
/// or the heading went beyond the criterion.
pub fn judge(stats: &StatsSummary, end: &Ending, c: &Criterion) -> (Verdict, Option<String>) {
    let mut fails = Vec::new();
    if let Some(t) = end.stopped_at_s {
        fails.push(format!("stopped at t = {t:.1} s of {} s: a partial run", end.duration_s));
    }
    if let Some(t) = end.diverged_at_s {
        fails.push(format!("the plant diverged at t = {t:.1} s"));
    }
    if end.duration_s <= end.init_s {
        // The statistics then cover the start-up (`Scenario::statistics_from_s`): a transient
        // from the initial state, not station keeping, so it is reported but not judged.
        fails.push(format!(
            "the run ends at t = {} s, at or before the initialisation (init_s = {} s): no \
             settled window to judge (the statistics cover the whole run, start-up included)",
            end.duration_s, end.init_s
        ));
        return (Verdict { pass: false, reason: fails.join("; "), criterion: *c }, None);
    }
    if stats.samples == 0 {
        fails.push(format!(
            "no samples after the initialisation (t = {} s): nothing to judge",
            end.init_s
        ));
    }
    let mut lost = Vec::new();
    if stats.max_offset_m > c.radius_m {
        lost.push(format!("max offset {:.2} m > {} m", stats.max_offset_m, c.radius_m));
    }
    if stats.max_heading_error_deg > c.heading_deg {
        lost.push(format!(
            "max heading error {:.2}° > {}°",
            stats.max_heading_error_deg, c.heading_deg
        ));
    }
    let loss = (!lost.is_empty())
        .then(|| format!("{LOSS_OF_POSITION}: {} after t = {} s", lost.join(", "), end.init_s));
    fails.extend(lost);
    let reason = if fails.is_empty() {
        format!(
            "held: max offset {:.2} m ≤ {} m, max heading error {:.2}° ≤ {}° over {} samples \
             after t = {} s",
            stats.max_offset_m,
            c.radius_m,
            stats.max_heading_error_deg,
            c.heading_deg,
            stats.samples,
            end.init_s
        )
    } else {
        fails.join("; ")
    };
    (Verdict { pass: fails.is_empty(), reason, criterion: *c }, loss)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(offset: f64, heading: f64, samples: u64) -> StatsSummary {
        StatsSummary {
            diverged: false,
            max_offset_m: offset,
            rms_offset_m: 0.0,
            max_lf_offset_m: 0.0,
            rms_lf_offset_m: 0.0,
            max_wf_offset_m: 0.0,
            rms_wf_offset_m: 0.0,
            max_heading_error_deg: heading,
            rms_heading_error_deg: 0.0,
            max_surge_acc_ms2: 0.0,
            max_sway_acc_ms2: 0.0,
            max_heave_acc_ms2: 0.0,
            max_point_surge_acc_ms2: 0.0,
            max_point_sway_acc_ms2: 0.0,
            max_point_heave_acc_ms2: 0.0,
            max_roll_deg: 0.0,
            max_pitch_deg: 0.0,
            max_thrust_utilisation: None,
            mean_thrust_utilisation: None,
            saturated_fraction: None,
            max_abs_tau: [0.0; 3],
            rms_tau: [0.0; 3],
            installed_thrust_n: 0.0,
            tau_above_installed_fraction: None,
            max_path_error_m: None,
            rms_path_error_m: None,
            max_model_path_error_m: None,
            rms_model_path_error_m: None,
            max_post_failure_utilisation: None,
            samples,
            exceedances: Vec::new(),
        }
    }

    const END: Ending =
        Ending { diverged_at_s: None, stopped_at_s: None, duration_s: 900.0, init_s: 200.0 };

    #[test]
    fn within_the_criterion_passes_and_on_its_edge_too() {
        let c = Criterion::default();
        let (v, loss) = judge(&stats(1.1, 0.4, 7000), &END, &c);
        assert!(v.pass, "{}", v.reason);
        assert!(loss.is_none());
        assert!(v.reason.starts_with("held: max offset 1.10 m ≤ 5 m"), "{}", v.reason);
        assert!(judge(&stats(5.0, 3.0, 1), &END, &c).0.pass);
    }

    #[test]
    fn beyond_either_limit_is_a_loss_of_position() {
        let c = Criterion::default();
        let (v, loss) = judge(&stats(595.0, 178.0, 7000), &END, &c);
        assert!(!v.pass);
        let loss = loss.unwrap();
        assert!(loss.starts_with(LOSS_OF_POSITION), "{loss}");
        assert!(loss.contains("max offset 595.00 m > 5 m"), "{loss}");
        assert!(loss.contains("max heading error 178.00° > 3°"), "{loss}");
        let (v, loss) = judge(&stats(1.0, 3.5, 7000), &END, &c);
        assert!(!v.pass && loss.is_some(), "{}", v.reason);
        let wide = Criterion { radius_m: 600.0, heading_deg: 180.0 };
        assert!(judge(&stats(595.0, 178.0, 7000), &END, &wide).0.pass);
    }

    #[test]
    fn a_stopped_diverged_or_empty_run_fails_without_a_loss_entry() {
        let c = Criterion::default();
        let stopped = Ending { stopped_at_s: Some(12.5), ..END };
        let (v, loss) = judge(&stats(0.1, 0.1, 10), &stopped, &c);
        assert!(!v.pass && loss.is_none());
        assert!(v.reason.contains("stopped at t = 12.5 s of 900 s"), "{}", v.reason);
        let diverged = Ending { diverged_at_s: Some(40.0), ..END };
        assert!(judge(&stats(0.1, 0.1, 10), &diverged, &c).0.reason.contains("diverged"));
        let (v, _) = judge(&stats(0.0, 0.0, 0), &END, &c);
        assert!(!v.pass && v.reason.contains("no samples"), "{}", v.reason);
    }

    #[test]
    fn a_run_no_longer_than_its_initialisation_is_not_judged() {
        let c = Criterion::default();
        let short = Ending { duration_s: 120.0, init_s: 600.0, ..END };
        // Statistics over its start-up, well beyond the criterion: still no loss of position.
        let (v, loss) = judge(&stats(13.7, 4.2, 1200), &short, &c);
        assert!(!v.pass && loss.is_none(), "{}", v.reason);
        assert!(
            v.reason.contains("t = 120 s") && v.reason.contains("init_s = 600 s"),
            "{}",
            v.reason
        );
        assert!(!judge(&stats(0.5, 0.3, 1200), &short, &c).0.pass);
    }

    #[test]
    fn a_criterion_must_be_positive_and_finite() {
        assert!(Criterion::new(5.0, 3.0, "--r", "--h").is_ok());
        let e = Criterion::new(-1.0, 3.0, "--r", "--h").unwrap_err();
        assert!(e.starts_with("--r -1"), "{e}");
        let e = Criterion::new(5.0, f64::NAN, "--r", "--h").unwrap_err();
        assert!(e.starts_with("--h NaN"), "{e}");
    }
}
