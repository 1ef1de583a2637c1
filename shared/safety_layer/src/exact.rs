//! The exact decision for the cells a virtual sensor found occupied: the braking manoeuvre of
//! the chair's actual pose and command, sampled every few millimetres, against each cell as
//! the square it is (the obstacle may lie anywhere in it).
//!
//! A cell **blocks** a command when the manoeuvre brings the footprint closer to it than
//! `min(margin, d₀)`, d₀ being the signed distance now (negative: the square overlaps the
//! footprint). So a cell further than the margin may be approached up to the margin, and a
//! cell already within it — the wall the chair was left against — may not be approached at
//! all, while every motion that takes the chair away from it stays free. The distance of a
//! point to the footprint swept between two samples is at most half their gap smaller than
//! at the samples, so the margin is widened by that half gap.

use crate::sweep::{braking_poses, movement_bound};
use rolland_chair::Limits;

/// A convex polygon, counter-clockwise, with its outward edge normals.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexFootprint {
    verts: Vec<[f64; 2]>,
    normals: Vec<[f64; 2]>,
    radius: f64,
}

impl ConvexFootprint {
    /// The convex hull of `points` (the safety layer's footprint: a concave outline is
    /// guarded by its hull, which contains it).
    pub fn hull(points: &[[f64; 2]]) -> Result<Self, String> {
        let mut p: Vec<[f64; 2]> = points.to_vec();
        if p.iter().any(|q| !(q[0].is_finite() && q[1].is_finite())) {
            return Err("footprint: not finite".into());
        }
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
            (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
        };
        // Andrew's monotone chain.
        let mut hull: Vec<[f64; 2]> = Vec::with_capacity(p.len() * 2);
        for pass in 0..2 {
            let start = hull.len();
            let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
                Box::new(p.iter())
            } else {
                Box::new(p.iter().rev())
            };
            for &q in iter {
                while hull.len() >= start + 2
                    && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 1e-12
                {
                    hull.pop();
                }
                hull.push(q);
            }
            hull.pop();
        }
        if hull.len() < 3 {
            return Err("footprint: needs three points that are not in a line".into());
        }
        let n = hull.len();
        let normals = (0..n)
            .map(|i| {
                let (a, b) = (hull[i], hull[(i + 1) % n]);
                let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                [(b[1] - a[1]) / len, -(b[0] - a[0]) / len]
            })
            .collect();
        let radius = hull.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
        Ok(Self {
            verts: hull,
            normals,
            radius,
        })
    }

    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.verts
    }

    /// Distance of the farthest vertex from `base_link`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

/// One edge of a polygon prepared for distance queries.
#[derive(Debug, Clone, Copy, Default)]
struct Edge {
    ax: f64,
    ay: f64,
    /// Unit direction and length.
    dx: f64,
    dy: f64,
    len: f64,
}

/// Signed distance from (x, y) to the convex polygon of `edges` (negative inside).
fn signed_distance(edges: &[Edge], x: f64, y: f64) -> f64 {
    let mut max_line = f64::NEG_INFINITY;
    let mut best2 = f64::INFINITY;
    for e in edges {
        let (rx, ry) = (x - e.ax, y - e.ay);
        // Outward normal of a counter-clockwise edge: (dy, −dx).
        let line = rx * e.dy - ry * e.dx;
        max_line = max_line.max(line);
        if line > 0.0 {
            let t = (rx * e.dx + ry * e.dy).clamp(0.0, e.len);
            let (px, py) = (rx - t * e.dx, ry - t * e.dy);
            best2 = best2.min(px * px + py * py);
        }
    }
    if max_line <= 0.0 {
        max_line
    } else {
        best2.sqrt()
    }
}

/// Quadrant of a direction, counter-clockwise from +x: the corner of an axis-aligned square
/// that lies furthest along it.
fn quadrant(nx: f64, ny: f64) -> usize {
    if nx > 0.0 && ny >= 0.0 {
        0
    } else if nx <= 0.0 && ny > 0.0 {
        1
    } else if nx < 0.0 && ny <= 0.0 {
        2
    } else {
        3
    }
}

/// The braking manoeuvre of one command from one pose, with the footprint at each sample
/// grown by a grid cell's square (Minkowski sum), computed when first needed. Reused from
/// check to check so that a cycle allocates nothing once warm.
#[derive(Debug, Default)]
pub struct ExactSweep {
    /// Samples in the grid frame.
    poses: Vec<(f64, f64, f64)>,
    /// Per sample: how far any footprint point may have moved since the first, m.
    reach: Vec<f64>,
    /// Largest gap between two samples, m.
    gap: f64,
    edges: Vec<Edge>,
    ready: Vec<bool>,
    corners: Vec<[f64; 2]>,
}

/// Sample spacing of the exact manoeuvre (at the footprint's farthest point), m.
pub(crate) const EXACT_STEP_M: f64 = 0.002;
/// Approaching a cell already within the margin by less than this counts as not approaching
/// it (rounding only).
const APPROACH_EPS_M: f64 = 1e-9;

