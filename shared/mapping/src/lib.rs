//! The evidence grid and the distance grid (thesis A.1 §4, §2.3.1).
//!
//! The evidence grid has 300 × 300 cells of 2.5 cm in the `odom` frame (odometry
//! orientation) around the chair, one byte of occupancy evidence per cell: 127 is unknown,
//! 128 and above occupied. Each scan is laid in from the odometry pose and the scanner's
//! mounting pose: cells a beam passes lose evidence, the cell it ends in gains evidence; a
//! beam at maximum range clears but never marks. A beam with an invalid reading (NaN, ≤ 0) is
//! ignored altogether: clearing along a beam that measured nothing could erase an obstacle
//! right beside the chair (a dazzled or covered scanner window).
//!
//! Evidence relaxes towards "faded" (126: seen once, nothing known now) with time (`fade_s`
//! from certain), so what the scanners cannot see any more does not leave permanent trails of
//! moved obstacles and walking people; what they still see is refreshed by every scan. Only a
//! cell never seen is "unknown" (127). Beside the chair (its
//! enclosing circle grown by `hold_m`: the scanners' blind zones) nothing fades, free or
//! occupied, and the unknown cells under the chair are free: the safety layer counts an
//! unknown cell as an obstacle, and must not find one where the chair itself stands.
//! The window follows the chair by whole cells so evidence stays where it was seen.
//!
//! The exact distance grid (with nearest occupied cells) is computed from the evidence grid
//! only as often as it is read: its one reader, planning, runs at 10 Hz while scans arrive at
//! 50 Hz, and the transform is most of mapping's work (`distance_period_ms`).

use rolland_chair::ChairConfig;
use rolland_grids::DistanceTransform;
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};
use serde::Deserialize;
use std::f64::consts::SQRT_2;

/// The grid's wire meaning is the message's; the names here are for the mapping code.
pub use rolland_messages::{
    EVIDENCE_FADED as FADED, EVIDENCE_OCCUPIED as OCCUPIED, EVIDENCE_UNKNOWN as UNKNOWN,
};
const FREE_STEP: u8 = 6;
const HIT_STEP: u8 = 48;
/// How far beside the chair a wall running along its side is looked for at start-up, m.
const WALL_SEARCH_M: f64 = 0.6;
/// A wall seen at both ends of a blind strip, and along each end, this nearly at the same
/// distance runs along it, m.
const WALL_PARALLEL_M: f64 = 0.05;
/// Re-centre the window when the chair is this far from its centre, m.
const RECENTRE_M: f64 = 0.5;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MappingParams {
    /// Time for evidence to fade from certain (0 or 255) to unknown, s.
    pub fade_s: f64,
    /// Evidence this close to the chair's enclosing circle never fades, m: the blind zones
    /// beside the chair are right there — a door jamb that the chair stands next to for longer
    /// than `fade_s` must not vanish from under the safety layer, and the free floor beside it
    /// must not turn unknown, which the safety layer counts as an obstacle.
    pub hold_m: f64,
    /// A scanner whose newest scan is older than this is silent (dead, unplugged, or its
    /// clock stalled), ms: 2.5 scan periods.
    pub scan_timeout_ms: f64,
    /// A scan with more than this share of invalid readings (NaN, ≤ 0) is refused.
    pub max_invalid_fraction: f64,
    /// This many scans in a row with ranges identical to the one before are a frozen device
    /// (a real scanner's readings always carry noise); 0 turns the check off.
    pub frozen_scans: u32,
    /// The distance grid is published at most this often, ms: the period of its fastest reader
    /// (planning, 100 ms). The safety layer reads the evidence grid, which every scan updates.
    pub distance_period_ms: f64,
}

impl Default for MappingParams {
    fn default() -> Self {
        Self {
            fade_s: 8.0,
            hold_m: 0.3,
            scan_timeout_ms: 100.0,
            max_invalid_fraction: 0.5,
            frozen_scans: 5,
            distance_period_ms: 100.0,
        }
    }
}

impl MappingParams {
    pub fn validate(&self, process: &str) -> Result<(), String> {
        if !(self.fade_s.is_finite() && self.fade_s > 0.0) {
            return Err(format!(
                "processes.{process}.params.fade_s: must be a positive number of seconds"
            ));
        }
        if !(self.hold_m.is_finite() && self.hold_m >= 0.0) {
            return Err(format!(
                "processes.{process}.params.hold_m: must be a distance ≥ 0 m"
            ));
        }
        if !(self.scan_timeout_ms.is_finite() && self.scan_timeout_ms > 0.0) {
            return Err(format!(
                "processes.{process}.params.scan_timeout_ms: must be a positive number of ms"
            ));
        }
        if !(self.distance_period_ms.is_finite()
            && (0.0..=10_000.0).contains(&self.distance_period_ms))
        {
            return Err(format!(
                "processes.{process}.params.distance_period_ms: must be within 0..=10000 ms"
            ));
        }
        if !(0.0..=1.0).contains(&self.max_invalid_fraction) {
            return Err(format!(
                "processes.{process}.params.max_invalid_fraction: must be within 0..=1"
            ));
        }
        Ok(())
    }
}

/// Odometry is not carried further than this to a scan's stamp, s: a scan so far from the
/// newest pose is placed at the nearer end (the scanner's timeout refuses older ones).
const POSE_SHIFT_MAX_S: f64 = 0.1;

