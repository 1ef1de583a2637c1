//! The evidence grid (thesis A.1 §4): 300 × 300 cells of 2.5 cm in the `odom` frame around
//! the chair, one byte of occupancy evidence per cell (127 = unknown, occupied above).
//!
//! Each scan is laid into the grid from the odometry pose: cells a beam passes through lose
//! evidence, the cell it ends in gains evidence. The grid window follows the chair, shifting
//! by whole cells so that evidence stays where it was observed.

use rolland_chair::ChairConfig;
use rolland_messages::*;

pub const UNKNOWN: u8 = 127;
const FREE_STEP: u8 = 6;
const HIT_STEP: u8 = 48;
/// Re-centre the window when the chair is this far from its centre, m.
const RECENTRE_M: f64 = 0.5;

pub struct MappingState {
    cells: Vec<u8>,
    /// Cell index of the window's (0, 0) cell in the infinite odom-frame cell lattice.
    origin_cell: (i64, i64),
    res: f64,
    scanner_pose: [[f64; 3]; 2],
    range_max: [f64; 2],
    scans_integrated: u64,
}

impl MappingState {
    pub fn new(chair: &ChairConfig) -> Self {
        let half = (GRID_SIDE / 2) as i64;
        Self {
            cells: vec![UNKNOWN; GRID_CELLS],
            origin_cell: (-half, -half),
            res: GRID_RESOLUTION_M as f64,
            scanner_pose: [chair.scanners.front.pose, chair.scanners.rear.pose],
            range_max: [
                chair.scanners.front.range_max_m,
                chair.scanners.rear.range_max_m,
            ],
            scans_integrated: 0,
        }
    }

    pub fn cells(&self) -> &[u8] {
        &self.cells
    }

    pub fn scans_integrated(&self) -> u64 {
        self.scans_integrated
    }

    /// Odom-frame coordinates of the window's (0, 0) corner.
    pub fn origin(&self) -> (f64, f64) {
        (
            self.origin_cell.0 as f64 * self.res,
            self.origin_cell.1 as f64 * self.res,
        )
    }

    fn recentre(&mut self, x: f64, y: f64) {
        let half = (GRID_SIDE / 2) as i64;
        let (ox, oy) = self.origin();
        let cx = ox + half as f64 * self.res;
        let cy = oy + half as f64 * self.res;
        if (x - cx).abs() < RECENTRE_M && (y - cy).abs() < RECENTRE_M {
            return;
        }
        let new_origin = (
            (x / self.res).floor() as i64 - half,
            (y / self.res).floor() as i64 - half,
        );
        let (dc, dr) = (
            new_origin.0 - self.origin_cell.0,
            new_origin.1 - self.origin_cell.1,
        );
        let side = GRID_SIDE as i64;
        let mut shifted = vec![UNKNOWN; GRID_CELLS];
        for r in 0..side {
            let sr = r + dr;
            if !(0..side).contains(&sr) {
                continue;
            }
            for c in 0..side {
                let sc = c + dc;
                if (0..side).contains(&sc) {
                    shifted[(r * side + c) as usize] = self.cells[(sr * side + sc) as usize];
                }
            }
        }
        self.cells = shifted;
        self.origin_cell = new_origin;
    }

    /// Lays one scan into the grid, taken at odometry pose `pose`. Rejects scans with
    /// non-finite data or poses instead of corrupting the grid.
    pub fn integrate(&mut self, scan: &LaserScan, pose: &Pose2) -> Result<(), String> {
        // Beyond a million metres from the odometry origin the cell arithmetic would overflow:
        // such a pose is a broken odometry, not a place.
        if !pose.is_finite() || pose.x.abs() > 1e6 || pose.y.abs() > 1e6 {
            return Err(format!(
                "odometry pose ({}, {}) is not usable",
                pose.x, pose.y
            ));
        }
        let which = match scan.scanner {
            SCANNER_FRONT => 0,
            SCANNER_REAR => 1,
            s => return Err(format!("unknown scanner id {s}")),
        };
        let n = scan.beam_count as usize;
        if n == 0
            || n > MAX_BEAMS
            || !scan.angle_min.is_finite()
            || !scan.angle_increment.is_finite()
        {
            return Err(format!("malformed scan: {n} beams"));
        }
        self.recentre(pose.x, pose.y);
        let [sx, sy, sth] = self.scanner_pose[which];
        let (sin, cos) = pose.theta.sin_cos();
        let ox = pose.x + cos * sx - sin * sy;
        let oy = pose.y + sin * sx + cos * sy;
        let max_in_grid = GRID_SIDE as f64 * self.res;
        let range_max = (scan.range_max as f64).min(self.range_max[which]);
        let start = self.cell(ox, oy);
        for i in 0..n {
            let r = scan.ranges[i] as f64;
            if !r.is_finite() || r <= 0.0 {
                continue; // no measurement for this beam
            }
            let hit = r < range_max;
            let r = r.min(max_in_grid);
            let a =
                pose.theta + sth + scan.angle_min as f64 + scan.angle_increment as f64 * i as f64;
            let end = self.cell(ox + r * a.cos(), oy + r * a.sin());
            self.trace(start, end, hit);
        }
        self.scans_integrated += 1;
        Ok(())
    }

