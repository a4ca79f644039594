//! Shared sample messages and proptest strategies for the protocol tests.
#![allow(dead_code)]

use proptest::prelude::*;
use protocol::*;

/// One sample of each message kind, with values that exercise every field. The golden vectors
/// in `golden/frames.txt` are the frames of exactly these.
pub fn samples() -> Vec<(&'static str, Msg)> {
    let mut fb = heapless::Vec::new();
    for i in 0..6u8 {
        let status = match i {
            2 => ThrusterStatus::Tripped,
            4 => ThrusterStatus::Degraded,
            _ => ThrusterStatus::Available,
        };
        fb.push(ThrusterState {
            thrust_n: 150_000.0 + 1000.0 * f32::from(i),
            azimuth_rad: -1.5 + 0.5 * f32::from(i),
            status,
        })
        .unwrap();
    }
    let mut cmds = heapless::Vec::new();
    for i in 0..6u8 {
        cmds.push(ThrusterCommand {
            thrust_n: 100_000.0 * f32::from(i),
            azimuth_rad: 0.25 * f32::from(i),
        })
        .unwrap();
    }
    vec![
        ("hello", Msg::C(ToController::Hello(Hello::new(Role::Plant)))),
        (
            "hello_reply",
            Msg::P(ToPlant::HelloReply(HelloReply {
                hello: Hello::new(Role::Controller),
                result: HandshakeResult::Accepted,
                config_digest: 0x0123_4567_89ab_cdef,
            })),
        ),
        (
            "sensor",
            Msg::C(ToController::Sensor(SensorSample {
                seq: 1234,
                tick_us: 3_600_000_000,
                north_m: 1.25,
                east_m: -0.75,
                down_m: 0.125,
                roll_rad: 0.01,
                pitch_rad: -0.02,
                heading_rad: 3.1,
                body_velocity: Some(BodyVelocity { u_mps: 0.1, v_mps: -0.2, w_mps: 0.05 }),
                yaw_rate_radps: None,
                wind_speed_mps: 15.0,
                wind_from_rad: 1.5707964,
                valid: valid::ALL & !valid::YAW_RATE,
            })),
        ),
        (
            "thrusters",
            Msg::C(ToController::Thrusters(ThrusterFeedback {
                seq: 77,
                tick_us: 100_000,
                thrusters: fb,
            })),
        ),
        (
            "command",
            Msg::P(ToPlant::Command(ActuatorCommand {
                seq: 1235,
                tick_us: 3_600_100_000,
                answers_seq: 1234,
                tau: [2.5e5, -6.0e5, 1.2e7],
                thrusters: cmds,
                status: status::ACTIVE | status::LAW_OBRC,
                alarms: alarm::THRUSTER_TRIPPED | alarm::CONSEQUENCE,
                post_failure_utilisation: heapless::Vec::from_slice(&[0.62, 1.35, f32::INFINITY])
                    .unwrap(),
            })),
        ),
        (
            "setpoint",
            Msg::C(ToController::Setpoint(Setpoint {
                north_m: 80.0,
                east_m: 0.0,
                heading_rad: 0.0,
            })),
        ),
        (
            "path",
            Msg::C(ToController::Path(PathSegment {
                to_north_m: 80.0,
                to_east_m: 0.0,
                heading_rad: 0.0,
                speed_mps: 0.02,
            })),
        ),
        ("mode", Msg::C(ToController::Mode(ModeSelect { law: ControlLaw::Pid, enabled: true }))),
        (
            "heartbeat_to_controller",
            Msg::C(ToController::Heartbeat(Heartbeat { role: Role::Operator, tick_us: 42 })),
        ),
        (
            "heartbeat_to_plant",
            Msg::P(ToPlant::Heartbeat(Heartbeat { role: Role::Controller, tick_us: u64::MAX })),
        ),
        (
            "config_chunk",
            Msg::C(ToController::Config(ConfigChunk {
                digest: 0xfedc_ba98_7654_3210,
                total_len: 1300,
                offset: 224,
                // A full chunk: the largest message to the controller.
                data: (0..CONFIG_CHUNK_LEN).map(|i| (i * 7 % 256) as u8).collect(),
            })),
        ),
        (
            "config_reply_accepted",
            Msg::P(ToPlant::ConfigReply(ConfigReply {
                config_digest: 0xfedc_ba98_7654_3210,
                refused: None,
            })),
        ),
        (
            "step_time",
            Msg::P(ToPlant::StepTime(StepTime { tick_us: 12_300_000, clock_ticks: 0x00ff_ffff })),
        ),
        (
            "config_reply_invalid",
            Msg::P(ToPlant::ConfigReply(ConfigReply {
                config_digest: 0x0123_4567_89ab_cdef,
                refused: Some(ConfigRefusal::Invalid {
                    field: "redundancy_groups".try_into().unwrap(),
                    reason: "a group names a thruster beyond the layout".try_into().unwrap(),
                }),
            })),
        ),
    ]
}