/// Where odometry says the chair was at `stamp_ns`: its newest pose carried back (or on) at
/// its measured speeds. A scan placed at a pose taken after it puts what it saw further
/// along the chair's way than it is — at 1.5 m/s, 1.5 cm per 10 ms, more than the check's
/// margin.
pub fn pose_at(odom: &Odometry, stamp_ns: u64) -> Pose2 {
    let dt = (stamp_ns as i128 - odom.header.stamp_ns as i128) as f64 * 1e-9;
    let dt = dt.clamp(-POSE_SHIFT_MAX_S, POSE_SHIFT_MAX_S);
    let p = odom.pose;
    if !(odom.v.is_finite() && odom.omega.is_finite()) {
        return p;
    }
    let (x, y, theta) = rolland_chair::integrate_pose(p.x, p.y, p.theta, odom.v, odom.omega, dt);
    Pose2::new(x, y, theta)
}

pub struct MappingState {
    cells: Vec<u8>,
    /// The re-centred window is built here, then swapped with `cells`.
    spare_cells: Vec<u8>,
    /// Cell index of the window's (0, 0) cell in the infinite odom-frame cell lattice.
    origin_cell: (i64, i64),
    res: f64,
    scanner_pose: [[f64; 3]; 2],
    range_max: [f64; 2],
    scans_integrated: u64,
    fade_step_ns: u64,
    last_fade_ns: Option<u64>,
    /// The chair's enclosing circle (centre in the chair frame, radius) grown by `hold_m`:
    /// obstacle evidence inside it does not fade.
    hold_centre: [f64; 2],
    hold_radius: f64,
    /// The footprint's bounding box in the chair frame (`ChairConfig::footprint_bounds`).
    own_box: [f64; 4],
    /// Scanners integrated at least once; the sides are assumed once both have been.
    scanned: [bool; 2],
    sides_assumed: bool,
    distance: DistanceTransform,
    distance_current: bool,
    distance_period_ns: u64,
    /// When the distance grid was last due.
    last_distance_ns: Option<u64>,
    scanners: [ScannerHealth; 2],
    scan_timeout_ns: u64,
    max_invalid_fraction: f64,
    frozen_scans: u32,
}

/// What mapping knows of one scanner's health.
#[derive(Debug, Clone, Default)]
struct ScannerHealth {
    seen_seq: u64,
    /// Stamp of its newest scan.
    last_stamp_ns: Option<u64>,
    last_ranges: Vec<f32>,
    repeats: u32,
    /// Why its newest scan was refused.
    refused: Option<String>,
}

/// What one mapping cycle produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MappingCycle {
    /// `(stamp_ns, origin_ns)` of the grids to publish now; `None`: nothing new, or a scanner
    /// is faulty and the grids are withheld (the safety layer then stops on a stale grid).
    pub publish: Option<(u64, u64)>,
    /// With the grids, the distance grid is due too ([`MappingState::update_distance`], then
    /// [`MappingState::write_distance`]).
    pub distance: bool,
    /// What was refused or found faulty this cycle.
    pub errors: Vec<String>,
}

const SCANNER_NAMES: [&str; 2] = ["front", "rear"];

