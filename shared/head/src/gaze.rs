//! The qualitative head joystick (thesis §3.2.2, A.5 §5.1): the user looks at a spot on the
//! floor; the ray of view from the eye point, pitched down by the head's pitch and turned by
//! its yaw, meets the floor at the target; the target's heading is the tangent of the
//! distance grid's iso-distance line there (parallel to the nearby walls), pointing away from
//! the chair. Holding the gaze on one spot (a dwell) confirms it.
//!
//! Why a dwell and not a nod: a nod moves the gaze, and so the target, by metres at these
//! distances (1° of pitch at 2.5 m is 20 cm on the floor); a dwell keeps it where the user
//! looks. False triggers are kept out by asking for the gaze to hold within `radius` for the
//! whole dwell, on the floor between `min_distance` and `max_distance` of the eye, and by a
//! refractory time after each confirmation.

/// The eye point in the chair's frame (base_link: x forward, y left), and its height over
/// the floor, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyePoint {
    pub x: f64,
    pub y: f64,
    pub height: f64,
}

/// Where the ray of view meets the floor, in the frame of `chair` (x, y, θ): the head's
/// pitch below the horizontal `pitch_down` (rad, positive looking down) and its yaw relative
/// to the chair's heading `yaw` (rad, left positive). `None` when the ray does not come down
/// within `max_distance` of the eye (at or above the horizon, or too shallow).
pub fn floor_point(
    chair: [f64; 3],
    eye: EyePoint,
    pitch_down: f64,
    yaw: f64,
    max_distance: f64,
) -> Option<[f64; 2]> {
    if !(pitch_down.is_finite() && yaw.is_finite()) || pitch_down <= 0.0 {
        return None;
    }
    let d = eye.height / pitch_down.tan();
    if d.is_nan() || d > max_distance {
        return None;
    }
    let (s, c) = chair[2].sin_cos();
    let (ex, ey) = (
        chair[0] + c * eye.x - s * eye.y,
        chair[1] + s * eye.x + c * eye.y,
    );
    let (ds, dc) = (chair[2] + yaw).sin_cos();
    Some([ex + d * dc, ey + d * ds])
}

/// The target's heading: along the iso-distance line of `distance` (m to the nearest
/// obstacle, `None` off the grid) at `t`, pointing away from `chair`; where the distance is
/// flat (open space) or unknown, the direction from the chair to the target.
pub fn target_heading(
    distance: impl Fn(f64, f64) -> Option<f64>,
    t: [f64; 2],
    chair: [f64; 2],
    step: f64,
) -> f64 {
    let away = [t[0] - chair[0], t[1] - chair[1]];
    let straight = away[1].atan2(away[0]);
    let (Some(xp), Some(xm), Some(yp), Some(ym)) = (
        distance(t[0] + step, t[1]),
        distance(t[0] - step, t[1]),
        distance(t[0], t[1] + step),
        distance(t[0], t[1] - step),
    ) else {
        return straight;
    };
    let g = [(xp - xm) / (2.0 * step), (yp - ym) / (2.0 * step)];
    // A distance field has |∇d| = 1 near one wall; well below it, it is flat or a ridge
    // between walls, where the tangent means nothing.
    if g[0].hypot(g[1]) < 0.5 {
        return straight;
    }
    let mut tangent = [-g[1], g[0]];
    if tangent[0] * away[0] + tangent[1] * away[1] < 0.0 {
        tangent = [-tangent[0], -tangent[1]];
    }
    tangent[1].atan2(tangent[0])
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwellParams {
    /// The gaze held this long confirms, ns.
    pub dwell_ns: u64,
    /// … within this distance of where it began, m.
    pub radius: f64,
    /// No new confirmation this long after one, ns.
    pub refractory_ns: u64,
}

/// What the dwell detector sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dwell {
    /// No target on the floor (looking up, away, or too close).
    Idle,
    /// Holding the gaze on `at`; `fraction` of the dwell done.
    Holding { at: [f64; 2], fraction: f64 },
    /// The dwell is complete: `at` is the confirmed target.
    Confirmed { at: [f64; 2] },
}

#[derive(Debug, Clone)]
pub struct DwellDetector {
    p: DwellParams,
    anchor: Option<([f64; 2], u64)>,
    confirmed_ns: Option<u64>,
}

impl DwellDetector {
    pub fn new(p: DwellParams) -> Self {
        Self {
            p,
            anchor: None,
            confirmed_ns: None,
        }
    }

    /// Starts over (the user looked away, the tracker failed, the chair moved).
    pub fn reset(&mut self) {
        self.anchor = None;
    }

