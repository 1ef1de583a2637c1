#![allow(dead_code, clippy::all)]
//! THE NEGATIVE CONTROL of `never_trapped.rs`: the virtual-sensor table as it was before the
//! exact decision (commit 6b5a51b), kept verbatim but for its unit tests, so the trapped-pose
//! fraction of today's table can be measured beside the new one. Not used by the chair.
//!
//! Virtual sensors (thesis A.1 §7, A.5 §3.2, A.6 §3): for an initial heading θ and a command
//! (v, ω), the evidence-grid cells the chair's footprint would sweep during an immediate full
//! stop — the system's reaction time at (v, ω), then braking at the chair's deceleration
//! limits. A command is safe when no occupied cell lies in its virtual sensor.
//!
//! **Layout (decided by measurement, see docs/RESULTS.md):** one table per heading bucket, in grid
//! cells relative to the chair's cell, as row spans, so a check is a handful of contiguous
//! byte scans with no trigonometry. The sweep is computed once per (v, ω) bucket in the chair
//! frame as a distance field; each heading bucket then rasterises it conservatively: a grid
//! cell belongs to the sensor when its square could meet the sweep for any heading, speed and
//! chair position inside the bucket (the slacks below). Cells that the chair is already close
//! to but that the manoeuvre does not approach are left out, so a chair standing beside a wall
//! may still drive along it or away from it.

use rolland_chair::{integrate_pose, normalize_angle, ramp_towards, ChairConfig};
use rolland_grids::DistanceTransform;
use std::f64::consts::PI;

/// Table parameters (deployment `[processes.safety.params]`).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorConfig {
    /// Time from a verdict to the brakes acting (safety cycle, transport, base), s.
    pub reaction_time_s: f64,
    /// Extra clearance around the chair, m.
    pub margin_m: f64,
    pub theta_buckets: usize,
    pub v_step: f64,
    pub omega_step: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            reaction_time_s: 0.1,
            margin_m: 0.01,
            theta_buckets: 180,
            v_step: 0.1,
            omega_step: 0.15,
        }
    }
}

/// One row run of a sensor: cells `(dc0 ..dc0+len, dr)` relative to the chair's cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C)]
pub struct Span {
    pub dr: i8,
    pub dc0: i8,
    pub len: u8,
    _pad: u8,
}

#[derive(Debug, Clone, Copy, Default)]
struct SensorRef {
    first: u32,
    count: u32,
}

/// What the braking manoeuvre of a (v, ω) bucket takes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StopFigures {
    pub time_s: f64,
    pub distance_m: f64,
}

/// The result of one check.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Check {
    pub clear: bool,
    /// Occupied cells inside the sensor.
    pub cells_hit: u32,
    /// Distance from the chair's cell to the nearest of them, m (∞ if none).
    pub nearest_hit_m: f64,
    pub stop: StopFigures,
}

pub struct VirtualSensorTable {
    res: f64,
    cfg: SensorConfig,
    v_min: f64,
    nv: usize,
    w_min: f64,
    nw: usize,
    sensors: Vec<SensorRef>,
    spans: Vec<Span>,
    stops: Vec<StopFigures>,
}

/// Spacing of the sampled poses of a manoeuvre (at the chair's far corners), m.
const POSE_STEP_M: f64 = 0.006;

/// Samples of the braking manoeuvre from (v, ω): chair-frame poses, then its figures.
fn braking_poses(
    chair: &ChairConfig,
    reaction_s: f64,
    v: f64,
    w: f64,
    out: &mut Vec<(f64, f64, f64)>,
) -> StopFigures {
    let l = &chair.limits;
    let dt = 0.002;
    let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
    let (mut cv, mut cw) = (v, w);
    let mut t = 0.0;
    let mut dist = 0.0;
    let mut last = (0.0, 0.0, 0.0);
    out.push((0.0, 0.0, 0.0));
    while t < 30.0 && (t < reaction_s || cv != 0.0 || cw != 0.0) {
        if t >= reaction_s {
            cv = ramp_towards(cv, 0.0, l.decel_max * dt);
            cw = ramp_towards(cw, 0.0, l.alpha_max * dt);
        }
        (x, y, th) = integrate_pose(x, y, th, cv, cw, dt);
        dist += (cv * dt).abs();
        t += dt;
        // A new sample whenever any point of the chair (within 1 m) moved POSE_STEP.
        if ((x - last.0).powi(2) + (y - last.1).powi(2)).sqrt() + (th - last.2).abs() * 1.0
            > POSE_STEP_M
        {
            out.push((x, y, th));
            last = (x, y, th);
        }
    }
    out.push((x, y, th));
    StopFigures {
        time_s: t,
        distance_m: dist,
    }
}