/// A message of either direction.
#[derive(Debug, Clone, PartialEq)]
pub enum Msg {
    /// To the controller.
    C(ToController),
    /// To the plant.
    P(ToPlant),
}

impl Msg {
    pub fn encode<'a>(&self, buf: &'a mut [u8]) -> Result<&'a [u8], Error> {
        match self {
            Msg::C(m) => m.encode_frame(buf),
            Msg::P(m) => m.encode_frame(buf),
        }
    }
}

/// Floats: with `finite`, only finite values (so `PartialEq` round trips hold); otherwise any bit
/// pattern, NaNs and infinities included.
pub fn float(finite: bool) -> BoxedStrategy<f32> {
    if finite {
        prop_oneof![
            Just(0.0f32),
            Just(-0.0f32),
            -1.0e9f32..1.0e9f32,
            any::<f32>().prop_filter("finite", |x| x.is_finite())
        ]
        .boxed()
    } else {
        any::<u32>().prop_map(f32::from_bits).boxed()
    }
}

fn role() -> impl Strategy<Value = Role> {
    prop_oneof![Just(Role::Plant), Just(Role::Controller), Just(Role::Operator)]
}

fn hello() -> impl Strategy<Value = Hello> {
    (any::<u16>(), any::<u64>(), role()).prop_map(|(version, schema_hash, role)| Hello {
        version,
        schema_hash,
        role,
    })
}

fn thruster_status() -> impl Strategy<Value = ThrusterStatus> {
    prop_oneof![
        Just(ThrusterStatus::Available),
        Just(ThrusterStatus::Tripped),
        Just(ThrusterStatus::Degraded)
    ]
}

fn hvec<T: core::fmt::Debug + Clone + 'static>(
    s: impl Strategy<Value = T> + 'static,
) -> impl Strategy<Value = heapless::Vec<T, MAX_THRUSTERS>> {
    proptest::collection::vec(s, 0..=MAX_THRUSTERS)
        .prop_map(|v| v.into_iter().collect::<heapless::Vec<T, MAX_THRUSTERS>>())
}

pub fn to_controller(finite: bool) -> impl Strategy<Value = ToController> {
    let f = move || float(finite);
    let sensor = (
        (any::<u32>(), any::<u64>(), f(), f(), f(), f(), f(), f()),
        (proptest::option::of((f(), f(), f())), proptest::option::of(f()), f(), f(), any::<u16>()),
    )
        .prop_map(|((seq, tick_us, n, e, d, r, p, h), (bv, yr, ws, wd, valid))| {
            ToController::Sensor(SensorSample {
                seq,
                tick_us,
                north_m: n,
                east_m: e,
                down_m: d,
                roll_rad: r,
                pitch_rad: p,
                heading_rad: h,
                body_velocity: bv.map(|(u, v, w)| BodyVelocity { u_mps: u, v_mps: v, w_mps: w }),
                yaw_rate_radps: yr,
                wind_speed_mps: ws,
                wind_from_rad: wd,
                valid,
            })
        });
    let thr = (any::<u32>(), any::<u64>(), hvec((f(), f(), thruster_status()))).prop_map(
        |(seq, tick_us, v)| {
            ToController::Thrusters(ThrusterFeedback {
                seq,
                tick_us,
                thrusters: v
                    .into_iter()
                    .map(|(t, a, s)| ThrusterState { thrust_n: t, azimuth_rad: a, status: s })
                    .collect(),
            })
        },
    );
    prop_oneof![
        hello().prop_map(ToController::Hello),
        sensor,
        thr,
        (f(), f(), f()).prop_map(|(n, e, h)| ToController::Setpoint(Setpoint {
            north_m: n,
            east_m: e,
            heading_rad: h
        })),
        (f(), f(), f(), f()).prop_map(|(n, e, h, s)| ToController::Path(PathSegment {
            to_north_m: n,
            to_east_m: e,
            heading_rad: h,
            speed_mps: s
        })),
        (prop_oneof![Just(ControlLaw::Obrc), Just(ControlLaw::Pid)], any::<bool>())
            .prop_map(|(law, enabled)| ToController::Mode(ModeSelect { law, enabled })),
        (role(), any::<u64>())
            .prop_map(|(role, tick_us)| ToController::Heartbeat(Heartbeat { role, tick_us })),
        (
            any::<u64>(),
            any::<u16>(),
            any::<u16>(),
            proptest::collection::vec(any::<u8>(), 0..=CONFIG_CHUNK_LEN)
        )
            .prop_map(|(digest, total_len, offset, data)| {
                ToController::Config(ConfigChunk {
                    digest,
                    total_len,
                    offset,
                    data: data.into_iter().collect(),
                })
            }),
    ]
}

