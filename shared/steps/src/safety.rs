//! The safety layer's check of every command before it reaches the motors.
//!
//! Until the virtual-sensor check of the evidence grid lands, this enforces what needs no map:
//! speed and acceleration limits, non-finite values, and staleness — a desired command,
//! odometry, evidence grid or supervisor order that is missing or stale brings the chair to
//! rest at the braking deceleration. Only this step's output is published on `cmd/safe`.

use crate::age_ns;
use rolland_chair::{ramp_towards, ChairConfig, Limits};
use rolland_messages::*;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SafetyParams {
    pub desired_timeout_ms: f64,
    pub odom_timeout_ms: f64,
    pub grid_timeout_ms: f64,
    pub stop_timeout_ms: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        Self {
            desired_timeout_ms: 100.0,
            odom_timeout_ms: 100.0,
            grid_timeout_ms: 200.0,
            stop_timeout_ms: 200.0,
        }
    }
}

/// The newest sample of each input, or `None` if never received.
#[derive(Debug, Clone, Copy, Default)]
pub struct SafetyInputs<'a> {
    pub desired: Option<&'a VelocityCommand>,
    pub odom: Option<&'a Odometry>,
    pub grid: Option<&'a Header>,
    pub stop: Option<&'a SupervisorStop>,
}

pub struct SafetyState {
    limits: Limits,
    timeouts_ns: [u64; 4],
    v: f64,
    omega: f64,
    last_ns: Option<u64>,
    seen: [u64; 3],
}

impl SafetyState {
    pub fn new(chair: &ChairConfig, params: &SafetyParams) -> Self {
        let ms = |v: f64| (v * 1e6) as u64;
        Self {
            limits: chair.limits.clone(),
            timeouts_ns: [
                ms(params.desired_timeout_ms),
                ms(params.odom_timeout_ms),
                ms(params.grid_timeout_ms),
                ms(params.stop_timeout_ms),
            ],
            v: 0.0,
            omega: 0.0,
            last_ns: None,
            seen: [0; 3],
        }
    }

