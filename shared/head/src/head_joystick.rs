//! The head joystick as the user meets it: it calibrates first and refuses to drive until
//! calibrated; a faulty tracker stops it and names the cause; after a fault or a calibration
//! it drives only once the head has rested in the dead zones (a tracker that comes back with
//! the head pitched forward must not lurch the chair); then Alg. 3 with damping.

use crate::calibration::{Calibration, CalibrationError, CalibrationPhase, Calibrator, Progress};
use crate::joystick::{Damper, JoystickParams};
use crate::tracker::{Reading, TrackerFault, TrackerMonitor, TrackerParams};

/// How long things take, ns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Per calibration posture: ignored while the head moves there, then averaged.
    pub settle_ns: u64,
    pub hold_ns: u64,
    /// The head at rest this long arms the joystick; `None` arms it at once (only for
    /// negative controls: the chair would lurch off with a head left pitched).
    pub rearm_ns: Option<u64>,
    /// Speed requests averaged (A.5 eq. 4).
    pub damping_cycles: usize,
}

/// What the joystick is doing; every state but `Driving` requests (0, 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JoystickStatus {
    Calibrating {
        phase: CalibrationPhase,
        fraction: f64,
        /// Why the calibration before this one was refused, if it was.
        refused: Option<CalibrationError>,
    },
    TrackerFault(TrackerFault),
    /// Calibrated, waiting for the head to rest in the dead zones.
    Rearming,
    Driving,
}

#[derive(Debug, Clone)]
pub struct HeadJoystick {
    params: JoystickParams,
    timing: Timing,
    tracker: TrackerMonitor,
    calibration: Option<Calibration>,
    /// `Some` while calibrating; a fresh calibrator starts at the first healthy reading.
    calibrating: Option<Option<Calibrator>>,
    refused: Option<CalibrationError>,
    damper: Damper,
    rest_since_ns: Option<u64>,
    armed: bool,
}

impl HeadJoystick {
    /// A joystick that starts by calibrating.
    pub fn new(params: JoystickParams, tracker: TrackerParams, timing: Timing) -> Self {
        Self {
            params,
            timing,
            tracker: TrackerMonitor::new(tracker),
            calibration: None,
            calibrating: Some(None),
            refused: None,
            damper: Damper::new(timing.damping_cycles),
            rest_since_ns: None,
            armed: false,
        }
    }

    /// Starts (again) a calibration; the chair stops until it is done and the head rests.
    pub fn calibrate(&mut self) {
        self.calibrating = Some(None);
        self.disarm();
    }

    pub fn calibration(&self) -> Option<Calibration> {
        self.calibration
    }

    /// The pitch beyond its dead zone as a share of the calibrated range (0 uncalibrated).
    pub fn pitch_share(&self, pitch: f64) -> f64 {
        self.calibration
            .map_or(0.0, |c| self.params.pitch_share(&c, pitch))
    }

    /// The speed request (v, ω) and the status for the newest reading. The reading's yaw is
    /// checked for health and otherwise unused.
    pub fn step(&mut self, now_ns: u64, reading: Option<Reading>) -> ((f64, f64), JoystickStatus) {
        let r = match self.tracker.check(now_ns, reading) {
            Ok(r) => r,
            Err(f) => {
                if let Some(c) = self.calibrating.as_mut() {
                    *c = None; // the postures are asked again from the first
                }
                self.disarm();
                return ((0.0, 0.0), JoystickStatus::TrackerFault(f));
            }
        };
        if let Some(slot) = self.calibrating.as_mut() {
            let t = self.timing;
            let c = slot.get_or_insert_with(|| Calibrator::new(now_ns, t.settle_ns, t.hold_ns));
            let status = match c.add(now_ns, r.pitch, r.roll) {
                Progress::Posture { phase, fraction } => JoystickStatus::Calibrating {
                    phase,
                    fraction,
                    refused: self.refused,
                },
                Progress::Done(cal) => self.finish_calibration(cal),
            };
            return ((0.0, 0.0), status);
        }
        let Some(cal) = self.calibration else {
            self.calibrate();
            return ((0.0, 0.0), JoystickStatus::Rearming);
        };
        if !self.armed {
            return ((0.0, 0.0), self.rearm(now_ns, &cal, r));
        }
        let (v, omega) = self.params.speed_request(&cal, r.pitch, r.roll);
        ((self.damper.damp(v), omega), JoystickStatus::Driving)
    }

