//! The base's own stop rule: it trusts no one to tell it to stop.

use crate::{ramp_towards, ChairConfig, StopModel};

/// What the base drives after applying its watchdog.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseCommand {
    pub v: f64,
    pub omega: f64,
    /// Braking because `cmd/safe` is stale or missing.
    pub watchdog_braking: bool,
    /// Braking because the supervisor ordered a stop or went silent.
    pub supervisor_stop: bool,
}

/// The rule the simulator and the real `base` driver share: `cmd/safe` that would be older
/// than `cmd_timeout` before the next cycle, a `supervisor/stop` that is set, or no fresh
/// `supervisor/stop` at all → brake by the [`StopModel`]. Otherwise follow `cmd/safe` within
/// the acceleration limits. So the brakes act at most `cmd_timeout` after the last `cmd/safe`
/// was checked — the safety check's reaction time must cover it.
#[derive(Debug, Clone)]
pub struct BaseWatchdog {
    cmd_timeout_ns: u64,
    stop_timeout_ns: u64,
    accel_max: f64,
    stop: StopModel,
    v_max: f64,
    v_reverse_max: f64,
    omega_max: f64,
}

impl BaseWatchdog {
    pub fn new(chair: &ChairConfig) -> Self {
        Self {
            cmd_timeout_ns: (chair.base.cmd_timeout_ms * 1e6) as u64,
            stop_timeout_ns: (chair.base.stop_timeout_ms * 1e6) as u64,
            accel_max: chair.limits.accel_max,
            stop: StopModel::of(&chair.limits),
            v_max: chair.limits.v_max,
            v_reverse_max: chair.limits.v_reverse_max,
            omega_max: chair.limits.omega_max,
        }
    }

