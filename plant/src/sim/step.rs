//! One step of the [`Plant`]: the stages that set the loads held or sampled over the step, the
//! RK4 integration, and the right-hand side of the equation of motion.

use super::frames::{flow_load, kinematics_sc, relative_heading};
use super::{EnvLoads, Params, Plant, Scratch, StepLoads, WaveStages};
use crate::hydro::database::wrap_pi;
use nalgebra::Vector6;

/// Cubic Lagrange weights through the step starts `t0, t0 − h, t0 − 2h, t0 − 3h` for the times
/// `t0 + h/2` and `t0 + h`.
const EXTRAPOLATE_HALF: [f64; 4] = [2.1875, -2.1875, 1.3125, -0.3125];
/// See [`EXTRAPOLATE_HALF`].
const EXTRAPOLATE_FULL: [f64; 4] = [4.0, -6.0, 4.0, -1.0];

impl Plant {
    /// Advance one step. No allocation.
    pub fn step(&mut self) {
        self.step_thrusters();
        self.prepare_step();
        if let Some(env) = self.state.ahead.take() {
            self.state.wind_now_mps = env.wind_end_mps;
            self.state.loads.env = env;
        }
        self.integrate();
        self.state.tick_us += self.params.h_us;
        self.follow_wave_pose();
        self.advance_waves();
    }

    /// Computes the part of the next [`Plant::step`] that does not depend on the commands (the
    /// wave loads and the gusts at its stage times), so that a caller waiting for the commands
    /// can do it meanwhile. Changes nothing the plant reports before that step; the step does it
    /// itself if it was not done, so the results are the same bit for bit either way. No
    /// allocation.
    pub fn prepare_step(&mut self) {
        if self.state.ahead.is_some() {
            return;
        }
        let mut env = self.state.loads.env.clone();
        self.sample_wave_loads(&mut env);
        self.ramp_wave_loads(&mut env);
        self.sample_gusts(&mut env);
        self.state.ahead = Some(env);
    }

    /// Thrusters: each one's lag and rate limits advanced over the step, and their load τ_thrust,
    /// held over the step. Nothing in paper mode (no thrusters).
    fn step_thrusters(&mut self) {
        let (p, st) = (&self.params, &mut self.state);
        if st.thrusters.is_empty() {
            return;
        }
        let h = p.h_s;
        let mut tau = [0.0; 6];
        for ((((st, spec), cmd), decay), trig) in st
            .thrusters
            .iter_mut()
            .zip(&p.thruster_specs)
            .zip(&st.thruster_cmd)
            .zip(&p.thruster_decay)
            .zip(st.thruster_trig.iter_mut())
        {
            st.step_with_decay(spec, cmd.0, cmd.1, h, *decay);
            // ThrusterState::load with the azimuth's (sin, cos) kept while it is unchanged
            if trig.0 != st.azimuth_rad {
                let (sn, cs) = st.azimuth_rad.sin_cos();
                *trig = (st.azimuth_rad, sn, cs);
            }
            let fx = st.thrust_n * trig.2;
            let fy = st.thrust_n * trig.1;
            tau[0] += fx;
            tau[1] += fy;
            tau[5] += spec.x_m * fy - spec.y_m * fx;
        }
        st.loads.tau_thrust = tau;
    }

    /// Wave loads at the start, middle and end of the step, un-ramped: exact at the start, and
    /// at the middle and end exact or extrapolated from the last four starts
    /// ([`WaveStages`]); the start's joins the history of the extrapolation.
    fn sample_wave_loads(&mut self, loads: &mut EnvLoads) {
        let Some(w) = self.waves.as_mut() else { return };
        let (p, st) = (&self.params, &mut self.state);
        let beta_rel = relative_heading(w.beta_rad, st.wave_pose[1][2], p.psi0);
        let hist = &mut st.wave_history;
        let extrapolate = p.wave_stages == WaveStages::Extrapolated && st.wave_history_len >= 3;
        if extrapolate {
            let (mut f1, mut f2) = ([0.0; 6], [0.0; 6]);
            w.loads1(beta_rel, p.drift_on, &mut f1, &mut f2);
            hist.rotate_right(1);
            hist[0] = (f1, f2);
            loads.wave1[0] = f1;
            loads.wave2[0] = f2;
            for (stage, wts) in [(1, &EXTRAPOLATE_HALF), (2, &EXTRAPOLATE_FULL)] {
                let (mut g1, mut g2) = ([0.0; 6], [0.0; 6]);
                for (wt, (a1, a2)) in wts.iter().zip(hist.iter()) {
                    for i in 0..6 {
                        g1[i] += wt * a1[i];
                        g2[i] += wt * a2[i];
                    }
                }
                loads.wave1[stage] = g1;
                loads.wave2[stage] = g2;
            }
        } else {
            w.loads3(beta_rel, p.drift_on, &mut loads.wave1, &mut loads.wave2);
            hist.rotate_right(1);
            hist[0] = (loads.wave1[0], loads.wave2[0]);
        }
        st.wave_history_len = (st.wave_history_len + 1).min(4);
    }

