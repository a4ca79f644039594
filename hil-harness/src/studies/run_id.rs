//! The identity of a campaign's run: which study, law or case, heading, peak period, lost
//! thruster or sensor delay. Its [`Display`](fmt::Display) is the run's name: the directory
//! `runs/NAME/` and the `run` column of `summary.csv`. Runs are looked up by value
//! ([`crate::studies::runner::find`]), never by building or parsing the name.

use std::fmt;

use crate::dp::scenario::{Actuation, Law, Preset};

/// The side the barge enters the jacket from (paper Table 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// Bow first (preset `entry-bow`).
    Bow,
    /// Stern first (preset `entry-stern`).
    Stern,
}

impl Entry {
    /// Both entries, in the order the campaign runs and reports them.
    pub const ALL: [Entry; 2] = [Entry::Bow, Entry::Stern];

    /// The scenario preset of the entry.
    pub fn preset(self) -> Preset {
        match self {
            Entry::Bow => Preset::EntryBow,
            Entry::Stern => Preset::EntryStern,
        }
    }

    /// Its tag in run names and figure file names.
    pub fn tag(self) -> &'static str {
        match self {
            Entry::Bow => "bow",
            Entry::Stern => "stern",
        }
    }
}

/// A case of the thruster study: a law, its gains, its actuation and whether the controller's
/// thruster monitor may drop thrusters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Case {
    /// The PID on the thrusters.
    Pid,
    /// The OBRC with the paper's gains on the thrusters.
    ObrcPaper,
    /// The tuned OBRC (`thrusters::tuned_obrc`) on the thrusters.
    ObrcTuned,
    /// [`Case::Pid`] with the thruster monitor off.
    PidNoMonitor,
    /// [`Case::ObrcTuned`] with the thruster monitor off.
    ObrcTunedNoMonitor,
    /// The OBRC with the paper's gains, τ applied directly (paper actuation).
    ObrcPaperTau,
}

impl Case {
    /// Its tag in run names.
    pub fn tag(self) -> &'static str {
        match self {
            Case::Pid => "pid",
            Case::ObrcPaper => "obrc-paper",
            Case::ObrcTuned => "obrc-tuned",
            Case::PidNoMonitor => "pid-nomon",
            Case::ObrcTunedNoMonitor => "obrc-tuned-nomon",
            Case::ObrcPaperTau => "obrc-paper-tau",
        }
    }

    /// The control law.
    pub fn law(self) -> Law {
        match self {
            Case::Pid | Case::PidNoMonitor => Law::Pid,
            Case::ObrcPaper | Case::ObrcTuned | Case::ObrcTunedNoMonitor | Case::ObrcPaperTau => {
                Law::Obrc
            }
        }
    }

    /// Whether the OBRC runs with the tuned gains (else the paper's).
    pub fn tuned(self) -> bool {
        matches!(self, Case::ObrcTuned | Case::ObrcTunedNoMonitor)
    }

    /// How the controller's output reaches the hull.
    pub fn actuation(self) -> Actuation {
        match self {
            Case::ObrcPaperTau => Actuation::Paper,
            _ => Actuation::Thrusters,
        }
    }

    /// Whether the controller's thruster monitor may drop a thruster.
    pub fn thruster_monitor(self) -> bool {
        !matches!(self, Case::PidNoMonitor | Case::ObrcTunedNoMonitor)
    }
}

/// A variant of the sensitivity study (`studies::sensitivity`): the modelling assumption it
/// changes against the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The validation's model as shipped.
    Baseline,
    /// Whole-body heave damping of 5 % of critical, the slot's surrogate.
    Slot05,
    /// Whole-body heave damping of 10 % of critical.
    Slot10,
    /// The alternative loading whose roll natural period is near 10 s.
    Hull,
}

impl Variant {
    /// Every variant, in the order the study runs and reports them.
    pub const ALL: [Variant; 4] =
        [Variant::Baseline, Variant::Slot05, Variant::Slot10, Variant::Hull];

    /// Its tag in run names.
    pub fn tag(self) -> &'static str {
        match self {
            Variant::Baseline => "base",
            Variant::Slot05 => "slot05",
            Variant::Slot10 => "slot10",
            Variant::Hull => "hull",
        }
    }
}