    /// The permitted command at `now_ns` and the record of the check.
    pub fn step(&mut self, now_ns: u64, input: &SafetyInputs) -> (VelocityCommand, SafetyCheck) {
        let mut limited = 0u32;
        let stale = |stamp: u64, i: usize| age_ns(now_ns, stamp) > self.timeouts_ns[i];
        let (mut tv, mut tw) = (0.0, 0.0);
        let (req_v, req_w) = input.desired.map(|d| (d.v, d.omega)).unwrap_or((0.0, 0.0));
        match input.desired {
            None => limited |= LIMIT_STALE_INPUT,
            Some(d) if stale(d.header.stamp_ns, 0) => limited |= LIMIT_STALE_INPUT,
            Some(d) if !(d.v.is_finite() && d.omega.is_finite()) => limited |= LIMIT_NOT_FINITE,
            Some(d) => (tv, tw) = (d.v, d.omega),
        }
        match input.odom {
            None => limited |= LIMIT_STALE_INPUT,
            Some(o) if stale(o.header.stamp_ns, 1) => limited |= LIMIT_STALE_INPUT,
            Some(o) if !(o.pose.is_finite() && o.v.is_finite() && o.omega.is_finite()) => {
                limited |= LIMIT_NOT_FINITE
            }
            Some(_) => {}
        }
        match input.grid {
            Some(g) if !stale(g.stamp_ns, 2) => {}
            _ => limited |= LIMIT_STALE_INPUT,
        }
        match input.stop {
            Some(s) if s.stop == 0 && !stale(s.header.stamp_ns, 3) => {}
            _ => limited |= LIMIT_SUPERVISOR_STOP,
        }
        if limited != 0 {
            (tv, tw) = (0.0, 0.0);
        }
        let l = &self.limits;
        let (cv, cw) = (
            tv.clamp(-l.v_reverse_max, l.v_max),
            tw.clamp(-l.omega_max, l.omega_max),
        );
        if (cv, cw) != (tv, tw) {
            limited |= LIMIT_SPEED;
        }
        let dt = match self.last_ns {
            Some(t) => (now_ns.saturating_sub(t) as f64 * 1e-9).min(0.1),
            None => 0.0,
        };
        self.last_ns = Some(now_ns);
        let slowing = cv.abs() < self.v.abs() || cv * self.v < 0.0;
        let dv = if slowing { l.decel_max } else { l.accel_max } * dt;
        let v = ramp_towards(self.v, cv, dv);
        let w = ramp_towards(self.omega, cw, l.alpha_max * dt);
        if (v, w) != (cv, cw) {
            limited |= LIMIT_ACCELERATION;
        }
        self.v = v;
        self.omega = w;

        // Origin: the oldest sensor stamp among the inputs that are new this cycle, i.e. the
        // news this command is the first to act on.
        let seqs = [
            input.desired.map(|d| (d.header.seq, d.header.origin_ns)),
            input.odom.map(|o| (o.header.seq, o.header.origin_ns)),
            input.grid.map(|g| (g.seq, g.origin_ns)),
        ];
        let mut origin = u64::MAX;
        for (i, s) in seqs.iter().enumerate() {
            if let Some((seq, o)) = s {
                if *seq != self.seen[i] {
                    self.seen[i] = *seq;
                    origin = origin.min(*o);
                }
            }
        }
        if origin == u64::MAX {
            origin = now_ns;
        }
        let header = Header {
            seq: 0,
            stamp_ns: now_ns,
            origin_ns: origin,
        };
        let cmd = VelocityCommand {
            header,
            v,
            omega: w,
            limited_by: limited,
            _pad: 0,
        };
        let check = SafetyCheck {
            header,
            requested_v: req_v,
            requested_omega: req_w,
            permitted_v: v,
            permitted_omega: w,
            limited_by: limited,
            _pad: 0,
        };
        (cmd, check)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    struct Fixture {
        desired: VelocityCommand,
        odom: Odometry,
        grid: Header,
        stop: SupervisorStop,
    }

    fn fresh(now: u64, v: f64, w: f64) -> Fixture {
        let h = |seq: u64| Header {
            seq,
            stamp_ns: now,
            origin_ns: now,
        };
        Fixture {
            desired: VelocityCommand {
                header: h(now),
                v,
                omega: w,
                ..Default::default()
            },
            odom: Odometry {
                header: h(now),
                ..Default::default()
            },
            grid: h(now),
            stop: SupervisorStop {
                header: h(now),
                ..Default::default()
            },
        }
    }

    fn run(s: &mut SafetyState, now: u64, f: &Fixture) -> VelocityCommand {
        s.step(
            now,
            &SafetyInputs {
                desired: Some(&f.desired),
                odom: Some(&f.odom),
                grid: Some(&f.grid),
                stop: Some(&f.stop),
            },
        )
        .0
    }

    fn state() -> SafetyState {
        SafetyState::new(&ChairConfig::rolland3(), &SafetyParams::default())
    }

    #[test]
    fn limits_speed_and_acceleration() {
        let mut s = state();
        let mut v = 0.0;
        for k in 1..=400 {
            let now = k * 20 * MS;
            let out = run(&mut s, now, &fresh(now, 5.0, 0.0));
            assert!(
                out.v >= v - 1e-12 && out.v - v <= 0.8 * 0.02 + 1e-9,
                "acceleration bound"
            );
            v = out.v;
        }
        assert_eq!(v, 1.5);
    }

    #[test]
    fn stale_or_missing_inputs_bring_the_chair_to_rest() {
        for broken in 0..5 {
            let mut s = state();
            let mut now = 0;
            for _ in 0..200 {
                now += 20 * MS;
                run(&mut s, now, &fresh(now, 1.0, 0.0));
            }
            let good = fresh(now, 1.0, 0.0);
            let mut out = VelocityCommand::default();
            for _ in 0..100 {
                now += 20 * MS;
                let mut f = fresh(now, 1.0, 0.0);
                match broken {
                    0 => f.desired = good.desired,
                    1 => f.odom = good.odom,
                    2 => f.grid = good.grid,
                    3 => f.stop = good.stop,
                    // Negative control: everything fresh, the chair keeps driving.
                    _ => {}
                }
                out = run(&mut s, now, &f);
            }
            if broken < 4 {
                assert_eq!(out.v, 0.0, "input {broken} stale must stop the chair");
                assert_ne!(
                    out.limited_by & (LIMIT_STALE_INPUT | LIMIT_SUPERVISOR_STOP),
                    0
                );
            } else {
                assert_eq!(out.v, 1.0, "negative control");
            }
        }
    }

    #[test]
    fn not_finite_commands_and_missing_inputs_stop() {
        let mut s = state();
        let out = run(&mut s, 20 * MS, &fresh(20 * MS, f64::NAN, 0.0));
        assert_eq!((out.v, out.omega), (0.0, 0.0));
        assert_ne!(out.limited_by & LIMIT_NOT_FINITE, 0);
        let (out, _) = s.step(40 * MS, &SafetyInputs::default());
        assert_eq!(out.v, 0.0);
        assert_ne!(out.limited_by & LIMIT_STALE_INPUT, 0);
    }

    #[test]
    fn supervisor_stop_stops() {
        let mut s = state();
        let mut now = 0;
        for _ in 0..200 {
            now += 20 * MS;
            run(&mut s, now, &fresh(now, 1.0, 0.0));
        }
        let mut out = VelocityCommand::default();
        for _ in 0..60 {
            now += 20 * MS;
            let mut f = fresh(now, 1.0, 0.0);
            f.stop.stop = 1;
            out = run(&mut s, now, &f);
        }
        assert_eq!(out.v, 0.0);
        assert_ne!(out.limited_by & LIMIT_SUPERVISOR_STOP, 0);
    }

    #[test]
    fn origin_is_the_oldest_fresh_input() {
        let mut s = state();
        let mut f = fresh(100 * MS, 0.5, 0.0);
        f.grid.origin_ns = 95 * MS;
        let out = run(&mut s, 100 * MS, &f);
        assert_eq!(out.header.origin_ns, 95 * MS);
        // Next cycle only the grid is new.
        f.grid = Header {
            seq: 2,
            stamp_ns: 118 * MS,
            origin_ns: 117 * MS,
        };
        let out = run(&mut s, 120 * MS, &f);
        assert_eq!(out.header.origin_ns, 117 * MS);
    }
}
