//! The seams the loop calls: the plant side and the controller side.
//!
//! The harness speaks to both sides in decoded [`protocol`] messages; framing, impairment and
//! transport are the harness's business. The real simulator (`plant`) and firmware core
//! (`controller`) are wired in by implementing these two traits; [`crate::engine::fixture`] has a toy
//! pair that exercises the harness meanwhile.
//!
//! Within one tick the loop calls, in this order: [`PlantSide::sample`] (at the sensor period),
//! [`ControllerSide::receive`] for each frame due at the controller and then
//! [`ControllerSide::step`] (at the controller period), [`PlantSide::receive`] for each frame due
//! at the plant, and [`PlantSide::step`] (every plant step). So a command computed at tick `t`
//! with no added latency acts on the plant from `t` on.

use protocol::{ToController, ToPlant};

/// The vessel simulator (or, on a real vessel, its sensor and thruster interface).
pub trait PlantSide {
    /// Appends the messages the plant sends at `now_us` (µs): sensor samples, thruster feedback,
    /// heartbeats. Called at every sensor period.
    fn sample(&mut self, now_us: u64, out: &mut Vec<ToController>);

    /// Takes one message from the controller, arrived by `now_us` (µs).
    fn receive(&mut self, now_us: u64, msg: &ToPlant);

    /// Advances the plant from `now_us` to `now_us + dt_us` (µs) under the commands it holds.
    fn step(&mut self, now_us: u64, dt_us: u64);

    /// Does ahead the part of the next [`PlantSide::step`] that does not depend on the
    /// commands, for a loop that would otherwise only wait for them (two-process lockstep).
    /// Must change nothing the side reports or records before that step, so that a run with it
    /// is the run without it bit for bit. The default does nothing.
    fn prepare_step(&mut self) {}
}

/// The DP controller.
pub trait ControllerSide {
    /// Takes one message from the plant or operator, arrived by `now_us` (µs).
    fn receive(&mut self, now_us: u64, msg: &ToController);

    /// Runs one controller period at `now_us` (µs) and appends what it sends.
    fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>);
}

impl<T: PlantSide + ?Sized> PlantSide for Box<T> {
    fn sample(&mut self, now_us: u64, out: &mut Vec<ToController>) {
        (**self).sample(now_us, out)
    }
    fn receive(&mut self, now_us: u64, msg: &ToPlant) {
        (**self).receive(now_us, msg)
    }
    fn step(&mut self, now_us: u64, dt_us: u64) {
        (**self).step(now_us, dt_us)
    }
    fn prepare_step(&mut self) {
        (**self).prepare_step()
    }
}

impl<T: ControllerSide + ?Sized> ControllerSide for Box<T> {
    fn receive(&mut self, now_us: u64, msg: &ToController) {
        (**self).receive(now_us, msg)
    }
    fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>) {
        (**self).step(now_us, out)
    }
}
