//! Nearness-Diagram navigation (Minguez & Montano 2004), the reactive baseline of thesis
//! Table 4.1, for a circular robot of radius R about the footprint's centre:
//!
//! 1. the nearness diagram: 2° sectors around the robot, each with the distance to the
//!    nearest obstacle (here a virtual range scan traced on the distance grid);
//! 2. discontinuities between neighbouring sectors whose distances differ by more than 2R
//!    (a gap the robot fits through), regions between them, and the region nearest the goal
//!    that the robot can enter (a valley);
//! 3. one of five situations — low safety (an obstacle nearer than the security distance D_s)
//!    on one side of the valley's gap (LS1) or both (LS2); high safety with the goal inside the
//!    region (HSGR), a wide region (HSWR) or a narrow one (HSNR) — each with its law for the
//!    direction of motion θ;
//! 4. the holonomic direction turned into (v, ω) for a differential drive: ω ∝ θ, v ∝ cos θ,
//!    slowed by the nearest obstacle's distance in low safety.

use crate::DistanceField;
use std::f64::consts::{FRAC_PI_2, PI};

#[derive(Debug, Clone, PartialEq)]
pub struct NdConfig {
    /// Robot circle about the footprint centre, m.
    pub radius: f64,
    /// Footprint centre in the chair frame (x ahead of the rear axle), m.
    pub centre_x: f64,
    /// Security distance D_s, m (thesis Table 4.1, NDN column 1: 55 cm).
    pub security: f64,
    /// Sectors (180 = 2° each).
    pub sectors: usize,
    /// Range of the nearness diagram, m.
    pub range: f64,
    /// A region wider than this many sectors is wide (the paper's s_max: a quarter turn).
    pub wide_sectors: usize,
    pub v_max: f64,
    pub omega_max: f64,
}

impl Default for NdConfig {
    fn default() -> Self {
        Self {
            radius: 0.35,
            centre_x: 0.31,
            security: 0.55,
            sectors: 180,
            range: 3.0,
            wide_sectors: 45,
            v_max: 0.8,
            omega_max: 0.8,
        }
    }
}

/// Which law decided the direction (for logs and tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NdSituation {
    Ls1,
    Ls2,
    Hsgr,
    Hswr,
    Hsnr,
}

/// The distance to the first occupied cell along a ray, by sphere tracing on the distance
/// field (each step as long as the free distance around the point), up to `range`.
fn trace(field: &impl DistanceField, x: f64, y: f64, angle: f64, range: f64) -> f64 {
    let (s, c) = angle.sin_cos();
    let mut d = 0.0;
    while d < range {
        let free = field.distance(x + c * d, y + s * d);
        if free <= 0.0 {
            return d;
        }
        d += free.max(field.resolution() * 0.5);
    }
    range
}

