//! The controller FMU: `DpController` (the `no_std` `controller` crate's `Controller<f64>`,
//! configured as `hil run` configures it) behind FMI 3.0 co-simulation.
//!
//! `doStep(t, h)`, `h` a multiple of the plant step (0.05 s) no longer than the controller
//! period (0.1 s), runs the controller if a period starts at `t` (with `h` = 0.05 s every other
//! step holds the last command); a period starting inside the step is refused. At `t` it takes
//! the messages its inputs carry, in the order the harness's plant side sends them: the
//! operator's (the handshake `Hello` and the mode at the first step, a new mode when
//! `dp_enabled` changes, the setpoint when it changes: the controller ignores a repeated one),
//! the sensor sample when `sensor_fresh`, the thruster feedback when `feedback_fresh`. Its
//! outputs are the command of the last period run, held until the next: the master passes them
//! to the plant for its step from `t` (docs/FMI.md, the order of `hil run`).

use fmi::fmi3::{Fmi3Error, Fmi3Res};
use fmi_export::FmuModel;
use fmi_export::fmi3::{CSDoStepResult, Context, DefaultLoggingCategory, UserModel};
use hil_harness::dp::controller_side::{DpController, restart_times};
use hil_harness::dp::plant_side::DpPlant;
use hil_harness::dp::scenario::{Actuation, Law};
use hil_harness::engine::sides::ControllerSide;
use protocol::{
    BodyVelocity, ControlLaw, Hello, ModeSelect, Role, SensorSample, Setpoint, ThrusterFeedback,
    ThrusterState, ToController, ToPlant,
};

use crate::THRUSTERS;
use crate::params;
use crate::plant::fail;
use crate::wire::{finite_f32, guarded, status_of, tick_us, whole_steps};

/// The DP controller of docs/MODEL.md (wave filter or pass-through, OBRC or PID, thrust
/// allocation, input checks and alarms; the firmware's core), configured for the T-U barge as
/// `hil run --preset standby` configures it: the sensor sample, thruster feedback and setpoint
/// in, the command out.
#[derive(FmuModel, Default, Debug)]
#[model(model_exchange = false, co_simulation = true, user_model = false)]
pub struct ControllerFmu {
    /// What the controller commands: 0 the generalised force tau_* (`--actuation paper`), 1 thrust and azimuth per thruster through its allocation (`--actuation thrusters`).
    #[variable(causality = Parameter, variability = Fixed, start = 0, initial = Exact)]
    pub actuation: i32,
    /// Control law: 0 the OBRC, 1 the PID.
    #[variable(causality = Parameter, variability = Fixed, start = 0, initial = Exact)]
    pub law: i32,
    /// The hydrodynamic database the controller's vessel model is derived from, as `hil run --db`; empty: the T-U barge database in the FMU's resources.
    #[variable(causality = Parameter, variability = Fixed, start = String::new(), initial = Exact)]
    pub database: String,

