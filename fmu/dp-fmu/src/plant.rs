//! The plant FMU: `DpPlant` (the T-U barge, its sensors and thrusters, the scenario's
//! environment) behind FMI 3.0 co-simulation.
//!
//! `doStep(t, h)` does, with `h` any multiple of the plant step h_p = 0.05 s: take the command
//! inputs (what `DpPlant::receive` takes from the controller at `t`), switch the fault inputs,
//! advance the barge `h / h_p` plant steps, taking a sensor sample at every sensor period on
//! the way, and leave the last sample of the step (taken at `t + h`, before the plant step
//! there, as `hil run` takes it) in the outputs. The sample at t = 0 is in the outputs after
//! initialisation.

use fmi::fmi3::{Fmi3Error, Fmi3Res};
use fmi_export::FmuModel;
use fmi_export::fmi3::{CSDoStepResult, Context, DefaultLoggingCategory, UserModel};
use hil_harness::dp::faults::FaultKind;
use hil_harness::dp::plant_side::DpPlant;
use hil_harness::engine::sides::PlantSide;
use protocol::{
    ActuatorCommand, SensorSample, ThrusterCommand, ThrusterFeedback, ToController, ToPlant,
};

use crate::THRUSTERS;
use crate::params::{self, EnvParams};
use crate::wire::{finite_f32, guarded, status_code, tick_us, whole_steps};

/// The T-U barge of docs/MODEL.md in the standby preset's scenario (the harness's plant
/// side): Cummins equation with first- and second-order waves, wind, current and thruster
/// models, stepped at 0.05 s; the sensor sample, thruster feedback, true state and topside
/// accelerations out.
#[derive(FmuModel, Default, Debug)]
#[model(model_exchange = false, co_simulation = true, user_model = false)]
pub struct PlantFmu {
    /// How the command acts: 0 the generalised force tau_* on the hull (`hil run --actuation paper`), 1 the thruster commands cmd_* (`--actuation thrusters`).
    #[variable(causality = Parameter, variability = Fixed, start = 0, initial = Exact)]
    pub actuation: i32,
    /// Significant wave height of the JONSWAP sea (gamma 1.4, 200 components).
    #[variable(causality = Parameter, variability = Fixed, start = 2.0, initial = Exact)]
    pub hs_m: f64,
    /// Peak period of the sea.
    #[variable(causality = Parameter, variability = Fixed, start = 7.0, initial = Exact)]
    pub tp_s: f64,
    /// Heading the waves go towards, relative to the barge's initial heading (0 following, 90 beam from starboard, 180 head sea).
    #[variable(causality = Parameter, variability = Fixed, start = 90.0, initial = Exact)]
    pub wave_heading_deg: f64,
    /// Mean wind speed, 10-minute mean at 10 m above the water.
    #[variable(causality = Parameter, variability = Fixed, start = 15.0, initial = Exact)]
    pub wind_mps: f64,
    /// Heading the wind blows towards (the convention of wave_heading_deg).
    #[variable(causality = Parameter, variability = Fixed, start = 90.0, initial = Exact)]
    pub wind_heading_deg: f64,
    /// Current speed, uniform over the draft.
    #[variable(causality = Parameter, variability = Fixed, start = 1.0, initial = Exact)]
    pub current_mps: f64,
    /// Heading the current sets towards (the convention of wave_heading_deg).
    #[variable(causality = Parameter, variability = Fixed, start = 90.0, initial = Exact)]
    pub current_heading_deg: f64,
    /// Seed of every random process of the run (wave phases, gusts, sensor noise), as `hil run --seed` (a 32-bit one: fmi-export 0.3 has no UInt64 variables).
    #[variable(causality = Parameter, variability = Fixed, start = 1, initial = Exact)]
    pub seed: u32,
    /// The hydrodynamic database (JSON, `hil hydro`'s format); empty: the T-U barge database in the FMU's resources.
    #[variable(causality = Parameter, variability = Fixed, start = String::new(), initial = Exact)]
    pub database: String,