/// One run of a campaign. Headings, periods and delays are the exact grid values the run's
/// scenario was built from, so lookups compare them exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunId {
    /// Table 4, standby: `obrc-b090-tp07`.
    Standby {
        /// The law.
        law: Law,
        /// Wave heading β (deg).
        heading_deg: f64,
        /// Peak period (s).
        tp_s: f64,
    },
    /// Table 6, entry: `bow-obrc-b090`.
    Entry {
        /// Bow or stern first.
        entry: Entry,
        /// The law.
        law: Law,
        /// Wave heading β (deg).
        heading_deg: f64,
    },
    /// Sensitivity study, OBRC standby in one variant: `sens-slot05-b090-tp07`.
    Sensitivity {
        /// The variant.
        variant: Variant,
        /// Wave heading β (deg).
        heading_deg: f64,
        /// Peak period (s).
        tp_s: f64,
    },
    /// Thruster study, stage 1 (saturation): `thr-obrc-tuned-b090`.
    Saturation {
        /// The case.
        case: Case,
        /// Wave heading β (deg).
        heading_deg: f64,
    },
    /// Thruster study, stage 2 (one thruster lost): `loss-pid-t3`.
    Loss {
        /// The case.
        case: Case,
        /// The thruster that trips, counted from 1.
        thruster: usize,
    },
    /// Thruster study, stage 3 (delay margin): `delay-pid-nomon-01500ms`.
    Delay {
        /// The case.
        case: Case,
        /// The sensor latency (ms).
        delay_ms: f64,
    },
    /// Capability Level 3, one case of the bisection: `cap-obrc-lost34-h090-n07.25-s1`. The
    /// environment is part of the name, so a rerun that reaches the same case finds it.
    Capability {
        /// The law.
        law: Law,
        /// The thrusters lost from the start (bit k: thruster k + 1; 0 intact).
        lost: u8,
        /// Capability heading (deg, where the environment comes from, clockwise from the bow).
        heading_deg: f64,
        /// The DP capability number of the environment, on the grid of
        /// `capability::level3::NUMBER_GRID`.
        number: f64,
        /// The seed.
        seed: u64,
    },
    /// Worst-case failure study, one case and seed: `wcf-pid-lost12-h090-p080-s1` (law, the
    /// group's thrusters, capability heading, percent of the post-failure limiting wind).
    Wcf {
        /// The law.
        law: Law,
        /// The thrusters lost at the failure (bit k: thruster k + 1).
        lost: u8,
        /// Capability heading (deg, where the environment comes from, clockwise from the bow).
        heading_deg: f64,
        /// The wind as a percentage of the group's post-failure static limiting wind.
        percent: u32,
        /// The seed.
        seed: u64,
    },
}

/// `lost12`: the thrusters of a mask, counted from 1; `intact` for none.
fn lost_tag(lost: u8) -> String {
    if lost == 0 {
        "intact".to_string()
    } else {
        let ks: String =
            (0..8).filter(|k| lost >> k & 1 == 1).map(|k| (k + 1).to_string()).collect();
        format!("lost{ks}")
    }
}

/// `h090`, or with its tenth off the whole degrees, `h002.5`.
fn heading_tag(heading_deg: f64) -> String {
    if (heading_deg - heading_deg.round()).abs() < 1e-9 {
        format!("h{heading_deg:03.0}")
    } else {
        format!("h{heading_deg:05.1}")
    }
}

/// The stem of a Level 3 target's case names: `cap-obrc-lost56-h090` (law, thrusters lost,
/// heading; a heading off the whole degrees with its tenth, `h002.5`, so that a fine heading
/// grid gives every heading its own name).
pub fn capability_target(law: Law, lost: u8, heading_deg: f64) -> String {
    format!("cap-{}-{}-{}", law.name(), lost_tag(lost), heading_tag(heading_deg))
}

