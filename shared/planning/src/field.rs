//! The distance grid as the mapping publishes it (`grid/distance`: millimetres per cell) seen
//! as a [`DistanceField`] without copying it.

use crate::DistanceField;

pub struct MillimetreGrid<'a> {
    cells: &'a [u16],
    width: usize,
    height: usize,
    origin: [f64; 2],
    resolution: f64,
    inv_resolution: f64,
}

impl<'a> MillimetreGrid<'a> {
    /// `cells[row · width + col]`: distance of cell (col, row) to the nearest occupied cell,
    /// mm. `None` if the geometry does not describe the cells.
    pub fn new(
        cells: &'a [u16],
        width: usize,
        height: usize,
        origin: [f64; 2],
        resolution: f64,
    ) -> Option<Self> {
        let ok = width > 0
            && height > 0
            && cells.len() == width * height
            && resolution.is_finite()
            && resolution > 0.0
            && origin.iter().all(|v| v.is_finite());
        ok.then_some(Self {
            cells,
            width,
            height,
            origin,
            resolution,
            inv_resolution: 1.0 / resolution,
        })
    }
}

impl MillimetreGrid<'_> {
    /// The cell (x, y) lies in: its distance (never further than the way out of the grid,
    /// beyond whose edge is occupied too) and the offset of (x, y) from its centre, in cells.
    /// `None` outside (or NaN). Truncation is floor for the non-negative values kept (`floor`
    /// is a library call on the baseline x86-64 target, and this is the planner's innermost
    /// operation).
    #[inline]
    fn cell(&self, x: f64, y: f64) -> Option<(f64, f64, f64)> {
        let c = (x - self.origin[0]) * self.inv_resolution;
        let r = (y - self.origin[1]) * self.inv_resolution;
        if !(c >= 0.0 && r >= 0.0 && c < self.width as f64 && r < self.height as f64) {
            return None;
        }
        let (ci, ri) = (c as usize, r as usize);
        let d = self.cells[ri * self.width + ci] as f64 * 1e-3;
        let edge = ci
            .min(ri)
            .min(self.width - 1 - ci)
            .min(self.height - 1 - ri)
            + 1;
        let offset = (c - ci as f64 - 0.5, r - ri as f64 - 0.5);
        Some((d.min(edge as f64 * self.resolution), offset.0, offset.1))
    }
}

impl DistanceField for MillimetreGrid<'_> {
    fn resolution(&self) -> f64 {
        self.resolution
    }

    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        // Outside (or NaN): unknown ground counts as occupied.
        self.cell(x, y).map_or(0.0, |(d, _, _)| d)
    }

    /// The cell-centre distance less how far (x, y) is from its cell's centre (exact) and
    /// half a cell diagonal (the obstacle anywhere in its square).
    #[inline]
    fn square_distance(&self, x: f64, y: f64) -> f64 {
        let half_diagonal = self.resolution * std::f64::consts::FRAC_1_SQRT_2;
        match self.cell(x, y) {
            None => -2.0 * half_diagonal, // outside (or NaN): occupied
            Some((d, fc, fr)) => d - (fc * fc + fr * fr).sqrt() * self.resolution - half_diagonal,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance from (x, y) to the square of cell (col, row).
    fn to_square(g: &MillimetreGrid, x: f64, y: f64, col: usize, row: usize) -> f64 {
        let x0 = g.origin[0] + col as f64 * g.resolution;
        let y0 = g.origin[1] + row as f64 * g.resolution;
        let dx = (x0 - x).max(x - x0 - g.resolution).max(0.0);
        let dy = (y0 - y).max(y - y0 - g.resolution).max(0.0);
        dx.hypot(dy)
    }

    #[test]
    fn square_distance_never_exceeds_the_distance_to_an_occupied_square() {
        // The grid as mapping makes it: exact cell-centre distances to the occupied cells.
        let (w, h, res) = (40usize, 30usize, 0.025);
        let occupied = [(12usize, 9usize), (13, 9), (30, 20), (5, 25)];
        let mut cells = vec![0u16; w * h];
        for r in 0..h {
            for c in 0..w {
                let d = occupied
                    .iter()
                    .map(|&(oc, or)| (c as f64 - oc as f64).hypot(r as f64 - or as f64) * res)
                    .fold(f64::INFINITY, f64::min);
                cells[r * w + c] = (d * 1e3).floor() as u16;
            }
        }
        let g = MillimetreGrid::new(&cells, w, h, [0.3, -0.2], res).unwrap();
        let (mut overstated, mut worst_gain) = (0, 0.0f64);
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20_000 {
            let x = 0.3 + next() * w as f64 * res;
            let y = -0.2 + next() * h as f64 * res;
            let truth = occupied
                .iter()
                .map(|&(c, r)| to_square(&g, x, y, c, r))
                .fold(f64::INFINITY, f64::min);
            let bound = g.square_distance(x, y);
            assert!(bound <= truth + 1e-9, "({x}, {y}): {bound} > {truth}");
            worst_gain = worst_gain.max(bound - (g.distance(x, y) - res * 2f64.sqrt()));
            // Negative control: the cell-centre distance overstates it.
            overstated += usize::from(g.distance(x, y) > truth + 1e-3);
        }
        assert!(overstated > 1000, "{overstated}");
        // And it is tighter than the worst case: up to half a cell diagonal.
        assert!(
            worst_gain > 0.5 * res * std::f64::consts::FRAC_1_SQRT_2,
            "{worst_gain}"
        );
    }

    #[test]
    fn cells_are_looked_up_where_they_lie_and_outside_is_occupied() {
        let mut cells = vec![1000u16; 20 * 10];
        cells[3 * 20 + 5] = 40;
        let g = MillimetreGrid::new(&cells, 20, 10, [-1.0, 2.0], 0.1).unwrap();
        assert_eq!(g.distance(-1.0 + 0.55, 2.0 + 0.35), 0.04);
        assert_eq!(g.distance(-1.05, 2.5), 0.0);
        assert_eq!(g.distance(f64::NAN, 2.5), 0.0);
        // One cell in from the edge: at most 0.1 m to the outside.
        assert!((g.distance(-0.95, 2.5) - 0.1).abs() < 1e-12);
        assert!(MillimetreGrid::new(&cells, 20, 11, [0.0, 0.0], 0.1).is_none());
        assert!(g.square_distance(f64::NAN, 2.5) < 0.0);
        assert!(g.square_distance(f64::INFINITY, 2.5) < 0.0);
        assert!(MillimetreGrid::new(&cells, 20, 10, [0.0, 0.0], f64::NAN).is_none());
    }
}
