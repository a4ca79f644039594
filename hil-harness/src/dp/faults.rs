//! Fault specifications (docs/MODEL.md §7), as given to `--fault` or in a scenario's `faults` list.
//!
//! # Syntax
//!
//! ```text
//! KIND[:ARG[:ARG]]@START[-END][/told|/silent]
//! ```
//!
//! Times are seconds of simulated time. Thruster numbers count from 1 in the layout order and may
//! be joined with `+` for a failure group (`thruster-trip:1+2@600`); `group-NAME` names one of the
//! vessel's redundancy groups (`thruster-trip:group-A@600`, [`crate::dp::vessel`]), resolved to
//! its thrusters with the scenario ([`FaultSpec::bind_group`]). Without `-END` a fault lasts to
//! the end of the run. `/told` makes the plant report the fault in its thruster status (tripped
//! for a trip, degraded for the others; the controller raises `THRUSTER_TRIPPED` or
//! `THRUSTER_DEGRADED`); `/silent` hides it so the controller must detect it. Each kind has a
//! default, listed below. Only the thruster kinds have a status to report the fault in, so only
//! they accept `/told`; a thruster may appear once per fault. The start must lie before the end of the run (checked with the
//! scenario, [`crate::dp::scenario::Scenario::validate`]).
//!
//! | kind | arguments | default | effect |
//! |---|---|---|---|
//! | `thruster-trip` | thrusters | told | thrust drops to zero |
//! | `thruster-stuck` | thrusters | silent | azimuth freezes where it is |
//! | `thruster-degraded` | thrusters, capacity fraction | told | thrust limited to the fraction |
//! | `thruster-reversed` | thrusters | silent | thrust delivered in the opposite direction |
//! | `posref-dropout` | — | silent | no position samples arrive (frames dropped) |
//! | `posref-jump` | metres[, direction deg] | silent | the measured position jumps (north by default) |
//! | `posref-drift` | m/s[, direction deg] | silent | the measured position drifts away |
//! | `heading-freeze` | — | silent | the heading sensor holds its last value |
//! | `sensor-nonfinite` | — | silent | the sensor sample carries NaN position values |
//! | `link-loss` | — | silent | no frames pass in either direction |
//! | `controller-restart` | — | silent | the controller is rebuilt from its configuration |
//!
//! Examples: `thruster-trip:3@600`, `thruster-trip:group-A@1800`, `thruster-stuck:2@900`,
//! `posref-dropout@1200-1260`,
//! `posref-jump:5@1500`, `heading-freeze@2000`, `thruster-degraded:4:0.5@300-900/silent`.

use std::{fmt, str::FromStr};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// What fails.
#[derive(Debug, Clone, PartialEq)]
pub enum FaultKind {
    /// Thrusters (0-based) stop producing thrust.
    ThrusterTrip {
        /// Thruster indices, from 0.
        thrusters: Vec<usize>,
    },
    /// Thrusters' azimuth freezes.
    ThrusterStuck {
        /// Thruster indices, from 0.
        thrusters: Vec<usize>,
    },
    /// Thrusters deliver at most `capacity` × their rated thrust.
    ThrusterDegraded {
        /// Thruster indices, from 0.
        thrusters: Vec<usize>,
        /// Remaining capacity fraction, in [0, 1].
        capacity: f64,
    },
    /// Thrusters push the wrong way.
    ThrusterReversed {
        /// Thruster indices, from 0.
        thrusters: Vec<usize>,
    },
    /// No position reference samples.
    PosrefDropout,
    /// The position reference jumps by `metres` towards `direction_deg` (from North).
    PosrefJump {
        /// Size of the jump (m).
        metres: f64,
        /// Direction of the jump (deg from North).
        direction_deg: f64,
    },
    /// The position reference drifts at `rate_mps` towards `direction_deg`.
    PosrefDrift {
        /// Drift rate (m/s).
        rate_mps: f64,
        /// Direction (deg from North).
        direction_deg: f64,
    },
    /// The heading sensor freezes.
    HeadingFreeze,
    /// NaN position values in the sensor samples.
    SensorNonfinite,
    /// The link carries nothing, either way.
    LinkLoss,
    /// The controller is rebuilt (state lost) at the start time.
    ControllerRestart,
}

