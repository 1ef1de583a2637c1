use crate::CubicBezier;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Forward,
    Backward,
}

/// The basic search space of eq. 4.2: `l1, l2 ∈ (0, l_max]` in steps of `delta`.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpace {
    pub l1_max: f64,
    pub l2_max: f64,
    pub delta: f64,
}

impl Default for SearchSpace {
    fn default() -> Self {
        // Thesis Table 4.1: l1max = l2max = 4.5 m; the defaults 5 m and 75 mm.
        Self {
            l1_max: 5.0,
            l2_max: 5.0,
            delta: 0.075,
        }
    }
}

/// All candidate curves from `start` (x, y, θ) to `goal` (x, y, θ) moving in `dir`:
/// `cp1 = cp0 ± l1 (cos θs, sin θs)`, `cp2 = cp3 ∓ l2 (cos θg, sin θg)` (eq. 4.2; upper signs
/// forward). Yields `(l1, l2, curve)`.
pub fn candidate_curves(
    start: [f64; 3],
    goal: [f64; 3],
    dir: Direction,
    space: &SearchSpace,
) -> impl Iterator<Item = (f64, f64, CubicBezier)> + '_ {
    let n1 = (space.l1_max / space.delta).floor() as usize;
    let n2 = (space.l2_max / space.delta).floor() as usize;
    let ends = Ends::new(start, goal);
    (1..=n1).flat_map(move |i| {
        (1..=n2).map(move |j| {
            let (l1, l2) = (i as f64 * space.delta, j as f64 * space.delta);
            (l1, l2, ends.curve(dir, l1, l2, 0.0))
        })
    })
}

/// Start and goal of a search with their heading vectors, computed once per search so that
/// each of its thousands of curves is built without trigonometry.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ends {
    p0: [f64; 2],
    u0: [f64; 2],
    p3: [f64; 2],
    u3: [f64; 2],
}

impl Ends {
    pub(crate) fn new(start: [f64; 3], goal: [f64; 3]) -> Self {
        let (s0, c0) = start[2].sin_cos();
        let (s3, c3) = goal[2].sin_cos();
        Self {
            p0: [start[0], start[1]],
            u0: [c0, s0],
            p3: [goal[0], goal[1]],
            u3: [c3, s3],
        }
    }

    /// Eq. 4.2 for one (l1, l2), to the goal moved by `l3` along its left normal (A.5 eq. 7).
    pub(crate) fn curve(&self, dir: Direction, l1: f64, l2: f64, l3: f64) -> CubicBezier {
        let sign = match dir {
            Direction::Forward => 1.0,
            Direction::Backward => -1.0,
        };
        let (p0, u0, u3) = (self.p0, self.u0, self.u3);
        let p3 = [self.p3[0] - l3 * u3[1], self.p3[1] + l3 * u3[0]];
        let cp1 = [p0[0] + sign * l1 * u0[0], p0[1] + sign * l1 * u0[1]];
        let cp2 = [p3[0] - sign * l2 * u3[0], p3[1] - sign * l2 * u3[1]];
        CubicBezier::new(p0, cp1, cp2, p3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_space_has_about_4400_curves_that_leave_and_arrive_aligned() {
        let s = SearchSpace::default();
        let start = [0.0, 0.75, 0.0];
        let goal = [2.5, -1.0, -std::f64::consts::FRAC_PI_2];
        let curves: Vec<_> = candidate_curves(start, goal, Direction::Forward, &s).collect();
        assert_eq!(curves.len(), 66 * 66);
        for (_, _, c) in curves.iter().step_by(97) {
            assert!((c.heading(0.0) - 0.0).abs() < 1e-9);
            assert!((c.heading(1.0) + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        }
        // Backwards: the curve leaves against the chair's heading.
        let (_, _, b) = candidate_curves(start, [-2.0, 0.75, 0.0], Direction::Backward, &s)
            .next()
            .unwrap();
        assert!((b.heading(0.0).abs() - std::f64::consts::PI).abs() < 1e-9);
    }
}
