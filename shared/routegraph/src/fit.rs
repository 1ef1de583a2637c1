//! The heading the chair fits best at a route's goal. The user chooses a place; the route set
//! gives its target a heading along the route's last segment, which in a small room or a door
//! can be one the chair cannot stand at (its 1.05 m length across a 1.9 m deep room, or 17°
//! off a 1 m door's axis): planning then finds no path for ever. So the goal keeps that
//! heading when the chair's outline has `FIT_M` of clearance there, and otherwise takes the
//! nearest heading at which it has, or failing that the one with the most clearance.

use rolland_messages::DistanceGrid;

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
}