    /// Commanded surge force X on the hull (actuation 0).
    #[variable(causality = Input, start = 0.0)]
    pub tau_x_n: f64,
    /// Commanded sway force Y on the hull (actuation 0).
    #[variable(causality = Input, start = 0.0)]
    pub tau_y_n: f64,
    /// Commanded yaw moment N on the hull (actuation 0).
    #[variable(causality = Input, start = 0.0)]
    pub tau_n_nm: f64,
    /// How many entries of cmd_thrust_n and cmd_azimuth_rad the command has (actuation 1); a thruster past them gets zero thrust at its azimuth.
    #[variable(causality = Input, variability = Discrete, start = 8)]
    pub cmd_count: u32,
    /// Commanded thrust per thruster, in the vessel's thruster order (actuation 1).
    #[variable(causality = Input, start = [0.0; 8])]
    pub cmd_thrust_n: [f64; THRUSTERS],
    /// Commanded azimuth per thruster (body frame, 0 forward, positive to starboard; actuation 1).
    #[variable(causality = Input, start = [0.0; 8])]
    pub cmd_azimuth_rad: [f64; THRUSTERS],
    /// The command's status word (protocol::status); FAIL_SAFE (8) zeroes the thrust.
    #[variable(causality = Input, variability = Discrete, start = 0)]
    pub cmd_status: u32,
    /// Fault switch per thruster: tripped (no thrust, reported Tripped in fb_status) while true.
    #[variable(causality = Input, variability = Discrete, start = [false; 8])]
    pub fault_thruster_trip: [bool; THRUSTERS],
    /// Fault switch: no position reference sample reaches the controller while true (sensor_fresh false).
    #[variable(causality = Input, variability = Discrete, start = false)]
    pub fault_posref_dropout: bool,
    /// Fault switch: the heading holds its value at the switch and the yaw rate reads 0 while true.
    #[variable(causality = Input, variability = Discrete, start = false)]
    pub fault_heading_freeze: bool,
    /// Fault switch: north_m and east_m read NaN while true (a sensor's non-finite output).
    #[variable(causality = Input, variability = Discrete, start = false)]
    pub fault_sensor_nonfinite: bool,

    /// Whether a sensor sample was taken at this communication point (false between sensor periods and under a dropout).
    #[variable(causality = Output, variability = Discrete, start = false, initial = Exact)]
    pub sensor_fresh: bool,
    /// Sequence number of the sensor sample (one per sensor period, wrapping).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub sensor_seq: u32,
    /// Measured north position of the reference point (f32 on the wire).
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub north_m: f64,
    /// Measured east position of the reference point.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub east_m: f64,
    /// Measured down position of the reference point.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub down_m: f64,
    /// Measured roll angle.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub roll_rad: f64,
    /// Measured pitch angle.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub pitch_rad: f64,
    /// Measured heading (from North, clockwise).
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub heading_rad: f64,
    /// Measured surge velocity.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub u_mps: f64,
    /// Measured sway velocity.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub v_mps: f64,
    /// Measured heave velocity.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub w_mps: f64,
    /// Measured yaw rate.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub yaw_rate_radps: f64,
    /// True wind speed at the anemometer.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub wind_speed_mps: f64,
    /// Direction the true wind comes from (from North, clockwise).
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub wind_from_rad: f64,
    /// Validity flags of the sample (protocol::valid).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub sensor_valid: u32,
    /// Whether thruster feedback was sent at this communication point (with the sample; actuation 1).
    #[variable(causality = Output, variability = Discrete, start = false, initial = Exact)]
    pub feedback_fresh: bool,
    /// Sequence number of the thruster feedback (wrapping).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub feedback_seq: u32,
    /// Number of thrusters of the vessel (0 with actuation 0).
    #[variable(causality = Output, variability = Discrete, start = 0, initial = Exact)]
    pub n_thrusters: u32,
    /// Delivered thrust per thruster (feedback).
    #[variable(causality = Output, start = [0.0; 8], initial = Exact)]
    pub fb_thrust_n: [f64; THRUSTERS],
    /// Azimuth per thruster (feedback).
    #[variable(causality = Output, start = [0.0; 8], initial = Exact)]
    pub fb_azimuth_rad: [f64; THRUSTERS],
    /// Status per thruster (feedback): 0 available, 1 tripped, 2 degraded.
    #[variable(causality = Output, variability = Discrete, start = [0; 8], initial = Exact)]
    pub fb_status: [i32; THRUSTERS],

    /// True north position of the reference point.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_north_m: f64,
    /// True east position.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_east_m: f64,
    /// True down position.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_down_m: f64,
    /// True roll angle.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_roll_rad: f64,
    /// True pitch angle.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_pitch_rad: f64,
    /// True heading.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_heading_rad: f64,
    /// True surge velocity.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_u_mps: f64,
    /// True sway velocity.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_v_mps: f64,
    /// True heave velocity.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_w_mps: f64,
    /// True roll rate.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_p_radps: f64,
    /// True pitch rate.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_q_radps: f64,
    /// True yaw rate.
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub true_r_radps: f64,
    /// Acceleration felt at the topside (surge; body axes, gravity included: docs/MODEL.md).
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub acc_x_mps2: f64,
    /// Acceleration felt at the topside (sway).
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub acc_y_mps2: f64,
    /// Acceleration felt at the topside (heave, down positive).
    #[variable(causality = Output, start = 0.0, initial = Exact)]
    pub acc_z_mps2: f64,

