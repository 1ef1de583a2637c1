//! The stop the chair makes, stated once: the base brakes by it ([`crate::BaseWatchdog`]) and
//! the safety check predicts it (`rolland_safety_layer`'s braking manoeuvre). After the
//! reaction time, v ramps to rest at `decel_max` and ω at `alpha_max`, each on its own.

use crate::{ramp_towards, Limits};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopModel {
    /// m/s².
    pub decel_max: f64,
    /// rad/s².
    pub alpha_max: f64,
}

impl StopModel {
    pub fn of(limits: &Limits) -> Self {
        Self {
            decel_max: limits.decel_max,
            alpha_max: limits.alpha_max,
        }
    }

    /// (v, ω) one braking step of `dt` s later.
    pub fn brake(&self, v: f64, omega: f64, dt: f64) -> (f64, f64) {
        (
            ramp_towards(v, 0.0, self.decel_max * dt),
            ramp_towards(omega, 0.0, self.alpha_max * dt),
        )
    }

    /// The fastest a wheel's speed changes while the chair brakes, m/s²: a drive whose own
    /// ramp is slower lags behind the stop (and the chair stops further than predicted).
    pub fn wheel_decel_max(&self, axle_width_m: f64) -> f64 {
        self.decel_max + self.alpha_max * axle_width_m / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ChairConfig;

    #[test]
    fn a_stop_ends_at_rest_within_the_time_each_ramp_needs() {
        let m = StopModel::of(&ChairConfig::rolland3().limits);
        let (mut v, mut w, mut t) = (-0.4, 1.07, 0.0);
        while (v, w) != (0.0, 0.0) {
            (v, w) = m.brake(v, w, 0.001);
            t += 0.001;
            assert!(t < 1.0, "never at rest");
        }
        let need = (0.4 / m.decel_max).max(1.07 / m.alpha_max);
        assert!((t - need).abs() < 0.002, "{t} vs {need}");
    }
}