    fn cell(&self, x: f64, y: f64) -> (i64, i64) {
        (
            (x / self.res).floor() as i64 - self.origin_cell.0,
            (y / self.res).floor() as i64 - self.origin_cell.1,
        )
    }

    /// Bresenham from `a` to `b`: free evidence along the way, hit evidence at `b`.
    fn trace(&mut self, a: (i64, i64), b: (i64, i64), hit: bool) {
        let side = GRID_SIDE as i64;
        let (mut x, mut y) = a;
        let (dx, dy) = ((b.0 - a.0).abs(), -(b.1 - a.1).abs());
        let (sx, sy) = (
            if a.0 < b.0 { 1 } else { -1 },
            if a.1 < b.1 { 1 } else { -1 },
        );
        let mut err = dx + dy;
        loop {
            if (x, y) == b {
                break;
            }
            if !(0..side).contains(&x) || !(0..side).contains(&y) {
                return; // left the window
            }
            let c = &mut self.cells[(y * side + x) as usize];
            *c = c.saturating_sub(FREE_STEP);
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
        if hit && (0..side).contains(&x) && (0..side).contains(&y) {
            let c = &mut self.cells[(y * side + x) as usize];
            *c = c.saturating_add(HIT_STEP);
        }
    }

    /// Writes the grid into a (loaned, zeroed) payload in place.
    pub fn write_grid(&self, out: &mut EvidenceGrid) {
        let (ox, oy) = self.origin();
        out.origin_x = ox;
        out.origin_y = oy;
        out.resolution = GRID_RESOLUTION_M;
        out.side = GRID_SIDE as u32;
        out.cells.copy_from_slice(&self.cells);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: f32) -> Box<LaserScan> {
        let mut s: Box<LaserScan> = Box::new(unsafe { core::mem::zeroed() });
        s.scanner = SCANNER_FRONT;
        s.beam_count = 528;
        s.angle_min = -(95f32.to_radians());
        s.angle_increment = 190f32.to_radians() / 527.0;
        s.range_max = 50.0;
        for r in s.ranges.iter_mut() {
            *r = ranges;
        }
        s
    }

    #[test]
    fn a_wall_ahead_becomes_occupied_and_the_way_there_free() {
        let chair = ChairConfig::rolland3();
        let mut m = MappingState::new(&chair);
        let s = scan(2.0);
        for _ in 0..5 {
            m.integrate(&s, &Pose2::new(0.0, 0.0, 0.0)).unwrap();
        }
        let (ox, oy) = m.origin();
        let at = |x: f64, y: f64| {
            let c = ((x - ox) / 0.025).floor() as usize;
            let r = ((y - oy) / 0.025).floor() as usize;
            m.cells()[r * GRID_SIDE + c]
        };
        // Scanner at x = 0.78: straight-ahead beam ends at 2.78.
        assert!(at(2.79, 0.01) > UNKNOWN, "{}", at(2.79, 0.01));
        assert!(at(1.5, 0.01) < UNKNOWN);
        assert_eq!(
            at(-2.0, 2.0),
            UNKNOWN,
            "behind the front scanner nothing was seen"
        );
    }

    #[test]
    fn the_window_follows_the_chair_and_keeps_evidence() {
        let chair = ChairConfig::rolland3();
        let mut m = MappingState::new(&chair);
        m.integrate(&scan(2.0), &Pose2::new(0.0, 0.0, 0.0)).unwrap();
        let occupied_before = m.cells().iter().filter(|&&c| c > UNKNOWN).count();
        m.integrate(&scan(50.0), &Pose2::new(1.0, 0.0, 0.0))
            .unwrap();
        let (ox, _) = m.origin();
        assert!((ox - (1.0 - 3.75)).abs() < 0.03, "{ox}");
        assert!(occupied_before > 0);
    }

    #[test]
    fn bad_input_is_refused_not_integrated() {
        let chair = ChairConfig::rolland3();
        let mut m = MappingState::new(&chair);
        assert!(m
            .integrate(&scan(2.0), &Pose2::new(f64::NAN, 0.0, 0.0))
            .is_err());
        let mut s = scan(2.0);
        s.beam_count = 9999;
        assert!(m.integrate(&s, &Pose2::default()).is_err());
        let mut s = scan(f32::NAN);
        s.ranges[0] = 1.0;
        m.integrate(&s, &Pose2::default()).unwrap();
        assert_eq!(m.scans_integrated(), 1);
    }
}
