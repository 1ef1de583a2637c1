//! Whether the chair fits from one pose to another at all, planner aside: the two poses are
//! joined in the chair's free configuration space (x, y, θ) with a margin to every obstacle.
//! A differential-drive chair that can turn on the spot can follow any path in the open free
//! configuration space as closely as it likes (Laumond et al., "A motion planner for
//! nonholonomic mobile robots", 1994), so connection there is what "fits" means.
//!
//! The test is a breadth-first search over a lattice of poses — 5 cm, 3° — where a pose counts
//! as free when its footprint keeps `margin_m` plus half the most any footprint point moves
//! to a neighbour: every pose between two free neighbours then keeps the margin, so a
//! connection found is a real one (the test may only miss a passage narrower than that).

use crate::{Footprint, OccupancyMap};
use std::collections::VecDeque;

const XY_STEP_M: f64 = 0.05;
const HEADINGS: usize = 120;

/// Whether `goal` can be reached from `start` (x, y, θ in the map's frame) keeping `margin_m`
/// from every obstacle.
pub fn fits(
    map: &OccupancyMap,
    footprint: &Footprint,
    start: [f64; 3],
    goal: [f64; 3],
    margin_m: f64,
) -> bool {
    let reach = footprint
        .polygon
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0, f64::max);
    let turn = std::f64::consts::TAU / HEADINGS as f64;
    let need = margin_m + XY_STEP_M.max(reach * turn) / 2.0;
    let (x0, y0) = (map.origin_x, map.origin_y);
    let nx = (map.width as f64 * map.resolution / XY_STEP_M) as usize;
    let ny = (map.height as f64 * map.resolution / XY_STEP_M) as usize;
    let index = |p: [f64; 3]| -> Option<usize> {
        let (i, j) = (
            ((p[0] - x0) / XY_STEP_M).round(),
            ((p[1] - y0) / XY_STEP_M).round(),
        );
        let k = (p[2].rem_euclid(std::f64::consts::TAU) / turn).round() as usize % HEADINGS;
        (i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny)
            .then(|| ((j as usize * nx) + i as usize) * HEADINGS + k)
    };
    let pose = |n: usize| {
        let (k, cell) = (n % HEADINGS, n / HEADINGS);
        let (i, j) = (cell % nx, cell / nx);
        [
            x0 + i as f64 * XY_STEP_M,
            y0 + j as f64 * XY_STEP_M,
            k as f64 * turn,
        ]
    };
    let free = |p: [f64; 3]| map.footprint_clearance(footprint, p[0], p[1], p[2]) >= need;
    let (Some(s), Some(g)) = (index(start), index(goal)) else {
        return false;
    };
    // 0 unseen, 1 queued (free), 2 blocked.
    let mut state = vec![0u8; nx * ny * HEADINGS];
    if !free(pose(s)) || !free(pose(g)) {
        return false;
    }
    state[s] = 1;
    let mut queue = VecDeque::from([s]);
    while let Some(n) = queue.pop_front() {
        if n == g {
            return true;
        }
        let (k, cell) = (n % HEADINGS, n / HEADINGS);
        let (i, j) = (cell % nx, cell / nx);
        let mut next = [usize::MAX; 6];
        next[0] = cell * HEADINGS + (k + 1) % HEADINGS;
        next[1] = cell * HEADINGS + (k + HEADINGS - 1) % HEADINGS;
        if i + 1 < nx {
            next[2] = n + HEADINGS;
        }
        if i > 0 {
            next[3] = n - HEADINGS;
        }
        if j + 1 < ny {
            next[4] = n + nx * HEADINGS;
        }
        if j > 0 {
            next[5] = n - nx * HEADINGS;
        }
        for m in next.into_iter().filter(|&m| m != usize::MAX) {
            if state[m] != 0 {
                continue;
            }
            state[m] = if free(pose(m)) { 1 } else { 2 };
            if state[m] == 1 {
                queue.push_back(m);
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DoorSide, DoorWorld};

    fn door(door_m: f64, corridor_m: f64) -> OccupancyMap {
        DoorWorld {
            door_m,
            corridor_m,
            side: DoorSide::Right,
            door_x_m: 2.0,
            dead_end_x_m: None,
        }
        .map()
    }

    #[test]
    fn a_door_fits_when_it_is_wide_enough_and_not_when_it_is_narrower_than_the_chair() {
        let fp = Footprint::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.025,
        );
        let (start, goal) = ([0.0, 0.65, 0.0], [2.45, -1.0, -std::f64::consts::FRAC_PI_2]);
        assert!(fits(&door(0.9, 1.3), &fp, start, goal, 0.01));
        // The chair is 0.62 m wide: a 0.6 m door cannot be passed at all.
        let narrow = [2.3, -1.0, -std::f64::consts::FRAC_PI_2];
        assert!(!fits(&door(0.6, 1.3), &fp, start, narrow, 0.01));
    }
}
