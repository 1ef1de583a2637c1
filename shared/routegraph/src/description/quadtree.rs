//! A point quad-tree over the global route graph's places (A.4 §5.2: finding the relata
//! within c₂ of ego was the interpreter's most expensive step until a quad-tree did it).

/// A leaf holds at most this many points before it splits.
const BUCKET: usize = 8;
/// … unless its square is already this small (many points at one spot), m.
const MIN_SIDE_M: f64 = 0.05;

#[derive(Debug, Clone)]
enum Node {
    Leaf(Vec<usize>),
    /// Children by quadrant: bit 0 east of the centre, bit 1 north of it.
    Split(Box<[QuadTree; 4]>),
}

/// Points `0..n` (indices into the slice it was built from) in squares of their region.
#[derive(Debug, Clone)]
pub struct QuadTree {
    centre: [f64; 2],
    half: f64,
    node: Node,
}

impl QuadTree {
    /// The tree of `points` (non-finite points are left out).
    pub fn new(points: &[[f64; 2]]) -> Self {
        let finite: Vec<usize> = (0..points.len())
            .filter(|&i| points[i].iter().all(|v| v.is_finite()))
            .collect();
        let (lo, hi) = finite.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), &i| {
                let p = points[i];
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        let (centre, half) = match finite.is_empty() {
            true => ([0.0, 0.0], 1.0),
            false => (
                [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
                ((hi[0] - lo[0]).max(hi[1] - lo[1]) / 2.0).max(MIN_SIDE_M) * 1.001,
            ),
        };
        Self::build(points, finite, centre, half)
    }

    fn build(points: &[[f64; 2]], ids: Vec<usize>, centre: [f64; 2], half: f64) -> Self {
        if ids.len() <= BUCKET || half < MIN_SIDE_M {
            let node = Node::Leaf(ids);
            return Self { centre, half, node };
        }
        let mut parts: [Vec<usize>; 4] = Default::default();
        for i in ids {
            parts[quadrant(centre, points[i])].push(i);
        }
        let h = half / 2.0;
        let child = |q: usize, ids: Vec<usize>| {
            let dx = if q & 1 == 1 { h } else { -h };
            let dy = if q & 2 == 2 { h } else { -h };
            Self::build(points, ids, [centre[0] + dx, centre[1] + dy], h)
        };
        let [a, b, c, d] = parts;
        let node = Node::Split(Box::new([
            child(0, a),
            child(1, b),
            child(2, c),
            child(3, d),
        ]));
        Self { centre, half, node }
    }

    /// Appends to `out` the points of `points` (the slice the tree was built from) within
    /// `radius` of `at`.
    pub fn within(&self, points: &[[f64; 2]], at: [f64; 2], radius: f64, out: &mut Vec<usize>) {
        // The square's nearest point to `at` is farther than the radius: nothing inside.
        let dx = ((at[0] - self.centre[0]).abs() - self.half).max(0.0);
        let dy = ((at[1] - self.centre[1]).abs() - self.half).max(0.0);
        if dx * dx + dy * dy > radius * radius {
            return;
        }
        match &self.node {
            Node::Leaf(ids) => out.extend(ids.iter().copied().filter(|&i| {
                let p = points[i];
                (p[0] - at[0]).hypot(p[1] - at[1]) <= radius
            })),
            Node::Split(children) => {
                for c in children.iter() {
                    c.within(points, at, radius, out);
                }
            }
        }
    }
}

fn quadrant(centre: [f64; 2], p: [f64; 2]) -> usize {
    usize::from(p[0] >= centre[0]) | (usize::from(p[1] >= centre[1]) << 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute(points: &[[f64; 2]], at: [f64; 2], r: f64) -> Vec<usize> {
        (0..points.len())
            .filter(|&i| (points[i][0] - at[0]).hypot(points[i][1] - at[1]) <= r)
            .collect()
    }

    #[test]
    fn a_radius_query_finds_exactly_the_points_a_full_scan_finds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut points: Vec<[f64; 2]> = (0..2000)
            .map(|_| [rng.gen_range(0.0..44.0), rng.gen_range(0.0..32.0)])
            .collect();
        // Many points on one spot and a non-finite one must not break it.
        points.extend([[5.0, 5.0]; 40]);
        points.push([f64::NAN, 1.0]);
        let tree = QuadTree::new(&points);
        for _ in 0..200 {
            let at = [rng.gen_range(-5.0..50.0), rng.gen_range(-5.0..40.0)];
            let r = rng.gen_range(0.0..20.0);
            let mut got = Vec::new();
            tree.within(&points, at, r, &mut got);
            got.sort_unstable();
            assert_eq!(got, brute(&points, at, r), "at {at:?} r {r}");
        }
        let mut spot = Vec::new();
        tree.within(&points, [5.0, 5.0], 0.0, &mut spot);
        assert!(spot.len() >= 40, "{}", spot.len());
    }

    #[test]
    fn negative_control_a_tree_that_skips_a_quadrant_misses_points() {
        let points: Vec<[f64; 2]> = (0..100)
            .map(|i| [(i % 10) as f64, (i / 10) as f64])
            .collect();
        let mut tree = QuadTree::new(&points);
        if let Node::Split(c) = &mut tree.node {
            c[3] = QuadTree {
                node: Node::Leaf(Vec::new()),
                ..c[3].clone()
            };
        }
        let mut got = Vec::new();
        tree.within(&points, [4.5, 4.5], 10.0, &mut got);
        assert!(got.len() < brute(&points, [4.5, 4.5], 10.0).len());
    }
}