impl MappingState {
    pub fn new(chair: &ChairConfig, params: &MappingParams) -> Self {
        let half = (GRID_SIDE / 2) as i64;
        let fp = &chair.geometry.footprint;
        let [x0, x1, y0, y1] = chair.footprint_bounds();
        let hold_centre = [(x0 + x1) / 2.0, (y0 + y1) / 2.0];
        let hold_radius = fp
            .iter()
            .map(|p| ((p[0] - hold_centre[0]).powi(2) + (p[1] - hold_centre[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        Self {
            cells: vec![UNKNOWN; GRID_CELLS],
            spare_cells: vec![UNKNOWN; GRID_CELLS],
            origin_cell: (-half, -half),
            res: GRID_RESOLUTION_M as f64,
            scanner_pose: [chair.scanners.front.pose, chair.scanners.rear.pose],
            range_max: [
                chair.scanners.front.range_max_m,
                chair.scanners.rear.range_max_m,
            ],
            scans_integrated: 0,
            // 128 steps of 1 from certain to unknown.
            fade_step_ns: ((params.fade_s / 128.0) * 1e9).max(1.0) as u64,
            last_fade_ns: None,
            hold_centre,
            hold_radius: hold_radius + params.hold_m,
            own_box: [x0, x1, y0, y1],
            scanned: [false; 2],
            sides_assumed: false,
            distance: DistanceTransform::new(GRID_SIDE, GRID_SIDE),
            distance_current: true,
            distance_period_ns: (params.distance_period_ms * 1e6) as u64,
            last_distance_ns: None,
            scanners: Default::default(),
            scan_timeout_ns: (params.scan_timeout_ms * 1e6) as u64,
            max_invalid_fraction: params.max_invalid_fraction,
            frozen_scans: params.frozen_scans,
        }
    }

    /// One cycle: lays in every scan not seen before (from where odometry says the chair was
    /// at the scan's stamp, [`pose_at`]), checks
    /// both scanners' health, and says whether the grids are to be published. A scanner that
    /// is silent, frozen or reads mostly nonsense withholds the grids: the chair must not drive
    /// on a map with a blind side.
    pub fn step(
        &mut self,
        now_ns: u64,
        scans: [Option<&LaserScan>; 2],
        odom: Option<&Odometry>,
    ) -> MappingCycle {
        let mut out = MappingCycle::default();
        let Some(odom) = odom else {
            return out; // no odometry yet: nothing can be placed
        };
        let mut stamp = None::<(u64, u64)>;
        for (i, scan) in scans.iter().enumerate() {
            let Some(scan) = scan else { continue };
            if scan.header.seq == self.scanners[i].seen_seq {
                continue;
            }
            self.scanners[i].seen_seq = scan.header.seq;
            let checked = self.check_scan(i, scan);
            let pose = pose_at(odom, scan.header.stamp_ns);
            match checked.and_then(|()| self.integrate(scan, &pose)) {
                Ok(()) => {
                    self.scanners[i].refused = None;
                    self.scanners[i].last_stamp_ns = Some(scan.header.stamp_ns);
                    let (s, o) = stamp.unwrap_or((0, u64::MAX));
                    stamp = Some((s.max(scan.header.stamp_ns), o.min(scan.header.origin_ns)));
                }
                Err(e) => {
                    out.errors
                        .push(format!("{} scanner: {e}", SCANNER_NAMES[i]));
                    self.scanners[i].refused = Some(e);
                }
            }
        }
        let mut healthy = true;
        for (i, h) in self.scanners.iter().enumerate() {
            let age = h.last_stamp_ns.map(|t| now_ns.saturating_sub(t));
            if h.refused.is_some() {
                healthy = false;
            } else if age.is_none_or(|a| a > self.scan_timeout_ns) {
                healthy = false;
                // Before a scanner's first scan (start-up) the grids are withheld quietly.
                if let (Some(a), true) = (age, stamp.is_some()) {
                    out.errors.push(format!(
                        "{} scanner: silent for {:.0} ms",
                        SCANNER_NAMES[i],
                        a as f64 * 1e-6
                    ));
                }
            }
        }
        if !healthy && !out.errors.is_empty() {
            out.errors.push("grids withheld".into());
        }
        out.publish = stamp.filter(|_| healthy);
        out.distance = out.publish.is_some() && self.distance_due(now_ns);
        out
    }

    fn distance_due(&mut self, now_ns: u64) -> bool {
        let due = self
            .last_distance_ns
            .is_none_or(|t| now_ns >= t.saturating_add(self.distance_period_ns));
        if due {
            self.last_distance_ns = Some(now_ns);
        }
        due
    }

    /// Refuses a scan that reads mostly nonsense, or repeats the one before exactly for too
    /// long (a frozen device).
    fn check_scan(&mut self, i: usize, scan: &LaserScan) -> Result<(), String> {
        let n = (scan.beam_count as usize).min(MAX_BEAMS);
        let ranges = &scan.ranges[..n];
        let invalid = ranges
            .iter()
            .filter(|r| !(r.is_finite() && **r > 0.0))
            .count();
        if n > 0 && invalid as f64 > self.max_invalid_fraction * n as f64 {
            return Err(format!("{invalid} of {n} readings invalid"));
        }
        let h = &mut self.scanners[i];
        if h.last_ranges.as_slice() == ranges {
            h.repeats += 1;
        } else {
            h.repeats = 0;
            h.last_ranges.clear();
            h.last_ranges.extend_from_slice(ranges);
        }
        if self.frozen_scans > 0 && h.repeats >= self.frozen_scans {
            return Err(format!(
                "frozen: {} identical scans in a row",
                h.repeats + 1
            ));
        }
        Ok(())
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

    /// Evidence at an odom-frame point, `None` outside the window.
    pub fn evidence_at(&self, x: f64, y: f64) -> Option<u8> {
        let (c, r) = self.cell(x, y);
        let side = GRID_SIDE as i64;
        ((0..side).contains(&c) && (0..side).contains(&r))
            .then(|| self.cells[(r * side + c) as usize])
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
        // Into the spare buffer, then swapped: no allocation in the cycle.
        let shifted = &mut self.spare_cells;
        shifted.fill(UNKNOWN);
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
        std::mem::swap(&mut self.cells, &mut self.spare_cells);
        self.origin_cell = new_origin;
    }

    /// Relaxes all evidence towards unknown for the time since the last fade, except the
    /// evidence near the chair at `pose`, free or occupied (only a beam seeing through it
    /// changes that): the blind zones beside the chair are there, and the safety layer counts
    /// what is unknown as an obstacle — a chair standing still must keep what it saw beside it.
    fn fade(&mut self, stamp_ns: u64, pose: &Pose2) {
        let last = *self.last_fade_ns.get_or_insert(stamp_ns);
        let steps = stamp_ns.saturating_sub(last) / self.fade_step_ns;
        if steps == 0 {
            return;
        }
        self.last_fade_ns = Some(last + steps * self.fade_step_ns);
        let s = steps.min(255) as u8;
        let (sin, cos) = pose.theta.sin_cos();
        let [hx, hy] = self.hold_centre;
        let (cx, cy) = (pose.x + cos * hx - sin * hy, pose.y + sin * hx + cos * hy);
        let (col, row) = self.cell(cx, cy);
        let r_cells = self.hold_radius / self.res + 1.0;
        let side = GRID_SIDE as i64;
        for (r, cells) in self.cells.chunks_exact_mut(GRID_SIDE).enumerate() {
            // The held columns of this row: those within the hold circle.
            let dr = (r as i64 - row) as f64;
            let half = (r_cells * r_cells - dr * dr).max(-1.0);
            let (h0, h1) = if half >= 0.0 {
                let w = half.sqrt();
                (
                    (col as f64 - w).ceil() as i64,
                    (col as f64 + w).floor() as i64,
                )
            } else {
                (side, -1)
            };
            for (c, e) in cells.iter_mut().enumerate() {
                if (h0..=h1).contains(&(c as i64)) {
                    continue; // held: beside the chair
                }
                // Faded evidence ends at FADED, not UNKNOWN: the cell was seen.
                *e = match *e {
                    UNKNOWN => UNKNOWN,
                    e if e > UNKNOWN => match e.saturating_sub(s) {
                        d if d > UNKNOWN => d,
                        _ => FADED,
                    },
                    e => e.saturating_add(s).min(FADED),
                };
            }
        }
    }

    /// The start-up assumption for the scanners' blind strips along the chair's sides: a strip
    /// is free up to a wall seen at both of its ends, and along each end, at about the same
    /// distance (it runs along the side: the wall's own cells stay unknown, an obstacle to the
    /// check). Two walls meeting in a corner beside the chair are no such wall (the census
    /// found a bin between them taken for free); unseen space at an end leaves the side unknown.
    fn assume_sides_free(&mut self, pose: &Pose2) {
        let [x0, x1, y0, y1] = self.own_box;
        let half = 0.075;
        for (edge, out) in [(y1, 1.0), (y0, -1.0)] {
            let (lo, hi) = if out > 0.0 {
                (edge, edge + WALL_SEARCH_M)
            } else {
                (edge - WALL_SEARCH_M, edge)
            };
            // The nearest obstacle's offset from the box in each half of each end of the strip.
            let halves = [
                (x1, x1 + half),
                (x1 + half, x1 + 2.0 * half),
                (x0 - 2.0 * half, x0 - half),
                (x0 - half, x0),
            ];
            let mut nearest = [f64::INFINITY; 4];
            let mut seen = true;
            for (k, (ex0, ex1)) in halves.into_iter().enumerate() {
                for (i, _, fy) in self.cells_in(pose, [ex0, ex1, lo, hi]) {
                    let offset = (fy - edge) * out;
                    match self.cells[i] {
                        e if e >= OCCUPIED => nearest[k] = nearest[k].min(offset),
                        UNKNOWN if offset < self.res => seen = false,
                        _ => {}
                    }
                }
            }
            let (min, max) = nearest
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &n| {
                    (a.min(n), b.max(n))
                });
            if !seen || !max.is_finite() || max - min > WALL_PARALLEL_M {
                continue;
            }
            let width = min - self.res;
            for (i, _, fy) in self.cells_in(pose, [x0, x1, lo, hi]) {
                if (fy - edge) * out <= width && self.cells[i] == UNKNOWN {
                    self.cells[i] = FADED;
                }
            }
        }
    }

    /// The cells whose centres lie in the chair-frame box `[x0, x1, y0, y1]` at `pose`, with
    /// those centres in the chair frame.
    fn cells_in(&self, pose: &Pose2, [x0, x1, y0, y1]: [f64; 4]) -> Vec<(usize, f64, f64)> {
        let (sin, cos) = pose.theta.sin_cos();
        let r = x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs())) + self.res;
        let (c0, r0) = self.cell(pose.x - r, pose.y - r);
        let (c1, r1) = self.cell(pose.x + r, pose.y + r);
        let side = GRID_SIDE as i64;
        let mut out = Vec::new();
        for row in r0.max(0)..=r1.min(side - 1) {
            for col in c0.max(0)..=c1.min(side - 1) {
                let x = ((self.origin_cell.0 + col) as f64 + 0.5) * self.res - pose.x;
                let y = ((self.origin_cell.1 + row) as f64 + 0.5) * self.res - pose.y;
                let (fx, fy) = (cos * x + sin * y, -sin * x + cos * y);
                if (x0..=x1).contains(&fx) && (y0..=y1).contains(&fy) {
                    out.push(((row * side + col) as usize, fx, fy));
                }
            }
        }
        out
    }

    /// Marks the unknown cells inside the chair's bounding box at `pose` free: nothing else
    /// stands where the chair stands, though no scanner sees under it (at start-up, the cells
    /// the safety layer would otherwise count as obstacles right against the chair's sides).
    /// The box, not the footprint: with the footprint, the unseen slivers beside its tapered
    /// front held chairs just started against walls (3 of 9 000 poses of
    /// `tests/swing_property.rs` trapped). Evidence of an obstacle there is kept.
    fn clear_under_chair(&mut self, pose: &Pose2) {
        let [x0, x1, y0, y1] = self.own_box;
        let (sin, cos) = pose.theta.sin_cos();
        let h = self.res / 2.0;
        let r = x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs())) + self.res;
        let (c0, r0) = self.cell(pose.x - r, pose.y - r);
        let (c1, r1) = self.cell(pose.x + r, pose.y + r);
        let side = GRID_SIDE as i64;
        for row in r0.max(0)..=r1.min(side - 1) {
            for col in c0.max(0)..=c1.min(side - 1) {
                let i = (row * side + col) as usize;
                if self.cells[i] != UNKNOWN {
                    continue;
                }
                let x = ((self.origin_cell.0 + col) as f64 + 0.5) * self.res - pose.x;
                let y = ((self.origin_cell.1 + row) as f64 + 0.5) * self.res - pose.y;
                // The cell's centre in the chair frame; its whole square inside the box.
                let (fx, fy) = (cos * x + sin * y, -sin * x + cos * y);
                let inside =
                    |v: f64, lo: f64, hi: f64| v - h * SQRT_2 >= lo && v + h * SQRT_2 <= hi;
                let under = inside(fx, x0, x1) && inside(fy, y0, y1);
                if under {
                    self.cells[i] = FADED;
                }
            }
        }
    }

