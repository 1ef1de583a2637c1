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
    let n = clearance.len().saturating_sub(1).max(1);
    let pts: Vec<[f64; 2]> = (0..=n).map(|i| curve.point(i as f64 / n as f64)).collect();
    let kappa: Vec<f64> = (0..=n)
        .map(|i| curve.curvature(i as f64 / n as f64))
        .collect();
    let ds: Vec<f64> = (0..n)
        .map(|i| ((pts[i + 1][0] - pts[i][0]).powi(2) + (pts[i + 1][1] - pts[i][1]).powi(2)).sqrt())
        .collect();
    // Upper bound: speed limit, clearance, and ω = v·κ within ω_max.
    let mut v: Vec<f64> = (0..=n)
        .map(|i| {
            let c = clearance.get(i).copied().unwrap_or(0.0).max(0.0);
            let by_turn = if kappa[i].abs() > 1e-9 {
                l.omega_max / kappa[i].abs()
            } else {
                f64::INFINITY
            };
            l.v_max.min(l.clearance_gain * c).min(by_turn)
        })
        .collect();
    v[0] = 0.0;
    v[n] = 0.0;
    // Forward: accelerate within accel_max and (through κ) alpha_max; backward: decelerate.
    for i in 0..n {
        let a = rot_limited(l.accel_max, l.alpha_max, kappa[i]);
        v[i + 1] = v[i + 1].min((v[i] * v[i] + 2.0 * a * ds[i]).sqrt());
    }
    for i in (0..n).rev() {
        let a = rot_limited(l.decel_max, l.alpha_max, kappa[i + 1]);
        v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * a * ds[i]).sqrt());
    }
    let sign = match dir {
        Direction::Forward => 1.0,
        Direction::Backward => -1.0,
    };
    let mut t = 0.0;
    (0..=n)
        .map(|i| {
            if i > 0 {
                let avg = (v[i] + v[i - 1]) / 2.0;
                t += if avg > 1e-9 { ds[i - 1] / avg } else { 0.0 };
            }
            let h = curve.heading(i as f64 / n as f64);
            let theta = if sign > 0.0 {
                h
            } else {
                h + std::f64::consts::PI
            };
            // Heading changes at κ per metre of travel in either direction.
            let omega = v[i] * kappa[i].clamp(-1e6, 1e6);
            TrajectorySample {
                x: pts[i][0],
                y: pts[i][1],
                theta: normalize_angle(theta),
                v: sign * v[i],
                omega,
                t,
            }
        })
        .collect()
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
    fn backwards_the_speeds_are_negative_and_the_chair_faces_away_from_the_motion() {
        let c = CubicBezier::new([0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0], [-3.0, 0.0]);
        let traj = speed_profile(&c, Direction::Backward, &vec![1.0; 51], &limits());
        assert!(traj[25].v < 0.0);
        assert!(traj[25].theta.abs() < 1e-9, "facing +x while moving −x");
    }
}
