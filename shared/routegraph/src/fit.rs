//! Where and how the chair fits at a route's goal. The user chooses a place; the route set
//! gives its target a heading along the route's last segment, which in a small room or a door
//! can be one the chair cannot stand at (its 1.05 m length across a 1.9 m deep room, or 17°
//! off a 1 m door's axis): planning then finds no path for ever. So the goal keeps that
//! heading when the chair's outline has `FIT_M` of clearance there, and otherwise takes the
//! nearest heading at which it has, or failing that the one with the most clearance. A goal
//! the chair fits at no heading (short of a frontier, on a chord through a door's jamb) is
//! moved along the route — on toward its target first, then back toward the chair — to the
//! first point where it does.

use rolland_messages::{DistanceGrid, Pose2, RouteOption, MAX_ROUTE_POINTS};

/// Steps along the route when looking for a goal the chair fits at, m; how far at most.
const STEP_M: f64 = 0.1;
const SEARCH_M: f64 = 3.0;
/// A goal moved back stays this far from the chair, m.
const NEAR_CHAIR_M: f64 = 0.5;

/// Clearance of the chair's outline at its goal that counts as fitting, m.
pub const FIT_M: f64 = 0.10;
/// Headings tried, evenly round the circle.
const HEADINGS: usize = 24;
const MAX_OUTLINE: usize = 64;

/// The chair's outline (footprint corners and edge midpoints, base_link).
#[derive(Debug, Clone, Copy)]
pub struct Outline {
    points: [[f64; 2]; MAX_OUTLINE],
    count: usize,
}

impl Outline {
    /// From the footprint polygon (chair.toml `geometry.footprint`).
    pub fn new(footprint: &[[f64; 2]]) -> Self {
        let mut o = Self {
            points: [[0.0; 2]; MAX_OUTLINE],
            count: 0,
        };
        let n = footprint.len().min(MAX_OUTLINE / 2);
        for i in 0..n {
            let (a, b) = (footprint[i], footprint[(i + 1) % n]);
            o.points[o.count] = a;
            o.points[o.count + 1] = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            o.count += 2;
        }
        o
    }