    /// The wave ramp ([`PlantConfig::wave_ramp_s`](super::PlantConfig::wave_ramp_s)) applied to
    /// the wave loads of the step's three stage times.
    fn ramp_wave_loads(&mut self, loads: &mut EnvLoads) {
        if self.waves.is_none() {
            return;
        }
        let (h, ramp_s) = (self.params.h_s, self.params.ramp_s);
        let t0 = self.state.tick_us as f64 * 1e-6;
        for half in 0..3 {
            let t = t0 + 0.5 * h * half as f64;
            if t < ramp_s {
                let g = 0.5 * (1.0 - (std::f64::consts::PI * t / ramp_s).cos());
                for i in 0..6 {
                    loads.wave1[half][i] *= g;
                    loads.wave2[half][i] *= g;
                }
            }
        }
    }

    /// Gusts: the wind's earth velocity at the start, middle and end of the step. Without gusts
    /// it stays the mean wind's.
    fn sample_gusts(&mut self, loads: &mut EnvLoads) {
        if let Some(g) = self.gusts.as_mut() {
            let u = g.step((self.state.tick_us + self.params.h_us) as f64 * 1e-6);
            loads.wind_end_mps = g.now_mps();
            let unit = self.params.wind_unit_ne;
            for (ne, u) in loads.wind_ne.iter_mut().zip(u) {
                *ne = [unit[0] * u, unit[1] * u];
            }
        }
    }

    /// Classical RK4 over the step, the radiation states together with the body states; keeps
    /// ν̇ at the step start and wraps the heading.
    fn integrate(&mut self) {
        let h = self.params.h_s;
        let (p, st) = (&self.params, &mut self.state);
        let Scratch { k, tmp } = &mut self.scratch;
        let loads = &st.loads;
        let y = &mut st.y;
        let n = y.len();
        let axpy = |out: &mut [f64], y: &[f64], a: f64, k: &[f64]| {
            for ((o, y), k) in out.iter_mut().zip(y).zip(k) {
                *o = y + a * k;
            }
        };
        deriv(p, loads, 0, y, &mut k[0]);
        axpy(tmp, y, 0.5 * h, &k[0]);
        deriv(p, loads, 1, tmp, &mut k[1]);
        axpy(tmp, y, 0.5 * h, &k[1]);
        deriv(p, loads, 1, tmp, &mut k[2]);
        axpy(tmp, y, h, &k[2]);
        deriv(p, loads, 2, tmp, &mut k[3]);
        let [k0, k1, k2, k3] = &*k;
        for ((((y, a), b), c), d) in y[..n].iter_mut().zip(k0).zip(k1).zip(k2).zip(k3) {
            *y += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
        }
        st.accel.copy_from_slice(&k[0][6..12]);
        y[5] = wrap_pi(y[5]);
    }

    /// Moves the pose the waves see one step towards the barge's
    /// ([`PlantConfig::wave_pose_lowpass_s`](super::PlantConfig::wave_pose_lowpass_s)).
    fn follow_wave_pose(&mut self) {
        let g = 1.0 - self.params.wave_pose_decay;
        let st = &mut self.state;
        let target = [st.y[0], st.y[1], st.y[5]];
        let [first, second] = &mut st.wave_pose;
        for (i, (a, t)) in first.iter_mut().zip(target).enumerate() {
            let d = t - *a;
            *a += g * if i == 2 { wrap_pi(d) } else { d };
        }
        for (i, (b, a)) in second.iter_mut().zip(*first).enumerate() {
            let d = a - *b;
            *b += g * if i == 2 { wrap_pi(d) } else { d };
        }
        st.wave_pose[1][2] = wrap_pi(st.wave_pose[1][2]);
    }

