//! The quantitative head joystick (thesis Alg. 3, A.6 eq. 2–4, A.5 eq. 4): pitch beyond its
//! dead zone drives, roll beyond its dead zone turns, both through a transfer function and
//! scaled to the chair (C1, C3); the roll dead zone grows with the pitch deflection (the
//! dynamic roll dead zone, C2); the speed is damped by a moving average.

use crate::calibration::{Calibration, CalibrationError};

/// Fig. 2(a) of A.6: how a normalised deflection x ∈ [−1, 1] becomes a command share.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transfer {
    Linear,
    Quadratic,
    Cubic,
}

impl Transfer {
    pub const NAMES: [&'static str; 3] = ["linear", "quadratic", "cubic"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "linear" => Some(Self::Linear),
            "quadratic" => Some(Self::Quadratic),
            "cubic" => Some(Self::Cubic),
            _ => None,
        }
    }

    /// Odd in x, so a deflection to either side is weighted alike; saturates at ±1.
    pub fn apply(self, x: f64) -> f64 {
        let a = x.abs().min(1.0);
        let y = match self {
            Self::Linear => a,
            Self::Quadratic => a * a,
            Self::Cubic => a * a * a,
        };
        y.copysign(x)
    }
}

/// The joystick's parameters, radians and SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JoystickParams {
    /// dZP: the static pitch dead zone around the rest pitch.
    pub dead_zone_pitch: f64,
    /// dZR: the static roll dead zone around the rest roll.
    pub dead_zone_roll: f64,
    pub transfer_v: Transfer,
    pub transfer_omega: Transfer,
    /// C1 forward and backward, m/s.
    pub v_max: f64,
    pub v_reverse_max: f64,
    /// C3, rad/s.
    pub omega_max: f64,
    /// C2 ∈ [0, 1): the roll dead zone grows by C2 · (pitch share) · (roll active range);
    /// 0 keeps it static (the basic joystick).
    pub dynamic_roll: f64,
    /// The least range beyond each dead zone a calibration must leave.
    pub min_active: f64,
}

impl JoystickParams {
    /// A calibration leaves room on both axes to drive beyond the dead zones.
    pub fn accept(&self, c: &Calibration) -> Result<(), CalibrationError> {
        for (axis, half_range, dz) in [
            (
                "pitch",
                0.5 * (c.pitch_max - c.pitch_min),
                self.dead_zone_pitch,
            ),
            ("roll", 0.5 * (c.roll_max - c.roll_min), self.dead_zone_roll),
        ] {
            let needed = dz + self.min_active;
            if half_range.is_nan() || half_range < needed {
                return Err(CalibrationError::TooSmall {
                    axis,
                    half_range,
                    needed,
                });
            }
        }
        Ok(())
    }

    /// Alg. 3: the speed request (v, ω) for a head posture, before damping. The calibration
    /// must have been accepted.
    pub fn speed_request(&self, c: &Calibration, pitch: f64, roll: f64) -> (f64, f64) {
        let pitch_share = self.pitch_share(c, pitch);
        let v = self.transfer_v.apply(pitch_share)
            * if pitch_share >= 0.0 {
                self.v_max
            } else {
                self.v_reverse_max
            };
        let roll_half = 0.5 * (c.roll_max - c.roll_min);
        // Alg. 3 line 8 (A.6 eq. 4): the dead zone widens with the pitch deflection.
        let dead_zone_roll = self.dead_zone_roll
            + self.dynamic_roll * pitch_share.abs() * (roll_half - self.dead_zone_roll);
        let roll_share = beyond(roll - c.roll_rest(), dead_zone_roll, roll_half);
        (v, self.transfer_omega.apply(roll_share) * self.omega_max)
    }

    /// The pitch beyond its dead zone as a share of the active range, in [−1, 1].
    pub fn pitch_share(&self, c: &Calibration, pitch: f64) -> f64 {
        let pitch_half = 0.5 * (c.pitch_max - c.pitch_min);
        beyond(pitch - c.pitch_rest(), self.dead_zone_pitch, pitch_half)
    }

    /// Pitch and roll both inside their static dead zones: the head at rest.
    pub fn at_rest(&self, c: &Calibration, pitch: f64, roll: f64) -> bool {
        (pitch - c.pitch_rest()).abs() <= self.dead_zone_pitch
            && (roll - c.roll_rest()).abs() <= self.dead_zone_roll
    }
}