    /// Lays one scan into the grid, taken at odometry pose `pose`. Rejects scans with malformed
    /// data or unusable poses instead of corrupting the grid.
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
            || !scan.range_max.is_finite()
        {
            return Err(format!("malformed scan: {n} beams"));
        }
        self.recentre(pose.x, pose.y);
        self.fade(scan.header.stamp_ns, pose);
        self.clear_under_chair(pose);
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
                continue;
            }
            let hit = r < range_max;
            let r = r.min(max_in_grid);
            let a =
                pose.theta + sth + scan.angle_min as f64 + scan.angle_increment as f64 * i as f64;
            let end = self.cell(ox + r * a.cos(), oy + r * a.sin());
            self.trace(start, end, hit);
        }
        self.scans_integrated += 1;
        self.scanned[which] = true;
        if self.scanned == [true; 2] && !self.sides_assumed {
            self.sides_assumed = true;
            self.assume_sides_free(pose);
        }
        self.distance_current = false;
        Ok(())
    }

    /// Brings the distance grid up to date with the evidence grid (after the evidence grid was
    /// published: the safety layer should not wait for it).
    pub fn update_distance(&mut self) {
        if !self.distance_current {
            let cells = &self.cells;
            self.distance.compute(|i| cells[i] >= OCCUPIED);
            self.distance_current = true;
        }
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

    /// Writes the evidence grid into a (loaned, zeroed) payload in place.
    pub fn write_grid(&self, out: &mut EvidenceGrid) {
        let (ox, oy) = self.origin();
        out.origin_x = ox;
        out.origin_y = oy;
        out.resolution = GRID_RESOLUTION_M;
        out.side = GRID_SIDE as u32;
        out.cells.copy_from_slice(&self.cells);
    }

    /// Writes the distance grid into a payload in place (call [`MappingState::update_distance`]
    /// first).
    pub fn write_distance(&self, out: &mut DistanceGrid) {
        let (ox, oy) = self.origin();
        out.origin_x = ox;
        out.origin_y = oy;
        out.resolution = GRID_RESOLUTION_M;
        out.side = GRID_SIDE as u32;
        // In f32, which the compiler vectorises: distances below 2²⁴ cells² are exact, and a
        // grid's farthest cell is 425 cells (10.6 m) away, far inside f32's precision.
        let mm_per_cell = (self.res * 1000.0) as f32;
        for (o, &d2) in out.cells_mm.iter_mut().zip(self.distance.dist2()) {
            *o = (d2.sqrt() * mm_per_cell).min(u16::MAX as f32) as u16;
        }
        out.nearest.copy_from_slice(self.distance.nearest());
    }
}

