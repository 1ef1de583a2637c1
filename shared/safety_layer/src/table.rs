//! The virtual-sensor table: for every (heading, v, ω) bucket the grid cells, relative to the
//! chair's cell, that could come within the margin of the footprint during the bucket's
//! braking manoeuvre — for any heading, speed and chair position inside the bucket. It is a
//! superset: a check scans these cells (a few contiguous byte runs, no trigonometry) and
//! hands the occupied ones to the exact decision ([`crate::exact`]).

use crate::exact::{ConvexFootprint, ExactSweep, EXACT_STEP_M};
use crate::sweep::{braking_poses, sample_gap_bound, StopFigures};
use rolland_chair::{normalize_angle, ChairConfig, Limits};
use rolland_grids::DistanceTransform;
use std::f64::consts::{PI, SQRT_2};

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

impl SensorConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.theta_buckets >= 8 && self.theta_buckets <= 3600) {
            return Err("theta_buckets must be in 8..=3600".into());
        }
        for (name, v) in [("v_step", self.v_step), ("omega_step", self.omega_step)] {
            if !(v.is_finite() && (0.01..=10.0).contains(&v)) {
                return Err(format!("{name} must be in [0.01, 10]"));
            }
        }
        for (name, v) in [
            ("reaction_time_s", self.reaction_time_s),
            ("margin_m", self.margin_m),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(format!("{name} must be in [0, 1]"));
            }
        }
        Ok(())
    }
}

/// One row run of a sensor: cells `(dc0 ..dc0+len, dr)` relative to the chair's cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C)]
pub struct Span {
    pub dr: i8,
    pub dc0: i8,
    pub len: u8,
    pub(crate) _pad: u8,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct SensorRef {
    pub first: u32,
    pub count: u32,
}

/// The result of one check.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Check {
    pub clear: bool,
    /// Occupied cells inside the sensor (each decided exactly until one blocks).
    pub cells_hit: u32,
    /// Distance from the chair's cell to the nearest cell that blocks, m (∞ if none).
    pub nearest_hit_m: f64,
    /// The nearest cell that blocks was never seen (a blind-zone cell beside the chair).
    pub blocked_unseen: bool,
    pub stop: StopFigures,
}

/// The evidence grid a check reads: `side` × `side` cells, row-major, cell (0, 0) at
/// (`origin_x`, `origin_y`); a cell at or above `occupied` is an obstacle, and so is a cell
/// of exactly `unseen` (never seen by a scanner): the chair may sweep only into space it has
/// seen free. `None` treats unseen space as free — only an ideal grid in a test has none.
#[derive(Debug, Clone, Copy)]
pub struct GridView<'a> {
    pub cells: &'a [u8],
    pub side: usize,
    pub origin_x: f64,
    pub origin_y: f64,
    pub occupied: u8,
    pub unseen: Option<u8>,
}

/// What a check needs besides the table, kept across checks so a cycle does not allocate.
#[derive(Debug, Default)]
pub struct CheckScratch {
    /// Cells found in the sensor: (column, row, unseen).
    hits: Vec<(i64, i64, bool)>,
    sweep: ExactSweep,
    /// The same manoeuvre for the shape unseen cells are decided against.
    blind_sweep: ExactSweep,
}

pub struct VirtualSensorTable {
    pub(crate) res: f64,
    pub(crate) cfg: SensorConfig,
    pub(crate) limits: Limits,
    pub(crate) footprint: ConvexFootprint,
    /// The scanners' fields of view: where an unseen cell is an obstacle.
    pub(crate) views: BlindZones,
    /// What an unseen cell is decided against ([`blind_side_shape`]).
    pub(crate) blind_shape: ConvexFootprint,
    pub(crate) v_min: f64,
    pub(crate) nv: usize,
    pub(crate) w_min: f64,
    pub(crate) nw: usize,
    pub(crate) sensors: Vec<SensorRef>,
    pub(crate) spans: Vec<Span>,
    pub(crate) stops: Vec<StopFigures>,
}