    /// Whether a new sensor sample is at the inputs (false: none arrived this period).
    #[variable(causality = Input, variability = Discrete, start = true)]
    pub sensor_fresh: bool,
    /// Sequence number of the sample (the controller flags a gap).
    #[variable(causality = Input, variability = Discrete, start = 0)]
    pub sensor_seq: u32,
    /// Measured north position of the reference point; a non-finite value is the controller's to reject (SENSOR_INVALID), as on the wire.
    #[variable(causality = Input, start = 0.0)]
    pub north_m: f64,
    /// Measured east position of the reference point.
    #[variable(causality = Input, start = 0.0)]
    pub east_m: f64,
    /// Measured down position of the reference point.
    #[variable(causality = Input, start = 0.0)]
    pub down_m: f64,
    /// Measured roll angle.
    #[variable(causality = Input, start = 0.0)]
    pub roll_rad: f64,
    /// Measured pitch angle.
    #[variable(causality = Input, start = 0.0)]
    pub pitch_rad: f64,
    /// Measured heading (from North, clockwise).
    #[variable(causality = Input, start = 0.0)]
    pub heading_rad: f64,
    /// Measured surge velocity.
    #[variable(causality = Input, start = 0.0)]
    pub u_mps: f64,
    /// Measured sway velocity.
    #[variable(causality = Input, start = 0.0)]
    pub v_mps: f64,
    /// Measured heave velocity.
    #[variable(causality = Input, start = 0.0)]
    pub w_mps: f64,
    /// Measured yaw rate.
    #[variable(causality = Input, start = 0.0)]
    pub yaw_rate_radps: f64,
    /// True wind speed at the anemometer.
    #[variable(causality = Input, start = 0.0)]
    pub wind_speed_mps: f64,
    /// Direction the true wind comes from.
    #[variable(causality = Input, start = 0.0)]
    pub wind_from_rad: f64,
    /// Validity flags of the sample (protocol::valid; 255 all valid).
    #[variable(causality = Input, variability = Discrete, start = 255)]
    pub sensor_valid: u32,
    /// Whether new thruster feedback is at the inputs (actuation 1).
    #[variable(causality = Input, variability = Discrete, start = true)]
    pub feedback_fresh: bool,
    /// Sequence number of the feedback.
    #[variable(causality = Input, variability = Discrete, start = 0)]
    pub feedback_seq: u32,
    /// Delivered thrust per thruster (feedback).
    #[variable(causality = Input, start = [0.0; 8])]
    pub fb_thrust_n: [f64; THRUSTERS],
    /// Azimuth per thruster (feedback).
    #[variable(causality = Input, start = [0.0; 8])]
    pub fb_azimuth_rad: [f64; THRUSTERS],
    /// Status per thruster (feedback): 0 available, 1 tripped, 2 degraded.
    #[variable(causality = Input, variability = Discrete, start = [0; 8])]
    pub fb_status: [i32; THRUSTERS],
    /// Station-keeping point, north.
    #[variable(causality = Input, start = 0.0)]
    pub setpoint_north_m: f64,
    /// Station-keeping point, east.
    #[variable(causality = Input, start = 0.0)]
    pub setpoint_east_m: f64,
    /// Station-keeping heading.
    #[variable(causality = Input, start = 0.0)]
    pub setpoint_heading_rad: f64,
    /// DP on (true) or standing by with zero thrust (false).
    #[variable(causality = Input, variability = Discrete, start = true)]
    pub dp_enabled: bool,

    /// Commanded surge force X.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub tau_x_n: f64,
    /// Commanded sway force Y.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub tau_y_n: f64,
    /// Commanded yaw moment N.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub tau_n_nm: f64,
    /// How many entries of cmd_thrust_n and cmd_azimuth_rad the command has (0 with actuation 0).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub cmd_count: u32,
    /// Commanded thrust per thruster.
    #[variable(causality = Output, start = [0.0; 8], initial = Exact)]
    pub cmd_thrust_n: [f64; THRUSTERS],
    /// Commanded azimuth per thruster.
    #[variable(causality = Output, start = [0.0; 8], initial = Exact)]
    pub cmd_azimuth_rad: [f64; THRUSTERS],
    /// Status word (protocol::status: 1 ACTIVE, 2 LAW_OBRC, 4 DEAD_RECKONING, 8 FAIL_SAFE, 16 SATURATED, 32 TAU_ONLY, 64 TRACKING_PATH).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub cmd_status: u32,
    /// Alarm word (protocol::alarm, docs/PROTOCOL.md).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub cmd_alarms: u32,

    #[variable(skip = true)]
    run: Run,
    /// Set when a call panicked (wire::guarded): the instance refuses every later step.
    #[variable(skip = true)]
    poisoned: bool,
}

#[derive(Default)]
struct Run(Option<Box<ControllerRun>>);

impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(r) => write!(f, "ControllerRun at {} µs", r.now_us),
            None => f.write_str("not initialised"),
        }
    }
}