    #[variable(skip = true)]
    run: Run,
    /// Set when a call panicked (wire::guarded): the instance refuses every later step.
    #[variable(skip = true)]
    poisoned: bool,
}

/// The simulation, built when initialisation ends.
#[derive(Default)]
struct Run(Option<Box<PlantRun>>);

impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(r) => write!(f, "PlantRun at {} µs", r.now_us),
            None => f.write_str("not initialised"),
        }
    }
}

struct PlantRun {
    dp: DpPlant,
    now_us: u64,
    step_us: u64,
    sample_us: u64,
    switched: Vec<FaultKind>,
    msgs: Vec<ToController>,
}

/// Logs `message` as an error of the instance and returns the error status.
pub(crate) fn fail<M: UserModel<LoggingCategory = DefaultLoggingCategory>>(
    context: &dyn Context<M>,
    message: &str,
) -> Fmi3Error {
    context.log(Fmi3Error::Error.into(), DefaultLoggingCategory::LogAll, format_args!("{message}"));
    Fmi3Error::Error
}

impl PlantFmu {
    fn env(&self) -> EnvParams {
        EnvParams {
            hs_m: self.hs_m,
            tp_s: self.tp_s,
            wave_heading_deg: self.wave_heading_deg,
            wind_mps: self.wind_mps,
            wind_heading_deg: self.wind_heading_deg,
            current_mps: self.current_mps,
            current_heading_deg: self.current_heading_deg,
        }
    }

    fn build(&self, resources: &std::path::Path) -> Result<PlantRun, String> {
        let s = params::scenario(self.actuation, 0, Some((&self.env(), u64::from(self.seed))))?;
        let db = params::database(&self.database, resources)?;
        // Keeps no samples for outputs (the FMU's outputs are its record): only t = 0 divides.
        let (dp, _) = DpPlant::new(&db, &s, u64::MAX).map_err(|e| e.to_string())?;
        Ok(PlantRun {
            dp,
            now_us: 0,
            step_us: s.plant_step_us(),
            sample_us: s.controller_period_us(),
            switched: Vec::new(),
            msgs: Vec::new(),
        })
    }

    /// The command of the inputs, as the controller's message would carry it.
    fn command(&self, now_us: u64) -> Result<ActuatorCommand, String> {
        let tau = [
            finite_f32("tau_x_n", self.tau_x_n)?,
            finite_f32("tau_y_n", self.tau_y_n)?,
            finite_f32("tau_n_nm", self.tau_n_nm)?,
        ];
        let count = self.cmd_count as usize;
        if count > THRUSTERS {
            return Err(format!("cmd_count = {count}: at most {THRUSTERS}"));
        }
        let mut thrusters = heapless::Vec::new();
        for k in 0..count {
            let c = ThrusterCommand {
                thrust_n: finite_f32(&format!("cmd_thrust_n[{k}]"), self.cmd_thrust_n[k])?,
                azimuth_rad: finite_f32(&format!("cmd_azimuth_rad[{k}]"), self.cmd_azimuth_rad[k])?,
            };
            // Cannot fail: count <= THRUSTERS, the vector's capacity.
            let _ = thrusters.push(c);
        }
        Ok(ActuatorCommand {
            seq: 0,
            tick_us: now_us,
            answers_seq: 0,
            tau,
            thrusters,
            status: self.cmd_status,
            alarms: 0,
            post_failure_utilisation: heapless::Vec::new(),
        })
    }

    /// The faults the switch inputs put in force.
    fn switched(&self) -> Vec<FaultKind> {
        let mut v: Vec<FaultKind> = (0..THRUSTERS)
            .filter(|&k| self.fault_thruster_trip[k])
            .map(|k| FaultKind::ThrusterTrip { thrusters: vec![k] })
            .collect();
        if self.fault_posref_dropout {
            v.push(FaultKind::PosrefDropout);
        }
        if self.fault_heading_freeze {
            v.push(FaultKind::HeadingFreeze);
        }
        if self.fault_sensor_nonfinite {
            v.push(FaultKind::SensorNonfinite);
        }
        v
    }

    fn show_sample(&mut self, s: Option<&SensorSample>) {
        self.sensor_fresh = s.is_some();
        let Some(s) = s else { return };
        self.sensor_seq = s.seq;
        self.north_m = f64::from(s.north_m);
        self.east_m = f64::from(s.east_m);
        self.down_m = f64::from(s.down_m);
        self.roll_rad = f64::from(s.roll_rad);
        self.pitch_rad = f64::from(s.pitch_rad);
        self.heading_rad = f64::from(s.heading_rad);
        // The plant's samples always carry both (plant::sim::Plant::sensor_sample).
        let b = s.body_velocity.unwrap_or(protocol::BodyVelocity {
            u_mps: f32::NAN,
            v_mps: f32::NAN,
            w_mps: f32::NAN,
        });
        self.u_mps = f64::from(b.u_mps);
        self.v_mps = f64::from(b.v_mps);
        self.w_mps = f64::from(b.w_mps);
        self.yaw_rate_radps = f64::from(s.yaw_rate_radps.unwrap_or(f32::NAN));
        self.wind_speed_mps = f64::from(s.wind_speed_mps);
        self.wind_from_rad = f64::from(s.wind_from_rad);
        self.sensor_valid = u32::from(s.valid);
    }