    pub fn step(&mut self, now_ns: u64, target: Option<[f64; 2]>) -> Dwell {
        let refractory = self
            .confirmed_ns
            .is_some_and(|c| now_ns.saturating_sub(c) < self.p.refractory_ns);
        let Some(t) = target.filter(|_| !refractory) else {
            self.anchor = None;
            return Dwell::Idle;
        };
        let (at, since) = match self.anchor {
            Some((a, s)) if (a[0] - t[0]).hypot(a[1] - t[1]) <= self.p.radius => (a, s),
            _ => {
                self.anchor = Some((t, now_ns));
                (t, now_ns)
            }
        };
        let held = now_ns.saturating_sub(since);
        if held >= self.p.dwell_ns {
            self.anchor = None;
            self.confirmed_ns = Some(now_ns);
            return Dwell::Confirmed { at };
        }
        Dwell::Holding {
            at,
            fraction: held as f64 / self.p.dwell_ns.max(1) as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deg;

    const EYE: EyePoint = EyePoint {
        x: 0.3,
        y: 0.0,
        height: 1.2,
    };
    const MS: u64 = 1_000_000;

    #[test]
    fn the_gaze_ray_meets_the_floor_where_geometry_says() {
        // 45° down straight ahead: 1.2 m in front of the eye.
        let t = floor_point([0.0, 0.0, 0.0], EYE, deg(45.0), 0.0, 3.5).unwrap();
        assert!((t[0] - 1.5).abs() < 1e-9 && t[1].abs() < 1e-9, "{t:?}");
        // Chair at (2, 1) facing +y, head turned 90° left, 30° down: the eye is at (2, 1.3),
        // the target 1.2/tan 30° = 2.078 m to the −x side of it.
        let t = floor_point([2.0, 1.0, deg(90.0)], EYE, deg(30.0), deg(90.0), 3.5).unwrap();
        assert!((t[0] - (2.0 - 1.2 / deg(30.0).tan())).abs() < 1e-9, "{t:?}");
        assert!((t[1] - 1.3).abs() < 1e-9, "{t:?}");
        // At or above the horizon, or too shallow to land within reach: no target.
        assert_eq!(floor_point([0.0; 3], EYE, 0.0, 0.0, 3.5), None);
        assert_eq!(floor_point([0.0; 3], EYE, deg(-10.0), 0.0, 3.5), None);
        assert_eq!(floor_point([0.0; 3], EYE, deg(10.0), 0.0, 3.5), None);
        assert_eq!(floor_point([0.0; 3], EYE, f64::NAN, 0.0, 3.5), None);
    }

    #[test]
    fn the_heading_follows_the_wall_and_points_away_from_the_chair() {
        // A wall along y = 0 (distance = y): the iso-distance lines run along x.
        let wall = |_: f64, y: f64| Some(y.max(0.0));
        let h = target_heading(wall, [3.0, 1.0], [0.0, 1.5], 0.05);
        assert!(h.abs() < 1e-9, "{h}");
        // The chair on the other side: the heading turns round.
        let h = target_heading(wall, [3.0, 1.0], [6.0, 1.5], 0.05);
        assert!((h.abs() - std::f64::consts::PI).abs() < 1e-9, "{h}");
        // A wall along x = 5 (distance = 5 − x): along y, away from a chair below.
        let h = target_heading(|x, _| Some(5.0 - x), [4.0, 2.0], [4.0, 0.0], 0.05);
        assert!((h - deg(90.0)).abs() < 1e-9, "{h}");
        // Open space (flat distance) or off the grid: straight from the chair to the target.
        let h = target_heading(|_, _| Some(2.0), [1.0, 1.0], [0.0, 0.0], 0.05);
        assert!((h - deg(45.0)).abs() < 1e-9, "{h}");
        let h = target_heading(|_, _| None, [0.0, 1.0], [0.0, 0.0], 0.05);
        assert!((h - deg(90.0)).abs() < 1e-9, "{h}");
    }

    fn detector() -> DwellDetector {
        DwellDetector::new(DwellParams {
            dwell_ns: 2000 * MS,
            radius: 0.25,
            refractory_ns: 3000 * MS,
        })
    }

    /// The gaze `at(t_s)` sampled at 50 Hz for `s` seconds: was it confirmed, and when.
    fn watch(d: &mut DwellDetector, s: f64, at: impl Fn(f64) -> Option<[f64; 2]>) -> Option<f64> {
        for k in 0..(s * 50.0) as u64 {
            let t = k as f64 / 50.0;
            if let Dwell::Confirmed { .. } = d.step(k * 20 * MS, at(t)) {
                return Some(t);
            }
        }
        None
    }

    #[test]
    fn a_steady_gaze_confirms_after_the_dwell_even_with_tremor() {
        let mut d = detector();
        // ±1° of tremor at 2.5 m is about ±8 cm on the floor.
        let t = watch(&mut d, 5.0, |t| Some([2.5 + 0.08 * (30.0 * t).sin(), 0.5]));
        assert!(t.is_some_and(|t| (1.99..2.1).contains(&t)), "{t:?}");
    }

    #[test]
    fn scanning_the_room_or_looking_up_never_confirms() {
        // Looking around: the gaze sweeps 0.3 m/s along the floor.
        let mut d = detector();
        assert_eq!(watch(&mut d, 20.0, |t| Some([1.5 + 0.3 * t, 0.0])), None);
        // Looking ahead at the horizon, or away, for a long time.
        let mut d = detector();
        assert_eq!(watch(&mut d, 20.0, |_| None), None);
        // Glancing at the floor for 1.5 s at a time, then up.
        let mut d = detector();
        let glance = |t: f64| (t % 2.5 < 1.5).then_some([2.0, 0.0]);
        assert_eq!(watch(&mut d, 20.0, glance), None);
        // Negative control: glances of 2.2 s do confirm.
        let mut d = detector();
        let glance = |t: f64| (t % 2.5 < 2.2).then_some([2.0, 0.0]);
        assert!(watch(&mut d, 20.0, glance).is_some());
    }

    #[test]
    fn after_a_confirmation_the_same_gaze_waits_out_the_refractory_time() {
        let mut d = detector();
        let mut confirmed = Vec::new();
        for k in 0..500u64 {
            if let Dwell::Confirmed { .. } = d.step(k * 20 * MS, Some([2.0, 0.0])) {
                confirmed.push(k as f64 * 0.02);
            }
        }
        // At 2 s, then not before 2 + 3 (refractory) + 2 (a new dwell) s.
        assert_eq!(confirmed.len(), 2, "{confirmed:?}");
        assert!((confirmed[1] - confirmed[0]) >= 5.0 - 1e-9, "{confirmed:?}");
    }
}
