//! The stop the chair makes, stated once: the base brakes by it ([`crate::BaseWatchdog`]), the
//! safety layer commands it (its braking manoeuvre) and its check predicts it
//! (`rolland_safety_layer`'s sweep). After the reaction time, v and ω ramp to rest together —
//! each at most at its limit (`decel_max`, `alpha_max`), the one that needs longer at it — so
//! the chair stops along the arc it drives. A stop begun at any moment of the reaction time
//! is then a part of the stop the check predicted; with v and ω braked each on its own it was
//! not (ω ended first, the chair ran on straight and off the predicted arc: issue 30, a
//! reckless user's forward turn that steer mode braked for and still hit).

use crate::Limits;

/// How long the drives run their last target once the PC's heartbeat stops, by default, ms
/// (CiA 402 consumer heartbeat, 1016h). With the safety period and two base periods it fits
/// the check's reaction time, so the drives' own stop begins within the predicted hold.
pub const DRIVES_PC_TIMEOUT_MS: u16 = 50;

/// How far the chair may come out of the predicted stop's sweep when the drives stop it on
/// their own ([`StopModel::quick_stop_decel`]), m: a chair deployment's margin is at least
/// this (rolland-base's `the_drives_own_quick_stop_…` test measures it).
pub const QUICK_STOP_OUT_M: f64 = 0.03;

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

    /// (v, ω) one braking step of `dt` s later: both scaled down by the same factor, so
    /// the curvature ω / v stays as it was.
    pub fn brake(&self, v: f64, omega: f64, dt: f64) -> (f64, f64) {
        let t = self.time_to_rest(v, omega);
        if t <= dt {
            return (0.0, 0.0);
        }
        let k = (t - dt) / t;
        (v * k, omega * k)
    }

    /// Time from (v, ω) to rest, s.
    pub fn time_to_rest(&self, v: f64, omega: f64) -> f64 {
        (v.abs() / self.decel_max).max(omega.abs() / self.alpha_max)
    }

    /// The fastest a wheel's speed changes while the chair brakes, m/s²: a drive whose own
    /// ramp is slower lags behind the stop (and the chair stops further than predicted).
    pub fn wheel_decel_max(&self, axle_width_m: f64) -> f64 {
        self.decel_max + self.alpha_max * axle_width_m / 2.0
    }

    /// The drives' own stop when the PC falls silent (CiA 402 quick stop, 6085h), m/s² at
    /// each wheel. Each wheel brakes on its own ramp, so the inner wheel of a turn stops
    /// first and the chair pivots off the model's arc; twice the fastest a wheel slows in the
    /// model's stop keeps it within [`QUICK_STOP_OUT_M`] of the predicted sweep (at the
    /// model's own rate it leaves it by up to 0.45 m). A fault stop: harder, but still under
    /// half a g.
    pub fn quick_stop_decel(&self, axle_width_m: f64) -> f64 {
        2.0 * self.wheel_decel_max(axle_width_m)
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

    /// The path of driving (v, ω) for `drive_s`, then braking by `brake`, sampled every ms.
    fn path(
        brake: impl Fn(f64, f64, f64) -> (f64, f64),
        (mut v, mut w): (f64, f64),
        drive_s: f64,
    ) -> Vec<(f64, f64, f64)> {
        let (mut p, mut t, mut out) = ((0.0, 0.0, 0.0), 0.0, vec![(0.0, 0.0, 0.0)]);
        while t < drive_s || (v, w) != (0.0, 0.0) {
            if t >= drive_s {
                (v, w) = brake(v, w, 0.001);
            }
            p = crate::integrate_pose(p.0, p.1, p.2, v, w, 0.001);
            out.push(p);
            t += 0.001;
        }
        out
    }

    /// How far the farthest point of a 0.9 m chair at the end of `early` is from every pose
    /// of `predicted`, m.
    fn off_the_prediction(early: &[(f64, f64, f64)], predicted: &[(f64, f64, f64)]) -> f64 {
        let end = early[early.len() - 1];
        predicted
            .iter()
            .map(|q| (end.0 - q.0).hypot(end.1 - q.1) + 0.9 * (end.2 - q.2).abs())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_stop_begun_within_the_reaction_time_ends_on_the_predicted_stop() {
        use rand::{Rng, SeedableRng};
        let l = ChairConfig::rolland3().limits;
        let m = StopModel::of(&l);
        let independent = |v: f64, w: f64, dt: f64| {
            (
                crate::ramp_towards(v, 0.0, l.decel_max * dt),
                crate::ramp_towards(w, 0.0, l.alpha_max * dt),
            )
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(30);
        let (mut worst, mut worst_independent) = (0.0f64, 0.0f64);
        for _ in 0..300 {
            let c = (rng.gen_range(-0.5..1.5), rng.gen_range(-1.2..1.2));
            let early = rng.gen_range(0.0..0.1);
            let predicted = path(|v, w, dt| m.brake(v, w, dt), c, 0.1);
            let actual = path(|v, w, dt| m.brake(v, w, dt), c, early);
            worst = worst.max(off_the_prediction(&actual, &predicted));
            let predicted = path(independent, c, 0.1);
            let actual = path(independent, c, early);
            worst_independent = worst_independent.max(off_the_prediction(&actual, &predicted));
        }
        assert!(worst < 0.002, "{worst} m off the predicted stop");
        // Negative control: v and ω braked each on its own leave the prediction by far more.
        assert!(worst_independent > 0.02, "{worst_independent}");
    }

    #[test]
    fn braking_keeps_the_curvature_and_each_limit() {
        let m = StopModel::of(&ChairConfig::rolland3().limits);
        let (mut v, mut w) = (1.2, -0.9);
        while (v, w) != (0.0, 0.0) {
            let (nv, nw) = m.brake(v, w, 0.01);
            assert!((v - nv).abs() <= m.decel_max * 0.01 + 1e-12);
            assert!((w - nw).abs() <= m.alpha_max * 0.01 + 1e-12);
            if nv != 0.0 {
                assert!((nw / nv - w / v).abs() < 1e-9);
            }
            (v, w) = (nv, nw);
        }
    }
}