/// One ND cycle: (v, ω) and the situation, or `None` if there is no valley to move into.
pub fn nd_command(
    cfg: &NdConfig,
    field: &impl DistanceField,
    pose: [f64; 3],
    goal: [f64; 2],
) -> Option<((f64, f64), NdSituation)> {
    let n = cfg.sectors.max(8);
    let step = 2.0 * PI / n as f64;
    let (s0, c0) = pose[2].sin_cos();
    let (cx, cy) = (pose[0] + c0 * cfg.centre_x, pose[1] + s0 * cfg.centre_x);
    // Sector k covers robot-relative bearings [k·step − π, (k+1)·step − π).
    let bearing = |k: usize| (k as f64 + 0.5) * step - PI;
    let sector_of = |a: f64| {
        let a = rolland_chair::normalize_angle(a) + PI;
        ((a / step) as usize).min(n - 1)
    };
    let dist: Vec<f64> = (0..n)
        .map(|k| trace(field, cx, cy, pose[2] + bearing(k), cfg.range))
        .collect();
    // The goal is for the chair's reference point (the rear axle), which is what arrives;
    // the obstacles are seen from the circle's centre.
    let goal_bearing =
        rolland_chair::normalize_angle((goal[1] - pose[1]).atan2(goal[0] - pose[0]) - pose[2]);
    let goal_dist = ((goal[0] - pose[0]).powi(2) + (goal[1] - pose[1]).powi(2)).sqrt();
    let s_goal = sector_of(goal_bearing);

    // Discontinuities: between k and k+1 where the distances jump by more than 2R; the
    // rising side is the far one.
    let mut disc = Vec::new();
    for k in 0..n {
        let j = (k + 1) % n;
        if (dist[k] - dist[j]).abs() > 2.0 * cfg.radius {
            disc.push(k);
        }
    }
    let nearest = (0..n)
        .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        .unwrap_or(0);
    let d_min = dist[nearest] - cfg.radius;

    // The goal in free space ahead (no obstacle between): drive at it (HSGR) unless unsafe.
    let goal_visible = dist[s_goal] >= goal_dist.min(cfg.range);
    // Regions: sectors between consecutive discontinuities (circularly); the valley is the
    // region nearest the goal that contains a far (rising) side.
    let (lo, hi, s_rd) = if disc.is_empty() {
        (0, n - 1, s_goal)
    } else {
        let mut best: Option<(usize, usize, usize, usize)> = None; // (cost, lo, hi, s_rd)
        for w in 0..disc.len() {
            let a = disc[w];
            let b = disc[(w + 1) % disc.len()];
            let lo = (a + 1) % n;
            let hi = b;
            let len = (hi + n - lo) % n + 1;
            // The rising discontinuity of this region: the side at which the region is far.
            let far_lo = dist[lo] > dist[a];
            let far_hi = dist[hi] > dist[(b + 1) % n];
            if !(far_lo || far_hi) {
                continue;
            }
            let s_rd = if far_lo && far_hi {
                let dl = sector_gap(lo, s_goal, n);
                let dh = sector_gap(hi, s_goal, n);
                if dl <= dh {
                    lo
                } else {
                    hi
                }
            } else if far_lo {
                lo
            } else {
                hi
            };
            let inside = (s_goal + n - lo) % n < len;
            let cost = if inside {
                0
            } else {
                sector_gap(s_rd, s_goal, n)
            };
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, lo, hi, s_rd));
            }
        }
        let (_, lo, hi, s_rd) = best?;
        (lo, hi, s_rd)
    };
    let len = (hi + n - lo) % n + 1;
    let inside = (s_goal + n - lo) % n < len;
    let s_other = if s_rd == lo { hi } else { lo };
    // Towards the inside of the valley from its rising discontinuity.
    let into = if s_rd == lo { 1.0 } else { -1.0 };
    let theta_rd = bearing(s_rd);

    let low_safety = d_min < cfg.security;
    let (theta, situation) = if low_safety {
        // Obstacles within D_s on either side of the gap's direction.
        let mut left = None::<(usize, f64)>;
        let mut right = None::<(usize, f64)>;
        for (k, &dk) in dist.iter().enumerate() {
            let d = dk - cfg.radius;
            if d >= cfg.security {
                continue;
            }
            let off = rolland_chair::normalize_angle(bearing(k) - theta_rd);
            let slot = if off >= 0.0 { &mut left } else { &mut right };
            if slot.is_none_or(|(_, e)| d < e) {
                *slot = Some((k, d));
            }
        }
        match (left, right) {
            (Some((kl, dl)), Some((kr, dr))) => {
                // LS2: between the two nearest obstacles, balanced by their distances.
                let (al, ar) = (bearing(kl), bearing(kr));
                let mid = rolland_chair::normalize_angle(
                    ar + rolland_chair::normalize_angle(al - ar) / 2.0,
                );
                let base = if goal_visible { goal_bearing } else { theta_rd };
                let toward =
                    rolland_chair::normalize_angle(base - mid).clamp(-FRAC_PI_2, FRAC_PI_2);
                let balance = (dl - dr) / (dl + dr).max(1e-6);
                (
                    mid + 0.5 * toward * (1.0 - balance.abs()) + balance * 0.5,
                    NdSituation::Ls2,
                )
            }
            (one_l, one_r) => {
                // LS1: away from the one side, towards the valley.
                let (k, d) = one_l.or(one_r).unwrap_or((nearest, d_min));
                let base = if goal_visible {
                    goal_bearing
                } else {
                    theta_rd + into * (step * (len as f64 / 2.0).min(cfg.wide_sectors as f64 / 2.0))
                };
                let away = -rolland_chair::normalize_angle(bearing(k) - base).signum();
                let push = (1.0 - d / cfg.security).clamp(0.0, 1.0) * FRAC_PI_2;
                // Pushed hardest by an obstacle ahead, half as hard by one beside, not at all
                // by one behind.
                let diff = rolland_chair::normalize_angle(bearing(k) - base).abs();
                let gain = 0.5 + 0.5 * diff.cos();
                (base + away * push * gain, NdSituation::Ls1)
            }
        }
    } else if inside || goal_visible {
        (goal_bearing, NdSituation::Hsgr)
    } else if len > cfg.wide_sectors {
        (
            theta_rd + into * step * cfg.wide_sectors as f64 / 2.0,
            NdSituation::Hswr,
        )
    } else {
        let mid = rolland_chair::normalize_angle(
            theta_rd + rolland_chair::normalize_angle(bearing(s_other) - theta_rd) / 2.0,
        );
        (mid, NdSituation::Hsnr)
    };
    let theta = rolland_chair::normalize_angle(theta);
    // A differential drive: turn towards θ, drive only while facing within 90° of it.
    let omega = cfg.omega_max * (theta / FRAC_PI_2).clamp(-1.0, 1.0);
    let slow = if low_safety {
        (d_min / cfg.security).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let near_goal = (goal_dist / 1.0).min(1.0);
    let v = cfg.v_max * theta.cos().max(0.0) * slow * near_goal;
    Some(((v, omega), situation))
}

