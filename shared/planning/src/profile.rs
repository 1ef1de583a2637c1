//! The speed profile along a chosen curve (thesis §4.2.3, eq. 4.3): an upper bound vb(λ) from
//! the clearance of the footprint and the curvature, then the translational and rotational
//! acceleration limits by a forward and a backward pass, from rest to rest.

use crate::{CubicBezier, Direction};
use rolland_chair::normalize_angle;

/// Limits of the profile.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileLimits {
    pub v_max: f64,
    pub omega_max: f64,
    pub accel_max: f64,
    pub decel_max: f64,
    pub alpha_max: f64,
    /// Speed allowed per metre of clearance (vb ≤ clearance_gain · clearance), 1/s.
    pub clearance_gain: f64,
    /// Speed at the first point, m/s: 0 from rest; the chair's speed when replanning on
    /// the move, so that a new trajectory does not begin by stopping.
    pub v_start: f64,
    /// The safety layer's full stop, which the speed must leave room for.
    pub stop: StopSweep,
    /// Speed at the last point, m/s: 0 stops at the goal; more passes it (the goal speed).
    pub v_end: f64,
}

/// The full stop the safety layer checks every command with (its virtual sensor): the
/// reaction time at the command, then braking at the chair's limits. A planned speed is kept
/// so low that, stopping from it, no point of the footprint moves further than the clearance
/// the pose has beyond `keep_m` — so the stop's sweep stays clear wherever the plan is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopSweep {
    pub reaction_s: f64,
    /// Braking deceleration, m/s², and angular deceleration, rad/s².
    pub decel: f64,
    pub alpha: f64,
    /// Distance of the footprint's farthest point from the reference point, m.
    pub reach_m: f64,
    /// Clearance that must remain after the stop, m (the planner's own clearance).
    pub keep_m: f64,
}

impl StopSweep {
    /// No stop to leave room for (the thesis's profile).
    pub const NONE: StopSweep = StopSweep {
        reaction_s: 0.0,
        decel: f64::INFINITY,
        alpha: f64::INFINITY,
        reach_m: 0.0,
        keep_m: 0.0,
    };

    /// How far any footprint point moves, at most, in the full stop from speed `v` along a
    /// curve of radius `r` (ω = v / r): translation plus reach × rotation, each during the
    /// reaction time and the braking.
    pub fn distance(&self, v: f64, r: f64) -> f64 {
        let (a, b) = self.coefficients(r);
        a * v * v + b * v
    }

    fn coefficients(&self, r: f64) -> (f64, f64) {
        let k = if r.is_finite() && r > 0.0 {
            1.0 / r
        } else {
            0.0
        };
        let a = 1.0 / (2.0 * self.decel) + self.reach_m * k * k / (2.0 * self.alpha);
        let b = self.reaction_s * (1.0 + self.reach_m * k);
        (a, b)
    }

    /// The largest turn rate on the spot whose stop moves no point further than the
    /// clearance `c` less `keep_m`: reach · (ω·t_r + ω²/2α) = room.
    pub fn turn_rate_within(&self, c: f64) -> f64 {
        let room = c - self.keep_m;
        if room <= 0.0 {
            return 0.0;
        }
        let (a, b) = (
            self.reach_m / (2.0 * self.alpha),
            self.reach_m * self.reaction_s,
        );
        if a <= 0.0 && b <= 0.0 {
            return f64::INFINITY;
        }
        2.0 * room / (b + (b * b + 4.0 * a * room).sqrt())
    }

    /// The largest speed on a curve of radius `r` whose stop moves no point further than the
    /// clearance `c` less `keep_m`: the positive root of a·v² + b·v = room.
    pub fn speed_within(&self, c: f64, r: f64) -> f64 {
        let room = c - self.keep_m;
        if room <= 0.0 {
            return 0.0;
        }
        let (a, b) = self.coefficients(r);
        if a <= 0.0 && b <= 0.0 {
            return f64::INFINITY;
        }
        2.0 * room / (b + (b * b + 4.0 * a * room).sqrt())
    }
}