/// `mapping`: lays every scan into the evidence grid (`grid/evidence`) and, as often as it is
/// read, publishes the distance grid (`grid/distance`). Woken by each scan.
impl rolland_process::Process for MappingState {
    const BINARY: &'static str = "rolland-mapping";
    type Params = MappingParams;
    type Resource = ();
    type Ports<B: Bus> = MappingPorts<B>;

    fn check(params: &MappingParams, setting: &Setting) -> Result<(), SetupError> {
        params.validate(setting.name).map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<MappingPorts<B>, PortError> {
        Ok(MappingPorts {
            scans: [
                bus.reader(topics::LASER_FRONT)?,
                bus.reader(topics::LASER_REAR)?,
            ],
            odom: bus.reader(topics::ODOM)?,
            grid: bus.writer(topics::GRID_EVIDENCE)?,
            distance: bus.writer(topics::GRID_DISTANCE)?,
        })
    }
    fn set_up(params: &MappingParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        Ok(MappingState::new(setting.chair, params))
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut MappingPorts<B>) -> Result<(), StepError> {
        p.odom.refresh()?;
        for scan in p.scans.iter_mut() {
            scan.refresh()?;
        }
        let scans = [p.scans[0].latest(), p.scans[1].latest()];
        let out = self.step(now_ns, scans, p.odom.latest());
        if let Some(stamps) = out.publish {
            p.grid.write(Some(stamps), |g| self.write_grid(g))?;
            if out.distance && p.distance.wanted() {
                // After the evidence grid: the safety layer is not kept waiting.
                self.update_distance();
                p.distance.write(Some(stamps), |d| self.write_distance(d))?;
            }
        }
        match out.errors.is_empty() {
            true => Ok(()),
            false => Err(StepError::Refused(out.errors.join("; "))),
        }
    }
}

/// The ports of [`MappingState`] as a process.
pub struct MappingPorts<B: Bus> {
    scans: [B::Reader<LaserScan>; 2],
    odom: B::Reader<Odometry>,
    grid: B::Writer<EvidenceGrid>,
    distance: B::Writer<DistanceGrid>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_simulator::SimState;
    use rolland_world::scenario::Scenario;
    use rolland_world::{Footprint, OccupancyMap};

