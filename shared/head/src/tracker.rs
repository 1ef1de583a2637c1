//! The head tracker's health. A reading the joystick may use is fresh, finite, inside the
//! tracker's physical range (A.6 eq. 1: pitch ±90°, roll and yaw ±180°) and alive: a real
//! tracker's readings always move a little, so a reading bit-identical for longer than the
//! frozen limit is a tracker that has stopped measuring and repeats itself.

use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;

/// Why the head tracker's reading is not used (the chair stops).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerFault {
    /// No reading yet, or the newest is older than the timeout.
    Silent,
    /// The reading has not changed for longer than the frozen limit.
    Frozen,
    /// An angle is NaN or infinite.
    NotFinite,
    /// An angle is outside the tracker's physical range.
    OutOfRange,
}

impl TrackerFault {
    pub const ALL: [Self; 4] = [
        Self::Silent,
        Self::Frozen,
        Self::NotFinite,
        Self::OutOfRange,
    ];

    /// 1..=4 on the wire (`HmiStatus::tracker_fault`; 0: healthy).
    pub fn code(self) -> u32 {
        Self::ALL.iter().position(|&f| f == self).unwrap_or(0) as u32 + 1
    }

    pub fn from_code(code: u32) -> Option<Self> {
        code.checked_sub(1)
            .and_then(|i| Self::ALL.get(i as usize).copied())
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Silent => "silent",
            Self::Frozen => "frozen",
            Self::NotFinite => "not finite",
            Self::OutOfRange => "out of range",
        }
    }
}

impl fmt::Display for TrackerFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerParams {
    /// A reading older than this is silence, ns.
    pub timeout_ns: u64,
    /// A reading unchanged for this long is frozen, ns.
    pub frozen_ns: u64,
}

/// One tracker reading: its stamp and (pitch, roll, yaw), radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    pub stamp_ns: u64,
    pub pitch: f64,
    pub roll: f64,
    pub yaw: f64,
}

/// Follows the tracker's readings to tell a frozen one.
#[derive(Debug, Clone)]
pub struct TrackerMonitor {
    p: TrackerParams,
    last: Option<[u64; 3]>,
    /// Stamp of the first reading with the current value.
    unchanged_since_ns: u64,
}

impl TrackerMonitor {
    pub fn new(p: TrackerParams) -> Self {
        Self {
            p,
            last: None,
            unchanged_since_ns: 0,
        }
    }

    /// The reading, if healthy at `now_ns`; else why not.
    pub fn check(
        &mut self,
        now_ns: u64,
        reading: Option<Reading>,
    ) -> Result<Reading, TrackerFault> {
        let r = reading.ok_or(TrackerFault::Silent)?;
        if now_ns.saturating_sub(r.stamp_ns) > self.p.timeout_ns {
            return Err(TrackerFault::Silent);
        }
        let angles = [r.pitch, r.roll, r.yaw];
        if angles.iter().any(|a| !a.is_finite()) {
            return Err(TrackerFault::NotFinite);
        }
        if r.pitch.abs() > FRAC_PI_2 || r.roll.abs() > PI || r.yaw.abs() > PI {
            return Err(TrackerFault::OutOfRange);
        }
        let bits = angles.map(f64::to_bits);
        if self.last != Some(bits) {
            self.last = Some(bits);
            self.unchanged_since_ns = r.stamp_ns;
        }
        if r.stamp_ns.saturating_sub(self.unchanged_since_ns) > self.p.frozen_ns {
            return Err(TrackerFault::Frozen);
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn monitor() -> TrackerMonitor {
        TrackerMonitor::new(TrackerParams {
            timeout_ns: 100 * MS,
            frozen_ns: 500 * MS,
        })
    }

    fn reading(stamp_ms: u64, pitch: f64) -> Option<Reading> {
        Some(Reading {
            stamp_ns: stamp_ms * MS,
            pitch,
            roll: 0.01,
            yaw: -0.2,
        })
    }

    #[test]
    fn a_moving_fresh_reading_is_healthy() {
        let mut m = monitor();
        for k in 0..200 {
            let r = reading(k * 10, 0.1 + 1e-4 * (k % 3) as f64);
            assert!(m.check(k * 10 * MS + 5 * MS, r).is_ok(), "{k}");
        }
    }

    #[test]
    fn silence_is_a_fault_and_so_is_none() {
        let mut m = monitor();
        assert_eq!(m.check(0, None), Err(TrackerFault::Silent));
        assert!(m.check(100 * MS, reading(0, 0.1)).is_ok(), "at the limit");
        assert_eq!(
            m.check(101 * MS, reading(0, 0.1)),
            Err(TrackerFault::Silent)
        );
    }

    #[test]
    fn not_finite_and_out_of_range_are_faults() {
        let mut m = monitor();
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(m.check(0, reading(0, bad)), Err(TrackerFault::NotFinite));
        }
        assert_eq!(m.check(0, reading(0, 1.6)), Err(TrackerFault::OutOfRange));
        let mut yaw = reading(0, 0.1);
        if let Some(r) = yaw.as_mut() {
            r.yaw = 3.2;
        }
        assert_eq!(m.check(0, yaw), Err(TrackerFault::OutOfRange));
        // Negative control: the edges of the range are inside it.
        assert!(m.check(0, reading(0, FRAC_PI_2)).is_ok());
    }

    #[test]
    fn a_repeated_reading_freezes_after_the_limit() {
        let mut m = monitor();
        for k in 0..=50 {
            assert!(m.check(k * 10 * MS, reading(k * 10, 0.3)).is_ok(), "{k}");
        }
        assert_eq!(
            m.check(510 * MS, reading(510, 0.3)),
            Err(TrackerFault::Frozen)
        );
        // It thaws with the first changed reading.
        assert!(m.check(520 * MS, reading(520, 0.3001)).is_ok());
    }

    #[test]
    fn fault_codes_round_trip() {
        for f in TrackerFault::ALL {
            assert_eq!(TrackerFault::from_code(f.code()), Some(f));
        }
        assert_eq!(TrackerFault::from_code(0), None);
    }
}