/// One sample of a trajectory: pose, speeds, and the time it is reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
    pub omega: f64,
    pub t: f64,
}

/// Samples `curve` at `n + 1` parameters; `clearance[i]` is the footprint's clearance at
/// sample i (m). Returns the trajectory (v signed: negative when driving backwards).
pub fn speed_profile(
    curve: &CubicBezier,
    dir: Direction,
    clearance: &[f64],
    l: &ProfileLimits,
) -> Vec<TrajectorySample> {
    let mut out = Vec::new();
    speed_profile_into(&mut Speeds::default(), &mut out, curve, dir, clearance, l);
    out
}

/// [`speed_profile`] into `out`, with `p`'s buffers: no allocation once they have grown.
pub(crate) fn speed_profile_into(
    p: &mut Speeds,
    out: &mut Vec<TrajectorySample>,
    curve: &CubicBezier,
    dir: Direction,
    clearance: &[f64],
    l: &ProfileLimits,
) {
    p.compute(curve, clearance, l);
    let sign = match dir {
        Direction::Forward => 1.0,
        Direction::Backward => -1.0,
    };
    let n = p.v.len() - 1;
    let mut t = 0.0;
    out.clear();
    out.extend((0..=n).map(|i| {
        if i > 0 {
            t += p.segment_time(i - 1);
        }
        let h = curve.heading(i as f64 / n as f64);
        let theta = if sign > 0.0 {
            h
        } else {
            h + std::f64::consts::PI
        };
        // Heading changes at κ per metre of travel in either direction.
        let omega = p.v[i] * p.kappa[i].clamp(-1e6, 1e6);
        TrajectorySample {
            x: p.pts[i][0],
            y: p.pts[i][1],
            theta: normalize_angle(theta),
            v: sign * p.v[i],
            omega,
            t,
        }
    }));
}

/// The speed profile along a sequence of poses (x, y, θ, curvature of the way there) — a
/// manoeuvre's segment — into `out`: the bounds of a curve's profile (speed limit, clearance
/// `clearance[i]`, turn, the stop's room), then the acceleration passes from `l.v_start` to
/// `l.v_end`. Allocates nothing once `out` has grown.
pub fn poses_profile_into(
    poses: &[[f64; 4]],
    clearance: &[f64],
    dir: Direction,
    l: &ProfileLimits,
    out: &mut Vec<TrajectorySample>,
) {
    let sign = match dir {
        Direction::Forward => 1.0,
        Direction::Backward => -1.0,
    };
    out.clear();
    for (i, p) in poses.iter().enumerate() {
        let c = clearance.get(i).copied().unwrap_or(0.0).max(0.0);
        let r = if p[3].abs() > 1e-9 {
            1.0 / p[3].abs()
        } else {
            f64::INFINITY
        };
        let cap = l.v_max.min(l.clearance_gain * c).min(l.omega_max * r);
        out.push(TrajectorySample {
            x: p[0],
            y: p[1],
            theta: normalize_angle(p[2]),
            v: cap.min(l.stop.speed_within(c, r)),
            omega: 0.0,
            t: 0.0,
        });
    }
    let n = out.len();
    if n == 0 {
        return;
    }
    out[0].v = out[0].v.min(l.v_start.max(0.0));
    out[n - 1].v = out[n - 1].v.min(l.v_end.max(0.0));
    let ds = |out: &[TrajectorySample], i: usize| {
        (out[i + 1].x - out[i].x).hypot(out[i + 1].y - out[i].y)
    };
    for i in 0..n.saturating_sub(1) {
        let a = rot_limited(l.accel_max, l.alpha_max, poses[i + 1][3]);
        let d = ds(out, i);
        out[i + 1].v = out[i + 1].v.min((out[i].v * out[i].v + 2.0 * a * d).sqrt());
    }
    for i in (0..n.saturating_sub(1)).rev() {
        let a = rot_limited(l.decel_max, l.alpha_max, poses[i + 1][3]);
        let d = ds(out, i);
        out[i].v = out[i]
            .v
            .min((out[i + 1].v * out[i + 1].v + 2.0 * a * d).sqrt());
    }
    let mut t = 0.0;
    for i in 0..n {
        if i > 0 {
            t += segment_time(ds(out, i - 1), out[i - 1].v, out[i].v);
        }
        let k = poses[i][3].clamp(-1e6, 1e6);
        out[i].omega = out[i].v * k;
        out[i].v *= sign;
        out[i].t = t;
    }
}