/// One fault with its timing. It serialises as its text, the syntax above.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultSpec {
    /// What fails.
    pub kind: FaultKind,
    /// Start (s of simulated time).
    pub start_s: f64,
    /// End (s), `None` for the rest of the run.
    pub end_s: Option<f64>,
    /// Whether the plant reports the fault (thruster status) or the controller must detect it.
    pub told: bool,
    /// The redundancy group it names (`group-NAME`), whose thrusters [`FaultSpec::bind_group`]
    /// puts in `kind`; `None` when it names thrusters by number.
    pub group: Option<String>,
    /// The text it was parsed from, for reports.
    pub text: String,
}

impl FaultSpec {
    /// Whether the fault is in force at time `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.start_s && self.end_s.is_none_or(|e| t_s < e)
    }

    /// The thrusters it acts on (empty for non-thruster faults, and for a group not yet bound).
    pub fn thrusters(&self) -> &[usize] {
        self.kind.thrusters()
    }

    /// Puts the thrusters of the group it names (if it names one) into its kind, from `vessel`'s
    /// groups; the error names the group and the groups there are.
    pub fn bind_group(&mut self, vessel: &crate::dp::vessel::Vessel) -> Result<(), String> {
        let Some(name) = &self.group else { return Ok(()) };
        let Some(g) = vessel.group(name) else {
            let have: Vec<&str> = vessel.groups.iter().map(|g| g.name.as_str()).collect();
            return Err(format!(
                "fault `{}`: vessel `{}` has no redundancy group `{name}` (groups: {})",
                self.text,
                vessel.name,
                if have.is_empty() { "none".to_string() } else { have.join(", ") }
            ));
        };
        let list: Vec<usize> = g.thrusters.iter().map(|k| k - 1).collect();
        if let Some(t) = self.kind.thrusters_mut() {
            *t = list;
        }
        Ok(())
    }
}

impl FaultKind {
    /// The thrusters it acts on (empty for non-thruster faults).
    pub fn thrusters(&self) -> &[usize] {
        match self {
            FaultKind::ThrusterTrip { thrusters }
            | FaultKind::ThrusterStuck { thrusters }
            | FaultKind::ThrusterDegraded { thrusters, .. }
            | FaultKind::ThrusterReversed { thrusters } => thrusters,
            _ => &[],
        }
    }

    fn thrusters_mut(&mut self) -> Option<&mut Vec<usize>> {
        match self {
            FaultKind::ThrusterTrip { thrusters }
            | FaultKind::ThrusterStuck { thrusters }
            | FaultKind::ThrusterDegraded { thrusters, .. }
            | FaultKind::ThrusterReversed { thrusters } => Some(thrusters),
            _ => None,
        }
    }
}

/// Why a fault spec does not parse; the message quotes the spec.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("fault `{spec}`: {reason} (syntax: KIND[:ARG[:ARG]]@START[-END][/told|/silent])")]
pub struct FaultParseError {
    /// The text given.
    pub spec: String,
    /// What is wrong with it.
    pub reason: String,
}

impl FromStr for FaultSpec {
    type Err = FaultParseError;