/// A chair-frame raster of `h` metres around a bounding box.
struct Raster {
    x0: f64,
    y0: f64,
    h: f64,
    w: usize,
    hgt: usize,
}

impl Raster {
    fn idx(&self, x: f64, y: f64) -> Option<usize> {
        let c = ((x - self.x0) / self.h).floor();
        let r = ((y - self.y0) / self.h).floor();
        if c < 0.0 || r < 0.0 || c >= self.w as f64 || r >= self.hgt as f64 {
            None
        } else {
            Some(r as usize * self.w + c as usize)
        }
    }
}

/// Marks the outline of the footprint at each pose, fills the enclosed area, and returns the
/// distance field (m) to the marked area; 0 inside.
fn swept_distance(
    raster: &Raster,
    footprint: &[[f64; 2]],
    poses: &[(f64, f64, f64)],
    dt: &mut DistanceTransform,
) -> Vec<f32> {
    let n = raster.w * raster.hgt;
    let mut mark = vec![false; n];
    for &(px, py, pth) in poses {
        let (s, c) = pth.sin_cos();
        for i in 0..footprint.len() {
            let [ax, ay] = footprint[i];
            let [bx, by] = footprint[(i + 1) % footprint.len()];
            let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
            let k = (len / (raster.h * 0.5)).ceil().max(1.0) as usize;
            for j in 0..=k {
                let t = j as f64 / k as f64;
                let (fx, fy) = (ax + t * (bx - ax), ay + t * (by - ay));
                if let Some(i) = raster.idx(px + c * fx - s * fy, py + s * fx + c * fy) {
                    mark[i] = true;
                }
            }
        }
    }
    // Fill: everything not reachable from the raster's border without crossing a mark.
    let mut outside = vec![false; n];
    let mut stack: Vec<usize> = Vec::new();
    for r in 0..raster.hgt {
        for c in 0..raster.w {
            if r == 0 || c == 0 || r == raster.hgt - 1 || c == raster.w - 1 {
                let i = r * raster.w + c;
                if !mark[i] && !outside[i] {
                    outside[i] = true;
                    stack.push(i);
                }
            }
        }
    }
    while let Some(i) = stack.pop() {
        let (r, c) = (i / raster.w, i % raster.w);
        let mut visit = |j: usize| {
            if !mark[j] && !outside[j] {
                outside[j] = true;
                stack.push(j);
            }
        };
        if c > 0 {
            visit(i - 1);
        }
        if c + 1 < raster.w {
            visit(i + 1);
        }
        if r > 0 {
            visit(i - raster.w);
        }
        if r + 1 < raster.hgt {
            visit(i + raster.w);
        }
    }
    dt.compute(|i| !outside[i]);
    dt.dist2()
        .iter()
        .map(|&d2| d2.sqrt() * raster.h as f32)
        .collect()
}