    fn finish_calibration(&mut self, cal: Calibration) -> JoystickStatus {
        match self.params.accept(&cal) {
            Ok(()) => {
                self.calibration = Some(cal);
                self.calibrating = None;
                self.refused = None;
                JoystickStatus::Rearming
            }
            Err(e) => {
                // Asked again from the first posture; the display says why.
                self.refused = Some(e);
                self.calibrating = Some(None);
                JoystickStatus::Calibrating {
                    phase: CalibrationPhase::PitchForward,
                    fraction: 0.0,
                    refused: Some(e),
                }
            }
        }
    }

    fn rearm(&mut self, now_ns: u64, cal: &Calibration, r: Reading) -> JoystickStatus {
        let Some(rearm_ns) = self.timing.rearm_ns else {
            self.armed = true;
            return JoystickStatus::Rearming;
        };
        if !self.params.at_rest(cal, r.pitch, r.roll) {
            self.rest_since_ns = None;
            return JoystickStatus::Rearming;
        }
        let since = *self.rest_since_ns.get_or_insert(now_ns);
        if now_ns.saturating_sub(since) >= rearm_ns {
            self.armed = true;
        }
        JoystickStatus::Rearming
    }

    fn disarm(&mut self) {
        self.armed = false;
        self.rest_since_ns = None;
        self.damper.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deg;
    use crate::joystick::Transfer;

    const MS: u64 = 1_000_000;

    fn joystick(rearm_ms: Option<u64>) -> HeadJoystick {
        let params = JoystickParams {
            dead_zone_pitch: deg(10.0),
            dead_zone_roll: deg(10.0),
            transfer_v: Transfer::Linear,
            transfer_omega: Transfer::Linear,
            v_max: 1.0,
            v_reverse_max: 0.5,
            omega_max: 0.8,
            dynamic_roll: 0.0,
            min_active: deg(5.0),
        };
        let tracker = TrackerParams {
            timeout_ns: 100 * MS,
            frozen_ns: 500 * MS,
        };
        let timing = Timing {
            settle_ns: 300 * MS,
            hold_ns: 500 * MS,
            rearm_ns: rearm_ms.map(|ms| ms * MS),
            damping_cycles: 1,
        };
        HeadJoystick::new(params, tracker, timing)
    }

    /// A reading at `t_ms` of (pitch, roll) in degrees, with the tracker's jitter.
    fn head(t_ms: u64, pitch: f64, roll: f64) -> Option<Reading> {
        let jitter = 1e-4 * (t_ms % 7) as f64;
        Some(Reading {
            stamp_ns: t_ms * MS,
            pitch: deg(pitch) + jitter,
            roll: deg(roll) + jitter,
            yaw: deg(30.0) + jitter,
        })
    }

    /// Runs `j` at 100 Hz from `from_ms` for `ms` with the head at (pitch, roll).
    fn hold(
        j: &mut HeadJoystick,
        from_ms: u64,
        ms: u64,
        pitch: f64,
        roll: f64,
    ) -> ((f64, f64), JoystickStatus) {
        let mut out = ((0.0, 0.0), JoystickStatus::Rearming);
        for t in (from_ms..from_ms + ms).step_by(10) {
            out = j.step(t * MS, head(t, pitch, roll));
        }
        out
    }

    /// The four postures of a calibration of ±40° pitch and roll, from `t0_ms`.
    fn calibrate(j: &mut HeadJoystick, t0_ms: u64) -> u64 {
        let mut t = t0_ms;
        for (pitch, roll) in [(40.0, 0.0), (-40.0, 0.0), (0.0, 40.0), (0.0, -40.0)] {
            hold(j, t, 810, pitch, roll);
            t += 810;
        }
        t
    }

    #[test]
    fn refuses_to_drive_until_calibrated_and_rested() {
        let mut j = joystick(Some(500));
        // Pitched fully forward before any calibration: the display asks for the first
        // posture and the chair does not move.
        let ((v, w), s) = hold(&mut j, 0, 300, 40.0, 0.0);
        assert_eq!((v, w), (0.0, 0.0));
        assert!(matches!(
            s,
            JoystickStatus::Calibrating {
                phase: CalibrationPhase::PitchForward,
                ..
            }
        ));
        let mut j = joystick(Some(500));
        let t = calibrate(&mut j, 0);
        let c = j.calibration().expect("calibrated");
        assert!((c.pitch_max - deg(40.0)).abs() < 1e-3, "{c:?}");
        // Calibrated, but the head is still rolled: rearming, no motion.
        let (vw, s) = hold(&mut j, t, 1000, 30.0, 0.0);
        assert_eq!((vw, s), ((0.0, 0.0), JoystickStatus::Rearming));
        // At rest for 0.5 s, then pitched forward: drives (20° beyond a 10° zone of 30°).
        hold(&mut j, t + 1000, 510, 0.0, 0.0);
        let ((v, w), s) = hold(&mut j, t + 1510, 100, 30.0, 0.0);
        assert_eq!(s, JoystickStatus::Driving);
        assert!((v - 2.0 / 3.0).abs() < 1e-3 && w.abs() < 1e-9, "{v} {w}");
    }

    #[test]
    fn a_calibration_without_range_is_refused_and_asked_again() {
        let mut j = joystick(Some(500));
        let mut t = 0;
        for (pitch, roll) in [(40.0, 0.0), (-40.0, 0.0), (0.0, 8.0), (0.0, -8.0)] {
            hold(&mut j, t, 810, pitch, roll);
            t += 810;
        }
        let (vw, s) = hold(&mut j, t, 20, 0.0, 0.0);
        assert_eq!(vw, (0.0, 0.0));
        let JoystickStatus::Calibrating { phase, refused, .. } = s else {
            panic!("{s:?}");
        };
        assert_eq!(phase, CalibrationPhase::PitchForward);
        assert!(matches!(
            refused,
            Some(CalibrationError::TooSmall { axis: "roll", .. })
        ));
        assert!(j.calibration().is_none());
    }

    #[test]
    fn a_faulty_tracker_stops_and_names_the_cause_and_the_head_must_rest_again() {
        for rearm_ms in [Some(500), None] {
            let mut j = joystick(rearm_ms);
            let t = calibrate(&mut j, 0);
            hold(&mut j, t, 600, 0.0, 0.0);
            let ((v, _), s) = hold(&mut j, t + 600, 200, 30.0, 0.0);
            assert!(v > 0.5 && s == JoystickStatus::Driving, "{v} {s:?}");
            // The tracker falls silent for 150 ms while the head is pitched forward.
            let t = t + 800;
            let ((v, _), s) = j.step((t + 150) * MS, head(t, 30.0, 0.0));
            assert_eq!(v, 0.0);
            assert_eq!(s, JoystickStatus::TrackerFault(TrackerFault::Silent));
            let ((v, _), s) = j.step((t + 160) * MS, head(t + 160, f64::NAN, 0.0));
            assert_eq!(
                (v, s),
                (0.0, JoystickStatus::TrackerFault(TrackerFault::NotFinite))
            );
            // It comes back with the head still pitched forward.
            let ((v, _), _) = hold(&mut j, t + 170, 300, 30.0, 0.0);
            if rearm_ms.is_some() {
                assert_eq!(v, 0.0, "drove off after the fault without the head at rest");
            } else {
                // Negative control: without re-arming, the chair lurches off at once.
                assert!(v > 0.5, "{v}");
            }
        }
    }

    #[test]
    fn a_tracker_fault_during_calibration_starts_it_again() {
        let mut j = joystick(Some(500));
        hold(&mut j, 0, 810, 40.0, 0.0);
        // Frozen: the same reading repeated for 0.6 s.
        let frozen = head(810, -40.0, 0.0);
        let mut s = JoystickStatus::Rearming;
        for t in (810..1500).step_by(10) {
            let mut r = frozen;
            if let Some(r) = r.as_mut() {
                r.stamp_ns = t * MS;
            }
            s = j.step(t * MS, r).1;
        }
        assert_eq!(s, JoystickStatus::TrackerFault(TrackerFault::Frozen));
        let (_, s) = hold(&mut j, 1500, 20, 40.0, 0.0);
        assert!(
            matches!(
                s,
                JoystickStatus::Calibrating {
                    phase: CalibrationPhase::PitchForward,
                    ..
                }
            ),
            "{s:?}"
        );
    }

    #[test]
    fn looking_around_never_moves_the_chair() {
        let mut j = joystick(Some(500));
        let t = calibrate(&mut j, 0);
        hold(&mut j, t, 600, 0.0, 0.0);
        for (k, yaw) in [-170.0, -90.0, 0.0, 45.0, 179.0].into_iter().enumerate() {
            let t = t + 600 + 10 * k as u64;
            let mut r = head(t, 0.0, 0.0);
            if let Some(r) = r.as_mut() {
                r.yaw = deg(yaw);
            }
            let ((v, w), s) = j.step(t * MS, r);
            assert_eq!((v, w, s), (0.0, 0.0, JoystickStatus::Driving), "yaw {yaw}°");
        }
    }
}