    // Long because it is the whole `--fault` grammar, one arm per kind: read side by side, the
    // kinds' syntaxes and messages stay consistent. It runs once per flag, not in the loop.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let err = |reason: String| FaultParseError { spec: text.to_string(), reason };
        let (body, told_flag) = match text.rsplit_once('/') {
            Some((b, "told")) => (b, Some(true)),
            Some((b, "silent")) => (b, Some(false)),
            Some((_, other)) => return Err(err(format!("unknown suffix `/{other}`"))),
            None => (text, None),
        };
        let (what, when) =
            body.split_once('@').ok_or_else(|| err("missing `@START` time".to_string()))?;
        if let Some(t) = when.strip_prefix('-') {
            return Err(err(format!(
                "start time `-{t}` is negative: times are seconds of simulated time >= 0"
            )));
        }
        let (start_s, end_s) = match when.split_once('-') {
            Some((a, b)) => (time(a).map_err(&err)?, Some(time(b).map_err(&err)?)),
            None => (time(when).map_err(&err)?, None),
        };
        if let Some(e) = end_s
            && e <= start_s
        {
            return Err(err(format!("end {e} s is not after start {start_s} s")));
        }
        let mut parts = what.split(':');
        let name = parts.next().unwrap_or_default();
        let args: Vec<&str> = parts.collect();
        let nargs = |n: std::ops::RangeInclusive<usize>| {
            if n.contains(&args.len()) {
                Ok(())
            } else {
                Err(err(format!(
                    "`{name}` takes {} to {} arguments, got {}",
                    n.start(),
                    n.end(),
                    args.len()
                )))
            }
        };
        let number = |s: &str, what: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("{what} `{s}` is not a number")))
        };
        let group = args
            .first()
            .and_then(|a| a.strip_prefix("group-"))
            .filter(|_| name.starts_with("thruster-"))
            .map(str::to_string);
        if group.as_deref() == Some("") {
            return Err(err("`group-` without a group name".to_string()));
        }
        let thrusters = |s: Option<&&str>| -> Result<Vec<usize>, FaultParseError> {
            let s = s.ok_or_else(|| err(format!("`{name}` needs thruster numbers")))?;
            if group.is_some() {
                // Bound to the vessel's group with the scenario.
                return Ok(Vec::new());
            }
            let mut list: Vec<usize> = Vec::new();
            for n in s.split('+') {
                let k = match n.parse::<usize>() {
                    Ok(k) if k >= 1 => k - 1,
                    _ => return Err(err(format!("thruster `{n}` is not a number from 1"))),
                };
                if list.contains(&k) {
                    return Err(err(format!("thruster {n} is listed twice in `{s}`")));
                }
                list.push(k);
            }
            Ok(list)
        };
        let (kind, default_told) = match name {
            "thruster-trip" => {
                nargs(1..=1)?;
                (FaultKind::ThrusterTrip { thrusters: thrusters(args.first())? }, true)
            }
            "thruster-stuck" => {
                nargs(1..=1)?;
                (FaultKind::ThrusterStuck { thrusters: thrusters(args.first())? }, false)
            }
            "thruster-reversed" => {
                nargs(1..=1)?;
                (FaultKind::ThrusterReversed { thrusters: thrusters(args.first())? }, false)
            }
            "thruster-degraded" => {
                nargs(2..=2)?;
                let capacity = number(args[1], "capacity")?;
                if !(0.0..=1.0).contains(&capacity) {
                    return Err(err(format!("capacity {capacity} is not in [0, 1]")));
                }
                (
                    FaultKind::ThrusterDegraded { thrusters: thrusters(args.first())?, capacity },
                    true,
                )
            }
            "posref-dropout" => {
                nargs(0..=0)?;
                (FaultKind::PosrefDropout, false)
            }
            "posref-jump" => {
                nargs(1..=2)?;
                let metres = number(args[0], "jump")?;
                let direction_deg = args.get(1).map(|d| number(d, "direction")).transpose()?;
                (
                    FaultKind::PosrefJump { metres, direction_deg: direction_deg.unwrap_or(0.0) },
                    false,
                )
            }
            "posref-drift" => {
                nargs(1..=2)?;
                let rate_mps = number(args[0], "drift rate")?;
                let direction_deg = args.get(1).map(|d| number(d, "direction")).transpose()?;
                (
                    FaultKind::PosrefDrift {
                        rate_mps,
                        direction_deg: direction_deg.unwrap_or(0.0),
                    },
                    false,
                )
            }
            "heading-freeze" => {
                nargs(0..=0)?;
                (FaultKind::HeadingFreeze, false)
            }
            "sensor-nonfinite" => {
                nargs(0..=0)?;
                (FaultKind::SensorNonfinite, false)
            }
            "link-loss" => {
                nargs(0..=0)?;
                (FaultKind::LinkLoss, false)
            }
            "controller-restart" => {
                nargs(0..=0)?;
                (FaultKind::ControllerRestart, false)
            }
            other => return Err(err(format!("unknown fault kind `{other}`"))),
        };
        if told_flag == Some(true) && kind.thrusters().is_empty() {
            return Err(err(format!(
                "`/told` does not apply to `{name}`, which has no status to report the fault in; \
                 the kinds that accept it: {}",
                TOLD_KINDS.join(", ")
            )));
        }
        Ok(FaultSpec {
            kind,
            start_s,
            end_s,
            told: told_flag.unwrap_or(default_told),
            group,
            text: text.to_string(),
        })
    }
}

/// The kinds that accept `/told`: those with a thruster status to report the fault in.
pub const TOLD_KINDS: [&str; 4] =
    ["thruster-trip", "thruster-stuck", "thruster-degraded", "thruster-reversed"];

fn time(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("time `{s}` is not a number of seconds >= 0")),
    }
}

impl fmt::Display for FaultSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl Serialize for FaultSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