struct ControllerRun {
    ctl: DpController,
    law: ControlLaw,
    now_us: u64,
    step_us: u64,
    period_us: u64,
    thrusters: usize,
    mode: Option<ModeSelect>,
    setpoint: Option<Setpoint>,
    out: Vec<ToPlant>,
}

impl ControllerFmu {
    fn build(&self, resources: &std::path::Path) -> Result<ControllerRun, String> {
        let s = params::scenario(self.actuation, self.law, None)?;
        let db = params::database(&self.database, resources)?;
        // The configuration `hil run` gives its controller (cli::setup::controller_config): the
        // plant is built once to derive the controller's vessel model.
        let (_, ccfg) = DpPlant::new(&db, &s, u64::MAX).map_err(|e| e.to_string())?;
        let ctl = DpController::new(ccfg, restart_times(&s)).map_err(|e| e.to_string())?;
        Ok(ControllerRun {
            ctl,
            law: match s.controller {
                Law::Obrc => ControlLaw::Obrc,
                Law::Pid => ControlLaw::Pid,
            },
            now_us: 0,
            step_us: s.plant_step_us(),
            period_us: s.controller_period_us(),
            thrusters: match s.actuation {
                Actuation::Paper => 0,
                Actuation::Thrusters => s.vessel.thrusters.len(),
            },
            mode: None,
            setpoint: None,
            out: Vec::new(),
        })
    }

    /// The messages the inputs carry at `now_us`, in the plant side's order.
    fn inbox(&self, run: &ControllerRun, now_us: u64) -> Result<Vec<ToController>, String> {
        let mut inbox = Vec::new();
        let mode = ModeSelect { law: run.law, enabled: self.dp_enabled };
        if run.mode.is_none() {
            inbox.push(ToController::Hello(Hello::new(Role::Plant)));
        }
        if run.mode != Some(mode) {
            inbox.push(ToController::Mode(mode));
        }
        let setpoint = Setpoint {
            north_m: finite_f32("setpoint_north_m", self.setpoint_north_m)?,
            east_m: finite_f32("setpoint_east_m", self.setpoint_east_m)?,
            heading_rad: finite_f32("setpoint_heading_rad", self.setpoint_heading_rad)?,
        };
        if run.setpoint != Some(setpoint) {
            inbox.push(ToController::Setpoint(setpoint));
        }
        if self.sensor_fresh {
            let valid = u16::try_from(self.sensor_valid).map_err(|_| {
                format!("sensor_valid = {} is not a 16-bit word", self.sensor_valid)
            })?;
            // The sensor values go on as the wire would carry them, finite or not: judging them
            // is the controller's input check.
            inbox.push(ToController::Sensor(SensorSample {
                seq: self.sensor_seq,
                tick_us: now_us,
                north_m: self.north_m as f32,
                east_m: self.east_m as f32,
                down_m: self.down_m as f32,
                roll_rad: self.roll_rad as f32,
                pitch_rad: self.pitch_rad as f32,
                heading_rad: self.heading_rad as f32,
                body_velocity: Some(BodyVelocity {
                    u_mps: self.u_mps as f32,
                    v_mps: self.v_mps as f32,
                    w_mps: self.w_mps as f32,
                }),
                yaw_rate_radps: Some(self.yaw_rate_radps as f32),
                wind_speed_mps: self.wind_speed_mps as f32,
                wind_from_rad: self.wind_from_rad as f32,
                valid,
            }));
        }
        if self.feedback_fresh && run.thrusters > 0 {
            let mut fb = ThrusterFeedback {
                seq: self.feedback_seq,
                tick_us: now_us,
                thrusters: heapless::Vec::new(),
            };
            for k in 0..run.thrusters.min(THRUSTERS) {
                let t = ThrusterState {
                    thrust_n: self.fb_thrust_n[k] as f32,
                    azimuth_rad: self.fb_azimuth_rad[k] as f32,
                    status: status_of(self.fb_status[k], k)?,
                };
                // Cannot fail: at most THRUSTERS entries, the vector's capacity.
                let _ = fb.thrusters.push(t);
            }
            inbox.push(ToController::Thrusters(fb));
        }
        Ok(inbox)
    }