impl fmt::Display for RunId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RunId::Standby { law, heading_deg: b, tp_s: tp } => {
                write!(f, "{}-b{b:03.0}-tp{tp:02.0}", law.name())
            }
            RunId::Entry { entry, law, heading_deg: b } => {
                write!(f, "{}-{}-b{b:03.0}", entry.tag(), law.name())
            }
            RunId::Sensitivity { variant, heading_deg: b, tp_s: tp } => {
                write!(f, "sens-{}-b{b:03.0}-tp{tp:02.0}", variant.tag())
            }
            RunId::Saturation { case, heading_deg: b } => write!(f, "thr-{}-b{b:03.0}", case.tag()),
            RunId::Loss { case, thruster: k } => write!(f, "loss-{}-t{k}", case.tag()),
            RunId::Delay { case, delay_ms: ms } => write!(f, "delay-{}-{ms:05.0}ms", case.tag()),
            RunId::Capability { law, lost, heading_deg, number: x, seed } => {
                write!(f, "{}-n{x:05.2}-s{seed}", capability_target(law, lost, heading_deg))
            }
            RunId::Wcf { law, lost, heading_deg, percent, seed } => write!(
                f,
                "wcf-{}-{}-{}-p{percent:03}-s{seed}",
                law.name(),
                lost_tag(lost),
                heading_tag(heading_deg)
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_directory_names_of_the_campaigns() {
        let name = |id: RunId| id.to_string();
        assert_eq!(
            name(RunId::Standby { law: Law::Obrc, heading_deg: 90.0, tp_s: 7.0 }),
            "obrc-b090-tp07"
        );
        assert_eq!(
            name(RunId::Standby { law: Law::Pid, heading_deg: 0.0, tp_s: 10.0 }),
            "pid-b000-tp10"
        );
        assert_eq!(
            name(RunId::Entry { entry: Entry::Stern, law: Law::Obrc, heading_deg: 135.0 }),
            "stern-obrc-b135"
        );
        assert_eq!(
            name(RunId::Sensitivity { variant: Variant::Slot05, heading_deg: 90.0, tp_s: 7.0 }),
            "sens-slot05-b090-tp07"
        );
        assert_eq!(
            name(RunId::Saturation { case: Case::ObrcTuned, heading_deg: 45.0 }),
            "thr-obrc-tuned-b045"
        );
        assert_eq!(name(RunId::Loss { case: Case::Pid, thruster: 3 }), "loss-pid-t3");
        assert_eq!(
            name(RunId::Delay { case: Case::PidNoMonitor, delay_ms: 1500.0 }),
            "delay-pid-nomon-01500ms"
        );
        assert_eq!(
            name(RunId::Delay { case: Case::ObrcPaperTau, delay_ms: 20000.0 }),
            "delay-obrc-paper-tau-20000ms"
        );
        assert_eq!(
            name(RunId::Capability {
                law: Law::Obrc,
                lost: 0b1100,
                heading_deg: 90.0,
                number: 7.25,
                seed: 1
            }),
            "cap-obrc-lost34-h090-n07.25-s1"
        );
        assert_eq!(
            name(RunId::Capability {
                law: Law::Pid,
                lost: 0,
                heading_deg: 0.0,
                number: 11.0,
                seed: 12
            }),
            "cap-pid-intact-h000-n11.00-s12"
        );
        assert_eq!(capability_target(Law::Obrc, 0b11_0000, 2.5), "cap-obrc-lost56-h002.5");
        assert_eq!(
            name(RunId::Wcf { law: Law::Pid, lost: 0b11, heading_deg: 90.0, percent: 80, seed: 3 }),
            "wcf-pid-lost12-h090-p080-s3"
        );
        assert_ne!(capability_target(Law::Obrc, 0, 0.4), capability_target(Law::Obrc, 0, 0.0));
    }

    #[test]
    fn cases_differ_only_where_their_names_say() {
        assert_eq!(Case::PidNoMonitor.law(), Case::Pid.law());
        assert!(Case::Pid.thruster_monitor() && !Case::PidNoMonitor.thruster_monitor());
        assert!(Case::ObrcTunedNoMonitor.tuned() && !Case::ObrcTunedNoMonitor.thruster_monitor());
        assert!(!Case::ObrcPaper.tuned() && Case::ObrcPaper.actuation() == Actuation::Thrusters);
        assert_eq!(Case::ObrcPaperTau.actuation(), Actuation::Paper);
    }
}
