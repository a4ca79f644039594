//! The messages, grouped by the direction they travel.
//!
//! Units: SI throughout (m, s, N, N·m, rad, m/s). Angles in radians. Positions are those of the
//! vessel's reference point in a local North-East-Down frame whose origin the operator chooses
//! near the work site (the jacket centre, for a float-over), so that `f32` keeps millimetre
//! resolution: f32 has a 24-bit mantissa, so within ±16 km a position is resolved to 1 mm.
//!
//! Time is always an integer tick in microseconds of the harness clock (`tick_us`), never a float
//! running sum.

use heapless::Vec;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

/// The largest number of thrusters any message can describe.
///
/// Eight covers the usual DP2/DP3 layouts of barges and construction vessels (the default layout of
/// this project has six). Raising it changes the schema hash, so both sides must be rebuilt.
pub const MAX_THRUSTERS: usize = 8;

/// The largest number of redundancy groups (thrusters that fail together, e.g. on one
/// switchboard) a controller checks in its consequence analysis.
pub const MAX_GROUPS: usize = 8;

/// Who is speaking on a link.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The vessel simulator (or, on a real vessel, the sensor and thruster interface).
    Plant,
    /// The DP controller.
    Controller,
    /// An operator station sending setpoints and mode changes.
    Operator,
}

/// The first message each side sends. The receiver checks it with [`Hello::check`].
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hello {
    /// [`crate::PROTOCOL_VERSION`] of the sender's build.
    pub version: u16,
    /// [`crate::schema_hash`] of the sender's build: differs whenever any message layout differs.
    pub schema_hash: u64,
    /// The sender's role.
    pub role: Role,
}

/// Outcome of a handshake, carried in [`HelloReply`].
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandshakeResult {
    /// Version, schema and role all matched.
    Accepted,
    /// The protocol versions differ.
    VersionMismatch,
    /// The versions match but the message layouts differ.
    SchemaMismatch,
    /// The peer is not in the role this side expects.
    RoleMismatch,
}

/// The controller's answer to a [`Hello`].
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub struct HelloReply {
    /// The replying side's own identity.
    pub hello: Hello,
    /// What the replying side concluded about the peer's [`Hello`].
    pub result: HandshakeResult,
    /// A digest of the configuration the controller runs (vessel model, gains, thruster layout),
    /// so that the operator can tell which build and settings answered. Zero when not computed.
    pub config_digest: u64,
}

/// Bit flags of [`SensorSample::valid`]: set when the field holds a usable measurement.
pub mod valid {
    /// North and east position.
    pub const POSITION_NE: u16 = 1 << 0;
    /// Down position (heave of the reference point).
    pub const DOWN: u16 = 1 << 1;
    /// Roll angle.
    pub const ROLL: u16 = 1 << 2;
    /// Pitch angle.
    pub const PITCH: u16 = 1 << 3;
    /// Heading (gyro compass).
    pub const HEADING: u16 = 1 << 4;
    /// Body velocities u, v, w.
    pub const BODY_VELOCITY: u16 = 1 << 5;
    /// Yaw rate r.
    pub const YAW_RATE: u16 = 1 << 6;
    /// Wind speed and direction.
    pub const WIND: u16 = 1 << 7;
    /// Every flag defined above.
    pub const ALL: u16 = 0xFF;
}

/// Body-fixed linear velocities of the reference point.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq)]
pub struct BodyVelocity {
    /// Surge velocity u (m/s, positive forward).
    pub u_mps: f32,
    /// Sway velocity v (m/s, positive to starboard).
    pub v_mps: f32,
    /// Heave velocity w (m/s, positive down).
    pub w_mps: f32,
}

/// One sample of the position reference, motion and wind sensors.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq)]
pub struct SensorSample {
    /// Sequence number, incremented by one per sample, wrapping.
    pub seq: u32,
    /// Sample time (µs of the harness clock).
    pub tick_us: u64,
    /// North position of the reference point (m).
    pub north_m: f32,
    /// East position of the reference point (m).
    pub east_m: f32,
    /// Down position of the reference point (m).
    pub down_m: f32,
    /// Roll angle φ (rad).
    pub roll_rad: f32,
    /// Pitch angle θ (rad).
    pub pitch_rad: f32,
    /// Heading ψ (rad, from North, clockwise positive).
    pub heading_rad: f32,
    /// Body velocities, when a velocity reference is fitted.
    pub body_velocity: Option<BodyVelocity>,
    /// Yaw rate r (rad/s), when a rate gyro is fitted.
    pub yaw_rate_radps: Option<f32>,
    /// True wind speed at the anemometer (m/s).
    pub wind_speed_mps: f32,
    /// Direction the true wind comes *from* (rad, from North, clockwise).
    pub wind_from_rad: f32,
    /// Validity flags, see [`valid`].
    pub valid: u16,
}

