//! Directional commands by head gesture (thesis §3.2.2, as planned there): the user faces the
//! direction (yaw, relative to the chair) and nods — the head pitched down beyond half its
//! range and back to rest within a short time. The direction is the yaw at the nod,
//! discretised into the qualitative directions the route graph's Alg. 4 interprets.
//!
//! A nod is short on purpose: looking down at the floor (the gaze target) and back, or a
//! slow tilt, takes longer than `max_ns` and is no command; tremor never leaves the rest.

/// The qualitative directions of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Left,
    FrontLeft,
    Front,
    FrontRight,
    Right,
}

impl Direction {
    pub const ALL: [Self; 5] = [
        Self::Left,
        Self::FrontLeft,
        Self::Front,
        Self::FrontRight,
        Self::Right,
    ];

    /// The sector of a yaw relative to the chair's heading (rad, left positive): 45° sectors
    /// centred on 0, ±45°, ±90°; beyond ±112.5° none (the user cannot face backwards).
    pub fn of_yaw(yaw: f64) -> Option<Self> {
        let d = yaw.to_degrees();
        Some(match d {
            d if !d.is_finite() || d.abs() > 112.5 => return None,
            d if d > 67.5 => Self::Left,
            d if d > 22.5 => Self::FrontLeft,
            d if d >= -22.5 => Self::Front,
            d if d >= -67.5 => Self::FrontRight,
            _ => Self::Right,
        })
    }

    /// 1..=5 on the wire (`HmiStatus::direction`; 0: none).
    pub fn code(self) -> u32 {
        Self::ALL.iter().position(|&d| d == self).unwrap_or(0) as u32 + 1
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Left => "left",
            Self::FrontLeft => "front-left",
            Self::Front => "front",
            Self::FrontRight => "front-right",
            Self::Right => "right",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodParams {
    /// Pitch share (of the calibrated forward range beyond the dead zone) a nod goes beyond.
    pub depth: f64,
    /// Down and back to rest within this, and not faster than `min_ns` (a jolt), ns.
    pub max_ns: u64,
    pub min_ns: u64,
}

/// Finds nods in the pitch share (`HeadJoystick::pitch_share`) over time.
#[derive(Debug, Clone)]
pub struct NodDetector {
    p: NodParams,
    /// When the head went beyond the depth, and the yaw then.
    down_since: Option<(u64, f64)>,
}

impl NodDetector {
    pub fn new(p: NodParams) -> Self {
        Self {
            p,
            down_since: None,
        }
    }

    /// A nod completed now: the yaw the user faced when it began.
    pub fn step(&mut self, now_ns: u64, pitch_share: f64, yaw: f64) -> Option<f64> {
        match self.down_since {
            None if pitch_share > self.p.depth => {
                self.down_since = Some((now_ns, yaw));
                None
            }
            None => None,
            Some((since, _)) if now_ns.saturating_sub(since) > self.p.max_ns => {
                // Held down too long: looking down, not nodding. Wait for the rest.
                if pitch_share <= 0.0 {
                    self.down_since = None;
                }
                None
            }
            Some((since, yaw0)) if pitch_share <= 0.0 => {
                self.down_since = None;
                (now_ns.saturating_sub(since) >= self.p.min_ns).then_some(yaw0)
            }
            Some(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deg;

    const MS: u64 = 1_000_000;

    fn detector() -> NodDetector {
        NodDetector::new(NodParams {
            depth: 0.5,
            max_ns: 800 * MS,
            min_ns: 150 * MS,
        })
    }

    /// The pitch share `share(t_s)` at 50 Hz for `s` seconds facing `yaw`: the nods found.
    fn watch(s: f64, yaw: f64, share: impl Fn(f64) -> f64) -> Vec<f64> {
        let mut d = detector();
        (0..(s * 50.0) as u64)
            .filter_map(|k| d.step(k * 20 * MS, share(k as f64 / 50.0), yaw))
            .collect()
    }

    #[test]
    fn a_nod_is_a_command_in_the_direction_faced() {
        // Down to 0.8 and back within 0.4 s, facing 50° left.
        let nod = |t: f64| if (1.0..1.4).contains(&t) { 0.8 } else { 0.0 };
        let found = watch(3.0, deg(50.0), nod);
        assert_eq!(found.len(), 1);
        assert_eq!(Direction::of_yaw(found[0]), Some(Direction::FrontLeft));
    }

    #[test]
    fn looking_down_a_slow_tilt_a_jolt_or_tremor_is_no_command() {
        // Looking down at the floor for 2 s, then up.
        assert!(watch(5.0, 0.0, |t| if (1.0..3.0).contains(&t) {
            0.8
        } else {
            0.0
        })
        .is_empty());
        // A jolt of 60 ms.
        assert!(watch(3.0, 0.0, |t| if (1.0..1.06).contains(&t) {
            0.9
        } else {
            0.0
        })
        .is_empty());
        // Shallow: never beyond half the range.
        assert!(watch(5.0, 0.0, |t| 0.4 * (t * 6.0).sin().abs()).is_empty());
        // Negative control: the same shallow wave, deeper, nods.
        assert!(!watch(5.0, 0.0, |t| (0.9 * (t * 6.0).sin()).max(0.0)).is_empty());
    }

    #[test]
    fn the_yaw_falls_into_its_sector() {
        for (yaw, d) in [
            (0.0, Some(Direction::Front)),
            (22.0, Some(Direction::Front)),
            (30.0, Some(Direction::FrontLeft)),
            (-50.0, Some(Direction::FrontRight)),
            (90.0, Some(Direction::Left)),
            (-100.0, Some(Direction::Right)),
            (150.0, None),
        ] {
            assert_eq!(Direction::of_yaw(deg(yaw)), d, "{yaw}°");
        }
        for d in Direction::ALL {
            assert!(d.code() >= 1 && d.code() <= 5 && !d.name().is_empty());
        }
    }
}