/// The profile of a turn on the spot through `poses` (equal x, y; θ changing monotonically):
/// ω within `l.omega_max`, the room for the full stop at the clearance `clearance[i]`, and
/// `l.alpha_max`, from rest to rest; v = 0.
pub fn turn_profile_into(
    poses: &[[f64; 4]],
    clearance: &[f64],
    l: &ProfileLimits,
    out: &mut Vec<TrajectorySample>,
) {
    out.clear();
    out.extend(poses.iter().enumerate().map(|(i, p)| {
        let c = clearance.get(i).copied().unwrap_or(0.0).max(0.0);
        TrajectorySample {
            x: p[0],
            y: p[1],
            theta: normalize_angle(p[2]),
            v: 0.0,
            omega: l.omega_max.min(l.stop.turn_rate_within(c)),
            t: 0.0,
        }
    }));
    let n = out.len();
    if n == 0 {
        return;
    }
    out[0].omega = 0.0;
    out[n - 1].omega = 0.0;
    let dth = |out: &[TrajectorySample], i: usize| normalize_angle(out[i + 1].theta - out[i].theta);
    for i in 0..n - 1 {
        let d = dth(out, i).abs();
        out[i + 1].omega = out[i + 1]
            .omega
            .min((out[i].omega.powi(2) + 2.0 * l.alpha_max * d).sqrt());
    }
    for i in (0..n - 1).rev() {
        let d = dth(out, i).abs();
        out[i].omega = out[i]
            .omega
            .min((out[i + 1].omega.powi(2) + 2.0 * l.alpha_max * d).sqrt());
    }
    let mut t = 0.0;
    let sign = if n > 1 && dth(out, 0) < 0.0 {
        -1.0
    } else {
        1.0
    };
    for i in 0..n {
        if i > 0 {
            t += segment_time(dth(out, i - 1).abs(), out[i - 1].omega, out[i].omega);
        }
        out[i].t = t;
    }
    for s in out.iter_mut() {
        s.omega *= sign;
    }
}

/// The time of travel of [`speed_profile`]'s trajectory (the planner's cost), s.
pub fn travel_time(curve: &CubicBezier, clearance: &[f64], l: &ProfileLimits) -> f64 {
    Speeds::default().travel_time(curve, clearance, l)
}

/// The speed along the curve at each sample, with what it was derived from; kept between
/// calls so that costing a curve allocates nothing.
#[derive(Debug, Default)]
pub(crate) struct Speeds {
    pts: Vec<[f64; 2]>,
    kappa: Vec<f64>,
    ds: Vec<f64>,
    v: Vec<f64>,
    used_clearance: Vec<f64>,
}

impl Speeds {
    /// The clearance per sample that the last [`Speeds::travel_time_bounded`] used.
    pub(crate) fn used_clearance(&self) -> &[f64] {
        &self.used_clearance
    }

    pub(crate) fn travel_time(
        &mut self,
        curve: &CubicBezier,
        clearance: &[f64],
        l: &ProfileLimits,
    ) -> f64 {
        self.compute(curve, clearance, l);
        (0..self.ds.len()).map(|i| self.segment_time(i)).sum()
    }

