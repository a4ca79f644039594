//! The DP controller side: the host-native firmware core behind [`ControllerSide`].

use crate::dp::SetupError;
use crate::dp::faults::FaultKind;
use crate::dp::scenario::Scenario;
use crate::engine::sides::ControllerSide;
use controller::{Controller, ControllerConfig};
use protocol::{HelloReply, ToController, ToPlant};

/// The host-native controller side: `controller::Controller<f64>` in process.
pub struct DpController {
    cfg: ControllerConfig,
    ctl: Controller<f64>,
    inbox: Vec<ToController>,
    replies: Vec<ToPlant>,
    restarts: Vec<f64>,
    restarted: usize,
}

impl DpController {
    /// Builds it; `restarts_s` are the times of `controller-restart` faults.
    pub fn new(cfg: ControllerConfig, restarts_s: Vec<f64>) -> Result<Self, SetupError> {
        let ctl = cfg.try_build::<f64>().map_err(SetupError::Controller)?;
        Ok(DpController {
            cfg,
            ctl,
            inbox: Vec::new(),
            replies: Vec::new(),
            restarts: restarts_s,
            restarted: 0,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<f64> {
        &self.ctl
    }
}

impl ControllerSide for DpController {
    fn receive(&mut self, _now_us: u64, msg: &ToController) {
        if let ToController::Hello(h) = msg {
            let reply = HelloReply::answering(h, self.ctl.config_digest());
            self.replies.push(ToPlant::HelloReply(reply));
        }
        self.inbox.push(msg.clone());
    }

    fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>) {
        let t_s = now_us as f64 * 1e-6;
        if self.restarts.get(self.restarted).is_some_and(|&r| t_s >= r) {
            self.restarted += 1;
            if let Ok(c) = self.cfg.try_build::<f64>() {
                self.ctl = c;
            }
        }
        out.append(&mut self.replies);
        let cmd = self.ctl.step(now_us, &self.inbox);
        self.inbox.clear();
        out.push(ToPlant::Command(cmd));
    }
}

/// The times of the scenario's `controller-restart` faults (s), sorted.
pub fn restart_times(s: &Scenario) -> Vec<f64> {
    let mut v: Vec<f64> = s
        .faults
        .iter()
        .filter(|f| matches!(f.kind, FaultKind::ControllerRestart))
        .map(|f| f.start_s)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}
