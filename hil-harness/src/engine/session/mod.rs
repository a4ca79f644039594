//! One run in two processes: the plant side (`hil plant`) and the controller side (`hil
//! controller`) over one iceoryx2 link, started in either order.
//!
//! Besides the protocol frames of the run, the two ends exchange harness control messages
//! ([`control::Control`], sent with [`IpcEnd::send_control`]); they never reach the plant or the
//! controller and are not part of the run's digest, so the frames the sides see are those of a
//! one-process run.
//!
//! The files: [`control`] the messages, `plant` and `controller` the two sides, `wait` what a
//! side does while it waits for its peer, [`settings`](mod@settings) the scenario in words for a refusal.
//!
//! # Start handshake
//!
//! A link takes one plant side and one controller side: a second of either is refused when it
//! opens its end ([`crate::link::LinkError::EndTaken`]), before any message.
//!
//! 1. The controller side opens its end and sends an *announce* every [`ANNOUNCE_EVERY`] until
//!    it is answered: its [`protocol::Hello`] (protocol version, schema hash, role), its clock
//!    and speed-up, the digest of its scenario and the digest of its controller configuration
//!    (`controller::ControllerConfig::digest`, the one `HelloReply::config_digest` carries).
//!    Before each announce it sends its settings in words ([`settings()`], in *settings* parts).
//! 2. The plant side waits for an announce, at most [`Session::connect_timeout`]. It checks the
//!    `Hello` with [`protocol::Hello::check`] (version, then schema, then role), then the clock,
//!    the scenario digest and the configuration digest. If anything differs it sends a *refuse*
//!    naming what (for the scenario: each setting that differs, with both values, from the
//!    settings parts), and both sides stop (exit code 2; [`SessionError::is_refusal`]). Otherwise it sends *start*: its own
//!    `Hello` and, in real time, the wall-clock instant (Unix ns) both pacers start on.
//! 3. The controller side checks the plant's `Hello` and the run begins. It too gives up after
//!    [`Session::connect_timeout`] without an answer.
//!
//! # Lockstep over two processes
//!
//! Both sides step the same virtual clock ([`crate::engine::clock::LockstepClock`]). The plant side owns the sensor
//! path's impairer, the controller side the command path's. At every controller tick the plant
//! side sends the sensor frames due and then a *barrier* with the tick; the controller side takes
//! frames until that barrier, so it steps on exactly the frames a one-process run hands it. The
//! controller side sends the command frames due and a barrier at every controller tick and at
//! every plant tick a command frame is due at; each barrier names the tick of the next one (the
//! next controller tick, or the first plant tick at or after the command path's next frame due:
//! frames enter that path only at controller steps, so nothing falls due between). The plant
//! side applies the frames before the barrier, then steps; at the ticks between, no command is
//! due and it steps without waiting. The order of calls is that of
//! [`crate::engine::lockstep::run_lockstep`], and the controller side computes the same digest over the
//! same events (and writes the same log with `--record`), so the run is bit for bit the run of
//! `hil run --transport inproc`. A side waits for a barrier at most [`Session::peer_timeout`]:
//! it spins for a few tens of µs (alone on a machine the peer answers within them), then
//! sleeps until the peer's next sample wakes it ([`crate::link::wake`]), so that a waiting side
//! leaves its core to others (another run, or its own peer).
//!
//! A limit: a barrier is not acknowledged, so at most [`crate::link::ipc::SUBSCRIBER_BUFFER`] − 1
//! frames may be due in one direction at one tick; more and iceoryx2 overwrites the oldest,
//! which the sequence numbers reveal and the run stops with an error (it never goes on with a
//! lost frame).
//!
//! # Real time over two processes
//!
//! [`crate::engine::realtime::plant_loop`] and [`crate::engine::realtime::controller_loop`], paced from the
//! common start instant, each with the peer timeout.
//!
//! # End of the run and lost peers
//!
//! The controller side ends with a *done* message carrying its [`ControllerReport`](crate::engine::tick::ControllerReport) (steps,
//! digest, command-path statistics, real-time timing) and waits for the plant side's *bye* (or
//! for the plant's end to close). While it waits for anything, each side watches its peer: once
//! the peer has been silent for 50 ms of wall time, and every 50 ms after (a sleeping side wakes
//! for it), it looks at the peer's node. A node iceoryx2 reports dead (its process is gone:
//! found at that look, whatever the peer timeout), a peer whose ports
//! left the link, or silence longer than the peer timeout stops it with
//! [`SessionError::PeerLost`] (real time: [`SessionError::LoopLostPeer`]), naming the peer and
//! the tick ([`SessionError::lost_peer`]). In real time the plant goes on meanwhile with the
//! controller's last command (the actuators hold it); in lockstep nothing is simulated while a
//! side waits. A dead node's shared memory is removed on the spot
//! ([`IpcEnd::cleanup_dead_nodes`]).

pub mod control;
mod controller;
mod error;
mod plant;
pub mod settings;
mod terms;
mod wait;

pub use control::{ControlError, Peer};
pub use controller::run_controller_side;
pub use error::{Lost, Mismatch, SessionError};
pub use plant::{PlantOutcome, run_plant_side};
pub use settings::settings;
pub use terms::{ANNOUNCE_EVERY, Session, scenario_digest};