    fn scan(ranges: f32) -> Box<LaserScan> {
        let mut s = LaserScan::boxed();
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

    fn mapping() -> MappingState {
        MappingState::new(&ChairConfig::rolland3(), &MappingParams::default())
    }

    #[test]
    fn a_wall_ahead_becomes_occupied_and_the_way_there_free() {
        let mut m = mapping();
        let s = scan(2.0);
        for _ in 0..5 {
            m.integrate(&s, &Pose2::new(0.0, 0.0, 0.0)).unwrap();
        }
        // Scanner at x = 0.78: straight-ahead beam ends at 2.78.
        assert!(m.evidence_at(2.79, 0.01).unwrap() >= OCCUPIED);
        assert!(m.evidence_at(1.5, 0.01).unwrap() < UNKNOWN);
        assert_eq!(
            m.evidence_at(-2.0, 2.0).unwrap(),
            UNKNOWN,
            "behind the front scanner nothing was seen"
        );
    }

    #[test]
    fn max_range_clears_but_never_marks_and_invalid_readings_do_nothing() {
        let mut m = mapping();
        m.integrate(&scan(50.0), &Pose2::default()).unwrap();
        assert!(m.cells().iter().all(|&c| c < OCCUPIED));
        assert!(m.evidence_at(2.0, 0.0).unwrap() < UNKNOWN);
        let mut m = mapping();
        m.integrate(&scan(f32::NAN), &Pose2::default()).unwrap();
        m.integrate(&scan(-1.0), &Pose2::default()).unwrap();
        // Nothing but the cells under the chair (free: the chair stands there).
        let known = m.cells().iter().filter(|&&c| c != UNKNOWN).count();
        assert!(known <= 43 * 26, "{known} cells changed");
        assert!(m.cells().iter().all(|&c| c <= UNKNOWN));
    }

    #[test]
    fn under_the_chair_is_free_and_what_no_scanner_saw_stays_unknown() {
        let mut m = mapping();
        m.integrate(&scan(f32::NAN), &Pose2::new(1.0, 0.5, 0.3))
            .unwrap();
        // The chair's middle, and beside it (a blind zone: never seen).
        let (s, c) = 0.3f64.sin_cos();
        let at = |x: f64, y: f64| {
            m.evidence_at(1.0 + c * x - s * y, 0.5 + s * x + c * y)
                .unwrap()
        };
        assert!(at(0.3, 0.0) < UNKNOWN, "under the chair");
        assert!(
            at(-0.12, 0.22) < UNKNOWN && at(0.74, -0.2) < UNKNOWN,
            "under its corners"
        );
        assert_eq!(at(0.3, 0.40), UNKNOWN, "beside it");
        assert_eq!(at(-0.35, 0.0), UNKNOWN, "behind it");
    }

    #[test]
    fn free_floor_beside_the_chair_never_fades_and_far_evidence_fades_to_faded_not_unknown() {
        let mut m = mapping();
        let s = scan(2.0);
        m.integrate(&s, &Pose2::default()).unwrap();
        // 0.3 m ahead of the front scanner (inside the hold circle) and 1.5 m ahead (outside).
        let (near, far) = ((1.1, 0.01), (2.3, 0.01));
        assert!(m.evidence_at(near.0, near.1).unwrap() < UNKNOWN);
        let mut blind = scan(f32::NAN);
        let mut t = 40_000_000;
        while t < (2.0 * MappingParams::default().fade_s * 1e9) as u64 {
            blind.header.stamp_ns = t;
            m.integrate(&blind, &Pose2::default()).unwrap();
            t += 40_000_000;
        }
        assert!(
            m.evidence_at(near.0, near.1).unwrap() < FADED,
            "held beside the chair"
        );
        assert_eq!(
            m.evidence_at(far.0, far.1).unwrap(),
            FADED,
            "faded, not unknown"
        );
        assert_eq!(
            m.evidence_at(2.79, 0.01).unwrap(),
            FADED,
            "the wall faded too"
        );
    }

    #[test]
    fn the_window_follows_the_chair_and_keeps_evidence() {
        let mut m = mapping();
        m.integrate(&scan(2.0), &Pose2::new(0.0, 0.0, 0.0)).unwrap();
        let before = m.evidence_at(2.79, 0.01).unwrap();
        m.integrate(&scan(f32::NAN), &Pose2::new(1.0, 0.0, 0.0))
            .unwrap();
        let (ox, _) = m.origin();
        assert!((ox - (1.0 - 3.75)).abs() < 0.03, "{ox}");
        assert_eq!(m.evidence_at(2.79, 0.01).unwrap(), before);
    }

    /// Both scanners' scans at `t` with ranges `r` (plus a little per-scan noise unless `frozen`).
    fn cycle(m: &mut MappingState, k: u64, front: f32, rear: f32, frozen: bool) -> MappingCycle {
        let t = k * 20_000_000;
        let noise = if frozen { 0.0 } else { (k % 7) as f32 * 1e-3 };
        let mut f = scan(front + noise);
        f.header = Header {
            seq: k,
            stamp_ns: t,
            origin_ns: t,
        };
        let mut r = scan(rear + noise);
        r.scanner = SCANNER_REAR;
        r.header = f.header;
        let odom = Odometry {
            header: f.header,
            ..Default::default()
        };
        m.step(t, [Some(&f), Some(&r)], Some(&odom))
    }

    /// A scan taken 20 ms before the newest odometry, the chair driving ahead at 1.5 m/s:
    /// laid in from where the chair was when it was taken, the wall 2 m ahead of the front
    /// scanner is where it is. Negative control: from the newest pose (odometry that says
    /// nothing of its speed) it lands 3 cm further on — three times the check's margin.
    #[test]
    fn a_scan_is_laid_in_from_where_the_chair_was_when_it_was_taken() {
        let wall_x = |v: f64| {
            let mut m = mapping();
            let stamped = |t: u64| Header {
                seq: 1,
                stamp_ns: t,
                origin_ns: t,
            };
            let mut f = scan(2.0);
            f.header = stamped(1_000_000_000);
            let odom = Odometry {
                header: stamped(1_020_000_000),
                pose: Pose2::new(0.03, 0.0, 0.0),
                v,
                ..Default::default()
            };
            m.step(1_020_000_000, [Some(&f), None], Some(&odom));
            let (ox, _) = m.origin();
            let c = (0..GRID_SIDE)
                .filter(|&c| m.cells()[(GRID_SIDE / 2) * GRID_SIDE + c] >= OCCUPIED)
                .max()
                .expect("the wall");
            ox + (c as f64 + 0.5) * 0.025
        };
        // The wall is at x = 0.78 + 2.0 = 2.78: its cell's centre within half a cell.
        assert!(
            (wall_x(1.5) - 2.78).abs() <= 0.0125 + 1e-9,
            "{}",
            wall_x(1.5)
        );
        assert!(wall_x(0.0) - 2.78 > 0.02, "{}", wall_x(0.0));
    }

    #[test]
    fn pose_at_carries_odometry_back_at_its_speeds_and_no_further_than_its_bound() {
        let odom = Odometry {
            header: Header {
                stamp_ns: 2_000_000_000,
                ..Default::default()
            },
            pose: Pose2::new(1.0, 2.0, 0.5),
            v: 0.0,
            omega: 1.0,
            ..Default::default()
        };
        let p = pose_at(&odom, 1_950_000_000);
        assert!((p.theta - 0.45).abs() < 1e-9 && (p.x, p.y) == (1.0, 2.0));
        assert!((pose_at(&odom, 0).theta - (0.5 - POSE_SHIFT_MAX_S)).abs() < 1e-9);
        let broken = Odometry {
            v: f64::NAN,
            ..odom
        };
        assert_eq!(pose_at(&broken, 0), odom.pose);
    }

    #[test]
    fn a_faulty_scanner_withholds_the_grids_and_healthy_ones_publish() {
        // Negative control: two healthy scanners publish every cycle.
        let mut m = mapping();
        assert!((1..20).all(|k| cycle(&mut m, k, 2.0, 3.0, false).publish.is_some()));
        // Mostly invalid readings.
        let out = cycle(&mut m, 20, f32::NAN, 3.0, false);
        assert_eq!(out.publish, None);
        assert!(
            out.errors[0].contains("front scanner: 528 of 528 readings invalid"),
            "{:?}",
            out.errors
        );
        assert!(
            cycle(&mut m, 21, 2.0, 3.0, false).publish.is_some(),
            "recovers"
        );
        // Frozen: the same ranges again and again.
        let mut m = mapping();
        let outs: Vec<_> = (1..10).map(|k| cycle(&mut m, k, 2.0, 3.0, true)).collect();
        assert!(outs[..5].iter().all(|o| o.publish.is_some()));
        assert!(outs[5..].iter().all(|o| o.publish.is_none()));
        assert!(outs[5].errors[0].contains("frozen"), "{:?}", outs[5].errors);
        // Silent: the rear scanner stops (or its clock stalls).
        let mut m = mapping();
        cycle(&mut m, 1, 2.0, 3.0, false);
        let mut f = scan(2.0);
        f.header = Header {
            seq: 2,
            stamp_ns: 200_000_000,
            origin_ns: 200_000_000,
        };
        let odom = Odometry {
            header: f.header,
            ..Default::default()
        };
        let out = m.step(200_000_000, [Some(&f), None], Some(&odom));
        assert_eq!(out.publish, None);
        assert!(
            out.errors[0].contains("rear scanner: silent for 180 ms"),
            "{:?}",
            out.errors
        );
    }

    #[test]
    fn the_distance_grid_is_due_once_per_period_and_only_with_the_grids() {
        let mut m = mapping(); // 100 ms: every fifth 20 ms cycle
        let due: Vec<u64> = (1..=20)
            .filter(|&k| cycle(&mut m, k, 2.0, 3.0, false).distance)
            .collect();
        assert_eq!(due, [1, 6, 11, 16]);
        // Withheld grids carry no distance grid, and the next healthy cycle gets it.
        let mut m = mapping();
        assert!(cycle(&mut m, 1, 2.0, 3.0, false).distance);
        let out = cycle(&mut m, 6, f32::NAN, 3.0, false);
        assert!(out.publish.is_none() && !out.distance);
        assert!(cycle(&mut m, 7, 2.0, 3.0, false).distance);
        // Period 0: with every scan, as before.
        let params = MappingParams {
            distance_period_ms: 0.0,
            ..Default::default()
        };
        let mut m = MappingState::new(&ChairConfig::rolland3(), &params);
        assert!((1..10).all(|k| cycle(&mut m, k, 2.0, 3.0, false).distance));
    }

    #[test]
    fn bad_input_is_refused_not_integrated() {
        let mut m = mapping();
        assert!(m
            .integrate(&scan(2.0), &Pose2::new(f64::NAN, 0.0, 0.0))
            .is_err());
        assert!(m
            .integrate(&scan(2.0), &Pose2::new(1e300, 0.0, 0.0))
            .is_err());
        let mut s = scan(2.0);
        s.beam_count = 9999;
        assert!(m.integrate(&s, &Pose2::default()).is_err());
        assert_eq!(m.scans_integrated(), 0);
    }

    #[test]
    fn a_person_no_longer_seen_fades_within_the_fading_time_and_not_before() {
        let mut m = mapping();
        let mut s = scan(2.0);
        let t0 = 1_000_000_000u64;
        for k in 0..10 {
            s.header.stamp_ns = t0 + k * 40_000_000;
            m.integrate(&s, &Pose2::default()).unwrap();
        }
        assert_eq!(m.evidence_at(2.79, 0.01).unwrap(), 255);
        // From now on the scanner no longer sees that place (blind zone: no valid reading).
        let mut blind = scan(f32::NAN);
        let fade = MappingParams::default().fade_s;
        let mut t = t0 + 400_000_000;
        while t < t0 + 400_000_000 + (fade * 0.5 * 1e9) as u64 {
            blind.header.stamp_ns = t;
            m.integrate(&blind, &Pose2::default()).unwrap();
            t += 40_000_000;
        }
        assert!(
            m.evidence_at(2.79, 0.01).unwrap() >= OCCUPIED,
            "still there at half the fading time"
        );
        while t < t0 + 400_000_000 + (fade * 1e9) as u64 + 100_000_000 {
            blind.header.stamp_ns = t;
            m.integrate(&blind, &Pose2::default()).unwrap();
            t += 40_000_000;
        }
        assert!(
            m.evidence_at(2.79, 0.01).unwrap() < OCCUPIED,
            "no trail after the fading time"
        );
    }

    #[test]
    fn an_obstacle_beside_the_chair_is_held_while_a_far_one_fades() {
        let mut m = mapping();
        let t0 = 1_000_000_000u64;
        // A wall 0.2 m before the front scanner (beside the body, inside the hold circle),
        // then seen no more for twice the fading time.
        let mut near = scan(0.2);
        for k in 0..10 {
            near.header.stamp_ns = t0 + k * 40_000_000;
            m.integrate(&near, &Pose2::default()).unwrap();
        }
        assert!(m.evidence_at(0.99, 0.01).unwrap() >= OCCUPIED);
        let mut blind = scan(f32::NAN);
        let fade = MappingParams::default().fade_s;
        let mut t = t0 + 400_000_000;
        while t < t0 + 400_000_000 + (2.0 * fade * 1e9) as u64 {
            blind.header.stamp_ns = t;
            m.integrate(&blind, &Pose2::default()).unwrap();
            t += 40_000_000;
        }
        assert!(
            m.evidence_at(0.99, 0.01).unwrap() >= OCCUPIED,
            "held beside the chair"
        );
        // Negative control: once the chair has moved away it fades like anything else.
        let away = Pose2::new(-2.0, 0.0, 0.0);
        while t < t0 + 400_000_000 + (3.2 * fade * 1e9) as u64 {
            blind.header.stamp_ns = t;
            m.integrate(&blind, &away).unwrap();
            t += 40_000_000;
        }
        assert!(
            m.evidence_at(0.99, 0.01).unwrap() < OCCUPIED,
            "faded once left behind"
        );
    }

    #[test]
    fn scans_of_a_known_world_reconstruct_it_within_one_neighbouring_cell() {
        let chair = ChairConfig::rolland3();
        let scenario = Scenario::parse(
            "duration_s = 5\n[world]\nbuiltin = \"office\"\n[start]\npose = [5.0, 6.0, 0.4]\n",
            std::path::Path::new("t.toml"),
        )
        .unwrap();
        let world: OccupancyMap = scenario
            .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
            .unwrap();
        let mut sim = SimState::new(world.clone(), &chair, &scenario, 0);
        let mut m = mapping();
        let mut s = LaserScan::boxed();
        // Odometry starts at (0, 0, 0) while the chair stands at the scenario's start.
        let [wx, wy, wth] = scenario.start;
        for k in 0..10u64 {
            for which in 0..2 {
                sim.render_scan(which, k * 20_000_000, &mut s);
                m.integrate(&s, &Pose2::default()).unwrap();
            }
        }
        let (ox, oy) = m.origin();
        let (sn, cs) = wth.sin_cos();
        let mut occupied = 0;
        for (i, &e) in m.cells().iter().enumerate() {
            if e < OCCUPIED {
                continue;
            }
            occupied += 1;
            let (c, r) = ((i % GRID_SIDE) as f64, (i / GRID_SIDE) as f64);
            let (px, py) = (ox + (c + 0.5) * 0.025, oy + (r + 0.5) * 0.025);
            // odom → world
            let (x, y) = (wx + cs * px - sn * py, wy + sn * px + cs * py);
            // Centre-to-centre distance to the nearest wall cell of the world; the two lattices
            // are rotated against each other, so a neighbouring cell is up to 2 pitches away.
            let near = world.distance_at(x, y);
            assert!(
                near <= 2.0 * 0.025 + 1e-6,
                "evidence cell at ({x:.3}, {y:.3}) is {near:.3} m from any wall"
            );
        }
        assert!(
            occupied > 300,
            "the walls around the chair are seen: {occupied} cells"
        );
    }

    /// The census start that found the start-up "wall seen at both ends of a blind strip"
    /// assumption wrong: beside the chair a bin, the south wall at one end of the strip and the
    /// east wall at the other at nearly the same distance. Two walls meeting are no wall along
    /// the side, so the bin's unseen corner stays unknown (an obstacle to the check).
    #[test]
    fn two_walls_meeting_beside_a_chair_just_started_are_no_wall_along_it() {
        let chair = ChairConfig::rolland3();
        let scenario = Scenario::parse(
            "duration_s = 5\n[world]\nbuiltin = \"lab_course\"\n[start]\npose = [6.31, 0.796, 0.636]\n",
            std::path::Path::new("t.toml"),
        )
        .unwrap();
        let world: OccupancyMap = scenario
            .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
            .unwrap();
        let mut sim = SimState::new(world, &chair, &scenario, 0);
        let mut m = mapping();
        let mut s = LaserScan::boxed();
        for k in 0..10u64 {
            for which in 0..2 {
                sim.render_scan(which, k * 20_000_000, &mut s);
                m.integrate(&s, &Pose2::default()).unwrap();
            }
        }
        // The bin's corner nearest the chair, (6.6, 0.5) in the world, in the odom frame.
        let [wx, wy, wth] = scenario.start;
        let (sn, cs) = wth.sin_cos();
        let odom = |x: f64, y: f64| {
            let (dx, dy) = (x - wx, y - wy);
            (cs * dx + sn * dy, -sn * dx + cs * dy)
        };
        for (x, y) in [(6.61, 0.49), (6.65, 0.45), (6.7, 0.48)] {
            let (ox, oy) = odom(x, y);
            assert_eq!(
                m.evidence_at(ox, oy),
                Some(UNKNOWN),
                "the bin at ({x}, {y})"
            );
        }
        // The control: ahead of the chair the scanners see the floor free.
        let (ox, oy) = odom(6.31 + 1.2 * cs, 0.796 + 1.2 * sn);
        assert!(m.evidence_at(ox, oy).unwrap() < FADED);
    }

    #[test]
    fn the_distance_grid_is_written_with_nearest_cells() {
        let mut m = mapping();
        for _ in 0..3 {
            m.integrate(&scan(2.0), &Pose2::default()).unwrap();
        }
        let mut d = DistanceGrid::boxed();
        m.update_distance();
        m.write_distance(&mut d);
        let (ox, oy) = m.origin();
        let c = ((0.0 - ox) / 0.025) as usize;
        let r = ((0.0 - oy) / 0.025) as usize;
        let i = r * GRID_SIDE + c;
        let n = d.nearest[i] as usize;
        assert!(m.cells()[n] >= OCCUPIED);
        // Against brute force over the occupied cells.
        let best = (0..GRID_CELLS)
            .filter(|&k| m.cells()[k] >= OCCUPIED)
            .map(|k| {
                ((((k % GRID_SIDE) as f64 - c as f64).powi(2)
                    + ((k / GRID_SIDE) as f64 - r as f64).powi(2))
                .sqrt())
                    * 25.0
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (d.cells_mm[i] as f64 - best).abs() <= 1.0,
            "{} vs {best}",
            d.cells_mm[i]
        );
        assert!(
            best > 2000.0 && best < 2200.0,
            "the 2 m ring seen from base_link: {best}"
        );
    }
}