/// The state a thruster reports.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThrusterStatus {
    /// Running and following its commands.
    Available,
    /// Stopped by its own protection; produces no thrust.
    Tripped,
    /// Running with reduced capacity or with a known defect.
    Degraded,
}

/// What one thruster reports back.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq)]
pub struct ThrusterState {
    /// Delivered thrust (N), as measured or estimated from shaft speed and pitch.
    pub thrust_n: f32,
    /// Azimuth angle of the thrust (rad, in the body frame, 0 = forward, positive to starboard).
    pub azimuth_rad: f32,
    /// The thruster's own status.
    pub status: ThrusterStatus,
}

/// Feedback of every thruster, in the order of the controller's thruster layout.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq)]
pub struct ThrusterFeedback {
    /// Sequence number, incremented by one per message, wrapping.
    pub seq: u32,
    /// Time of the feedback (µs of the harness clock).
    pub tick_us: u64,
    /// One entry per thruster, at most [`MAX_THRUSTERS`].
    pub thrusters: Vec<ThrusterState, MAX_THRUSTERS>,
}

/// The command for one thruster.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq)]
pub struct ThrusterCommand {
    /// Commanded thrust (N, non-negative for azimuth thrusters).
    pub thrust_n: f32,
    /// Commanded azimuth (rad, body frame, 0 = forward, positive to starboard).
    pub azimuth_rad: f32,
}

/// Bit flags of [`ActuatorCommand::status`].
pub mod status {
    /// The controller is running its control law (cleared while disabled or in fail-safe).
    pub const ACTIVE: u32 = 1 << 0;
    /// The OBRC law produced this command (else the PID).
    pub const LAW_OBRC: u32 = 1 << 1;
    /// The position used is predicted by the estimator (dead reckoning): the sensor input is lost
    /// or rejected and the hold-over time has not yet run out.
    pub const DEAD_RECKONING: u32 = 1 << 2;
    /// The declared fail-safe is in force: zero thrust demanded, thrusters left at their azimuth.
    pub const FAIL_SAFE: u32 = 1 << 3;
    /// The demand could not be met by the available thrusters (allocation saturated).
    pub const SATURATED: u32 = 1 << 4;
    /// `tau` was applied directly (the paper's actuation); the thruster list is empty.
    pub const TAU_ONLY: u32 = 1 << 5;
    /// A reference model is moving the setpoint along a path.
    pub const TRACKING_PATH: u32 = 1 << 6;

    /// The name of one status bit (its constant's name), `"UNKNOWN"` for any other value.
    pub const fn name(bit: u32) -> &'static str {
        match bit {
            ACTIVE => "ACTIVE",
            LAW_OBRC => "LAW_OBRC",
            DEAD_RECKONING => "DEAD_RECKONING",
            FAIL_SAFE => "FAIL_SAFE",
            SATURATED => "SATURATED",
            TAU_ONLY => "TAU_ONLY",
            TRACKING_PATH => "TRACKING_PATH",
            _ => "UNKNOWN",
        }
    }
}

/// Bit flags of [`ActuatorCommand::alarms`]. An alarm stays set while its cause lasts.
pub mod alarm {
    /// A sensor value was not finite or out of range and was rejected.
    pub const SENSOR_INVALID: u32 = 1 << 0;
    /// No fresh sensor sample arrived within the timeout.
    pub const SENSOR_TIMEOUT: u32 = 1 << 1;
    /// The sensor sequence numbers jumped (samples lost).
    pub const SENSOR_SEQ_GAP: u32 = 1 << 2;
    /// A thruster reported itself tripped.
    pub const THRUSTER_TRIPPED: u32 = 1 << 3;
    /// A thruster's feedback disagreed with its command for longer than the set time; it was
    /// dropped from the allocation.
    pub const THRUSTER_MISMATCH: u32 = 1 << 4;
    /// Thruster feedback is missing or stale.
    pub const FEEDBACK_TIMEOUT: u32 = 1 << 5;
    /// The position jumped by more than the configured limit between samples.
    pub const POSITION_JUMP: u32 = 1 << 6;
    /// The heading sensor output has not changed for longer than the configured time.
    pub const HEADING_FROZEN: u32 = 1 << 7;
    /// The allocation could not meet the demand.
    pub const CAPACITY: u32 = 1 << 8;
    /// An operator message was rejected (non-finite or out of range).
    pub const OPERATOR_INVALID: u32 = 1 << 9;
    /// The heartbeat of the peer was lost, or messages were lost at the receiver (overload).
    pub const LINK_LOST: u32 = 1 << 10;
    /// The controller itself failed (a firmware panic, or a configuration that fails its own
    /// check); it sends one fail-safe command with this alarm and stops.
    pub const INTERNAL_FAULT: u32 = 1 << 11;
    /// Consequence analysis: if one of the configured redundancy groups failed now, the
    /// thrusters left could not hold the present load (post-failure utilisation above the
    /// configured limit; see [`super::ActuatorCommand::post_failure_utilisation`]).
    pub const CONSEQUENCE: u32 = 1 << 12;
    /// A thruster reported itself degraded (running with reduced capacity or a known defect,
    /// [`super::ThrusterStatus::Degraded`]). It stays in the allocation: the status carries no
    /// capacity, so the allocation cannot plan with one.
    pub const THRUSTER_DEGRADED: u32 = 1 << 13;