    /// The outline's least clearance on `grid` with base_link at `at` heading `theta`.
    pub fn clearance(&self, grid: &DistanceGrid, at: [f64; 2], theta: f64) -> f64 {
        let (s, c) = theta.sin_cos();
        self.points[..self.count]
            .iter()
            .map(|p| {
                let (x, y) = (at[0] + c * p[0] - s * p[1], at[1] + s * p[0] + c * p[1]);
                grid.distance_at(x, y).unwrap_or(0.0)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The route's goal (`RouteOption::goal`) where and as the chair fits (the module's text).
    pub fn fitting_goal(&self, grid: &DistanceGrid, r: &RouteOption) -> Pose2 {
        let g = r.goal;
        let fit = |at: [f64; 2], arriving: f64| {
            let t = self.heading(grid, at, arriving);
            (self.clearance(grid, at, t) >= FIT_M).then(|| Pose2::new(at[0], at[1], t))
        };
        if let Some(p) = fit([g.x, g.y], g.theta) {
            return p;
        }
        let n = (r.point_count as usize).min(MAX_ROUTE_POINTS);
        let pts = &r.points[..n];
        let length = polyline_length(pts);
        let at_goal = arc_of(pts, [g.x, g.y]);
        let steps = (SEARCH_M / STEP_M) as usize;
        let forward = (1..=steps)
            .map(|k| at_goal + k as f64 * STEP_M)
            .take_while(|&s| s <= length);
        let back = (1..=steps)
            .map(|k| at_goal - k as f64 * STEP_M)
            .take_while(|&s| s >= NEAR_CHAIR_M);
        forward
            .chain(back)
            .find_map(|s| {
                let (at, heading) = point_at(pts, s);
                fit(at, heading)
            })
            .unwrap_or(Pose2::new(
                g.x,
                g.y,
                self.heading(grid, [g.x, g.y], g.theta),
            ))
    }

    /// The heading for a goal at `at` that arrives with `arriving` (see the module's text).
    pub fn heading(&self, grid: &DistanceGrid, at: [f64; 2], arriving: f64) -> f64 {
        if self.count == 0 || self.clearance(grid, at, arriving) >= FIT_M {
            return arriving;
        }
        let off = |t: f64| rolland_chair::normalize_angle(t - arriving).abs();
        let mut best = (arriving, f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..HEADINGS {
            let t = rolland_chair::normalize_angle(
                arriving + k as f64 * std::f64::consts::TAU / HEADINGS as f64,
            );
            let c = self.clearance(grid, at, t).min(FIT_M);
            // The most clearance up to FIT_M, then the nearest the arriving heading.
            if c > best.1 || (c == best.1 && off(t) < best.2) {
                best = (t, c, off(t));
            }
        }
        best.0
    }
}

fn leg(a: [f32; 2], b: [f32; 2]) -> f64 {
    ((b[0] - a[0]) as f64).hypot((b[1] - a[1]) as f64)
}

fn polyline_length(pts: &[[f32; 2]]) -> f64 {
    pts.windows(2).map(|w| leg(w[0], w[1])).sum()
}

/// How far along the polyline the point nearest `p` lies, m.
fn arc_of(pts: &[[f32; 2]], p: [f64; 2]) -> f64 {
    let (mut best, mut best_d, mut start) = (0.0, f64::INFINITY, 0.0);
    for w in pts.windows(2) {
        let (a, b) = (
            [w[0][0] as f64, w[0][1] as f64],
            [w[1][0] as f64, w[1][1] as f64],
        );
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let t = match len > 1e-9 {
            true => (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (len * len)).clamp(0.0, 1.0),
            false => 0.0,
        };
        let d = (a[0] + t * dx - p[0]).hypot(a[1] + t * dy - p[1]);
        if d < best_d {
            (best, best_d) = (start + t * len, d);
        }
        start += len;
    }
    best
}

/// The point `s` m along the polyline, and the heading of its leg there.
fn point_at(pts: &[[f32; 2]], s: f64) -> ([f64; 2], f64) {
    let mut left = s;
    for w in pts.windows(2) {
        let len = leg(w[0], w[1]);
        let (dx, dy) = ((w[1][0] - w[0][0]) as f64, (w[1][1] - w[0][1]) as f64);
        if left <= len || len <= 1e-9 {
            let f = if len > 1e-9 { left / len } else { 0.0 };
            return (
                [w[0][0] as f64 + f * dx, w[0][1] as f64 + f * dy],
                dy.atan2(dx),
            );
        }
        left -= len;
    }
    let last = pts.last().copied().unwrap_or([0.0, 0.0]);
    ([last[0] as f64, last[1] as f64], 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_messages::{Zeroable, GRID_SIDE};

    const FOOTPRINT: [[f64; 2]; 4] = [[0.84, -0.31], [0.84, 0.31], [-0.21, 0.31], [-0.21, -0.31]];

    /// A walled room `w` × `h` m at the grid's origin (2.5 cm cells).
    fn room(w: f64, h: f64) -> Box<DistanceGrid> {
        let mut g = DistanceGrid::boxed();
        (g.side, g.resolution) = (GRID_SIDE as u32, 0.025);
        for row in 0..GRID_SIDE {
            for col in 0..GRID_SIDE {
                let (x, y) = ((col as f64 + 0.5) * 0.025, (row as f64 + 0.5) * 0.025);
                let d = x.min(w - x).min(y).min(h - y).max(0.0);
                g.cells_mm[row * GRID_SIDE + col] = (d * 1000.0) as u16;
            }
        }
        g
    }

    #[test]
    fn a_goal_in_a_shallow_room_is_turned_to_fit_the_chair() {
        // 1.7 m deep: headed south (as it entered) the chair's front touches the wall.
        let g = room(3.5, 1.7);
        let o = Outline::new(&FOOTPRINT);
        let south = -std::f64::consts::FRAC_PI_2;
        assert!(o.clearance(&g, [1.5, 0.85], south) < FIT_M);
        let t = o.heading(&g, [1.5, 0.85], south);
        assert!(o.clearance(&g, [1.5, 0.85], t) >= FIT_M, "{t}");
        // The nearest heading that fits: turned toward the room's length, no further.
        let off = rolland_chair::normalize_angle(t - south).abs();
        assert!(
            off > 0.1 && off <= std::f64::consts::FRAC_PI_2,
            "{}°",
            t.to_degrees()
        );
        let nearer = rolland_chair::normalize_angle(t - (t - south).signum() * 0.26);
        assert!(
            o.clearance(&g, [1.5, 0.85], nearer) < FIT_M,
            "15° nearer must not fit"
        );
        // Negative control: where it fits as it arrives, the heading is kept exactly.
        let big = room(6.0, 6.0);
        assert_eq!(o.heading(&big, [3.0, 3.0], south), south);
    }

    #[test]
    fn a_goal_the_chair_fits_nowhere_at_moves_back_along_its_route() {
        let g = room(3.5, 1.7);
        let o = Outline::new(&FOOTPRINT);
        let mut r = RouteOption {
            point_count: 3,
            ..RouteOption::default()
        };
        r.points[..3].copy_from_slice(&[[0.3, 0.85], [1.5, 0.85], [3.3, 0.85]]);
        r.goal = Pose2::new(3.3, 0.85, 0.0);
        let p = o.fitting_goal(&g, &r);
        // Back along the route, the first point it fits at (here turned toward the room).
        assert!(
            (2.4..3.3).contains(&p.x) && (p.y - 0.85).abs() < 1e-6,
            "{p:?}"
        );
        assert!(o.clearance(&g, [p.x, p.y], p.theta) >= FIT_M);
        // Negative control: a goal it fits at stays where it is.
        r.goal = Pose2::new(1.5, 0.85, 0.0);
        assert_eq!(o.fitting_goal(&g, &r), r.goal);
    }
}