/// Spacing of the sampled poses of a bucket's manoeuvre (at the footprint's far points), m.
const POSE_STEP_M: f64 = 0.006;

/// The buckets of a table and what every bucket's build shares.
pub(crate) struct Layout {
    pub res: f64,
    pub cfg: SensorConfig,
    pub limits: Limits,
    pub footprint: ConvexFootprint,
    pub v_min: f64,
    pub nv: usize,
    pub w_min: f64,
    pub nw: usize,
    /// ω buckets from here on are built; those below mirror them (symmetric footprint).
    pub w_first: usize,
    /// Slack of the conservative rasterisation that does not grow with distance, m.
    pub geo: f64,
    pub views: BlindZones,
}

/// One (v, ω) bucket built: its braking figures and its sensor for every heading.
pub(crate) struct Bucket {
    pub stop: StopFigures,
    /// Spans per heading bucket, in order.
    pub counts: Vec<u32>,
    pub spans: Vec<Span>,
}

impl Layout {
    pub fn new(chair: &ChairConfig, cfg: &SensorConfig, res: f64) -> Result<Self, String> {
        cfg.validate()?;
        let l = &chair.limits;
        let footprint = ConvexFootprint::hull(&chair.geometry.footprint)?;
        // Buckets centred on multiples of the step, so "straight" and "standing" have buckets
        // of their own: [k·step − step/2, k·step + step/2], clipped to the limits.
        let kv0 = (l.v_reverse_max / cfg.v_step).round() as i64;
        let kw0 = (l.omega_max / cfg.omega_step).round() as i64;
        let nv = (kv0 + (l.v_max / cfg.v_step).round() as i64 + 1) as usize;
        let nw = (2 * kw0 + 1) as usize;
        let symmetric = footprint.vertices().iter().all(|&[x, y]| {
            footprint
                .vertices()
                .iter()
                .any(|&[x2, y2]| (x2 - x).abs() < 1e-9 && (y2 + y).abs() < 1e-9)
        });
        let h = res / 2.0;
        // The cell's square and the chair's position inside its cell (half a diagonal each),
        // the raster (half its diagonal), half the pose spacing here and in the exact check,
        // and the margin; the heading bucket adds |p|·Δθ/2 per point.
        let gap = sample_gap_bound(l, EXACT_STEP_M, footprint.radius());
        let geo = res * SQRT_2 + h * SQRT_2 / 2.0 + POSE_STEP_M / 2.0 + gap / 2.0 + cfg.margin_m;
        Ok(Self {
            res,
            cfg: cfg.clone(),
            limits: l.clone(),
            footprint,
            v_min: -(kv0 as f64) * cfg.v_step,
            nv,
            w_min: -(kw0 as f64) * cfg.omega_step,
            nw,
            w_first: if symmetric { kw0 as usize } else { 0 },
            geo,
            views: BlindZones::of(chair),
        })
    }

    /// The command range of bucket (iv, iw), clipped to the limits.
    fn command_range(&self, iv: usize, iw: usize) -> ((f64, f64), (f64, f64)) {
        let (l, c) = (&self.limits, &self.cfg);
        let vc = self.v_min + iv as f64 * c.v_step;
        let wc = self.w_min + iw as f64 * c.omega_step;
        (
            (
                (vc - c.v_step / 2.0).max(-l.v_reverse_max),
                (vc + c.v_step / 2.0).min(l.v_max),
            ),
            (
                (wc - c.omega_step / 2.0).max(-l.omega_max),
                (wc + c.omega_step / 2.0).min(l.omega_max),
            ),
        )
    }

