//! The first parameter λ at which the footprint, placed tangentially on a curve, touches an
//! occupied cell (thesis §4.2.3), on the distance grid: a circle around the whole footprint is
//! tested first; if the obstacles are nearer than that, contour points are tested in order,
//! skipping those that the clearance of an already tested point proves free. Both shortcuts
//! only skip what is provably free, so the result equals testing every contour point.

use crate::{CubicBezier, Direction};

/// Distances to the nearest occupied cell on a grid.
pub trait DistanceField {
    /// Cell size, m.
    fn resolution(&self) -> f64;
    /// Distance from the centre of the cell containing (x, y) to the nearest occupied cell's
    /// centre, m; 0 if that cell is occupied or outside the grid. Cells outside the grid count
    /// as occupied, so the distance is at most the distance to the nearest cell outside it
    /// (the shortcuts rely on this).
    fn distance(&self, x: f64, y: f64) -> f64;
}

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
        Self {
            contour,
            arc,
            perimeter: s,
            centre,
            radius,
        }
    }

    /// Whether the footprint at pose (x, y, θ) touches an occupied cell.
    pub fn collides(&self, field: &impl DistanceField, x: f64, y: f64, theta: f64) -> bool {
        let slack = field.resolution() * std::f64::consts::SQRT_2 + 1e-9;
        let (s, c) = theta.sin_cos();
        let world = |p: [f64; 2]| (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]);
        let (cx, cy) = world(self.centre);
        if field.distance(cx, cy) > self.radius + slack {
            return false; // nothing within the enclosing circle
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

    /// The reference: every contour point's cell tested.
    pub fn collides_naive(&self, field: &impl DistanceField, x: f64, y: f64, theta: f64) -> bool {
        let (s, c) = theta.sin_cos();
        self.contour
            .iter()
            .any(|p| field.distance(x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]) <= 0.0)
    }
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
