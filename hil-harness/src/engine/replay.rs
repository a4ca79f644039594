//! Replay: feed a log's frames to a controller again and check that it sends bit for bit the
//! commands it sent when the log was written.
//!
//! The log holds the controller's boundary in order (see [`crate::link::record`]): kind-0 frames are
//! handed to [`ControllerSide::receive`] at their tick, each kind-2 record runs
//! [`ControllerSide::step`], and the kind-1 frames that follow a step are what that step must
//! send, in order, byte for byte.

use std::fmt;

use protocol::{ActuatorCommand, MAX_FRAME_LEN, ToController, ToPlant, alarm, status};

use crate::engine::sides::ControllerSide;
use crate::link::Direction;
use crate::link::record::{Log, LogHeader, RecordKind};

/// Where and how a replay first diverged from the log, or why it could not run.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayError {
    /// The log was written by a build with another protocol.
    IncompatibleLog {
        /// The log's header.
        log: LogHeader,
        /// This build's.
        ours: LogHeader,
    },
    /// A recorded command precedes any step.
    CommandWithoutStep {
        /// Record index.
        record: usize,
    },
    /// The replayed controller sent something else than the log holds.
    Diverged {
        /// Tick of the step (µs): the first tick at which the commands differ.
        tick_us: u64,
        /// Record index of the step.
        record: usize,
        /// Which of the step's frames (from 0) differs first.
        index: usize,
        /// What differs, field by field ([`difference`]).
        what: String,
    },
    /// The log holds no controller step: nothing was checked.
    NoSteps,
}

impl fmt::Display for ReplayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReplayError::IncompatibleLog { log, ours } => write!(
                f,
                "log written with protocol v{} (schema {:#018x}), this build speaks v{} \
                 (schema {:#018x})",
                log.protocol_version, log.schema_hash, ours.protocol_version, ours.schema_hash
            ),
            ReplayError::CommandWithoutStep { record } => {
                write!(f, "record {record}: a command frame before any controller step")
            }
            ReplayError::Diverged { tick_us, record, index, what } => write!(
                f,
                "commands differ first at tick {tick_us} µs (t = {:.2} s; step record {record}, \
                 frame {index} of the step): {what}",
                *tick_us as f64 * 1e-6
            ),
            ReplayError::NoSteps => {
                write!(f, "the log holds no controller step: there is nothing to replay")
            }
        }
    }
}

impl std::error::Error for ReplayError {}

/// What a successful replay covered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplaySummary {
    /// Frames fed to the controller.
    pub frames_in: u64,
    /// Recorded frames to the controller that did not decode: skipped, as the live loop
    /// skipped (and counted) them.
    pub undecodable_in: u64,
    /// Steps run.
    pub steps: u64,
    /// Command frames compared (all equal).
    pub frames_compared: u64,
}

/// What a message is, in words.
fn kind(m: &ToPlant) -> &'static str {
    match m {
        ToPlant::HelloReply(_) => "a handshake reply",
        ToPlant::Command(_) => "a command",
        ToPlant::Heartbeat(_) => "a heartbeat",
        ToPlant::ConfigReply(_) => "a configuration reply",
        ToPlant::StepTime(_) => "a step time",
    }
}

/// The fields of two commands that differ, named as `summary.json` and `timeseries.csv` name
/// them (thrusters and groups numbered from 1), with both values.
fn command_difference(a: &ActuatorCommand, b: &ActuatorCommand) -> Vec<String> {
    let mut out = Vec::new();
    let mut field = |name: String, x: String, y: String| {
        if x != y {
            out.push(format!("{name}: recorded {x}, replayed {y}"));
        }
    };
    field("sequence number".into(), a.seq.to_string(), b.seq.to_string());
    field("tick".into(), format!("{} µs", a.tick_us), format!("{} µs", b.tick_us));
    field("answers sample".into(), a.answers_seq.to_string(), b.answers_seq.to_string());
    let tau = ["tau_x (N)", "tau_y (N)", "tau_n (N·m)"];
    for (k, name) in tau.iter().enumerate() {
        field(name.to_string(), format!("{:e}", a.tau[k]), format!("{:e}", b.tau[k]));
    }
    let bits = |w: u32, name: fn(u32) -> &'static str| {
        let set: Vec<&str> = (0..32).filter(|i| w & (1 << i) != 0).map(|i| name(1 << i)).collect();
        format!("[{}]", set.join(", "))
    };
    field("status".into(), bits(a.status, status::name), bits(b.status, status::name));
    field("alarms".into(), bits(a.alarms, alarm::name), bits(b.alarms, alarm::name));
    field("thrusters".into(), a.thrusters.len().to_string(), b.thrusters.len().to_string());
    for (k, (x, y)) in a.thrusters.iter().zip(&b.thrusters).enumerate() {
        let t = k + 1;
        field(format!("t{t} thrust (N)"), format!("{:e}", x.thrust_n), format!("{:e}", y.thrust_n));
        field(
            format!("t{t} azimuth (deg)"),
            format!("{:.6}", x.azimuth_rad.to_degrees()),
            format!("{:.6}", y.azimuth_rad.to_degrees()),
        );
    }
    let (u, v) = (&a.post_failure_utilisation, &b.post_failure_utilisation);
    field("groups".into(), u.len().to_string(), v.len().to_string());
    for (k, (x, y)) in u.iter().zip(v).enumerate() {
        field(format!("g{} post-failure utilisation", k + 1), x.to_string(), y.to_string());
    }
    out
}