impl ExactSweep {
    /// Buffers for the longest braking manoeuvre within `limits` (a stop from the fastest
    /// command): a sample is kept per [`EXACT_STEP_M`] the footprint's farthest point moves,
    /// so no check within the limits grows them.
    pub fn for_limits(limits: &Limits, footprint: &ConvexFootprint, reaction_s: f64) -> Self {
        let r = footprint.radius();
        let v = limits.v_max.max(limits.v_reverse_max);
        let stop_s = reaction_s
            + (v / limits.decel_max.max(1e-3)).max(limits.omega_max / limits.alpha_max.max(1e-3));
        let reach = (v + limits.omega_max * r) * stop_s;
        let n = ((reach / EXACT_STEP_M).ceil() as usize).min(1 << 20) + 3;
        let per = footprint.verts.len() + 4;
        Self {
            poses: Vec::with_capacity(n),
            reach: Vec::with_capacity(n),
            gap: 0.0,
            edges: Vec::with_capacity(n * per),
            ready: Vec::with_capacity(n),
            corners: Vec::with_capacity(2 * per),
        }
    }

    /// Samples the braking manoeuvre of (v, ω) from `pose` (grid frame).
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        limits: &Limits,
        footprint: &ConvexFootprint,
        reaction_s: f64,
        pose: (f64, f64, f64),
        v: f64,
        w: f64,
    ) {
        self.poses.clear();
        let r = footprint.radius();
        braking_poses(limits, reaction_s, v, w, EXACT_STEP_M, r, &mut self.poses);
        let (s, c) = pose.2.sin_cos();
        for p in self.poses.iter_mut() {
            *p = (
                pose.0 + c * p.0 - s * p.1,
                pose.1 + s * p.0 + c * p.1,
                pose.2 + p.2,
            );
        }
        self.reach.clear();
        self.gap = 0.0;
        let mut acc = 0.0;
        self.reach.push(0.0);
        for k in 1..self.poses.len() {
            let d = movement_bound(self.poses[k - 1], self.poses[k], r);
            self.gap = self.gap.max(d);
            acc += d;
            self.reach.push(acc);
        }
        let per = footprint.verts.len() + 4;
        self.edges.resize(self.poses.len() * per, Edge::default());
        self.ready.clear();
        self.ready.resize(self.poses.len(), false);
    }

    /// The footprint at sample `k` grown by a square of half side `h`.
    fn polygon(&mut self, footprint: &ConvexFootprint, h: f64, k: usize) -> &[Edge] {
        let per = footprint.verts.len() + 4;
        if !self.ready[k] {
            self.ready[k] = true;
            let (px, py, th) = self.poses[k];
            let (s, c) = th.sin_cos();
            let sq = [[h, h], [-h, h], [-h, -h], [h, -h]];
            let n = footprint.verts.len();
            let rot = |v: [f64; 2]| [c * v[0] - s * v[1], s * v[0] + c * v[1]];
            self.corners.clear();
            for i in 0..n {
                let [wx, wy] = rot(footprint.verts[i]);
                let prev = rot(footprint.normals[(i + n - 1) % n]);
                let next = rot(footprint.normals[i]);
                let (mut q, q_end) = (quadrant(prev[0], prev[1]), quadrant(next[0], next[1]));
                self.corners.push([px + wx + sq[q][0], py + wy + sq[q][1]]);
                while q != q_end {
                    q = (q + 1) % 4;
                    self.corners.push([px + wx + sq[q][0], py + wy + sq[q][1]]);
                }
            }
            // n + 4 corners (one per quadrant change of the normals); any slot left over
            // repeats the first edge, which changes no distance.
            let m = self.corners.len().min(per);
            for j in 0..per {
                let e = if j < m {
                    let (a, b) = (self.corners[j], self.corners[(j + 1) % m]);
                    let len = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-12);
                    Edge {
                        ax: a[0],
                        ay: a[1],
                        dx: (b[0] - a[0]) / len,
                        dy: (b[1] - a[1]) / len,
                        len,
                    }
                } else {
                    self.edges[k * per]
                };
                self.edges[k * per + j] = e;
            }
        }
        &self.edges[k * per..(k + 1) * per]
    }

    /// Whether the cell square centred at (x, y) with half side `h` blocks the manoeuvre (see
    /// the module), with `margin_m` the extra clearance asked for.
    pub(crate) fn blocks(
        &mut self,
        footprint: &ConvexFootprint,
        h: f64,
        x: f64,
        y: f64,
        margin_m: f64,
    ) -> bool {
        let d0 = signed_distance(self.polygon(footprint, h, 0), x, y);
        let limit = (margin_m + self.gap / 2.0).min(d0 - APPROACH_EPS_M);
        let mut k = 1;
        while k < self.poses.len() {
            let d = signed_distance(self.polygon(footprint, h, k), x, y);
            if d < limit {
                return true;
            }
            // No sample can come closer than d by more than it moves: skip those that cannot
            // reach the limit.
            let budget = self.reach[k] + (d - limit);
            k += 1 + self.reach[k + 1..].partition_point(|&r| r <= budget);
        }
        false
    }

    /// The chair's signed distance to the square at (x, y) now, m.
    pub fn distance_now(&mut self, footprint: &ConvexFootprint, h: f64, x: f64, y: f64) -> f64 {
        signed_distance(self.polygon(footprint, h, 0), x, y)
    }

    /// The smallest signed distance of the sampled manoeuvre to the square at (x, y), m.
    pub fn min_distance(&mut self, footprint: &ConvexFootprint, h: f64, x: f64, y: f64) -> f64 {
        (0..self.poses.len())
            .map(|k| signed_distance(self.polygon(footprint, h, k), x, y))
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest gap between two samples, m.
    pub fn gap(&self) -> f64 {
        self.gap
    }

    /// The sampled poses (grid frame).
    pub fn poses(&self) -> &[(f64, f64, f64)] {
        &self.poses
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_chair::ChairConfig;

    fn fp() -> ConvexFootprint {
        ConvexFootprint::hull(&ChairConfig::rolland3().geometry.footprint).unwrap()
    }

    #[test]
    fn the_hull_of_the_rolland_outline_is_the_outline_and_a_dent_is_filled() {
        let chair = ChairConfig::rolland3();
        assert_eq!(fp().vertices().len(), chair.geometry.footprint.len());
        let dented = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.2], [1.0, 1.0], [0.0, 1.0]];
        let h = ConvexFootprint::hull(&dented).unwrap();
        assert_eq!(h.vertices().len(), 4, "{:?}", h.vertices());
        assert!(ConvexFootprint::hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
    }

    #[test]
    fn signed_distance_to_a_square_grown_footprint_matches_geometry() {
        let f = fp();
        let mut s = ExactSweep::default();
        s.prepare(
            &ChairConfig::rolland3().limits,
            &f,
            0.1,
            (0.0, 0.0, 0.0),
            0.0,
            0.0,
        );
        let h = 0.0125;
        // Beside the left side (y = 0.31): a square centred 5 cm further is 5 − 1.25 cm away.
        assert!((s.distance_now(&f, h, 0.1, 0.36) - 0.0375).abs() < 1e-9);
        // Ahead of the front (x = 0.84).
        assert!((s.distance_now(&f, h, 0.94, 0.0) - 0.0875).abs() < 1e-9);
        // Diagonal off the corner (0.80, 0.26)-(0.84, 0.20) region: beyond the corner of the
        // grown polygon, the distance is to the square's corner.
        let d = s.distance_now(&f, h, 1.0, 1.0);
        let corner = (1.0f64 - h - 0.80).hypot(1.0 - h - 0.26);
        assert!(d <= corner + 1e-9 && d > 0.5, "{d} vs {corner}");
        // Inside: negative, by the depth to the nearest side plus h.
        assert!((s.distance_now(&f, h, 0.3, 0.0) - -(0.31 + h)).abs() < 1e-9);
        // Rotated by a quarter turn, the left side faces −x.
        s.prepare(
            &ChairConfig::rolland3().limits,
            &f,
            0.1,
            (0.0, 0.0, std::f64::consts::FRAC_PI_2),
            0.0,
            0.0,
        );
        assert!((s.distance_now(&f, h, -0.36, 0.1) - 0.0375).abs() < 1e-9);
    }

    #[test]
    fn backing_away_from_a_near_cell_is_free_and_driving_at_it_is_not() {
        let f = fp();
        let l = ChairConfig::rolland3().limits;
        let h = 0.0125;
        // A cell 5 mm beyond the front, within the 1 cm margin.
        let (x, y) = (0.84 + 0.005 + h, 0.0);
        let mut s = ExactSweep::default();
        s.prepare(&l, &f, 0.1, (0.0, 0.0, 0.0), -0.3, 0.0);
        assert!(!s.blocks(&f, h, x, y, 0.01), "backing away");
        s.prepare(&l, &f, 0.1, (0.0, 0.0, 0.0), 0.05, 0.0);
        assert!(s.blocks(&f, h, x, y, 0.01), "creeping at it");
        // A cell 30 cm ahead: slow is free (stops in 1 cm), fast is not.
        let (x, y) = (0.84 + 0.30 + h, 0.0);
        s.prepare(&l, &f, 0.1, (0.0, 0.0, 0.0), 0.1, 0.0);
        assert!(!s.blocks(&f, h, x, y, 0.01));
        s.prepare(&l, &f, 0.1, (0.0, 0.0, 0.0), 1.0, 0.0);
        assert!(s.blocks(&f, h, x, y, 0.01));
    }
}
