//! The first parameter λ at which the footprint, placed tangentially on a curve, touches an
//! occupied cell (thesis §4.2.3), on the distance grid: a circle around the whole footprint is
//! tested first; if the obstacles are nearer than that, contour points are tested in order,
//! skipping those that the clearance of an already tested point proves free. Both shortcuts
//! only skip what is provably free, so the result equals testing every contour point.

use crate::{CubicBezier, Direction};
use rolland_chair::plane::{point_in_polygon, segment_distance};

/// Distances to the nearest occupied cell on a grid.
pub trait DistanceField {
    /// Cell size, m.
    fn resolution(&self) -> f64;
    /// Distance from the centre of the cell containing (x, y) to the nearest occupied cell's
    /// centre, m; 0 if that cell is occupied or outside the grid. Cells outside the grid count
    /// as occupied, so the distance is at most the distance to the nearest cell outside it
    /// (the shortcuts rely on this).
    fn distance(&self, x: f64, y: f64) -> f64;
    /// A lower bound on the distance from (x, y) to every occupied cell taken as the square
    /// it is (the safety layer's view: the obstacle may lie anywhere in it), m. By default
    /// the worst case: (x, y) and the obstacle each up to half a cell diagonal from the
    /// centres `distance` measures between.
    fn square_distance(&self, x: f64, y: f64) -> f64 {
        self.distance(x, y) - self.resolution() * std::f64::consts::SQRT_2
    }
}

/// A distance field seen as its [`DistanceField::square_distance`]: a footprint that keeps a
/// clearance on it keeps it from the occupied cells' squares, as the safety layer measures.
/// It keeps the shortcuts' premise: between two points its value falls by at most their
/// distance plus a cell diagonal.
pub struct Squares<'a, F: DistanceField>(pub &'a F);

impl<F: DistanceField> DistanceField for Squares<'_, F> {
    fn resolution(&self) -> f64 {
        self.0.resolution()
    }
    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        self.0.square_distance(x, y)
    }
    fn square_distance(&self, x: f64, y: f64) -> f64 {
        self.0.square_distance(x, y)
    }
}

/// A distance field with every distance less `by`: a footprint free on it keeps `by` from
/// every occupied cell as the field measures it (on [`Squares`]: from the cells' squares —
/// the clearance the planner leaves for the safety layer).
pub struct Inflated<'a, F: DistanceField> {
    pub field: &'a F,
    pub by: f64,
}

impl<F: DistanceField> DistanceField for Inflated<'_, F> {
    fn resolution(&self) -> f64 {
        self.field.resolution()
    }
    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        self.field.distance(x, y) - self.by
    }
}

const COVER_CIRCLES: usize = 4;

/// The footprint outline, sampled in order, and its enclosing circle.
#[derive(Debug, Clone)]
pub struct ContourChecker {
    /// Contour points in the chair frame, in order along the outline.
    pub contour: Vec<[f64; 2]>,
    /// Distance along the outline from point 0, m (bounds the distance between points).
    arc: Vec<f64>,
    perimeter: f64,
    centre: [f64; 2],
    radius: f64,
    /// A circle inside the footprint: an obstacle in it is a collision without further test.
    inner_centre: [f64; 2],
    inner_radius: f64,
    /// Largest distance of a contour point from the reference point (bounds how far any
    /// contour point moves when the chair turns).
    reach: f64,
    /// Circles along the footprint's length that together cover it: centre, radius.
    cover: Vec<([f64; 2], f64)>,
}