    /// Builds bucket (iv, iw): the union of the sweeps of its four corner commands, then each
    /// heading bucket rasterised conservatively.
    pub fn bucket(&self, iv: usize, iw: usize) -> Result<Bucket, String> {
        let ((v0, v1), (w0, w1)) = self.command_range(iv, iw);
        let mut poses = Vec::new();
        let mut stop = StopFigures::default();
        let r = self.footprint.radius().max(1.0);
        for (v, w) in [(v0, w0), (v0, w1), (v1, w0), (v1, w1)] {
            let s = braking_poses(
                &self.limits,
                self.cfg.reaction_time_s,
                v,
                w,
                POSE_STEP_M,
                r,
                &mut poses,
            );
            stop.time_s = stop.time_s.max(s.time_s);
            stop.distance_m = stop.distance_m.max(s.distance_m);
        }
        let dth = 2.0 * PI / self.cfg.theta_buckets as f64;
        let fp = self.footprint.vertices();
        let (raster, rmax) = Raster::around(fp, &poses, self.res / 2.0, self.geo, dth);
        let swept = raster.swept_distance(fp, &poses);
        let reach = rmax + raster.pad;
        let cells = (reach / self.res).ceil() as i64 + 1;
        if cells > 127 {
            return Err(format!(
                "a sensor reaches {reach:.2} m: beyond the table's ±127 cells"
            ));
        }
        let mut out = Bucket {
            stop,
            counts: Vec::with_capacity(self.cfg.theta_buckets),
            spans: Vec::new(),
        };
        // The heading bucket's share of the slack grows with the distance from the chair.
        let side_c = (2 * cells + 1) as usize;
        let slack: Vec<f64> = (0..side_c * side_c)
            .map(|i| {
                let (dc, dr) = ((i % side_c) as i64 - cells, (i / side_c) as i64 - cells);
                self.geo + ((dc * dc + dr * dr) as f64).sqrt() * self.res * dth / 2.0
            })
            .collect();
        let mut row_bits = Vec::new();
        for ith in 0..self.cfg.theta_buckets {
            let th = -PI + (ith as f64 + 0.5) * dth;
            let before = out.spans.len();
            self.rasterise(
                &raster,
                &swept,
                &slack,
                th,
                cells,
                &mut row_bits,
                &mut out.spans,
            );
            out.counts.push((out.spans.len() - before) as u32);
        }
        Ok(out)
    }

    /// Appends the spans of the cells at heading `th` whose square could come within the
    /// slack of the sweep.
    #[allow(clippy::too_many_arguments)]
    fn rasterise(
        &self,
        raster: &Raster,
        swept: &[f32],
        slack: &[f64],
        th: f64,
        cells: i64,
        row_bits: &mut Vec<bool>,
        spans: &mut Vec<Span>,
    ) {
        let res = self.res;
        let (s, c) = th.sin_cos();
        // Only the cells inside the rotated raster can belong to the sensor.
        let (gx0, gy0, gx1, gy1) = raster.rotated_bounds(s, c);
        let dc_lo = ((gx0 / res).floor() as i64).max(-cells);
        let dc_hi = ((gx1 / res).ceil() as i64).min(cells);
        let dr_lo = ((gy0 / res).floor() as i64).max(-cells);
        let dr_hi = ((gy1 / res).ceil() as i64).min(cells);
        let inv_h = 1.0 / raster.h;
        let side_c = (2 * cells + 1) as usize;
        for dr in dr_lo..=dr_hi {
            let slack_row = ((dr + cells) as usize) * side_c;
            row_bits.clear();
            let gy = dr as f64 * res;
            // Grid frame → chair frame at the bucket's heading, stepped along the row.
            let mut px = c * (dc_lo as f64 * res) + s * gy;
            let mut py = -s * (dc_lo as f64 * res) + c * gy;
            for dc in dc_lo..=dc_hi {
                let fc = (px - raster.x0) * inv_h;
                let fr = (py - raster.y0) * inv_h;
                let inside = fc >= 0.0
                    && fr >= 0.0
                    && (fc as usize) < raster.w
                    && (fr as usize) < raster.hgt
                    && {
                        let d = swept[fr as usize * raster.w + fc as usize] as f64;
                        d <= slack[slack_row + (dc + cells) as usize]
                    };
                row_bits.push(inside);
                px += c * res;
                py -= s * res;
            }
            push_runs(row_bits, dr, dc_lo, spans);
        }
    }
}