    /// The name of one alarm bit (its constant's name), `"UNKNOWN"` for any other value.
    pub const fn name(bit: u32) -> &'static str {
        match bit {
            SENSOR_INVALID => "SENSOR_INVALID",
            SENSOR_TIMEOUT => "SENSOR_TIMEOUT",
            SENSOR_SEQ_GAP => "SENSOR_SEQ_GAP",
            THRUSTER_TRIPPED => "THRUSTER_TRIPPED",
            THRUSTER_MISMATCH => "THRUSTER_MISMATCH",
            FEEDBACK_TIMEOUT => "FEEDBACK_TIMEOUT",
            POSITION_JUMP => "POSITION_JUMP",
            HEADING_FROZEN => "HEADING_FROZEN",
            CAPACITY => "CAPACITY",
            OPERATOR_INVALID => "OPERATOR_INVALID",
            LINK_LOST => "LINK_LOST",
            INTERNAL_FAULT => "INTERNAL_FAULT",
            CONSEQUENCE => "CONSEQUENCE",
            THRUSTER_DEGRADED => "THRUSTER_DEGRADED",
            _ => "UNKNOWN",
        }
    }
}

/// The controller's output for one period.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq)]
pub struct ActuatorCommand {
    /// Sequence number, incremented by one per command, wrapping.
    pub seq: u32,
    /// Time at which the command was computed (µs of the harness clock).
    pub tick_us: u64,
    /// Sequence number of the [`SensorSample`] this command answers.
    pub answers_seq: u32,
    /// Generalised force demanded in the body frame: [X (N), Y (N), N (N·m)].
    pub tau: [f32; 3],
    /// Per-thruster commands in layout order; empty when [`status::TAU_ONLY`] is set.
    pub thrusters: Vec<ThrusterCommand, MAX_THRUSTERS>,
    /// Status word, see [`status`].
    pub status: u32,
    /// Alarm word, see [`alarm`].
    pub alarms: u32,
    /// The consequence analysis: per configured redundancy group, in the configuration's
    /// order, the utilisation (–) of the present load on the thrusters left if that group were
    /// lost now (above 1: could not be held; infinite: the thrusters left cannot produce it).
    /// Empty when the controller has no groups or does not allocate to thrusters.
    pub post_failure_utilisation: Vec<f32, MAX_GROUPS>,
}

/// A station-keeping point and heading.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// North coordinate (m).
    pub north_m: f32,
    /// East coordinate (m).
    pub east_m: f32,
    /// Heading (rad, from North, clockwise).
    pub heading_rad: f32,
}

/// A straight path from the current setpoint to a new point at a given speed.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq)]
pub struct PathSegment {
    /// North coordinate of the end point (m).
    pub to_north_m: f32,
    /// East coordinate of the end point (m).
    pub to_east_m: f32,
    /// Heading to hold along the path and at its end (rad).
    pub heading_rad: f32,
    /// Speed along the path (m/s, positive).
    pub speed_mps: f32,
}

/// Which control law runs.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlLaw {
    /// The observer-based robust controller.
    Obrc,
    /// The PID controller.
    Pid,
}

/// Operator mode selection.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModeSelect {
    /// The law to run.
    pub law: ControlLaw,
    /// `true` to run DP, `false` to stand by with zero thrust.
    pub enabled: bool,
}

/// A keep-alive, sent by each side at least once per its configured heartbeat period.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub struct Heartbeat {
    /// The sender's role.
    pub role: Role,
    /// Time of sending (µs of the harness clock).
    pub tick_us: u64,
}

