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
    let sign = match dir {
        Direction::Forward => 1.0,
        Direction::Backward => -1.0,
    };
    let n1 = (space.l1_max / space.delta).floor() as usize;
    let n2 = (space.l2_max / space.delta).floor() as usize;
    let (cs, ss) = (start[2].cos(), start[2].sin());
    let (cg, sg) = (goal[2].cos(), goal[2].sin());
    (1..=n1).flat_map(move |i| {
        (1..=n2).map(move |j| {
            let (l1, l2) = (i as f64 * space.delta, j as f64 * space.delta);
            let cp0 = [start[0], start[1]];
            let cp3 = [goal[0], goal[1]];
            let cp1 = [cp0[0] + sign * l1 * cs, cp0[1] + sign * l1 * ss];
            let cp2 = [cp3[0] - sign * l2 * cg, cp3[1] - sign * l2 * sg];
            (l1, l2, CubicBezier::new(cp0, cp1, cp2, cp3))
        })
    })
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