/// What differs between a recorded frame and what the replay sent, in the terms of the run's
/// outputs; `None` on either side: that side sent nothing there.
pub fn difference(recorded: Option<&[u8]>, replayed: Option<&ToPlant>) -> String {
    let rec = recorded.map(|frame| {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = frame.len().min(MAX_FRAME_LEN);
        buf[..n].copy_from_slice(&frame[..n]);
        ToPlant::decode_frame(&mut buf[..n])
    });
    match (rec, replayed) {
        (None, None) => "nothing on either side".into(),
        (None, Some(m)) => format!("the log holds nothing more, the replay sent {}", kind(m)),
        (Some(Ok(m)), None) => format!("the log holds {}, the replay sent nothing", kind(&m)),
        (Some(Err(e)), _) => format!("the recorded frame does not decode ({e})"),
        (Some(Ok(ToPlant::Command(a))), Some(ToPlant::Command(b))) => {
            let d = command_difference(&a, b);
            if d.is_empty() {
                "the commands' fields agree, their encodings differ".into()
            } else {
                d.join("; ")
            }
        }
        (Some(Ok(a)), Some(b)) if std::mem::discriminant(&a) != std::mem::discriminant(b) => {
            format!("recorded {}, replayed {}", kind(&a), kind(b))
        }
        (Some(Ok(ToPlant::HelloReply(a))), Some(ToPlant::HelloReply(b)))
            if a.config_digest != b.config_digest && a.result == b.result =>
        {
            format!(
                "the handshake reply's configuration digest: recorded {:#018x}, replayed \
                 {:#018x}: the replayed controller is configured otherwise than the logged one",
                a.config_digest, b.config_digest
            )
        }
        (Some(Ok(a)), Some(b)) => format!("{}: recorded {a:?}, replayed {b:?}", kind(b)),
    }
}

