//! The braking manoeuvre of a command: the chair poses of an immediate full stop from (v, ω) —
//! the reaction time at (v, ω), then braking as the chair's [`StopModel`] says — sampled so
//! that no point of the chair moves more than a given step between two samples.

use rolland_chair::{integrate_pose, Limits, StopModel};

/// What the braking manoeuvre of a command takes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StopFigures {
    pub time_s: f64,
    pub distance_m: f64,
}

/// Integration step of the manoeuvre, s.
pub(crate) const DT_S: f64 = 0.001;

/// Samples the braking manoeuvre from (v, ω) in the frame of its start into `out` (appended),
/// a new sample whenever a point within `radius_m` of `base_link` may have moved more than
/// `step_m`; the last pose (at rest) is always a sample.
pub(crate) fn braking_poses(
    limits: &Limits,
    reaction_s: f64,
    v: f64,
    w: f64,
    step_m: f64,
    radius_m: f64,
    out: &mut Vec<(f64, f64, f64)>,
) -> StopFigures {
    let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
    let (mut cv, mut cw) = (v, w);
    let stop = StopModel::of(limits);
    let mut t = 0.0;
    let mut dist = 0.0;
    let mut last = (0.0, 0.0, 0.0);
    out.push((0.0, 0.0, 0.0));
    while t < 30.0 && (t < reaction_s || cv != 0.0 || cw != 0.0) {
        if t >= reaction_s {
            (cv, cw) = stop.brake(cv, cw, DT_S);
        }
        (x, y, th) = integrate_pose(x, y, th, cv, cw, DT_S);
        dist += (cv * DT_S).abs();
        t += DT_S;
        if movement_bound(last, (x, y, th), radius_m) > step_m {
            out.push((x, y, th));
            last = (x, y, th);
        }
    }
    if last != (x, y, th) {
        out.push((x, y, th));
    }
    StopFigures {
        time_s: t,
        distance_m: dist,
    }
}

/// The most any point within `radius_m` of `base_link` moves from pose `a` to pose `b`:
/// translation plus the chord of the rotation (bounded by the arc).
pub(crate) fn movement_bound(a: (f64, f64, f64), b: (f64, f64, f64), radius_m: f64) -> f64 {
    let dth = rolland_chair::normalize_angle(b.2 - a.2).abs();
    (b.0 - a.0).hypot(b.1 - a.1) + dth * radius_m
}

/// The largest gap between two samples of [`braking_poses`] with `step_m`: the step plus
/// what one integration step can add.
pub(crate) fn sample_gap_bound(limits: &Limits, step_m: f64, radius_m: f64) -> f64 {
    step_m + (limits.v_max.max(limits.v_reverse_max) + limits.omega_max * radius_m) * DT_S
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_chair::ChairConfig;

    #[test]
    fn samples_are_no_further_apart_than_the_bound_and_end_at_rest() {
        let chair = ChairConfig::rolland3();
        let l = &chair.limits;
        let bound = sample_gap_bound(l, 0.002, 0.9);
        for (v, w) in [
            (1.5, 0.0),
            (-0.5, 1.2),
            (0.3, -0.6),
            (0.0, 1.2),
            (0.05, 0.0),
        ] {
            let mut poses = Vec::new();
            let stop = braking_poses(l, 0.1, v, w, 0.002, 0.9, &mut poses);
            for p in poses.windows(2) {
                assert!(movement_bound(p[0], p[1], 0.9) <= bound + 1e-12);
            }
            // Both ramp to rest together, in the time the slower one needs at its limit.
            let t = (v.abs() / l.decel_max).max(w.abs() / l.alpha_max);
            let d = v * 0.1 + v * t / 2.0;
            let last = poses[poses.len() - 1];
            if w == 0.0 {
                assert!((last.0 - d).abs() < 0.005, "{v}: {last:?} vs {d}");
            }
            assert!((stop.distance_m - d.abs()).abs() < 0.005);
        }
    }
}
