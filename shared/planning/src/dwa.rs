//! The Dynamic Window Approach (Fox, Burgard, Thrun 1997), one of the two baselines the CBCPP
//! is compared with: every cycle, circular arcs (v, ω) within the dynamic window reachable
//! in one interval, kept if the chair can still stop on the arc before its footprint meets an
//! obstacle (the braking condition), scored by heading to the goal, clearance along the arc
//! and speed. The footprint is the chair's full contour, tested like the CBCPP's.

use crate::{ContourChecker, DistanceField};

#[derive(Debug, Clone, PartialEq)]
pub struct DwaConfig {
    pub v_max: f64,
    pub omega_max: f64,
    pub accel: f64,
    pub alpha: f64,
    /// Braking decelerations of the braking condition.
    pub brake_v: f64,
    pub brake_omega: f64,
    /// The interval the window is reachable in, s (the paper's 0.25 s).
    pub interval_s: f64,
    /// Samples across the window in v and ω.
    pub v_samples: usize,
    pub omega_samples: usize,
    /// The pose at this time ahead is scored for heading, s.
    pub heading_horizon_s: f64,
    /// Clearance along the arc counts up to this, m.
    pub clearance_cap_m: f64,
    /// Arcs keep the footprint this far from obstacles, m (the safety layer's own rim is
    /// 5–7 cm: an arc inside it would be braked, and the window would be stuck).
    pub margin_m: f64,
    /// Objective weights (the paper's α = 2, β = 0.2, γ = 0.2).
    pub w_heading: f64,
    pub w_clearance: f64,
    pub w_velocity: f64,
}

impl Default for DwaConfig {
    fn default() -> Self {
        Self {
            v_max: 0.8,
            omega_max: 0.8,
            accel: 0.5,
            alpha: 1.0,
            brake_v: 0.8,
            brake_omega: 1.0,
            interval_s: 0.25,
            v_samples: 9,
            omega_samples: 15,
            heading_horizon_s: 1.0,
            clearance_cap_m: 1.5,
            margin_m: 0.15,
            w_heading: 2.0,
            w_clearance: 0.2,
            w_velocity: 0.2,
        }
    }
}

/// Distance along the arc (v, ω) from `pose` at which the footprint first comes within
/// `margin` of an occupied cell, as time of travel, s; `horizon` if it never does within it.
pub(crate) fn time_to_collision(
    checker: &ContourChecker,
    field: &impl DistanceField,
    pose: [f64; 3],
    v: f64,
    omega: f64,
    horizon: f64,
    margin: f64,
) -> f64 {
    // Steps short enough that no contour point moves more than a cell between tests.
    let speed = v.abs() + checker.reach() * omega.abs();
    if speed < 1e-9 {
        let (s, c) = pose[2].sin_cos();
        return if checker.clearance(field, pose[0], pose[1], c, s, margin + 1.0) > margin {
            horizon
        } else {
            0.0
        };
    }
    let dt = field.resolution() / speed;
    let slack = crate::collision::cell_slack(field);
    let mut t = 0.0;
    let mut budget = -1.0;
    while t <= horizon {
        if budget <= 0.0 {
            let [x, y, th] = arc_pose(pose, v, omega, t);
            let (s, c) = th.sin_cos();
            let clearance = checker.clearance(field, x, y, c, s, margin + 0.5);
            if clearance <= margin {
                return t;
            }
            budget = clearance - margin - slack;
        }
        t += dt;
        budget -= field.resolution();
    }
    horizon
}

/// The pose after `t` s on the arc (v, ω) from `pose`.
pub fn arc_pose(pose: [f64; 3], v: f64, omega: f64, t: f64) -> [f64; 3] {
    let [x, y, th] = pose;
    if omega.abs() < 1e-9 {
        return [x + v * t * th.cos(), y + v * t * th.sin(), th];
    }
    let r = v / omega;
    let th1 = th + omega * t;
    [
        x + r * (th1.sin() - th.sin()),
        y - r * (th1.cos() - th.cos()),
        th1,
    ]
}