    fn show_feedback(&mut self, fb: Option<&ThrusterFeedback>) {
        self.feedback_fresh = fb.is_some();
        let Some(fb) = fb else { return };
        self.feedback_seq = fb.seq;
        for (k, t) in fb.thrusters.iter().enumerate().take(THRUSTERS) {
            self.fb_thrust_n[k] = f64::from(t.thrust_n);
            self.fb_azimuth_rad[k] = f64::from(t.azimuth_rad);
            self.fb_status[k] = status_code(t.status);
        }
    }

    /// Takes the sensor sample of `now_us` and shows it in the outputs.
    fn sample(&mut self, now_us: u64) {
        let Some(run) = self.run.0.as_mut() else { return };
        run.msgs.clear();
        run.dp.sample(now_us, &mut run.msgs);
        let msgs = std::mem::take(&mut run.msgs);
        let sensor = msgs.iter().find_map(|m| match m {
            ToController::Sensor(s) => Some(s),
            _ => None,
        });
        let feedback = msgs.iter().find_map(|m| match m {
            ToController::Thrusters(f) => Some(f),
            _ => None,
        });
        self.show_sample(sensor);
        self.show_feedback(feedback);
        if let Some(run) = self.run.0.as_mut() {
            run.msgs = msgs;
        }
    }

    /// Shows the true state and the topside accelerations.
    fn show_state(&mut self) {
        let Some(run) = self.run.0.as_ref() else { return };
        let p = run.dp.plant();
        let (eta, nu) = (p.eta(), p.nu());
        let acc = hil_harness::results::metrics::felt_acceleration(
            &p.body_acceleration(),
            &nu,
            &eta,
            &run.dp.point.from_cog_m,
        );
        [
            self.true_north_m,
            self.true_east_m,
            self.true_down_m,
            self.true_roll_rad,
            self.true_pitch_rad,
            self.true_heading_rad,
        ] = eta;
        [
            self.true_u_mps,
            self.true_v_mps,
            self.true_w_mps,
            self.true_p_radps,
            self.true_q_radps,
            self.true_r_radps,
        ] = nu;
        [self.acc_x_mps2, self.acc_y_mps2, self.acc_z_mps2] = acc;
    }

    fn step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        let run = self.run.0.as_ref().ok_or("doStep before initialisation")?;
        let (step_us, sample_us) = (run.step_us, run.sample_us);
        let now = tick_us(t_s, run.now_us)?;
        let n = whole_steps(h_s, step_us)?;
        let cmd = self.command(now)?;
        let switched = self.switched();
        let run = self.run.0.as_mut().ok_or("doStep before initialisation")?;
        if switched != run.switched {
            run.dp
                .switch_faults(now, &switched)
                .map_err(|e| format!("fault_thruster_trip: {e}"))?;
            run.switched = switched;
        }
        run.dp.receive(now, &ToPlant::Command(cmd));
        for i in 0..n {
            let t = now + i * step_us;
            if i > 0 && t.is_multiple_of(sample_us) {
                self.sample(t);
            }
            let run = self.run.0.as_mut().ok_or("no run")?;
            run.dp.step(t, step_us);
            if let Some(at) = run.dp.diverged_at_s {
                let why = run.dp.problems.last().cloned().unwrap_or_default();
                return Err(format!("the plant diverged at t = {at} s: {why}"));
            }
        }
        let end = now + n * step_us;
        if let Some(run) = self.run.0.as_mut() {
            run.now_us = end;
        }
        if end.is_multiple_of(sample_us) {
            self.sample(end);
        } else {
            self.sensor_fresh = false;
            self.feedback_fresh = false;
        }
        self.show_state();
        Ok(())
    }
}

impl UserModel for PlantFmu {
    type LoggingCategory = DefaultLoggingCategory;

    fn configurate(&mut self, context: &dyn Context<Self>) -> Result<(), Fmi3Error> {
        let mut poisoned = self.poisoned;
        let r = guarded(&mut poisoned, || {
            let run = self.build(context.resource_path())?;
            self.n_thrusters = run.dp.plant().thrusters().len() as u32;
            self.run = Run(Some(Box::new(run)));
            self.sample(0);
            self.show_state();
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
