//! On-board consequence analysis (IMO MSC.1/Circ.1580 §1.2.5, §4.3): each period, would the
//! vessel still hold position if its worst-case failure happened now?
//!
//! The load to hold is estimated as the low-pass of the τ the thrusters delivered (body frame,
//! first order, time constant [`ConsequenceConfig::load_filter_s`]): in station keeping the mean
//! thrust balances the mean environment, and the filter takes out the wave-frequency and most
//! of the gust-frequency part. For each redundancy group of the configuration the
//! [`Capability`] solver gives the utilisation of that load on the thrusters still available
//! once the group is lost. The `CONSEQUENCE` alarm is raised in the period in which the largest
//! of them exceeds [`ConsequenceConfig::alarm_above`], and cleared once it is below
//! [`ConsequenceConfig::clear_below`] (hysteresis, so that a load at the limit does not make the
//! alarm chatter).
//!
//! The solve is the capability analysis's own, in its bounded-cost form: warm started from the
//! previous period's answer for the same group, at most [`ConsequenceConfig::max_iterations`]
//! Newton iterations per group per period, no allocation.

use nalgebra::{ComplexField, Vector3};
use protocol::{MAX_GROUPS, MAX_THRUSTERS};

use crate::capability::{Capability, Warm};
use crate::config::ConsequenceConfig;
use crate::math::Real;

/// What the build fixes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsequenceCheck<T: Real> {
    cap: Capability<T>,
    groups: [u8; MAX_GROUPS],
    n_groups: usize,
    /// Per-period factor of the load filter (–).
    alpha: T,
    alarm_above: T,
    clear_below: T,
    max_iter: u32,
}

/// What the step changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsequenceState<T: Real> {
    load: Vector3<T>,
    started: bool,
    warm: [Warm<T>; MAX_GROUPS],
    /// Post-failure utilisation per group, last period (–).
    utilisation: [T; MAX_GROUPS],
    alarm: bool,
}

impl<T: Real> Default for ConsequenceState<T> {
    fn default() -> Self {
        ConsequenceState {
            load: Vector3::zeros(),
            started: false,
            warm: [Warm::default(); MAX_GROUPS],
            utilisation: [T::c(0.0); MAX_GROUPS],
            alarm: false,
        }
    }
}

impl<T: Real> ConsequenceState<T> {
    /// Post-failure utilisation per configured group (–), in the configuration's order.
    pub fn utilisation(&self, n_groups: usize) -> &[T] {
        self.utilisation.get(..n_groups).unwrap_or(&[])
    }

    /// The filtered load being checked (N, N, N·m, body frame).
    pub fn load(&self) -> Vector3<T> {
        self.load
    }

    /// The alarm is raised.
    pub fn alarm(&self) -> bool {
        self.alarm
    }
}

impl<T: Real> ConsequenceCheck<T> {
    /// The check for `cap`'s layout, the groups (bit masks over the layout, bit i = thruster i)
    /// and the settings, for periods of `h_s` (s).
    pub fn new(cap: Capability<T>, groups: &[u8], cfg: &ConsequenceConfig, h_s: f64) -> Self {
        let mut g = [0u8; MAX_GROUPS];
        let mut n = 0;
        for (slot, &mask) in g.iter_mut().zip(groups.iter()) {
            *slot = mask;
            n += 1;
        }
        let tc = cfg.load_filter_s;
        let alpha = if tc > 0.0 { 1.0 - libm::exp(-h_s / tc) } else { 1.0 };
        ConsequenceCheck {
            cap,
            groups: g,
            n_groups: n,
            alpha: T::c(alpha),
            alarm_above: T::c(cfg.alarm_above),
            clear_below: T::c(cfg.clear_below),
            max_iter: cfg.max_iterations,
        }
    }

    /// Number of groups checked.
    pub fn groups(&self) -> usize {
        self.n_groups
    }

    /// One period: filters `delivered` (N, N, N·m, body frame) into the load, checks it after
    /// each group's loss from the thrusters `available` now, and returns whether the alarm is
    /// raised.
    pub fn step(
        &self,
        st: &mut ConsequenceState<T>,
        delivered: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
    ) -> bool {
        if st.started {
            st.load += (delivered - st.load) * self.alpha;
        } else {
            st.load = *delivered;
            st.started = true;
        }
        let mut worst = T::c(0.0);
        let each = self.groups.iter().zip(st.warm.iter_mut()).zip(st.utilisation.iter_mut());
        for ((&mask, warm), u) in each.take(self.n_groups) {
            let mut left = *available;
            for (i, a) in left.iter_mut().enumerate() {
                if 1u8.checked_shl(i as u32).is_some_and(|bit| mask & bit != 0) {
                    *a = false;
                }
            }
            *u = self.cap.utilisation_warm(&st.load, &left, warm, self.max_iter);
            // A non-finite value (infinite: the load cannot be produced; NaN: never expected)
            // is carried through and raises the alarm.
            if !ComplexField::is_finite(u) || *u > worst {
                worst = *u;
            }
        }
        let unbounded = !ComplexField::is_finite(&worst);
        st.alarm = if st.alarm {
            unbounded || worst >= self.clear_below
        } else {
            unbounded || worst > self.alarm_above
        };
        st.alarm
    }
}