/// One DWA cycle: the best admissible (v, ω), or `None` if no arc of the window lets the
/// chair stop in time.
pub fn dwa_command(
    cfg: &DwaConfig,
    checker: &ContourChecker,
    field: &impl DistanceField,
    pose: [f64; 3],
    current: (f64, f64),
    goal: [f64; 2],
) -> Option<(f64, f64)> {
    let (v0, w0) = current;
    // Do not run past the goal: the top speed is one that can still stop at it.
    let to_goal = ((goal[0] - pose[0]).powi(2) + (goal[1] - pose[1]).powi(2)).sqrt();
    let v_top = cfg.v_max.min((2.0 * cfg.brake_v * to_goal).sqrt());
    let v_lo = (v0 - cfg.accel * cfg.interval_s).max(0.0);
    let v_hi = (v0 + cfg.accel * cfg.interval_s).min(v_top).max(v_lo);
    let w_lo = (w0 - cfg.alpha * cfg.interval_s).max(-cfg.omega_max);
    let w_hi = (w0 + cfg.alpha * cfg.interval_s)
        .min(cfg.omega_max)
        .max(w_lo);
    let lin = |lo: f64, hi: f64, k: usize, n: usize| {
        if n <= 1 {
            lo
        } else {
            lo + (hi - lo) * k as f64 / (n - 1) as f64
        }
    };
    let horizon = cfg.clearance_cap_m / cfg.v_max.max(1e-3) + 1.0;
    // Never ask for more margin than the chair has now: it must be able to move away.
    let (s0, c0) = pose[2].sin_cos();
    let here = checker.clearance(field, pose[0], pose[1], c0, s0, cfg.margin_m + 0.1);
    let margin = cfg.margin_m.min((here - 0.01).max(0.0));
    struct Arc {
        v: f64,
        w: f64,
        heading: f64,
        clearance: f64,
        velocity: f64,
    }
    let mut arcs = Vec::new();
    for i in 0..cfg.v_samples {
        let v = lin(v_lo, v_hi, i, cfg.v_samples);
        for j in 0..cfg.omega_samples {
            let w = lin(w_lo, w_hi, j, cfg.omega_samples);
            let tc = time_to_collision(checker, field, pose, v, w, horizon, margin);
            // Braking condition: braking v and ω together keeps the chair on the arc and
            // covers half the distance of full speed over the braking time.
            let t_brake = (v / cfg.brake_v).max(w.abs() / cfg.brake_omega);
            if tc < horizon && t_brake / 2.0 + 0.05 >= tc {
                continue;
            }
            if tc == 0.0 {
                continue;
            }
            let [x, y, th] = arc_pose(pose, v, w, cfg.heading_horizon_s);
            let bearing = (goal[1] - y).atan2(goal[0] - x);
            let off = rolland_chair::normalize_angle(bearing - th).abs();
            let along = if v > 1e-6 { v * tc } else { horizon * 0.5 };
            arcs.push(Arc {
                v,
                w,
                heading: 1.0 - off / std::f64::consts::PI,
                clearance: along.min(cfg.clearance_cap_m) / cfg.clearance_cap_m,
                velocity: v / cfg.v_max,
            });
        }
    }
    // Each term normalised over the window (the paper's smoothing of the objective).
    let sum = |f: &dyn Fn(&Arc) -> f64| arcs.iter().map(f).sum::<f64>().max(1e-9);
    let (sh, sc, sv) = (
        sum(&|a| a.heading),
        sum(&|a| a.clearance),
        sum(&|a| a.velocity),
    );
    arcs.iter()
        .map(|a| {
            let g = cfg.w_heading * a.heading / sh
                + cfg.w_clearance * a.clearance / sc
                + cfg.w_velocity * a.velocity / sv;
            (g, a.v, a.w)
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, v, w)| (v, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_world::OccupancyMap;

    use crate::test_world::World;

    fn room(wall_x: f64) -> World {
        let mut m = OccupancyMap::new(320, 160, 0.025, -2.0, -2.0);
        m.fill_rect(-2.0, -2.0, 6.0, -1.9);
        m.fill_rect(-2.0, 1.9, 6.0, 2.0);
        m.fill_rect(-2.0, -2.0, -1.9, 2.0);
        m.fill_rect(wall_x, -2.0, wall_x + 0.1, 2.0);
        World(m.finish())
    }

    fn checker() -> ContourChecker {
        ContourChecker::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.025,
        )
    }

    #[test]
    fn arcs_end_where_the_kinematics_say() {
        let p = arc_pose([0.0, 0.0, 0.0], 1.0, std::f64::consts::FRAC_PI_2, 1.0);
        let r = 2.0 / std::f64::consts::PI;
        assert!((p[0] - r).abs() < 1e-12 && (p[1] - r).abs() < 1e-12);
    }

    #[test]
    fn heads_for_the_goal_in_the_open_and_refuses_to_drive_into_a_wall() {
        let open = room(5.8);
        let c = checker();
        let cfg = DwaConfig::default();
        let (v, w) = dwa_command(&cfg, &c, &open, [0.0, 0.0, 0.0], (0.5, 0.0), [4.0, 1.0]).unwrap();
        assert!(v > 0.3 && w > 0.0, "({v}, {w})");
        // At full speed 0.5 m before a wall, with the goal behind it: every forward arc that
        // keeps the heading fails the braking condition; what is left turns or slows.
        let wall = room(1.35);
        let t = time_to_collision(&c, &wall, [0.0, 0.0, 0.0], 0.8, 0.0, 5.0, 0.0);
        assert!(
            (t * 0.8 - 0.5).abs() < 0.05,
            "collision after {} m",
            t * 0.8
        );
        if let Some((v, w)) = dwa_command(&cfg, &c, &wall, [0.0, 0.0, 0.0], (0.8, 0.0), [4.0, 0.0])
        {
            let tc = time_to_collision(&c, &wall, [0.0, 0.0, 0.0], v, w, 5.0, 0.0);
            let t_brake = (v / cfg.brake_v).max(w.abs() / cfg.brake_omega);
            assert!(t_brake / 2.0 < tc, "({v}, {w}) cannot stop in time");
        }
    }
}