#[cfg(doc)]
use crate::link::ipc::IpcEnd;

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::engine::clock::Clock;
    use crate::engine::fixture::{ToyController, ToyPlant};
    use crate::engine::impair::ImpairConfig;
    use crate::engine::lockstep::run_lockstep;
    use crate::engine::run::LoopConfig;
    use crate::link::ipc::unique_link_name;
    use crate::link::record::Recorder;

    fn session(link: &str) -> Session {
        Session {
            link: link.into(),
            clock: Clock::Lockstep,
            scenario_digest: 1,
            config_digest: 2,
            settings: settings(&"toy", &LoopConfig::default()),
            connect_timeout: Duration::from_secs(10),
            peer_timeout: Duration::from_secs(10),
            announce_start: false,
        }
    }

    /// The two halves in two threads over iceoryx2 give the one-process run bit for bit:
    /// digest, log, counts and the plant's final state, with every impairment on.
    #[test]
    fn split_lockstep_is_the_one_process_run() {
        let cfg = LoopConfig {
            duration_us: 30_000_000,
            seed: 5,
            sensor_link: ImpairConfig {
                latency_us: 10_000,
                jitter_us: 90_000,
                drop_prob: 0.05,
                duplicate_prob: 0.05,
                reorder_prob: 0.05,
                reorder_extra_us: 250_000,
                stale_start_prob: 0.02,
                stale_len_frames: 3,
                ..Default::default()
            },
            command_link: ImpairConfig {
                latency_us: 70_000,
                jitter_us: 40_000,
                drop_prob: 0.03,
                duplicate_prob: 0.02,
                ..Default::default()
            },
            ..Default::default()
        };
        let (mut a, mut b) = crate::link::inproc_pair();
        let mut plant = ToyPlant::new(8.0, 2.0, 0.1);
        let mut rec = Recorder::new(Vec::new(), None).unwrap();
        let one = run_lockstep(
            &mut plant,
            &mut ToyController::new(),
            &mut a,
            &mut b,
            &cfg,
            Some(&mut rec),
        )
        .unwrap();
        let one_log = rec.finish().unwrap();

        let s = session(&unique_link_name("split"));
        let (outcome, two_log, split_plant) = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                let mut rec = Recorder::new(Vec::new(), None).unwrap();
                run_controller_side(&mut ToyController::new(), &cfg, &s, Some(&mut rec)).unwrap();
                rec.finish().unwrap()
            });
            let mut p = ToyPlant::new(8.0, 2.0, 0.1);
            let o = run_plant_side(&mut p, &cfg, &s).unwrap();
            (o, c.join().unwrap(), p)
        });
        assert_eq!(outcome.loop_summary, one);
        assert_eq!(two_log, one_log, "logs differ");
        assert_eq!(split_plant.north_m.to_bits(), plant.north_m.to_bits());
        assert!(one.sensor_link.dropped > 0 && one.command_link.duplicated > 0, "{one:?}");
        assert!(!crate::link::ipc::link_exists(&s.link).unwrap(), "nothing left behind");
    }

    #[test]
    fn a_mismatched_scenario_is_refused_on_both_sides() {
        let link = unique_link_name("mismatch");
        let plant_s = session(&link);
        let ctrl_s = Session {
            scenario_digest: 99,
            settings: settings(&"toy", &LoopConfig { seed: 4, ..Default::default() }),
            ..session(&link)
        };
        let cfg = LoopConfig { duration_us: 1_000_000, ..Default::default() };
        let (p, c) = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                run_controller_side::<Vec<u8>>(&mut ToyController::new(), &cfg, &ctrl_s, None)
            });
            let p = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &plant_s);
            (p, c.join().unwrap())
        });
        let p = p.unwrap_err();
        assert!(p.is_refusal(), "{p}");
        assert!(p.to_string().contains("loop.seed: plant 0, controller 4"), "{p}");
        let c = c.unwrap_err();
        assert!(c.is_refusal(), "{c}");
        assert!(c.to_string().contains("the plant refused this controller"), "{c}");
    }

    /// The same scenario with another controller configuration (another database or build) is
    /// refused by its digests.
    #[test]
    fn a_mismatched_configuration_under_the_same_scenario_is_refused() {
        let link = unique_link_name("config");
        let plant_s = session(&link);
        let ctrl_s = Session { config_digest: 3, ..session(&link) };
        let cfg = LoopConfig { duration_us: 1_000_000, ..Default::default() };
        let p = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                run_controller_side::<Vec<u8>>(&mut ToyController::new(), &cfg, &ctrl_s, None)
            });
            let p = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &plant_s);
            assert!(c.join().unwrap().is_err_and(|e| e.is_refusal()));
            p
        });
        let e = p.unwrap_err().to_string();
        assert!(e.contains("another controller configuration (digest 0x0000000000000003)"), "{e}");
    }

    #[test]
    fn a_mismatched_clock_is_refused_naming_both() {
        let link = unique_link_name("clock");
        let plant_s = session(&link);
        let ctrl_s = Session { clock: Clock::Realtime { speedup: 4.0 }, ..session(&link) };
        let cfg = LoopConfig { duration_us: 1_000_000, ..Default::default() };
        let p = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                run_controller_side::<Vec<u8>>(&mut ToyController::new(), &cfg, &ctrl_s, None)
            });
            let p = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &plant_s);
            assert!(c.join().unwrap().is_err_and(|e| e.is_refusal()));
            p
        });
        let e = p.unwrap_err().to_string();
        let want = "the controller runs with --clock realtime --speedup 4, this plant with \
                    --clock lockstep";
        assert!(e.contains(want), "{e}");
    }

    #[test]
    fn a_missing_controller_times_out_naming_it() {
        let s = Session { connect_timeout: Duration::from_millis(200), ..session("nobody") };
        let s = Session { link: unique_link_name("nobody"), ..s };
        let cfg = LoopConfig::default();
        let e = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &s).unwrap_err();
        assert!(matches!(e, SessionError::NoPeer { .. }), "{e}");
        assert!(e.to_string().starts_with("no `hil controller` on link `nobody-"), "{e}");
    }
}