    /// [`Speeds::travel_time`] with the clearance looked up as it goes — `clearance(λ, point)`
    /// at every `stride`-th sample, the samples between taking the smaller of their two
    /// neighbours' — or ∞ for a curve with a cusp, or as soon as it cannot beat `give_up`
    /// (a curve whose time is found ≥ `give_up` may also return that time).
    ///
    /// The curve is walked from its end, where every curve of a search shares the slow
    /// approach to the goal, with the braking pass alone: its speeds are never below the
    /// final profile's, so the time so far is a lower bound of the time of that tail.
    pub(crate) fn travel_time_bounded(
        &mut self,
        curve: &CubicBezier,
        n: usize,
        stride: usize,
        mut clearance: impl FnMut(f64, [f64; 2]) -> f64,
        l: &ProfileLimits,
        give_up: f64,
    ) -> f64 {
        let stride = stride.max(1);
        for b in [
            &mut self.kappa,
            &mut self.ds,
            &mut self.v,
            &mut self.used_clearance,
        ] {
            // Every entry is written before it is read: only the length matters.
            b.resize(n + 1, 0.0);
        }
        self.pts.resize(n + 1, [0.0; 2]);
        // Here the curvature is kept as the radius of curvature r = 1/|κ| (∞ on a straight),
        // which turns the turn and acceleration bounds into products: this is the
        // planner's innermost loop.
        let cap = |r: f64, c: f64| {
            let v = l.v_max.min(l.clearance_gain * c).min(l.omega_max * r);
            v.min(l.stop.speed_within(c, r))
        };
        let rot = |a: f64, r: f64| a.min(l.alpha_max * r);
        let (pts, radius, ds, v, used) = (
            &mut self.pts,
            &mut self.kappa,
            &mut self.ds,
            &mut self.v,
            &mut self.used_clearance,
        );
        let p0 = curve.point(0.0);
        // The end of the curve.
        let t = curve.tangent(1.0);
        if t == [0.0, 0.0] {
            return f64::INFINITY;
        }
        let mut tangent_after = t;
        pts[n] = curve.point(1.0);
        radius[n] = curve.radius_at(1.0, t);
        let mut c_hi = clearance(1.0, pts[n]).max(0.0);
        used[n] = c_hi;
        v[n] = l.v_end.max(0.0).min(cap(radius[n], c_hi));
        let mut tail = 0.0;
        let mut hi = n;
        while hi > 0 {
            // The chunk [lo, hi): lo is the stride point below hi, where the clearance is
            // looked up; the samples between take the smaller of lo's and hi's.
            let lo = ((hi - 1) / stride) * stride;
            for j in (lo..hi).rev() {
                let lam = j as f64 / n as f64;
                let t = curve.tangent(lam);
                if t[0] * tangent_after[0] + t[1] * tangent_after[1] <= 0.0 {
                    return f64::INFINITY; // a cusp: the tangent vanishes or turns back
                }
                tangent_after = t;
                let p = curve.point(lam);
                ds[j] = ((pts[j + 1][0] - p[0]).powi(2) + (pts[j + 1][1] - p[1]).powi(2)).sqrt();
                pts[j] = p;
                radius[j] = curve.radius_at(lam, t);
            }
            let c_lo = clearance(lo as f64 / n as f64, pts[lo]).max(0.0);
            let between = c_lo.min(c_hi);
            for j in (lo..hi).rev() {
                let c = if j == lo { c_lo } else { between };
                used[j] = c;
                let a = rot(l.decel_max, radius[j + 1]);
                v[j] = cap(radius[j], c).min((v[j + 1] * v[j + 1] + 2.0 * a * ds[j]).sqrt());
                tail += segment_time(ds[j], v[j], v[j + 1]);
            }
            // The way from the start to here is at least the chord, covered from the start
            // speed at most at the acceleration and speed limits.
            let chord = ((pts[lo][0] - p0[0]).powi(2) + (pts[lo][1] - p0[1]).powi(2)).sqrt();
            if tail + head_time(chord, l) >= give_up {
                return f64::INFINITY;
            }
            c_hi = c_lo;
            hi = lo;
        }
        v[0] = v[0].min(l.v_start.max(0.0));
        for j in 0..n {
            let a = rot(l.accel_max, radius[j]);
            v[j + 1] = v[j + 1].min((v[j] * v[j] + 2.0 * a * ds[j]).sqrt());
        }
        (0..n).map(|j| self.segment_time(j)).sum()
    }