fn text() -> impl Strategy<Value = heapless::String<REFUSAL_TEXT_LEN>> {
    "[a-z_. ±≥]{0,20}".prop_map(|s| s.as_str().try_into().unwrap())
}

fn refusal() -> impl Strategy<Value = ConfigRefusal> {
    prop_oneof![
        (any::<u16>(), any::<u16>()).prop_map(|(expected_offset, offset)| {
            ConfigRefusal::OutOfOrder { expected_offset, offset }
        }),
        any::<u16>().prop_map(|total_len| ConfigRefusal::TooLong { total_len }),
        Just(ConfigRefusal::Undecodable),
        any::<u64>().prop_map(|computed| ConfigRefusal::DigestMismatch { computed }),
        (text(), text()).prop_map(|(field, reason)| ConfigRefusal::Invalid { field, reason }),
        (any::<u8>(), any::<u32>()).prop_map(|(axis, rho1_per_s)| {
            ConfigRefusal::ObserverUnstable { axis, rho1_per_s }
        }),
    ]
}

pub fn to_plant(finite: bool) -> impl Strategy<Value = ToPlant> {
    let f = move || float(finite);
    let result = prop_oneof![
        Just(HandshakeResult::Accepted),
        Just(HandshakeResult::VersionMismatch),
        Just(HandshakeResult::SchemaMismatch),
        Just(HandshakeResult::RoleMismatch)
    ];
    let cmd = (
        (any::<u32>(), any::<u64>(), any::<u32>(), [f(), f(), f()]),
        (
            hvec((f(), f())),
            any::<u32>(),
            any::<u32>(),
            proptest::collection::vec(f(), 0..=MAX_GROUPS),
        ),
    )
        .prop_map(|((seq, tick_us, answers_seq, tau), (v, status, alarms, post))| {
            ToPlant::Command(ActuatorCommand {
                seq,
                tick_us,
                answers_seq,
                tau,
                thrusters: v
                    .into_iter()
                    .map(|(t, a)| ThrusterCommand { thrust_n: t, azimuth_rad: a })
                    .collect(),
                status,
                alarms,
                post_failure_utilisation: post.into_iter().collect(),
            })
        });
    prop_oneof![
        (hello(), result, any::<u64>()).prop_map(|(hello, result, config_digest)| {
            ToPlant::HelloReply(HelloReply { hello, result, config_digest })
        }),
        cmd,
        (role(), any::<u64>())
            .prop_map(|(role, tick_us)| ToPlant::Heartbeat(Heartbeat { role, tick_us })),
        (any::<u64>(), proptest::option::of(refusal())).prop_map(|(config_digest, refused)| {
            ToPlant::ConfigReply(ConfigReply { config_digest, refused })
        }),
        (any::<u64>(), any::<u32>()).prop_map(|(tick_us, clock_ticks)| ToPlant::StepTime(
            StepTime { tick_us, clock_ticks }
        )),
    ]
}

/// A small deterministic PRNG (xorshift64*), so the long robustness runs need no extra crate and
/// are reproducible from their seed.
pub struct XorShift(pub u64);

impl XorShift {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}