impl VirtualSensorTable {
    /// Builds the table for `chair` on a grid of `res` metres per cell.
    pub fn build(chair: &ChairConfig, cfg: &SensorConfig, res: f64) -> Result<Self, String> {
        let l = &chair.limits;
        if !(cfg.theta_buckets >= 8 && cfg.theta_buckets <= 3600) {
            return Err("theta_buckets must be in 8..=3600".into());
        }
        for (name, v) in [("v_step", cfg.v_step), ("omega_step", cfg.omega_step)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a positive number"));
            }
        }
        for (name, v) in [
            ("reaction_time_s", cfg.reaction_time_s),
            ("margin_m", cfg.margin_m),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(format!("{name} must be in [0, 1]"));
            }
        }
        // Buckets centred on multiples of the step, so "straight" and "standing" have buckets
        // of their own: [k·step − step/2, k·step + step/2], clipped to the limits.
        let kv0 = (l.v_reverse_max / cfg.v_step).round() as i64;
        let kw0 = (l.omega_max / cfg.omega_step).round() as i64;
        let nv = (kv0 + (l.v_max / cfg.v_step).round() as i64 + 1) as usize;
        let nw = (2 * kw0 + 1) as usize;
        let (v_min, w_min) = (-(kv0 as f64) * cfg.v_step, -(kw0 as f64) * cfg.omega_step);
        let n_theta = cfg.theta_buckets;
        let dth = 2.0 * PI / n_theta as f64;
        let fp = &chair.geometry.footprint;
        let h = res / 2.0;
        // Slack of the conservative rasterisation: the cell's square (half diagonal), the
        // chair's position inside its cell (half diagonal), the raster (half diagonal), half
        // the pose spacing, the margin; the heading bucket adds |p|·Δθ/2 per point.
        let geo = res * std::f64::consts::SQRT_2
            + h * std::f64::consts::SQRT_2 / 2.0
            + POSE_STEP_M / 2.0
            + cfg.margin_m;
        // A cell the chair is already near counts only if the manoeuvre approaches it by more
        // than this (or half its distance): the ω bucket's width alone swings the rear corners
        // by ~4 mm, which must not trap a chair standing beside a wall.
        let approach: f64 = 0.005;

        let mut sensors = vec![SensorRef::default(); n_theta * nv * nw];
        let mut stops = vec![StopFigures::default(); nv * nw];
        let mut spans = Vec::new();
        let mut poses = Vec::new();
        let mut row_bits: Vec<bool> = Vec::new();
        // A footprint symmetric about its x axis sweeps mirror images for ±ω: the sensor of
        // (−θ, v, −ω) is that of (θ, v, ω) mirrored across the grid's x axis. Build ω ≥ 0 only.
        let symmetric = fp.iter().all(|&[x, y]| {
            fp.iter()
                .any(|&[x2, y2]| (x2 - x).abs() < 1e-9 && (y2 + y).abs() < 1e-9)
        });
        let w_first = if symmetric { kw0 as usize } else { 0 };
        for iv in 0..nv {
            for iw in w_first..nw {
                let vc = v_min + iv as f64 * cfg.v_step;
                let wc = w_min + iw as f64 * cfg.omega_step;
                let (v0, v1) = (
                    (vc - cfg.v_step / 2.0).max(-l.v_reverse_max),
                    (vc + cfg.v_step / 2.0).min(l.v_max),
                );
                let (w0, w1) = (
                    (wc - cfg.omega_step / 2.0).max(-l.omega_max),
                    (wc + cfg.omega_step / 2.0).min(l.omega_max),
                );
                poses.clear();
                let mut stop = StopFigures::default();
                for (v, w) in [(v0, w0), (v0, w1), (v1, w0), (v1, w1)] {
                    let s = braking_poses(chair, cfg.reaction_time_s, v, w, &mut poses);
                    stop.time_s = stop.time_s.max(s.time_s);
                    stop.distance_m = stop.distance_m.max(s.distance_m);
                }
                stops[iv * nw + iw] = stop;
                // Bounding box of the sweep in the chair frame, plus the largest slack.
                let (mut bx0, mut by0, mut bx1, mut by1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
                let mut rmax: f64 = 0.0;
                for &(px, py, pth) in &poses {
                    let (s, c) = pth.sin_cos();
                    for [fx, fy] in fp {
                        let (x, y) = (px + c * fx - s * fy, py + s * fx + c * fy);
                        bx0 = bx0.min(x);
                        by0 = by0.min(y);
                        bx1 = bx1.max(x);
                        by1 = by1.max(y);
                        rmax = rmax.max((x * x + y * y).sqrt());
                    }
                }
                let pad = geo + (rmax + geo) * dth / 2.0 + 2.0 * h;
                let raster = Raster {
                    x0: bx0 - pad,
                    y0: by0 - pad,
                    h,
                    w: ((bx1 - bx0 + 2.0 * pad) / h).ceil() as usize + 1,
                    hgt: ((by1 - by0 + 2.0 * pad) / h).ceil() as usize + 1,
                };
                let mut dt = DistanceTransform::new(raster.w, raster.hgt);
                let swept = swept_distance(&raster, fp, &poses, &mut dt);
                let now = swept_distance(&raster, fp, &[(0.0, 0.0, 0.0)], &mut dt);
                let reach = rmax + pad;
                let cells = (reach / res).ceil() as i64 + 1;
                if cells > 127 {
                    return Err(format!(
                        "a sensor reaches {reach:.2} m: beyond the table's ±127 cells"
                    ));
                }
                // Per-cell slack (the heading bucket's share grows with the distance).
                let side_c = (2 * cells + 1) as usize;
                let slack_tab: Vec<f64> = (0..side_c * side_c)
                    .map(|i| {
                        let (dc, dr) = (
                            (i % side_c) as f64 - cells as f64,
                            (i / side_c) as f64 - cells as f64,
                        );
                        geo + (dc * dc + dr * dr).sqrt() * res * dth / 2.0
                    })
                    .collect();
                let inv_h = 1.0 / raster.h;
                let corners = [
                    (raster.x0, raster.y0),
                    (raster.x0 + raster.w as f64 * h, raster.y0),
                    (raster.x0, raster.y0 + raster.hgt as f64 * h),
                    (
                        raster.x0 + raster.w as f64 * h,
                        raster.y0 + raster.hgt as f64 * h,
                    ),
                ];
                for ith in 0..n_theta {
                    let th = -PI + (ith as f64 + 0.5) * dth;
                    let (s, c) = th.sin_cos();
                    let first = spans.len() as u32;
                    // Only the cells inside the rotated raster can belong to the sensor.
                    let (mut gx0, mut gy0, mut gx1, mut gy1) =
                        (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
                    for (x, y) in corners {
                        let (gx, gy) = (c * x - s * y, s * x + c * y);
                        gx0 = gx0.min(gx);
                        gy0 = gy0.min(gy);
                        gx1 = gx1.max(gx);
                        gy1 = gy1.max(gy);
                    }
                    let dc_lo = ((gx0 / res).floor() as i64).max(-cells);
                    let dc_hi = ((gx1 / res).ceil() as i64).min(cells);
                    let dr_lo = ((gy0 / res).floor() as i64).max(-cells);
                    let dr_hi = ((gy1 / res).ceil() as i64).min(cells);
                    for dr in dr_lo..=dr_hi {
                        row_bits.clear();
                        let gy = dr as f64 * res;
                        // Grid frame → chair frame at the bucket's heading, stepped along the row.
                        let mut px = c * (dc_lo as f64 * res) + s * gy;
                        let mut py = -s * (dc_lo as f64 * res) + c * gy;
                        let (step_x, step_y) = (c * res, -s * res);
                        let slack_row = ((dr + cells) as usize) * side_c;
                        for dc in dc_lo..=dc_hi {
                            let fc = (px - raster.x0) * inv_h;
                            let fr = (py - raster.y0) * inv_h;
                            let inside = if fc >= 0.0
                                && fr >= 0.0
                                && (fc as usize) < raster.w
                                && (fr as usize) < raster.hgt
                            {
                                let i = fr as usize * raster.w + fc as usize;
                                let (dt_, d0) = (swept[i] as f64, now[i] as f64);
                                let slack = slack_tab[slack_row + (dc + cells) as usize];
                                dt_ <= slack
                                    && d0 > 0.0
                                    && (d0 > slack || dt_ < d0 - approach.min(d0 / 2.0))
                            } else {
                                false
                            };
                            row_bits.push(inside);
                            px += step_x;
                            py += step_y;
                        }
                        let mut k = 0;
                        while k < row_bits.len() {
                            if row_bits[k] {
                                let start = k;
                                while k < row_bits.len() && row_bits[k] && k - start < 255 {
                                    k += 1;
                                }
                                spans.push(Span {
                                    dr: dr as i8,
                                    dc0: (start as i64 + dc_lo) as i8,
                                    len: (k - start) as u8,
                                    _pad: 0,
                                });
                            } else {
                                k += 1;
                            }
                        }
                    }
                    sensors[(ith * nv + iv) * nw + iw] = SensorRef {
                        first,
                        count: spans.len() as u32 - first,
                    };
                }
            }
        }
        if symmetric {
            for iv in 0..nv {
                for iw in 0..w_first {
                    let mirror_w = 2 * w_first - iw;
                    stops[iv * nw + iw] = stops[iv * nw + mirror_w];
                    for ith in 0..n_theta {
                        let src = sensors[((n_theta - 1 - ith) * nv + iv) * nw + mirror_w];
                        let first = spans.len() as u32;
                        for k in src.first..src.first + src.count {
                            let sp = spans[k as usize];
                            spans.push(Span { dr: -sp.dr, ..sp });
                        }
                        sensors[(ith * nv + iv) * nw + iw] = SensorRef {
                            first,
                            count: src.count,
                        };
                    }
                }
            }
        }
        Ok(Self {
            res,
            cfg: cfg.clone(),
            v_min,
            nv,
            w_min,
            nw,
            sensors,
            spans,
            stops,
        })
    }

    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// Memory of the table, bytes.
    pub fn size_bytes(&self) -> usize {
        self.spans.len() * std::mem::size_of::<Span>()
            + self.sensors.len() * std::mem::size_of::<SensorRef>()
    }

    fn index(&self, theta: f64, v: f64, omega: f64) -> (usize, usize) {
        let n_theta = self.cfg.theta_buckets;
        let t = (normalize_angle(theta) + PI) / (2.0 * PI) * n_theta as f64;
        let ith = (t.floor() as usize).min(n_theta - 1);
        let iv = (((v - self.v_min) / self.cfg.v_step).round().max(0.0) as usize).min(self.nv - 1);
        let iw = (((omega - self.w_min) / self.cfg.omega_step)
            .round()
            .max(0.0) as usize)
            .min(self.nw - 1);
        ((ith * self.nv + iv) * self.nw + iw, iv * self.nw + iw)
    }

    /// The sensor's cells for heading `theta` and command (v, ω), relative to the chair's cell.
    pub fn cells(&self, theta: f64, v: f64, omega: f64) -> impl Iterator<Item = (i64, i64)> + '_ {
        let (i, _) = self.index(theta, v, omega);
        let s = self.sensors[i];
        self.spans[s.first as usize..(s.first + s.count) as usize]
            .iter()
            .flat_map(|sp| (0..sp.len as i64).map(move |k| (sp.dc0 as i64 + k, sp.dr as i64)))
    }

    /// Checks (v, ω) at heading `theta` for a chair standing in cell (`col`, `row`) of the
    /// `side` × `side` evidence grid `cells`; `occupied` is the evidence threshold. Cells
    /// outside the grid count as free: the grid is 7.5 m wide and no sensor reaches its edge.
    pub fn check(
        &self,
        cells: &[u8],
        side: usize,
        col: i64,
        row: i64,
        theta: f64,
        v: f64,
        omega: f64,
        occupied: u8,
    ) -> Check {
        let (i, is) = self.index(theta, v, omega);
        let s = self.sensors[i];
        let mut hits = 0u32;
        let mut nearest2 = i64::MAX;
        let side_i = side as i64;
        for sp in &self.spans[s.first as usize..(s.first + s.count) as usize] {
            let r = row + sp.dr as i64;
            if r < 0 || r >= side_i {
                continue;
            }
            let c0 = (col + sp.dc0 as i64).max(0);
            let c1 = (col + sp.dc0 as i64 + sp.len as i64).min(side_i);
            if c0 >= c1 {
                continue;
            }
            let base = (r * side_i) as usize;
            for (k, &e) in cells[base + c0 as usize..base + c1 as usize]
                .iter()
                .enumerate()
            {
                if e >= occupied {
                    hits += 1;
                    let dc = c0 + k as i64 - col;
                    nearest2 = nearest2.min(dc * dc + (sp.dr as i64).pow(2));
                }
            }
        }
        Check {
            clear: hits == 0,
            cells_hit: hits,
            nearest_hit_m: if hits == 0 {
                f64::INFINITY
            } else {
                (nearest2 as f64).sqrt() * self.res
            },
            stop: self.stops[is],
        }
    }
}