impl<'de> Deserialize<'de> for FaultSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> FaultSpec {
        s.parse().unwrap()
    }

    #[test]
    fn the_issue_examples_parse() {
        assert_eq!(p("thruster-trip:3@600").kind, FaultKind::ThrusterTrip { thrusters: vec![2] });
        assert!(p("thruster-trip:3@600").told);
        let s = p("thruster-stuck:2@900");
        assert_eq!(
            (s.kind.clone(), s.told, s.start_s),
            (FaultKind::ThrusterStuck { thrusters: vec![1] }, false, 900.0)
        );
        let d = p("posref-dropout@1200-1260");
        assert_eq!((d.start_s, d.end_s), (1200.0, Some(1260.0)));
        assert!(d.active(1200.0) && d.active(1259.9) && !d.active(1260.0) && !d.active(1199.0));
        assert_eq!(
            p("posref-jump:5@1500").kind,
            FaultKind::PosrefJump { metres: 5.0, direction_deg: 0.0 }
        );
        assert_eq!(p("heading-freeze@2000").kind, FaultKind::HeadingFreeze);
    }

    #[test]
    fn groups_suffixes_and_arguments() {
        let g = p("thruster-trip:1+2@10/silent");
        assert_eq!(g.thrusters(), &[0, 1]);
        assert!(!g.told);
        let d = p("thruster-degraded:4:0.5@300-900");
        assert_eq!(d.kind, FaultKind::ThrusterDegraded { thrusters: vec![3], capacity: 0.5 });
        assert_eq!(
            p("posref-drift:0.01:90@5").kind,
            FaultKind::PosrefDrift { rate_mps: 0.01, direction_deg: 90.0 }
        );
    }

    #[test]
    fn a_group_is_bound_to_the_vessel_s_thrusters() {
        let v = crate::dp::vessel::Vessel::tu_barge();
        let mut f = p("thruster-trip:group-A@1800");
        assert_eq!((f.group.as_deref(), f.thrusters()), (Some("A"), &[][..]));
        f.bind_group(&v).unwrap();
        assert_eq!(f.thrusters(), &[0, 1]);
        let mut d = p("thruster-degraded:group-C:0.5@10/silent");
        d.bind_group(&v).unwrap();
        assert_eq!(d.kind, FaultKind::ThrusterDegraded { thrusters: vec![4, 5], capacity: 0.5 });
        let e = p("thruster-stuck:group-Z@10").bind_group(&v).unwrap_err();
        assert!(e.contains("no redundancy group `Z`") && e.contains("groups: A, B, C"), "{e}");
        let e = "thruster-trip:group-@5".parse::<FaultSpec>().unwrap_err().to_string();
        assert!(e.contains("without a group name"), "{e}");
    }

    #[test]
    fn errors_say_what_is_wrong() {
        for (spec, needle) in [
            ("thruster-trip:3", "missing `@START`"),
            ("thruster-trip:0@5", "from 1"),
            ("thruster-trip@5", "takes 1 to 1"),
            ("warp-drive@5", "unknown fault kind"),
            ("posref-dropout@50-10", "not after start"),
            ("posref-jump:x@5", "not a number"),
            ("thruster-degraded:1:2@5", "not in [0, 1]"),
            ("heading-freeze@5/loud", "unknown suffix"),
            ("heading-freeze@-5", "start time `-5` is negative"),
            ("thruster-trip:3@-5", "start time `-5` is negative"),
            ("thruster-trip:3+3@5", "thruster 3 is listed twice in `3+3`"),
            ("thruster-degraded:1+2+1:0.5@5", "thruster 1 is listed twice"),
        ] {
            let e = spec.parse::<FaultSpec>().unwrap_err().to_string();
            assert!(e.contains(needle), "{spec}: {e}");
            assert!(e.contains(spec), "{spec}: {e}");
        }
    }

    /// `/told` only where there is a thruster status to carry it; the message names the kind and
    /// the kinds that take it. `/silent` is the default of those kinds and stays accepted.
    #[test]
    fn told_is_refused_where_nothing_can_be_told() {
        for spec in [
            "posref-jump:5@10/told",
            "heading-freeze@10/told",
            "controller-restart@10/told",
            "posref-dropout@10-20/told",
            "link-loss@10/told",
            "posref-drift:0.01@10/told",
            "sensor-nonfinite@10/told",
        ] {
            let e = spec.parse::<FaultSpec>().unwrap_err().to_string();
            let kind = spec.split(['@', ':']).next().unwrap();
            assert!(e.contains(&format!("`/told` does not apply to `{kind}`")), "{spec}: {e}");
            assert!(e.contains("thruster-trip, thruster-stuck, thruster-degraded"), "{spec}: {e}");
            let silent = spec.replace("/told", "/silent");
            assert!(!silent.parse::<FaultSpec>().unwrap().told, "{silent}");
        }
        for spec in ["thruster-stuck:2@5/told", "thruster-reversed:1@5/told"] {
            assert!(p(spec).told, "{spec}");
        }
    }
}