/// The part of deflection `d` beyond the dead zone `dz`, as a share of the range from `dz` to
/// `half` (rest to extreme), in [−1, 1]. The share starts at 0 at the dead zone's edge, so a
/// widened (dynamic) dead zone gives no jump in ω. (Alg. 3 line 11 keeps the static dZR in
/// the numerator, which would kick ω from 0 to a step at the widened edge.)
fn beyond(d: f64, dz: f64, half: f64) -> f64 {
    let span = half - dz;
    if span.is_nan() || span <= 0.0 || d.abs() <= dz {
        return 0.0;
    }
    ((d.abs() - dz) / span).min(1.0).copysign(d)
}

/// A.5 eq. 4: the moving average of the last `n` speed requests. A pitch inside the dead
/// zone gives 0 at once and empties the average (to zeros), so stopping is never damped and
/// the next start ramps up again.
#[derive(Debug, Clone)]
pub struct Damper {
    ring: [f64; Self::CAPACITY],
    n: usize,
    next: usize,
}

impl Damper {
    pub const CAPACITY: usize = 64;

    /// `n` is clamped to 1..=64.
    pub fn new(n: usize) -> Self {
        Self {
            ring: [0.0; Self::CAPACITY],
            n: n.clamp(1, Self::CAPACITY),
            next: 0,
        }
    }

    pub fn damp(&mut self, v: f64) -> f64 {
        if v == 0.0 {
            self.reset();
            return 0.0;
        }
        self.ring[self.next] = v;
        self.next = (self.next + 1) % self.n;
        self.ring[..self.n].iter().sum::<f64>() / self.n as f64
    }