    fn show(&mut self, out: &[ToPlant]) {
        for m in out {
            if let ToPlant::Command(c) = m {
                [self.tau_x_n, self.tau_y_n, self.tau_n_nm] = c.tau.map(f64::from);
                self.cmd_count = c.thrusters.len() as u32;
                self.cmd_thrust_n = [0.0; THRUSTERS];
                self.cmd_azimuth_rad = [0.0; THRUSTERS];
                for (k, t) in c.thrusters.iter().enumerate() {
                    self.cmd_thrust_n[k] = f64::from(t.thrust_n);
                    self.cmd_azimuth_rad[k] = f64::from(t.azimuth_rad);
                }
                self.cmd_status = c.status;
                self.cmd_alarms = c.alarms;
            }
        }
    }

    fn step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        let mut run = self.run.0.take().ok_or("doStep before initialisation")?;
        let result = self.step_run(&mut run, t_s, h_s);
        self.run = Run(Some(run));
        result
    }

    fn step_run(&mut self, run: &mut ControllerRun, t_s: f64, h_s: f64) -> Result<(), String> {
        let now = tick_us(t_s, run.now_us)?;
        let n = whole_steps(h_s, run.step_us)?;
        // One command per communication step: a step over more than one controller period
        // would hand the plant one command for periods the controller ran with different ones.
        if n * run.step_us > run.period_us {
            return Err(format!(
                "communicationStepSize = {h_s} s is longer than the controller period {} s",
                run.period_us as f64 / 1e6
            ));
        }
        // The controller computes its command from the inputs of the communication point, so
        // its periods must start at communication points, never inside a step.
        if let Some(i) = (1..n).find(|i| (now + i * run.step_us).is_multiple_of(run.period_us)) {
            return Err(format!(
                "a controller period starts at {} s, inside the step from {t_s} s: the \
                 communication points must fall on the controller's periods ({} s)",
                (now + i * run.step_us) as f64 / 1e6,
                run.period_us as f64 / 1e6
            ));
        }
        if now.is_multiple_of(run.period_us) {
            for msg in self.inbox(run, now)? {
                match &msg {
                    ToController::Mode(m) => run.mode = Some(*m),
                    ToController::Setpoint(s) => run.setpoint = Some(*s),
                    _ => {}
                }
                run.ctl.receive(now, &msg);
            }
            run.out.clear();
            run.ctl.step(now, &mut run.out);
            let out = std::mem::take(&mut run.out);
            self.show(&out);
            run.out = out;
        }
        run.now_us = now + n * run.step_us;
        Ok(())
    }
}

impl UserModel for ControllerFmu {
    type LoggingCategory = DefaultLoggingCategory;

    fn configurate(&mut self, context: &dyn Context<Self>) -> Result<(), Fmi3Error> {
        let mut poisoned = self.poisoned;
        let r = guarded(&mut poisoned, || {
            let run = self.build(context.resource_path())?;
            self.run = Run(Some(Box::new(run)));
            Ok(())
        });
        self.poisoned = poisoned;
        r.map_err(|e| fail(context, &e))
    }

    fn calculate_values(&mut self, _context: &dyn Context<Self>) -> Result<Fmi3Res, Fmi3Error> {
        // The outputs are set by the step that changes them.
        Ok(Fmi3Res::OK)
    }

    fn do_step(
        &mut self,
        context: &mut dyn Context<Self>,
        current_communication_point: f64,
        communication_step_size: f64,
        _no_set_fmu_state_prior_to_current_point: bool,
    ) -> Result<CSDoStepResult, Fmi3Error> {
        let mut poisoned = self.poisoned;
        let r = guarded(&mut poisoned, || {
            self.step(current_communication_point, communication_step_size)
        });
        self.poisoned = poisoned;
        r.map_err(|e| fail(&*context, &e))?;
        let end = current_communication_point + communication_step_size;
        context.set_time(end);
        Ok(CSDoStepResult::completed(end))
    }
}
