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

impl DistanceField for MillimetreGrid<'_> {
    fn resolution(&self) -> f64 {
        self.resolution
    }

    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        // Truncation is floor for the non-negative values kept (`floor` is a library call on
        // the baseline x86-64 target, and this is the planner's innermost operation).
        let c = (x - self.origin[0]) * self.inv_resolution;
        let r = (y - self.origin[1]) * self.inv_resolution;
        if !(c >= 0.0 && r >= 0.0 && c < self.width as f64 && r < self.height as f64) {
            return 0.0; // outside (or NaN): unknown ground counts as occupied
        }
        let (c, r) = (c as usize, r as usize);
        let d = self.cells[r * self.width + c] as f64 * 1e-3;
        // Beyond the grid's edge is occupied too: never further than the way out.
        let edge = c.min(r).min(self.width - 1 - c).min(self.height - 1 - r) + 1;
        d.min(edge as f64 * self.resolution)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(MillimetreGrid::new(&cells, 20, 10, [0.0, 0.0], f64::NAN).is_none());
    }
}