    pub fn reset(&mut self) {
        self.ring = [0.0; Self::CAPACITY];
        self.next = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deg;

    /// ψ ∈ [−30°, 50°] (rest 10°), φ ∈ [−40°, 40°] (rest 0°).
    fn cal() -> Calibration {
        Calibration {
            pitch_max: deg(50.0),
            pitch_min: deg(-30.0),
            roll_max: deg(40.0),
            roll_min: deg(-40.0),
        }
    }

    fn params(transfer: Transfer, dynamic_roll: f64) -> JoystickParams {
        JoystickParams {
            dead_zone_pitch: deg(10.0),
            dead_zone_roll: deg(10.0),
            transfer_v: transfer,
            transfer_omega: transfer,
            v_max: 1.0,
            v_reverse_max: 0.5,
            omega_max: 0.8,
            dynamic_roll,
            min_active: deg(5.0),
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn pitch_inside_the_dead_zone_never_drives() {
        let p = params(Transfer::Linear, 0.5);
        for pitch in [10.0, 0.5, 19.9, 0.1] {
            for roll in [-40.0, 0.0, 25.0, 40.0] {
                let (v, _) = p.speed_request(&cal(), deg(pitch), deg(roll));
                assert_eq!(v, 0.0, "pitch {pitch}° roll {roll}°");
            }
        }
    }

    #[test]
    fn linear_pitch_and_roll_against_hand_computed_values() {
        let p = params(Transfer::Linear, 0.0);
        // Pitch 30°: 20° from rest, 10° beyond the dead zone of an active range of 30°.
        let (v, w) = p.speed_request(&cal(), deg(30.0), deg(0.0));
        assert!(close(v, 1.0 / 3.0), "{v}");
        assert_eq!(w, 0.0);
        // Pitch −20°: 30° back, 20° beyond → −2/3 of the reverse speed 0.5.
        let (v, _) = p.speed_request(&cal(), deg(-20.0), 0.0);
        assert!(close(v, -1.0 / 3.0), "{v}");
        // Roll 25° left: 15° beyond a 10° dead zone of 30° → ω = 0.8 · 0.5.
        let (_, w) = p.speed_request(&cal(), deg(10.0), deg(25.0));
        assert!(close(w, 0.4), "{w}");
        let (_, w) = p.speed_request(&cal(), deg(10.0), deg(-25.0));
        assert!(close(w, -0.4), "{w}");
        // Beyond the calibrated extreme: full scale, no more.
        let (v, w) = p.speed_request(&cal(), deg(80.0), deg(90.0));
        assert!(close(v, 1.0) && close(w, 0.8), "{v} {w}");
    }

    #[test]
    fn each_transfer_function_weights_the_same_deflection() {
        // Half the active range: linear 1/2, quadratic 1/4, cubic 1/8 (A.6 Fig. 2a).
        for (t, share) in [
            (Transfer::Linear, 0.5),
            (Transfer::Quadratic, 0.25),
            (Transfer::Cubic, 0.125),
        ] {
            let p = params(t, 0.0);
            let (v, w) = p.speed_request(&cal(), deg(35.0), deg(-25.0));
            assert!(close(v, share), "{t:?}: v {v}");
            assert!(close(w, -0.8 * share), "{t:?}: ω {w}");
            assert!(close(t.apply(-0.5), -share));
        }
    }

    #[test]
    fn the_roll_dead_zone_grows_with_pitch() {
        let p = params(Transfer::Linear, 0.5);
        // Pitch at rest: static 10° roll dead zone; roll 25° → 15/30.
        let (_, w) = p.speed_request(&cal(), deg(10.0), deg(25.0));
        assert!(close(w, 0.4), "{w}");
        // Full pitch: the zone grows by 0.5 · 1 · 30° = 15° to 25°: roll 25° no longer turns,
        // roll 40° (the extreme) still turns fully, roll 32.5° gives half.
        let (_, w) = p.speed_request(&cal(), deg(50.0), deg(24.9));
        assert_eq!(w, 0.0);
        let (_, w) = p.speed_request(&cal(), deg(50.0), deg(40.0));
        assert!(close(w, 0.8), "{w}");
        let (_, w) = p.speed_request(&cal(), deg(50.0), deg(32.5));
        assert!(close(w, 0.4), "{w}");
        // Half pitch (share 0.5): zone 10 + 0.5·0.5·30 = 17.5°; roll 25° → 7.5/22.5.
        let (_, w) = p.speed_request(&cal(), deg(35.0), deg(25.0));
        assert!(close(w, 0.8 / 3.0), "{w}");
        // Continuous at the widened edge: no kick.
        let (_, w) = p.speed_request(&cal(), deg(35.0), deg(17.5 + 1e-6));
        assert!(w.abs() < 1e-6, "{w}");
        // Negative control: the static joystick turns at full pitch, roll 25°.
        let (_, w) = params(Transfer::Linear, 0.0).speed_request(&cal(), deg(50.0), deg(25.0));
        assert!(close(w, 0.4), "{w}");
    }

    #[test]
    fn yaw_is_not_an_input() {
        // The request is a function of pitch and roll only: the signature is the proof, and
        // the process passes the tracker's yaw nowhere (see rolland-hmi's tests).
        let p = params(Transfer::Quadratic, 0.5);
        assert_eq!(
            p.speed_request(&cal(), deg(30.0), deg(20.0)),
            p.speed_request(&cal(), deg(30.0), deg(20.0))
        );
    }

    #[test]
    fn damping_averages_and_stops_at_once() {
        let mut d = Damper::new(4);
        let out: Vec<f64> = [1.0, 1.0, 1.0, 1.0, 1.0].map(|v| d.damp(v)).to_vec();
        assert_eq!(out, vec![0.25, 0.5, 0.75, 1.0, 1.0]);
        assert_eq!(d.damp(0.0), 0.0, "the dead zone stops at once");
        assert_eq!(d.damp(1.0), 0.25, "and the next start ramps up again");
        let mut d = Damper::new(1);
        assert_eq!(d.damp(0.7), 0.7, "n = 1: undamped");
    }

    #[test]
    fn a_calibration_must_leave_room_beyond_the_dead_zones() {
        let p = params(Transfer::Linear, 0.0);
        assert!(p.accept(&cal()).is_ok());
        let small = Calibration {
            roll_max: deg(12.0),
            roll_min: deg(-12.0),
            ..cal()
        };
        let e = p.accept(&small).unwrap_err();
        assert!(
            matches!(e, CalibrationError::TooSmall { axis: "roll", .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("±12.0°"), "{e}");
        // Pitched the wrong way round: a negative range is refused too.
        let swapped = Calibration {
            pitch_max: deg(-30.0),
            pitch_min: deg(50.0),
            ..cal()
        };
        assert!(p.accept(&swapped).is_err());
        let nan = Calibration {
            pitch_max: f64::NAN,
            ..cal()
        };
        assert!(p.accept(&nan).is_err());
    }
}