/// Replays `log` into `controller`.
pub fn replay(
    log: &Log,
    controller: &mut dyn ControllerSide,
) -> Result<ReplaySummary, ReplayError> {
    let ours = LogHeader::current();
    if log.header.protocol_version != ours.protocol_version
        || log.header.schema_hash != ours.schema_hash
    {
        return Err(ReplayError::IncompatibleLog { log: log.header, ours });
    }
    let mut summary =
        ReplaySummary { frames_in: 0, undecodable_in: 0, steps: 0, frames_compared: 0 };
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut enc = [0u8; MAX_FRAME_LEN];
    let mut out: Vec<ToPlant> = Vec::new();
    let records = &log.records;
    let mut i = 0;
    while i < records.len() {
        let r = &records[i];
        match r.kind {
            RecordKind::Frame(Direction::ToController) => {
                let n = r.frame.len();
                buf[..n].copy_from_slice(&r.frame);
                match ToController::decode_frame(&mut buf[..n]) {
                    Ok(msg) => {
                        controller.receive(r.tick_us, &msg);
                        summary.frames_in += 1;
                    }
                    Err(_) => summary.undecodable_in += 1,
                }
                i += 1;
            }
            RecordKind::Frame(Direction::ToPlant) => {
                return Err(ReplayError::CommandWithoutStep { record: i });
            }
            // The parser keeps these out of `records`; nothing to replay in them.
            RecordKind::Meta | RecordKind::End => i += 1,
            RecordKind::Step => {
                let step_record = i;
                out.clear();
                controller.step(r.tick_us, &mut out);
                summary.steps += 1;
                i += 1;
                let start = i;
                while records
                    .get(i)
                    .is_some_and(|x| x.kind == RecordKind::Frame(Direction::ToPlant))
                {
                    i += 1;
                }
                let recorded = &records[start..i];
                for k in 0..recorded.len().max(out.len()) {
                    let replayed = match out.get(k) {
                        Some(m) => match m.encode_frame(&mut enc) {
                            Ok(f) => Some(f.to_vec()),
                            Err(e) => Some(format!("{e}").into_bytes()),
                        },
                        None => None,
                    };
                    let rec = recorded.get(k).map(|x| x.frame.clone());
                    if rec != replayed {
                        return Err(ReplayError::Diverged {
                            tick_us: r.tick_us,
                            record: step_record,
                            index: k,
                            what: difference(rec.as_deref(), out.get(k)),
                        });
                    }
                    summary.frames_compared += 1;
                }
            }
        }
    }
    if summary.steps == 0 {
        return Err(ReplayError::NoSteps);
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fixture::{ToyController, ToyPlant};
    use crate::engine::impair::ImpairConfig;
    use crate::engine::lockstep::run_lockstep;
    use crate::engine::run::LoopConfig;
    use crate::link::inproc_pair;
    use crate::link::record::{Recorder, parse};
    use std::path::Path;

    fn recorded_run() -> Log {
        let cfg = LoopConfig {
            duration_us: 30_000_000,
            seed: 3,
            sensor_link: ImpairConfig {
                jitter_us: 150_000,
                drop_prob: 0.1,
                duplicate_prob: 0.05,
                stale_start_prob: 0.02,
                stale_len_frames: 3,
                ..Default::default()
            },
            ..Default::default()
        };
        let (mut p, mut c) = inproc_pair();
        let mut rec = Recorder::new(Vec::new(), None).unwrap();
        run_lockstep(
            &mut ToyPlant::new(4.0, 3.0, -0.1),
            &mut ToyController::new(),
            &mut p,
            &mut c,
            &cfg,
            Some(&mut rec),
        )
        .unwrap();
        parse(&rec.finish().unwrap(), Path::new("mem")).unwrap()
    }

    #[test]
    fn a_recorded_run_replays_bit_for_bit() {
        let log = recorded_run();
        let s = replay(&log, &mut ToyController::new()).unwrap();
        assert_eq!(s.steps, 300);
        assert!(s.frames_compared >= 300 && s.frames_in > 200, "{s:?}");
    }

    /// A controller that differs from the recorded one from tick 1.5 s on.
    struct Tampered(ToyController);
    impl ControllerSide for Tampered {
        fn receive(&mut self, now_us: u64, msg: &ToController) {
            self.0.receive(now_us, msg)
        }
        fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>) {
            self.0.step(now_us, out);
            if now_us >= 1_500_000
                && let Some(ToPlant::Command(c)) = out.last_mut()
            {
                c.tau[2] = f32::from_bits(c.tau[2].to_bits() ^ 1);
            }
        }
    }

    #[test]
    fn a_divergence_names_the_first_tick() {
        let log = recorded_run();
        let e = replay(&log, &mut Tampered(ToyController::new())).unwrap_err();
        match &e {
            ReplayError::Diverged { tick_us, index, .. } => {
                assert_eq!((*tick_us, *index), (1_500_000, 0), "{e}")
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("tick 1500000 µs (t = 1.50 s"), "{e}");
        // Named as the outputs name it, with both values; the fields that agree are not listed.
        assert!(e.to_string().contains("tau_n (N·m): recorded "), "{e}");
        assert!(!e.to_string().contains("tau_x"), "{e}");
    }

    #[test]
    fn a_missing_command_is_a_divergence_too() {
        let mut log = recorded_run();
        let k = log
            .records
            .iter()
            .position(|r| r.kind == RecordKind::Frame(Direction::ToPlant) && r.tick_us == 900_000)
            .unwrap();
        log.records.remove(k);
        let e = replay(&log, &mut ToyController::new()).unwrap_err();
        assert!(matches!(e, ReplayError::Diverged { tick_us: 900_000, .. }), "{e}");
        assert!(
            e.to_string().contains("the log holds nothing more, the replay sent a command"),
            "{e}"
        );
    }

    /// A corrupt input frame is skipped and counted, as the live loop does with one; the
    /// commands then differ from the recording, since the live controller did see that frame.
    #[test]
    fn a_corrupt_input_frame_is_counted_and_the_divergence_named() {
        let mut log = recorded_run();
        let k = log
            .records
            .iter()
            .position(|r| {
                r.kind == RecordKind::Frame(Direction::ToController) && r.tick_us == 500_000
            })
            .unwrap();
        log.records[k].frame[2] ^= 0x10;
        let e = replay(&log, &mut ToyController::new()).unwrap_err();
        assert!(matches!(e, ReplayError::Diverged { tick_us: 500_000, .. }), "{e}");
    }

    #[test]
    fn a_log_of_another_schema_is_refused() {
        let mut log = recorded_run();
        log.header.schema_hash ^= 1;
        let e = replay(&log, &mut ToyController::new()).unwrap_err();
        assert!(matches!(e, ReplayError::IncompatibleLog { .. }), "{e}");
    }

    #[test]
    fn a_log_without_a_step_checks_nothing_and_says_so() {
        let mut log = recorded_run();
        log.records.retain(|r| r.kind == RecordKind::Frame(Direction::ToController));
        let e = replay(&log, &mut ToyController::new()).unwrap_err();
        assert_eq!(e, ReplayError::NoSteps);
        log.records.clear();
        assert_eq!(replay(&log, &mut ToyController::new()).unwrap_err(), ReplayError::NoSteps);
    }
}