/// Circles covering the footprint: it is cut into `n` slabs across its length, each covered by
/// the smallest circle about the slab's centre line point that holds the slab's part.
fn circle_cover(footprint: &[[f64; 2]], n: usize) -> Vec<([f64; 2], f64)> {
    let x0 = footprint.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    let x1 = footprint
        .iter()
        .map(|p| p[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let y0 = footprint.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    let y1 = footprint
        .iter()
        .map(|p| p[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let w = (x1 - x0) / n as f64;
    (0..n)
        .map(|k| {
            let (a, b) = (x0 + k as f64 * w, x0 + (k + 1) as f64 * w);
            let part = clip_slab(footprint, a, b);
            let centre = [(a + b) / 2.0, (y0 + y1) / 2.0];
            let r = part
                .iter()
                .map(|p| ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt())
                .fold(0.0, f64::max);
            (centre, r)
        })
        .collect()
}

/// The part of a polygon with a ≤ x ≤ b (Sutherland–Hodgman against the two lines).
fn clip_slab(poly: &[[f64; 2]], a: f64, b: f64) -> Vec<[f64; 2]> {
    let clip = |poly: &[[f64; 2]], inside: &dyn Fn([f64; 2]) -> bool, x: f64| {
        let mut out = Vec::new();
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            let cross = || {
                let t = (x - p[0]) / (q[0] - p[0]);
                [x, p[1] + t * (q[1] - p[1])]
            };
            match (inside(p), inside(q)) {
                (true, true) => out.push(q),
                (true, false) => out.push(cross()),
                (false, true) => {
                    out.push(cross());
                    out.push(q)
                }
                (false, false) => {}
            }
        }
        out
    };
    let left = clip(poly, &|p: [f64; 2]| p[0] >= a, a);
    clip(&left, &|p: [f64; 2]| p[0] <= b, b)
}

impl ContourChecker {
    /// `spacing`: at most the grid's cell size, so no occupied cell slips between points.
    pub fn new(footprint: &[[f64; 2]], spacing: f64) -> Self {
        let mut contour = Vec::new();
        let mut arc = Vec::new();
        let mut s = 0.0;
        for i in 0..footprint.len() {
            let [x0, y0] = footprint[i];
            let [x1, y1] = footprint[(i + 1) % footprint.len()];
            let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
            let n = (len / spacing).ceil().max(1.0) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                contour.push([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]);
                arc.push(s + t * len);
            }
            s += len;
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for [x, y] in footprint {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        let centre = [(x0 + x1) / 2.0, (y0 + y1) / 2.0];
        let radius = footprint
            .iter()
            .map(|[x, y]| ((x - centre[0]).powi(2) + (y - centre[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        // The inscribed circle about the box centre: its distance to the nearest edge (the
        // footprint is convex about that centre for every chair outline we know; if the centre
        // were outside, the radius is 0 and the test never fires).
        let inner_radius = if point_in_polygon(footprint, centre) {
            (0..footprint.len())
                .map(|i| {
                    segment_distance(centre, footprint[i], footprint[(i + 1) % footprint.len()])
                })
                .fold(f64::INFINITY, f64::min)
        } else {
            0.0
        };
        let reach = contour
            .iter()
            .map(|[x, y]| (x * x + y * y).sqrt())
            .fold(0.0, f64::max);
        Self {
            contour,
            arc,
            perimeter: s,
            centre,
            radius,
            inner_centre: centre,
            inner_radius,
            reach,
            cover: circle_cover(footprint, COVER_CIRCLES),
        }
    }

    /// The clearance of the circle cover at a pose, m: a lower bound of the footprint's own
    /// (by at most the circles' overhang, a few cm on this chair), from a handful of lookups.
    pub fn cover_clearance(
        &self,
        field: &impl DistanceField,
        x: f64,
        y: f64,
        c: f64,
        s: f64,
    ) -> f64 {
        self.cover
            .iter()
            .map(|&(p, r)| field.distance(x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]) - r)
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest distance of a contour point from the reference point, m.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// Radius of the circle enclosing the footprint, m.
    pub fn enclosing_radius(&self) -> f64 {
        self.radius
    }

    /// `None` if the footprint at the pose with heading (cos θ, sin θ) = `(c, s)` touches an
    /// occupied cell; otherwise a distance every contour point may move and still be free, m.
    /// Inscribed circle first (a sure hit), then the enclosing circle (a sure miss), then
    /// the contour with the skip rule.
    pub fn free_margin(
        &self,
        field: &impl DistanceField,
        x: f64,
        y: f64,
        c: f64,
        s: f64,
    ) -> Option<f64> {
        let slack = cell_slack(field);
        let world = |p: [f64; 2]| (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]);
        let (cx, cy) = world(self.centre);
        let dc = field.distance(cx, cy);
        if dc > self.radius + slack {
            return Some(dc - self.radius - slack);
        }
        if dc + slack < self.inner_radius {
            return None; // an occupied cell inside the footprint
        }
        let cover = self.cover_clearance(field, x, y, c, s) - slack;
        if cover > 0.0 {
            return Some(cover);
        }
        let n = self.contour.len();
        let mut margin = f64::INFINITY;
        let mut k = 0;
        while k < n {
            let (px, py) = world(self.contour[k]);
            let d = field.distance(px, py);
            if d <= 0.0 {
                return None;
            }
            let reach = d - slack;
            let mut j = k + 1;
            // Cover the following points while they keep at least half of this point's
            // clearance: the margin stays useful for skipping along the curve.
            while j < n && self.arc_between(k, j) < reach / 2.0 {
                j += 1;
            }
            margin = margin.min(reach - self.arc_between(k, j - 1));
            k = j.max(k + 1);
        }
        Some(margin.max(0.0))
    }

    /// The distance from the footprint's contour points to the nearest occupied cell, up to
    /// `cap`, m: `min(cap, the minimum over the contour points)`, exactly; points (and, by the
    /// enclosing circle, whole poses) that cannot lower it are skipped.
    pub fn clearance(
        &self,
        field: &impl DistanceField,
        x: f64,
        y: f64,
        c: f64,
        s: f64,
        cap: f64,
    ) -> f64 {
        let slack = cell_slack(field);
        let world = |p: [f64; 2]| (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]);
        let (cx, cy) = world(self.centre);
        if field.distance(cx, cy) - self.radius - slack >= cap {
            return cap;
        }
        let n = self.contour.len();
        let mut best = cap;
        let mut k = 0;
        while k < n {
            let (px, py) = world(self.contour[k]);
            let d = field.distance(px, py);
            best = best.min(d);
            if best <= 0.0 {
                return 0.0;
            }
            // Points j with d_k − |p_j − p_k| − slack ≥ best cannot be nearer than best (the
            // slack covers the cell-centre quantisation of the distances).
            let mut j = k + 1;
            while j < n && d - slack - self.arc_between(k, j) >= best {
                j += 1;
            }
            k = j.max(k + 1);
        }
        best
    }

    /// Whether the footprint at pose (x, y, θ) touches an occupied cell.
    pub fn collides(&self, field: &impl DistanceField, x: f64, y: f64, theta: f64) -> bool {
        let slack = cell_slack(field);
        let (s, c) = theta.sin_cos();
        let world = |p: [f64; 2]| (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]);
        let (cx, cy) = world(self.centre);
        let dc = field.distance(cx, cy);
        if dc > self.radius + slack {
            return false; // nothing within the enclosing circle
        }
        if dc + slack < self.inner_radius {
            return true;
        }
        let n = self.contour.len();
        let mut k = 0;
        while k < n {
            let (px, py) = world(self.contour[k]);
            let d = field.distance(px, py);
            if d <= 0.0 {
                return true;
            }
            // Points within d − slack of this one (bounded by the arc length) are free.
            let reach = d - slack;
            let mut j = k + 1;
            while j < n && reach > 0.0 && self.arc_between(k, j) < reach {
                j += 1;
            }
            k = j.max(k + 1);
        }
        false
    }

    fn arc_between(&self, k: usize, j: usize) -> f64 {
        let a = self.arc[j] - self.arc[k];
        a.min(self.perimeter - a)
    }

    /// The reference: every contour point's cell tested (and the inscribed circle, which
    /// belongs to what a collision is: an obstacle inside the footprint).
    pub fn collides_naive(&self, field: &impl DistanceField, x: f64, y: f64, theta: f64) -> bool {
        let (s, c) = theta.sin_cos();
        let world = |p: [f64; 2]| (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]);
        let slack = cell_slack(field);
        let (cx, cy) = world(self.inner_centre);
        field.distance(cx, cy) + slack < self.inner_radius
            || self.contour.iter().any(|&p| {
                let (px, py) = world(p);
                field.distance(px, py) <= 0.0
            })
    }
}

/// How far the distance between two points can differ from the distance between the centres
/// of their cells (half a cell diagonal each), m: what every test that reasons from cell
/// distances to points must allow for.
pub(crate) fn cell_slack(field: &impl DistanceField) -> f64 {
    field.resolution() * std::f64::consts::SQRT_2 + 1e-9
}

/// The heading (cos θ, sin θ) of the chair at λ: along the tangent forwards, against it
/// backwards; `None` where the tangent vanishes.
pub(crate) fn heading_on(curve: &CubicBezier, dir: Direction, l: f64) -> Option<(f64, f64)> {
    let t = curve.tangent(l);
    let n = (t[0] * t[0] + t[1] * t[1]).sqrt();
    if n < 1e-12 {
        return None;
    }
    let sign = match dir {
        Direction::Forward => 1.0,
        Direction::Backward => -1.0,
    };
    Some((sign * t[0] / n, sign * t[1] / n))
}

/// Whether the footprint placed tangentially at λ = i / samples, i = 0..=samples, is free
/// everywhere — the same answer as `first_collision(..).is_none()`, found faster: a pose is
/// only tested once the contour may have moved by more than the last tested pose's free
/// margin (the motion of any contour point between samples is bounded by the reference
/// point's displacement plus `reach` times the heading change).
pub fn curve_is_free(
    curve: &CubicBezier,
    dir: Direction,
    samples: usize,
    checker: &ContourChecker,
    field: &impl DistanceField,
) -> bool {
    let mut budget = -1.0; // test the first pose
    let mut prev: Option<([f64; 2], (f64, f64))> = None;
    for i in 0..=samples {
        let l = i as f64 / samples as f64;
        let p = curve.point(l);
        let Some(h) = heading_on(curve, dir, l).or(prev.map(|q| q.1)) else {
            return false; // a degenerate curve is not a path
        };
        if let Some((q, g)) = prev {
            let du = ((h.0 - g.0).powi(2) + (h.1 - g.1).powi(2)).sqrt();
            // Angle between unit vectors ≤ π/2 · chord.
            let moved = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
                + checker.reach * du * std::f64::consts::FRAC_PI_2;
            budget -= moved;
        }
        prev = Some((p, h));
        if budget <= 0.0 {
            match checker.free_margin(field, p[0], p[1], h.0, h.1) {
                None => return false,
                Some(m) => budget = m,
            }
        }
    }
    true
}

fn pose_on(curve: &CubicBezier, dir: Direction, l: f64) -> (f64, f64, f64) {
    let p = curve.point(l);
    let h = curve.heading(l);
    let th = match dir {
        Direction::Forward => h,
        Direction::Backward => h + std::f64::consts::PI,
    };
    (p[0], p[1], th)
}

/// The first sample index i (λ = i / samples) whose pose satisfies `hits`.
fn first_pose(
    curve: &CubicBezier,
    dir: Direction,
    samples: usize,
    hits: impl Fn(f64, f64, f64) -> bool,
) -> Option<usize> {
    (0..=samples).find(|&i| {
        let (x, y, th) = pose_on(curve, dir, i as f64 / samples as f64);
        hits(x, y, th)
    })
}

/// First of `samples + 1` parameters λ = i / samples at which the footprint touches an
/// obstacle, as its index; `None` if the curve is free.
pub fn first_collision(
    curve: &CubicBezier,
    dir: Direction,
    samples: usize,
    checker: &ContourChecker,
    field: &impl DistanceField,
) -> Option<usize> {
    first_pose(curve, dir, samples, |x, y, th| {
        checker.collides(field, x, y, th)
    })
}

/// The same without any shortcut.
pub fn first_collision_naive(
    curve: &CubicBezier,
    dir: Direction,
    samples: usize,
    checker: &ContourChecker,
    field: &impl DistanceField,
) -> Option<usize> {
    first_pose(curve, dir, samples, |x, y, th| {
        checker.collides_naive(field, x, y, th)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{candidate_curves, SearchSpace};
    use rand::{Rng, SeedableRng};

    struct Grid {
        res: f64,
        side: usize,
        dist: Vec<f64>,
    }

    impl DistanceField for Grid {
        fn resolution(&self) -> f64 {
            self.res
        }
        fn distance(&self, x: f64, y: f64) -> f64 {
            let (c, r) = ((x / self.res).floor(), (y / self.res).floor());
            if c < 0.0 || r < 0.0 || c >= self.side as f64 || r >= self.side as f64 {
                return 0.0;
            }
            let (ci, ri, last) = (c as usize, r as usize, self.side - 1);
            let border = (ci.min(ri).min(last - ci).min(last - ri) + 1) as f64 * self.res;
            self.dist[ri * self.side + ci].min(border)
        }
    }

    fn random_grid(seed: u64, density: f64) -> Grid {
        let side = 300;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let occ: Vec<bool> = (0..side * side)
            .map(|i| {
                let (c, r) = (i % side, i / side);
                // Keep the start free; obstacles elsewhere as small blobs.
                let near_start = (c as i64 - 40).abs() < 30 && (r as i64 - 150).abs() < 20;
                !near_start && rng.gen_bool(density)
            })
            .collect();
        let mut dt = rolland_grids::DistanceTransform::new(side, side);
        dt.compute(|i| occ[i]);
        Grid {
            res: 0.025,
            side,
            dist: dt
                .dist2()
                .iter()
                .map(|&d| (d as f64).sqrt() * 0.025)
                .collect(),
        }
    }

    fn footprint() -> Vec<[f64; 2]> {
        vec![
            [0.84, -0.20],
            [0.84, 0.20],
            [0.80, 0.26],
            [0.40, 0.31],
            [-0.18, 0.31],
            [-0.21, 0.27],
            [-0.21, -0.27],
            [-0.18, -0.31],
            [0.40, -0.31],
            [0.80, -0.26],
        ]
    }

    #[test]
    fn the_circle_cover_holds_the_footprint_and_overhangs_it_by_little() {
        let checker = ContourChecker::new(&footprint(), 0.0125);
        for p in &checker.contour {
            assert!(checker
                .cover
                .iter()
                .any(|(c, r)| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() <= r + 1e-9));
        }
        let widest = checker.cover.iter().map(|c| c.1).fold(0.0, f64::max);
        assert!(widest < 0.36, "{:?}", checker.cover);
    }

    #[test]
    fn the_pruned_clearance_is_the_minimum_over_all_contour_points() {
        let checker = ContourChecker::new(&footprint(), 0.0125);
        let g = random_grid(7, 0.003);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..500 {
            let (x, y, th) = (
                rng.gen_range(1.0..6.5),
                rng.gen_range(1.0..6.5),
                rng.gen_range(-3.2..3.2f64),
            );
            let (s, c) = th.sin_cos();
            let brute = checker
                .contour
                .iter()
                .map(|p| g.distance(x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(checker.clearance(&g, x, y, c, s, f64::INFINITY), brute);
            assert_eq!(checker.clearance(&g, x, y, c, s, 0.1), brute.min(0.1));
        }
    }

    #[test]
    fn the_fast_collision_parameter_equals_the_exhaustive_one_on_random_grids() {
        let checker = ContourChecker::new(&footprint(), 0.0125);
        let space = SearchSpace {
            l1_max: 3.0,
            l2_max: 3.0,
            delta: 0.4,
        };
        let (mut free, mut hit) = (0, 0);
        for (seed, density) in [(1, 0.0005), (2, 0.002), (3, 0.01)] {
            let g = random_grid(seed, density);
            for dir in [Direction::Forward, Direction::Backward] {
                let goal = match dir {
                    Direction::Forward => [5.5, 4.2, 0.6],
                    Direction::Backward => [0.4, 2.9, 0.3],
                };
                for (l1, l2, c) in candidate_curves([1.0, 3.75, 0.0], goal, dir, &space) {
                    let fast = first_collision(&c, dir, 100, &checker, &g);
                    let naive = first_collision_naive(&c, dir, 100, &checker, &g);
                    assert_eq!(fast, naive, "seed {seed} {dir:?} l1 {l1} l2 {l2}");
                    assert_eq!(
                        curve_is_free(&c, dir, 100, &checker, &g),
                        naive.is_none(),
                        "along-curve skipping: seed {seed} {dir:?} l1 {l1} l2 {l2}"
                    );
                    if fast.is_some() {
                        hit += 1
                    } else {
                        free += 1
                    }
                }
            }
        }
        assert!(
            hit > 20 && free > 20,
            "both outcomes exercised: {hit} hit, {free} free"
        );
    }
}