    fn compute(&mut self, curve: &CubicBezier, clearance: &[f64], l: &ProfileLimits) {
        let n = clearance.len().saturating_sub(1).max(1);
        let (pts, kappa, ds, v) = (&mut self.pts, &mut self.kappa, &mut self.ds, &mut self.v);
        pts.clear();
        kappa.clear();
        ds.clear();
        v.clear();
        for i in 0..=n {
            let lam = i as f64 / n as f64;
            let p = curve.point(lam);
            if let Some(q) = pts.last() {
                ds.push(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
            }
            pts.push(p);
            let k = curve.curvature(lam);
            kappa.push(k);
            // Upper bound: speed limit, clearance, and ω = v·κ within ω_max.
            let c = clearance.get(i).copied().unwrap_or(0.0).max(0.0);
            let r = if k.abs() > 1e-9 {
                1.0 / k.abs()
            } else {
                f64::INFINITY
            };
            let cap = l.v_max.min(l.clearance_gain * c).min(l.omega_max * r);
            v.push(cap.min(l.stop.speed_within(c, r)));
        }
        v[0] = v[0].min(l.v_start.max(0.0));
        v[n] = v[n].min(l.v_end.max(0.0));
        // Forward: accelerate within accel_max and (through κ) alpha_max; backward: decelerate.
        for i in 0..n {
            let a = rot_limited(l.accel_max, l.alpha_max, kappa[i]);
            v[i + 1] = v[i + 1].min((v[i] * v[i] + 2.0 * a * ds[i]).sqrt());
        }
        for i in (0..n).rev() {
            let a = rot_limited(l.decel_max, l.alpha_max, kappa[i + 1]);
            v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * a * ds[i]).sqrt());
        }
    }

    /// Time over segment i; a segment the profile cannot move on (no clearance) takes forever.
    fn segment_time(&self, i: usize) -> f64 {
        segment_time(self.ds[i], self.v[i], self.v[i + 1])
    }
}

/// A lower bound of the time to cover `d` from the profile's start speed within v_max and
/// accel_max (ignoring everything that can only slow it).
fn head_time(d: f64, l: &ProfileLimits) -> f64 {
    let (v0, a, vm) = (l.v_start.clamp(0.0, l.v_max), l.accel_max, l.v_max);
    if a <= 0.0 || vm <= 0.0 {
        return 0.0;
    }
    // Accelerating from v0 to vm takes (vm − v0)/a over (vm² − v0²)/2a.
    let ramp = (vm * vm - v0 * v0) / (2.0 * a);
    if d >= ramp {
        (vm - v0) / a + (d - ramp) / vm
    } else {
        ((v0 * v0 + 2.0 * a * d).sqrt() - v0) / a
    }
}