    /// Advances the wave field to the new time, at the pose the waves see.
    fn advance_waves(&mut self) {
        let s = self.wave_position();
        let t = self.state.tick_us as f64 * 1e-6;
        if let Some(w) = self.waves.as_mut() {
            w.advance(t, s);
        }
    }

    /// Position along the waves' direction of the database's reference point (horizontal, earth
    /// frame), at the pose the waves see; 0 without waves.
    pub(super) fn wave_position(&self) -> f64 {
        let [north, east, psi] = self.state.wave_pose[1];
        let (s, c) = psi.sin_cos();
        let rx = -self.params.cog_from_ref.x;
        let ry = -self.params.cog_from_ref.y;
        let n = north + c * rx - s * ry;
        let e = east + s * rx + c * ry;
        self.waves.as_ref().map(|w| w.along(n, e)).unwrap_or(0.0)
    }
}

/// The state derivative `out` at `y` at RK4 stage time `stage` (0 start, 1 middle, 2 end of the
/// step): `η̇ = J(η) ν`, `ν̇ = (M_RB + A∞)⁻¹ (τ − μ − D ν − G δ)`, and the radiation states'.
fn deriv(p: &Params, loads: &StepLoads, stage: usize, y: &[f64], out: &mut [f64]) {
    let eta = &y[..6];
    let nu_s = &y[6..12];
    let nu = [nu_s[0], nu_s[1], nu_s[2], nu_s[3], nu_s[4], nu_s[5]];
    let mut mu = [0.0; 6];
    let (head, tail) = out.split_at_mut(12);
    p.rad.eval(&y[12..], &nu, tail, &mut mu);
    let mut tau = [0.0; 6];
    for i in 0..6 {
        tau[i] = loads.env.wave1[stage][i]
            + loads.env.wave2[stage][i]
            + loads.tau_paper[i]
            + loads.tau_thrust[i];
    }
    // barge earth velocity (horizontal) for the relative flows
    let mut eta_dot = [0.0; 6];
    let (spsi, cpsi) = kinematics_sc(eta, &nu, &mut eta_dot);
    let flow_ne = [&loads.env.wind_ne[stage], &p.current_ne];
    for (flow, ne) in [&p.wind, &p.current].into_iter().zip(flow_ne) {
        if !flow.parts.is_empty() {
            let f = flow_load(flow, *ne, [eta_dot[0], eta_dot[1]], spsi, cpsi);
            for i in 0..6 {
                tau[i] += f[i];
            }
        }
    }
    if let Some(fl) = &p.fenders {
        let f = fl.load(eta[0], eta[1], eta[5], nu[0], nu[1], nu[5]);
        for i in 0..6 {
            tau[i] += f[i];
        }
    }
    let delta = Vector6::new(0.0, 0.0, eta[2], eta[3], eta[4], 0.0);
    let rhs = Vector6::from_fn(|i, _| tau[i] - mu[i])
        - p.damping * Vector6::from_row_slice(&nu)
        - p.restoring * delta;
    let acc = p.minv * rhs;
    head[..6].copy_from_slice(&eta_dot);
    for i in 0..6 {
        head[6 + i] = acc[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolation_weights_are_cubic_lagrange_and_accurate_for_waves() {
        // exact for cubics through the nodes 0, −1, −2, −3 (step units)
        for (wts, tau) in [(&EXTRAPOLATE_HALF, 0.5), (&EXTRAPOLATE_FULL, 1.0)] {
            for p in 0..4 {
                let f = |t: f64| t.powi(p);
                let e: f64 = wts.iter().enumerate().map(|(m, w)| w * f(-(m as f64))).sum();
                assert!((e - f(tau)).abs() < 1e-12, "degree {p}");
            }
        }
        // a sinusoid at ω h = 0.0925 (1.85 rad/s at h = 0.05 s): error below (ωh)⁴ of the
        // amplitude at the step end and below 0.28 (ωh)⁴ at the middle (the WaveStages docs)
        let wh: f64 = 0.0925;
        for (wts, tau, bound) in [(&EXTRAPOLATE_HALF, 0.5, 0.28), (&EXTRAPOLATE_FULL, 1.0, 1.0)] {
            for phase in [0.0, 0.7, 2.1] {
                let f = |t: f64| (wh * t + phase).cos();
                let e: f64 = wts.iter().enumerate().map(|(m, w)| w * f(-(m as f64))).sum();
                assert!((e - f(tau)).abs() < bound * wh.powi(4), "{tau} {phase}: {}", e - f(tau));
            }
        }
    }
}