/// Bytes of a configuration one [`ConfigChunk`] carries at most: with the variant index (1 byte),
/// the other fields (at most 10 + 3 + 3 bytes) and the length of `data` (2) a chunk is at most
/// 243 bytes, within [`crate::MAX_PAYLOAD_LEN`].
pub const CONFIG_CHUNK_LEN: usize = 224;

/// The longest configuration encoding a controller accepts (bytes).
pub const MAX_CONFIG_LEN: usize = 2048;

/// One piece of a configuration load (see the crate documentation, *Configuration load*).
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq, Eq)]
pub struct ConfigChunk {
    /// The digest of the whole configuration (`ControllerConfig::digest`), the same in every
    /// chunk of one load.
    pub digest: u64,
    /// Length of the whole encoding (bytes, at most [`MAX_CONFIG_LEN`]).
    pub total_len: u16,
    /// Where this chunk's bytes start in the encoding (bytes); 0 begins a new load.
    pub offset: u16,
    /// The bytes, at most [`CONFIG_CHUNK_LEN`].
    pub data: Vec<u8, CONFIG_CHUNK_LEN>,
}

/// Longest text of a [`ConfigRefusal::Invalid`] field name or reason (bytes).
pub const REFUSAL_TEXT_LEN: usize = 64;

/// Why a controller refused a configuration load.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq, Eq)]
pub enum ConfigRefusal {
    /// A chunk did not continue the load: its offset is not where the previous one ended, or its
    /// length or digest differ from the first chunk's.
    OutOfOrder {
        /// The offset expected.
        expected_offset: u16,
        /// The offset received.
        offset: u16,
    },
    /// The encoding is longer than [`MAX_CONFIG_LEN`], or a chunk runs past `total_len`.
    TooLong {
        /// The length announced (bytes).
        total_len: u16,
    },
    /// The bytes are not a configuration of this controller's build.
    Undecodable,
    /// The decoded configuration's digest is not the one announced.
    DigestMismatch {
        /// The digest of what was decoded.
        computed: u64,
    },
    /// The configuration fails its check (`ControllerConfig::check`).
    Invalid {
        /// The field (its path in `ControllerConfig`).
        field: heapless::String<REFUSAL_TEXT_LEN>,
        /// What is wrong with it.
        reason: heapless::String<REFUSAL_TEXT_LEN>,
    },
    /// The OBRC's discrete observer would be unstable at the configured period.
    ObserverUnstable {
        /// The axis (0 surge, 1 sway, 2 yaw).
        axis: u8,
        /// The ρ1 at which it was found (s⁻¹, rounded down).
        rho1_per_s: u32,
    },
}

/// The controller's answer to the last [`ConfigChunk`] of a load.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq, Eq)]
pub struct ConfigReply {
    /// The digest of the configuration the controller runs after the load: the loaded one when
    /// accepted, the one it ran before when refused.
    pub config_digest: u64,
    /// `None` when accepted, else why not.
    pub refused: Option<ConfigRefusal>,
}

/// How long a controller took over one step, by its own clock: sent by the firmware after each
/// command, so that a harness can show the DP computer's compute time, not the emulator's (QEMU
/// answers at the host's speed; under `-icount` the firmware's clock counts the instructions it
/// ran). A host-native controller does not send it.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepTime {
    /// The step's tick (µs of the harness clock), as in the command it follows.
    pub tick_us: u64,
    /// Ticks of the controller's clock from taking the step's trigger to handing its command
    /// to the link (the firmware: SysTick on the 25 MHz system clock of `mps2-an386`).
    pub clock_ticks: u32,
}

/// Everything that travels *to* the controller: from the plant and from the operator.
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq)]
pub enum ToController {
    /// Handshake opener.
    Hello(Hello),
    /// A sensor sample.
    Sensor(SensorSample),
    /// Thruster feedback.
    Thrusters(ThrusterFeedback),
    /// A new station-keeping point.
    Setpoint(Setpoint),
    /// A straight path to follow.
    Path(PathSegment),
    /// Mode selection.
    Mode(ModeSelect),
    /// Keep-alive.
    Heartbeat(Heartbeat),
    /// A piece of a configuration load.
    Config(ConfigChunk),
}

/// Everything that travels *from* the controller to the plant (and the operator display).
#[derive(Serialize, Deserialize, Schema, Debug, Clone, PartialEq)]
pub enum ToPlant {
    /// Handshake answer.
    HelloReply(HelloReply),
    /// The command for this period.
    Command(ActuatorCommand),
    /// Keep-alive.
    Heartbeat(Heartbeat),
    /// The answer to a configuration load.
    ConfigReply(ConfigReply),
    /// The controller's own measure of the step it has just run (after its command).
    StepTime(StepTime),
}
