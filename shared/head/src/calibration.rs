//! Calibration of the head joystick (thesis A.6 §4.1): the user tilts the head fully forward,
//! back, left and right in turn; the readings of each posture are averaged into ψmax, ψmin,
//! φmax, φmin, and the rest posture is their middle, ψ0 = (ψmax + ψmin)/2, φ0 likewise.

use crate::tracker::TrackerFault;
use std::fmt;

/// The postures asked for, in this order (the thesis's sets P_max, P_min, R_max, R_min).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationPhase {
    PitchForward,
    PitchBack,
    RollLeft,
    RollRight,
}

impl CalibrationPhase {
    pub const ORDER: [Self; 4] = [
        Self::PitchForward,
        Self::PitchBack,
        Self::RollLeft,
        Self::RollRight,
    ];

    /// What the display asks the user to do.
    pub fn prompt(self) -> &'static str {
        match self {
            Self::PitchForward => "tilt your head forward as far as is comfortable",
            Self::PitchBack => "tilt your head back as far as is comfortable",
            Self::RollLeft => "tilt your head to the left as far as is comfortable",
            Self::RollRight => "tilt your head to the right as far as is comfortable",
        }
    }

    /// 1..=4 on the wire (`HmiStatus::calibration_phase`; 0: none).
    pub fn code(self) -> u32 {
        Self::ORDER.iter().position(|&p| p == self).unwrap_or(0) as u32 + 1
    }

    pub fn from_code(code: u32) -> Option<Self> {
        code.checked_sub(1)
            .and_then(|i| Self::ORDER.get(i as usize).copied())
    }
}

/// A user's head range, radians: the averaged extreme postures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    pub pitch_max: f64,
    pub pitch_min: f64,
    pub roll_max: f64,
    pub roll_min: f64,
}

impl Calibration {
    /// ψ0: the rest pitch.
    pub fn pitch_rest(&self) -> f64 {
        0.5 * (self.pitch_max + self.pitch_min)
    }
    /// φ0: the rest roll.
    pub fn roll_rest(&self) -> f64 {
        0.5 * (self.roll_max + self.roll_min)
    }
}

/// Why a calibration was not taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalibrationError {
    /// Half of an axis's range (rest to extreme) does not reach beyond its dead zone by the
    /// least active range: the axis, the half range and what is needed, radians.
    TooSmall {
        axis: &'static str,
        half_range: f64,
        needed: f64,
    },
    /// The head tracker failed while a posture was held.
    Tracker(TrackerFault),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooSmall {
                axis,
                half_range,
                needed,
            } => write!(
                f,
                "the {axis} range reached ±{:.1}° from rest; the joystick needs ±{:.1}° \
                 (dead zone and active range)",
                half_range.to_degrees(),
                needed.to_degrees()
            ),
            Self::Tracker(t) => write!(f, "the head tracker failed: {t}"),
        }
    }
}

/// Where a calibration is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Holding `phase`; `fraction` of its time has passed.
    Posture {
        phase: CalibrationPhase,
        fraction: f64,
    },
    /// Every posture taken: the averaged range (to be accepted by the joystick's parameters).
    Done(Calibration),
}

/// The calibration in progress. Each posture is held `settle + hold`; the readings of the
/// settle time (the head moving there) are ignored, those of the hold averaged.
#[derive(Debug, Clone)]
pub struct Calibrator {
    phase: usize,
    phase_start_ns: u64,
    settle_ns: u64,
    hold_ns: u64,
    sum: f64,
    n: u32,
    means: [f64; 4],
    done: Option<Calibration>,
}

impl Calibrator {
    pub fn new(now_ns: u64, settle_ns: u64, hold_ns: u64) -> Self {
        Self {
            phase: 0,
            phase_start_ns: now_ns,
            settle_ns,
            hold_ns: hold_ns.max(1),
            sum: 0.0,
            n: 0,
            means: [0.0; 4],
            done: None,
        }
    }

    pub fn phase(&self) -> CalibrationPhase {
        CalibrationPhase::ORDER[self.phase.min(3)]
    }

    /// Takes one healthy reading (pitch, roll). Once done, it stays done.
    pub fn add(&mut self, now_ns: u64, pitch: f64, roll: f64) -> Progress {
        if let Some(c) = self.done {
            return Progress::Done(c);
        }
        let phase = self.phase();
        let elapsed = now_ns.saturating_sub(self.phase_start_ns);
        if elapsed >= self.settle_ns {
            self.sum += match phase {
                CalibrationPhase::PitchForward | CalibrationPhase::PitchBack => pitch,
                CalibrationPhase::RollLeft | CalibrationPhase::RollRight => roll,
            };
            self.n += 1;
        }
        if elapsed < self.settle_ns + self.hold_ns || self.n == 0 {
            let fraction = elapsed as f64 / (self.settle_ns + self.hold_ns) as f64;
            return Progress::Posture {
                phase,
                fraction: fraction.min(1.0),
            };
        }
        self.means[self.phase] = self.sum / self.n as f64;
        (self.sum, self.n) = (0.0, 0);
        self.phase += 1;
        self.phase_start_ns = now_ns;
        if self.phase < 4 {
            return Progress::Posture {
                phase: self.phase(),
                fraction: 0.0,
            };
        }
        let [pitch_max, pitch_min, roll_max, roll_min] = self.means;
        let c = Calibration {
            pitch_max,
            pitch_min,
            roll_max,
            roll_min,
        };
        self.done = Some(c);
        Progress::Done(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deg;

    const MS: u64 = 1_000_000;

    /// Holds each posture's value for 1.5 s at 100 Hz; the first 0.4 s of each are off by 30°
    /// (the head still moving), which the settle time must ignore.
    fn run(postures: [(f64, f64); 4]) -> Vec<Progress> {
        let mut c = Calibrator::new(0, 500 * MS, 1000 * MS);
        let mut out = Vec::new();
        let mut t = 0;
        for (pitch, roll) in postures {
            for k in 0..=150 {
                let off = if k < 40 { deg(30.0) } else { 0.0 };
                out.push(c.add(t, pitch + off, roll + off));
                t += 10 * MS;
            }
        }
        out
    }

    #[test]
    fn averages_each_held_posture_and_rests_in_the_middle() {
        let out = run([
            (deg(40.0), 0.0),
            (deg(-30.0), 0.0),
            (0.0, deg(35.0)),
            (0.0, deg(-25.0)),
        ]);
        let Some(Progress::Done(c)) = out.last().copied() else {
            panic!("not done: {:?}", out.last());
        };
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(c.pitch_max, deg(40.0)), "{c:?}");
        assert!(close(c.pitch_min, deg(-30.0)), "{c:?}");
        assert!(close(c.roll_max, deg(35.0)), "{c:?}");
        assert!(close(c.roll_min, deg(-25.0)), "{c:?}");
        assert!(close(c.pitch_rest(), deg(5.0)));
        assert!(close(c.roll_rest(), deg(5.0)));
        // The postures were asked in the thesis's order, each after the one before.
        let phases: Vec<u32> = out
            .iter()
            .filter_map(|p| match p {
                Progress::Posture { phase, .. } => Some(phase.code()),
                Progress::Done(_) => None,
            })
            .collect();
        assert!(phases.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!((phases[0], *phases.last().unwrap()), (1, 4));
    }

    #[test]
    fn phase_codes_round_trip() {
        for p in CalibrationPhase::ORDER {
            assert_eq!(CalibrationPhase::from_code(p.code()), Some(p));
        }
        assert_eq!(CalibrationPhase::from_code(0), None);
        assert_eq!(CalibrationPhase::from_code(5), None);
    }
}