    /// `cmd_safe`: `(stamp_ns, v, ω)` of the newest `cmd/safe`; `stop`: `(stamp_ns, stop set)`
    /// of the newest `supervisor/stop`; `(v, ω)`: what the wheels do now; `dt`: control period.
    pub fn command(
        &self,
        now_ns: u64,
        cmd_safe: Option<(u64, f64, f64)>,
        stop: Option<(u64, bool)>,
        v: f64,
        omega: f64,
        dt: f64,
    ) -> BaseCommand {
        let fresh = |stamp: u64, timeout: u64| now_ns.saturating_sub(stamp) <= timeout;
        let supervisor_stop = match stop {
            Some((stamp, set)) => set || !fresh(stamp, self.stop_timeout_ns),
            None => true,
        };
        // Followed now, a command is followed till the next cycle: that must not pass its
        // timeout.
        let cmd_timeout = self.cmd_timeout_ns.saturating_sub((dt * 1e9) as u64);
        let target = match cmd_safe {
            Some((stamp, tv, tw))
                if fresh(stamp, cmd_timeout) && tv.is_finite() && tw.is_finite() =>
            {
                Some((
                    tv.clamp(-self.v_reverse_max, self.v_max),
                    tw.clamp(-self.omega_max, self.omega_max),
                ))
            }
            _ => None,
        };
        let watchdog_braking = target.is_none();
        if watchdog_braking || supervisor_stop {
            let (v, omega) = self.stop.brake(v, omega, dt);
            return BaseCommand {
                v,
                omega,
                watchdog_braking,
                supervisor_stop,
            };
        }
        let (tv, tw) = target.unwrap_or((0.0, 0.0));
        // Slowing down may use the braking deceleration; speeding up the acceleration limit.
        let dv_max = if tv.abs() < v.abs() || tv * v < 0.0 {
            self.stop.decel_max
        } else {
            self.accel_max
        };
        BaseCommand {
            v: ramp_towards(v, tv, dv_max * dt),
            omega: ramp_towards(omega, tw, self.stop.alpha_max * dt),
            watchdog_braking: false,
            supervisor_stop: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn wd() -> BaseWatchdog {
        BaseWatchdog::new(&ChairConfig::rolland3())
    }

    #[test]
    fn follows_a_fresh_command_within_the_acceleration_limit() {
        let c = wd().command(
            1000 * MS,
            Some((995 * MS, 1.0, 0.0)),
            Some((995 * MS, false)),
            0.0,
            0.0,
            0.01,
        );
        assert!(!c.watchdog_braking && !c.supervisor_stop);
        assert!(c.v > 0.0 && c.v <= ChairConfig::rolland3().limits.accel_max * 0.01 + 1e-12);
    }

    #[test]
    fn brakes_when_cmd_safe_is_stale() {
        let c = wd().command(
            1000 * MS,
            Some((850 * MS, 1.0, 0.0)),
            Some((995 * MS, false)),
            1.0,
            0.0,
            0.01,
        );
        assert!(c.watchdog_braking);
        assert!(c.v < 1.0);
        // Negative control: the same command 5 ms old is followed.
        let c = wd().command(
            1000 * MS,
            Some((995 * MS, 1.0, 0.0)),
            Some((995 * MS, false)),
            1.0,
            0.0,
            0.01,
        );
        assert!(!c.watchdog_braking && c.v == 1.0);
    }

    /// When the base, cycling every `period_ms` from `phase_ms`, first brakes after a
    /// `cmd/safe` stamped at 0 and never followed by another, ms after the stamp.
    fn braking_starts(period_ms: u64, phase_ms: u64) -> u64 {
        let w = wd();
        (0..)
            .map(|k| phase_ms + k * period_ms)
            .find(|&t| {
                let c = w.command(
                    t * MS,
                    Some((0, 1.0, 0.0)),
                    Some((t * MS, false)),
                    1.0,
                    0.0,
                    period_ms as f64 / 1e3,
                );
                c.watchdog_braking
            })
            .unwrap_or(u64::MAX)
    }

    #[test]
    fn the_brakes_act_by_the_command_timeout_whatever_the_cycle_phase() {
        let timeout = ChairConfig::rolland3().base.cmd_timeout_ms as u64;
        for period in [1, 4, 10, 20] {
            let latest = (0..period).map(|p| braking_starts(period, p)).max();
            assert!(latest <= Some(timeout), "period {period}: {latest:?} ms");
            // Not before the timeout's last cycle: the rule is no stricter than it must be.
            let earliest = (0..period).map(|p| braking_starts(period, p)).min();
            assert!(
                earliest > Some(timeout - 2 * period),
                "period {period}: {earliest:?} ms"
            );
        }
    }

    #[test]
    fn brakes_on_supervisor_stop_or_its_silence_or_not_finite_commands() {
        let w = wd();
        let c = w.command(
            1000 * MS,
            Some((995 * MS, 1.0, 0.0)),
            Some((995 * MS, true)),
            1.0,
            0.0,
            0.01,
        );
        assert!(c.supervisor_stop && c.v < 1.0);
        let c = w.command(
            1000 * MS,
            Some((995 * MS, 1.0, 0.0)),
            Some((500 * MS, false)),
            1.0,
            0.0,
            0.01,
        );
        assert!(c.supervisor_stop && c.v < 1.0);
        let c = w.command(1000 * MS, Some((995 * MS, 1.0, 0.0)), None, 1.0, 0.0, 0.01);
        assert!(c.supervisor_stop);
        let c = w.command(
            1000 * MS,
            Some((995 * MS, f64::NAN, 0.0)),
            Some((995 * MS, false)),
            1.0,
            0.0,
            0.01,
        );
        assert!(c.watchdog_braking && c.v < 1.0);
    }

    #[test]
    fn braking_comes_to_rest_at_the_deceleration_limit() {
        let w = wd();
        let (mut v, mut t) = (1.0, 0.0);
        while v > 0.0 {
            v = w.command(0, None, None, v, 0.0, 0.01).v;
            t += 0.01;
            assert!(t < 10.0);
        }
        let decel = ChairConfig::rolland3().limits.decel_max;
        assert!((t - 1.0 / decel).abs() < 0.02, "{t}");
    }
}