fn segment_time(ds: f64, v0: f64, v1: f64) -> f64 {
    let avg = (v0 + v1) / 2.0;
    if avg > 1e-9 {
        ds / avg
    } else if ds > 1e-9 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The translational acceleration that keeps ω̇ = κ·v̇ within α_max.
fn rot_limited(a: f64, alpha: f64, kappa: f64) -> f64 {
    if kappa.abs() > 1e-9 {
        a.min(alpha / kappa.abs())
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> ProfileLimits {
        ProfileLimits {
            v_max: 1.5,
            omega_max: 1.2,
            accel_max: 0.8,
            decel_max: 1.5,
            alpha_max: 2.0,
            clearance_gain: 2.0,
            v_start: 0.0,
            stop: StopSweep::NONE,
            v_end: 0.0,
        }
    }

    #[test]
    fn from_rest_to_rest_within_every_bound() {
        let c = CubicBezier::new([0.0, 0.75], [1.5, 0.75], [2.5, 0.5], [2.5, -1.0]);
        let clearance: Vec<f64> = (0..=100).map(|i| 0.2 + 0.3 * (i as f64 / 100.0)).collect();
        let traj = speed_profile(&c, Direction::Forward, &clearance, &limits());
        assert_eq!(traj.len(), 101);
        assert_eq!(traj[0].v, 0.0);
        assert_eq!(traj[100].v, 0.0);
        let l = limits();
        for (i, w) in traj.windows(2).enumerate() {
            let ds = ((w[1].x - w[0].x).powi(2) + (w[1].y - w[0].y).powi(2)).sqrt();
            assert!(
                w[1].v <= l.v_max + 1e-9 && w[1].v <= l.clearance_gain * clearance[i + 1] + 1e-9
            );
            assert!(
                w[1].omega.abs() <= l.omega_max + 1e-6,
                "ω {} at {i}",
                w[1].omega
            );
            // v² grows by at most 2·a·ds, shrinks by at most 2·d·ds.
            let dv2 = w[1].v * w[1].v - w[0].v * w[0].v;
            assert!(
                dv2 <= 2.0 * l.accel_max * ds + 1e-9 && -dv2 <= 2.0 * l.decel_max * ds + 1e-9,
                "at {i}"
            );
            assert!(w[1].t >= w[0].t);
        }
        assert!(
            traj[100].t > 2.0 && traj[100].t < 20.0,
            "time of travel {}",
            traj[100].t
        );
        assert!((traj[100].theta + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn the_bounded_walk_gives_the_two_pass_profiles_time() {
        let mut speeds = Speeds::default();
        let mut k = 0;
        for (cp1, cp2) in [
            ([1.5, 0.75], [2.5, 0.5]),
            ([0.3, 0.0], [2.9, -0.4]),
            ([3.0, 1.0], [0.5, -2.0]),
            ([0.05, 0.0], [2.45, -0.95]),
        ] {
            for v_start in [0.0, 0.4] {
                for stride in [1, 4, 7] {
                    k += 1;
                    let c = CubicBezier::new([0.0, 0.0], cp1, cp2, [2.5, -1.0]);
                    let l = ProfileLimits {
                        v_start,
                        ..limits()
                    };
                    // A clearance that varies along the way (a door near the end).
                    let clearance = |_: f64, p: [f64; 2]| 0.1 + 0.2 * (p[0] - 1.0).abs().min(1.0);
                    let t =
                        speeds.travel_time_bounded(&c, 100, stride, clearance, &l, f64::INFINITY);
                    let reference = travel_time(&c, speeds.used_clearance(), &l);
                    assert!(
                        (t - reference).abs() <= 1e-9 * reference.max(1.0),
                        "case {k}: {t} vs {reference}"
                    );
                    // Below its time it cannot win (∞, or its time if the bound came late);
                    // above it, it is costed exactly.
                    assert!(
                        speeds.travel_time_bounded(&c, 100, stride, clearance, &l, t * 0.999)
                            >= t * 0.999
                    );
                    let again =
                        speeds.travel_time_bounded(&c, 100, stride, clearance, &l, t * 1.001);
                    assert!((again - t).abs() <= 1e-9 * t, "case {k}");
                }
            }
        }
    }

    #[test]
    fn backwards_the_speeds_are_negative_and_the_chair_faces_away_from_the_motion() {
        let c = CubicBezier::new([0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0], [-3.0, 0.0]);
        let traj = speed_profile(&c, Direction::Backward, &vec![1.0; 51], &limits());
        assert!(traj[25].v < 0.0);
        assert!(traj[25].theta.abs() < 1e-9, "facing +x while moving −x");
    }
}