/// Sectors between a and b around the circle (the shorter way).
fn sector_gap(a: usize, b: usize, n: usize) -> usize {
    let d = (a + n - b) % n;
    d.min(n - d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_world::OccupancyMap;

    use crate::test_world::World;

    fn room(block: bool) -> World {
        let mut m = OccupancyMap::new(400, 240, 0.025, -2.0, -3.0);
        m.fill_rect(-2.0, -3.0, 8.0, -2.9);
        m.fill_rect(-2.0, 2.9, 8.0, 3.0);
        m.fill_rect(-2.0, -3.0, -1.9, 3.0);
        m.fill_rect(7.9, -3.0, 8.0, 3.0);
        if block {
            m.fill_rect(2.5, -0.6, 2.8, 0.6);
        }
        World(m.finish())
    }

    #[test]
    fn drives_at_a_visible_goal_and_around_a_block_in_the_way() {
        let cfg = NdConfig::default();
        let ((v, w), s) = nd_command(&cfg, &room(false), [0.0, 0.0, 0.0], [5.0, 1.0]).unwrap();
        assert_eq!(s, NdSituation::Hsgr);
        assert!(v > 0.5 && w > 0.0, "({v}, {w})");
        // A block straight ahead hides the goal behind it: ND steers past one side.
        let ((v, w), s) = nd_command(&cfg, &room(true), [0.0, 0.0, 0.0], [5.0, 0.0]).unwrap();
        assert_ne!(s, NdSituation::Hsgr, "the goal is not visible");
        assert!(w.abs() > 0.05 && v > 0.0, "({v}, {w}) in {s:?}");
    }

    #[test]
    fn near_an_obstacle_it_is_low_safety_and_turns_away() {
        let cfg = NdConfig::default();
        // 0.18 m between the robot circle and the south wall, heading 0.6 rad towards it, goal along it.
        let pose = [0.0, -2.2, -0.6];
        let ((v, w), s) = nd_command(&cfg, &room(false), pose, [6.0, -2.1]).unwrap();
        assert!(matches!(s, NdSituation::Ls1 | NdSituation::Ls2), "{s:?}");
        // Negative control: without a security distance it is high safety, heads for the
        // goal, and turns less away from the wall.
        let bold = NdConfig {
            security: 0.0,
            ..cfg.clone()
        };
        let ((v_hs, w_hs), s_hs) = nd_command(&bold, &room(false), pose, [6.0, -2.1]).unwrap();
        assert_eq!(s_hs, NdSituation::Hsgr);
        assert!(
            w > w_hs + 0.05 && v < v_hs,
            "low safety ({v}, {w}) vs high ({v_hs}, {w_hs})"
        );
    }
}