/// Appends the runs of set bits of one row as spans.
fn push_runs(row_bits: &[bool], dr: i64, dc_lo: i64, spans: &mut Vec<Span>) {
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

/// A chair-frame raster of `h` metres around the bounding box of a sweep.
struct Raster {
    x0: f64,
    y0: f64,
    h: f64,
    w: usize,
    hgt: usize,
    pad: f64,
}

impl Raster {
    /// The raster around the sweep of `fp` over `poses`, padded by the largest slack; with
    /// the farthest distance of the sweep from `base_link`.
    fn around(
        fp: &[[f64; 2]],
        poses: &[(f64, f64, f64)],
        h: f64,
        geo: f64,
        dth: f64,
    ) -> (Self, f64) {
        let (mut bx0, mut by0, mut bx1, mut by1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        let mut rmax: f64 = 0.0;
        for &(px, py, pth) in poses {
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
            pad,
        };
        (raster, rmax)
    }

    fn idx(&self, x: f64, y: f64) -> Option<usize> {
        let c = ((x - self.x0) / self.h).floor();
        let r = ((y - self.y0) / self.h).floor();
        if c < 0.0 || r < 0.0 || c >= self.w as f64 || r >= self.hgt as f64 {
            None
        } else {
            Some(r as usize * self.w + c as usize)
        }
    }

    /// Bounds of the raster rotated into the grid frame by (sin, cos).
    fn rotated_bounds(&self, s: f64, c: f64) -> (f64, f64, f64, f64) {
        let (x1, y1) = (
            self.x0 + self.w as f64 * self.h,
            self.y0 + self.hgt as f64 * self.h,
        );
        let mut b = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for (x, y) in [(self.x0, self.y0), (x1, self.y0), (self.x0, y1), (x1, y1)] {
            let (gx, gy) = (c * x - s * y, s * x + c * y);
            b = (b.0.min(gx), b.1.min(gy), b.2.max(gx), b.3.max(gy));
        }
        b
    }

    /// Marks the outline of the footprint at each pose, fills the enclosed area, and returns
    /// the distance field (m) to the marked area; 0 inside.
    fn swept_distance(&self, footprint: &[[f64; 2]], poses: &[(f64, f64, f64)]) -> Vec<f32> {
        let n = self.w * self.hgt;
        let mut mark = vec![false; n];
        for &(px, py, pth) in poses {
            let (s, c) = pth.sin_cos();
            for i in 0..footprint.len() {
                let [ax, ay] = footprint[i];
                let [bx, by] = footprint[(i + 1) % footprint.len()];
                let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
                let k = (len / (self.h * 0.5)).ceil().max(1.0) as usize;
                for j in 0..=k {
                    let t = j as f64 / k as f64;
                    let (fx, fy) = (ax + t * (bx - ax), ay + t * (by - ay));
                    if let Some(i) = self.idx(px + c * fx - s * fy, py + s * fx + c * fy) {
                        mark[i] = true;
                    }
                }
            }
        }
        let outside = self.flood_outside(&mark);
        let mut dt = DistanceTransform::new(self.w, self.hgt);
        dt.compute(|i| !outside[i]);
        dt.dist2()
            .iter()
            .map(|&d2| d2.sqrt() * self.h as f32)
            .collect()
    }

    /// Everything reachable from the raster's border without crossing a mark.
    fn flood_outside(&self, mark: &[bool]) -> Vec<bool> {
        let mut outside = vec![false; mark.len()];
        let mut stack: Vec<usize> = Vec::new();
        for r in 0..self.hgt {
            for c in 0..self.w {
                if r == 0 || c == 0 || r == self.hgt - 1 || c == self.w - 1 {
                    let i = r * self.w + c;
                    if !mark[i] && !outside[i] {
                        outside[i] = true;
                        stack.push(i);
                    }
                }
            }
        }
        while let Some(i) = stack.pop() {
            let (r, c) = (i / self.w, i % self.w);
            let mut visit = |j: usize| {
                if !mark[j] && !outside[j] {
                    outside[j] = true;
                    stack.push(j);
                }
            };
            if c > 0 {
                visit(i - 1);
            }
            if c + 1 < self.w {
                visit(i + 1);
            }
            if r > 0 {
                visit(i - self.w);
            }
            if r + 1 < self.hgt {
                visit(i + self.w);
            }
        }
        outside
    }
}

impl VirtualSensorTable {
    /// Builds the table for `chair` on a grid of `res` metres per cell, on every core.
    pub fn build(chair: &ChairConfig, cfg: &SensorConfig, res: f64) -> Result<Self, String> {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self::build_with_threads(chair, cfg, res, threads)
    }

    /// As [`VirtualSensorTable::build`] on `threads` threads; the result is the same for any
    /// number.
    pub fn build_with_threads(
        chair: &ChairConfig,
        cfg: &SensorConfig,
        res: f64,
        threads: usize,
    ) -> Result<Self, String> {
        let layout = Layout::new(chair, cfg, res)?;
        let jobs: Vec<(usize, usize)> = (0..layout.nv)
            .flat_map(|iv| (layout.w_first..layout.nw).map(move |iw| (iv, iw)))
            .collect();
        let next = std::sync::atomic::AtomicUsize::new(0);
        let mut built: Vec<Option<Result<Bucket, String>>> =
            (0..jobs.len()).map(|_| None).collect();
        std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads.clamp(1, 16))
                .map(|_| {
                    scope.spawn(|| {
                        let mut mine = Vec::new();
                        loop {
                            let j = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                            let Some(&(iv, iw)) = jobs.get(j) else { break };
                            mine.push((j, layout.bucket(iv, iw)));
                        }
                        mine
                    })
                })
                .collect();
            for w in workers {
                if let Ok(mine) = w.join() {
                    for (j, b) in mine {
                        built[j] = Some(b);
                    }
                }
            }
        });
        let mut buckets = Vec::with_capacity(jobs.len());
        for (j, b) in built.into_iter().enumerate() {
            let b = b.ok_or_else(|| format!("bucket {j} was not built (a worker failed)"))??;
            buckets.push(b);
        }
        Ok(Self::assemble(layout, &jobs, buckets))
    }

    /// Lays the built buckets out in index order and mirrors the ω < 0 half.
    fn assemble(layout: Layout, jobs: &[(usize, usize)], buckets: Vec<Bucket>) -> Self {
        let n_theta = layout.cfg.theta_buckets;
        let (nv, nw, w_first) = (layout.nv, layout.nw, layout.w_first);
        let mut sensors = vec![SensorRef::default(); n_theta * nv * nw];
        let mut stops = vec![StopFigures::default(); nv * nw];
        let mut spans =
            Vec::with_capacity(buckets.iter().map(|b| b.spans.len()).sum::<usize>() * 2);
        for (&(iv, iw), b) in jobs.iter().zip(&buckets) {
            stops[iv * nw + iw] = b.stop;
            let mut at = 0usize;
            for (ith, &count) in b.counts.iter().enumerate() {
                let first = spans.len() as u32;
                spans.extend_from_slice(&b.spans[at..at + count as usize]);
                at += count as usize;
                sensors[(ith * nv + iv) * nw + iw] = SensorRef { first, count };
            }
        }
        // A footprint symmetric about its x axis sweeps mirror images for ±ω: the sensor of
        // (−θ, v, −ω) is that of (θ, v, ω) mirrored across the grid's x axis.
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
        Self::from_parts(layout, sensors, spans, stops)
    }

    /// A table from its stored parts (the cache), laid out as `layout` says.
    pub(crate) fn from_parts(
        layout: Layout,
        sensors: Vec<SensorRef>,
        spans: Vec<Span>,
        stops: Vec<StopFigures>,
    ) -> Self {
        Self {
            res: layout.res,
            cfg: layout.cfg,
            limits: layout.limits,
            blind_shape: blind_side_shape(&layout.footprint, &layout.views),
            footprint: layout.footprint,
            views: layout.views,
            v_min: layout.v_min,
            nv: layout.nv,
            w_min: layout.w_min,
            nw: layout.nw,
            sensors,
            spans,
            stops,
        }
    }

    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    pub fn resolution(&self) -> f64 {
        self.res
    }

    /// The footprint the table guards (the hull of the chair's outline).
    pub fn footprint(&self) -> &ConvexFootprint {
        &self.footprint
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

    /// A scratch sized for this table's largest check (its largest sensor's cells, the
    /// longest braking manoeuvre within its limits): checks then allocate nothing, even the
    /// first one near an obstacle.
    pub fn scratch(&self) -> CheckScratch {
        let cells = (0..self.sensors.len())
            .map(|i| {
                self.sensor_spans(i)
                    .iter()
                    .map(|s| s.len as usize)
                    .sum::<usize>()
            })
            .max()
            .unwrap_or(0);
        let reaction = self.cfg.reaction_time_s;
        CheckScratch {
            hits: Vec::with_capacity(cells),
            sweep: ExactSweep::for_limits(&self.limits, &self.footprint, reaction),
            blind_sweep: ExactSweep::for_limits(&self.limits, &self.blind_shape, reaction),
        }
    }

    fn sensor_spans(&self, i: usize) -> &[Span] {
        let s = self.sensors[i];
        &self.spans[s.first as usize..(s.first + s.count) as usize]
    }

    /// The sensor's cells for heading `theta` and command (v, ω), relative to the chair's cell.
    pub fn cells(&self, theta: f64, v: f64, omega: f64) -> impl Iterator<Item = (i64, i64)> + '_ {
        let (i, _) = self.index(theta, v, omega);
        self.sensor_spans(i)
            .iter()
            .flat_map(|sp| (0..sp.len as i64).map(move |k| (sp.dc0 as i64 + k, sp.dr as i64)))
    }

    /// Checks (v, ω) for the chair at `pose` (x, y, θ in the grid's frame): the occupied cells
    /// of its virtual sensor, and the unseen ones in the scanners' blind zones beside the
    /// chair ([`BlindZones`]), each decided exactly (see [`crate::exact`]): the chair may not
    /// sweep where no scanner can look and none has looked. An unseen cell is decided against
    /// [`blind_side_shape`], so driving straight along unseen space is no approach. Cells outside the grid count as
    /// free: the grid is 7.5 m wide and no sensor reaches its edge.
    pub fn check(
        &self,
        grid: &GridView,
        pose: (f64, f64, f64),
        v: f64,
        omega: f64,
        scratch: &mut CheckScratch,
    ) -> Check {
        let (i, is) = self.index(pose.2, v, omega);
        let col = ((pose.0 - grid.origin_x) / self.res).floor() as i64;
        let row = ((pose.1 - grid.origin_y) / self.res).floor() as i64;
        self.sensed_cells(grid, i, (col, row), pose, &mut scratch.hits);
        let mut out = Check {
            clear: true,
            nearest_hit_m: f64::INFINITY,
            cells_hit: scratch.hits.len() as u32,
            blocked_unseen: false,
            stop: self.stops[is],
        };
        if scratch.hits.is_empty() {
            return out;
        }
        let (limits, reaction) = (&self.limits, self.cfg.reaction_time_s);
        let mut ready = [false; 2];
        // Nearest first: the first cell that blocks is the nearest one, and ends the check.
        scratch
            .hits
            .sort_unstable_by_key(|&(c, r, _)| (c - col).pow(2) + (r - row).pow(2));
        let h = self.res / 2.0;
        for &(c, r, unseen) in &scratch.hits {
            let (sweep, shape) = if unseen {
                (&mut scratch.blind_sweep, &self.blind_shape)
            } else {
                (&mut scratch.sweep, &self.footprint)
            };
            if !ready[unseen as usize] {
                sweep.prepare(limits, shape, reaction, pose, v, omega);
                ready[unseen as usize] = true;
            }
            let x = grid.origin_x + (c as f64 + 0.5) * self.res;
            let y = grid.origin_y + (r as f64 + 0.5) * self.res;
            if sweep.blocks(shape, h, x, y, self.cfg.margin_m) {
                (out.clear, out.blocked_unseen) = (false, unseen);
                out.nearest_hit_m =
                    (((c - col).pow(2) + (r - row).pow(2)) as f64).sqrt() * self.res;
                break;
            }
        }
        out
    }

    /// The occupied cells (absolute column, row) of sensor `i` for a chair at `pose` in cell
    /// (col, row), and the unseen ones in its blind zones.
    fn sensed_cells(
        &self,
        grid: &GridView,
        i: usize,
        (col, row): (i64, i64),
        pose: (f64, f64, f64),
        out: &mut Vec<(i64, i64, bool)>,
    ) {
        out.clear();
        let side = grid.side as i64;
        let (occupied, unseen) = (grid.occupied, grid.unseen);
        let (sin, cos) = pose.2.sin_cos();
        for sp in self.sensor_spans(i) {
            let r = row + sp.dr as i64;
            if r < 0 || r >= side {
                continue;
            }
            let c0 = (col + sp.dc0 as i64).max(0);
            let c1 = (col + sp.dc0 as i64 + sp.len as i64).min(side);
            if c0 >= c1 {
                continue;
            }
            let base = (r * side) as usize;
            for (k, &e) in grid.cells[base + c0 as usize..base + c1 as usize]
                .iter()
                .enumerate()
            {
                let c = c0 + k as i64;
                if e >= occupied {
                    out.push((c, r, false));
                } else if unseen == Some(e) {
                    // The cell's centre in the chair frame.
                    let x = grid.origin_x + (c as f64 + 0.5) * self.res - pose.0;
                    let y = grid.origin_y + (r as f64 + 0.5) * self.res - pose.1;
                    if self.views.blind(cos * x + sin * y, -sin * x + cos * y) {
                        out.push((c, r, true));
                    }
                }
            }
        }
    }
}

/// Where the scanners cannot look from where the chair stands: outside both fields of view
/// (the strips beside the chair, between the two 190° scanners). An unseen cell there is an
/// obstacle to the check — nothing may have been missed — while an unseen cell a scanner
/// looks at lies in the shadow of something it sees, or beyond its range, and is free as
/// it always was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlindZones {
    /// Per scanner: its position and heading in the chair frame, half its field of view.
    scanners: [(f64, f64, f64, f64); 2],
}

impl BlindZones {
    pub fn of(chair: &ChairConfig) -> Self {
        let view = |s: &rolland_chair::ScannerConfig| {
            (
                s.pose[0],
                s.pose[1],
                s.pose[2],
                s.fov_deg.to_radians() / 2.0,
            )
        };
        Self {
            scanners: [view(&chair.scanners.front), view(&chair.scanners.rear)],
        }
    }

    /// The front scanner's x in the chair frame.
    pub fn front_x(&self) -> f64 {
        self.scanners[0].0
    }

    /// Whether chair-frame point (x, y) is outside every scanner's field of view.
    pub fn blind(&self, x: f64, y: f64) -> bool {
        self.scanners.iter().all(|&(sx, sy, th, half)| {
            let a = normalize_angle((y - sy).atan2(x - sx) - th);
            a.abs() > half
        })
    }
}

/// What an unseen cell is decided against: the footprint with its widest sides drawn straight
/// forward to where the front scanner's view begins beside the chair. Driving straight, the
/// chair's tapered front then sweeps nothing beside it that this shape does not already
/// cover, so unseen space along its sides is no approach; a turn that swings a side into it
/// is.
fn blind_side_shape(f: &ConvexFootprint, views: &BlindZones) -> ConvexFootprint {
    let v = f.vertices();
    let (y0, y1) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[1]), b.max(p[1])));
    let x1 = v.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    // The front scanner's view reaches back past its own x by a little at the side's width.
    let x = views.front_x().min(x1);
    let mut points = v.to_vec();
    points.extend([[x, y0], [x, y1]]);
    // The hull of the footprint and two more points has an area whenever the footprint has.
    ConvexFootprint::hull(&points).unwrap_or_else(|_| f.clone())
}
