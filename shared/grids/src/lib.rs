//! Exact Euclidean distance transforms in linear time (Felzenszwalb & Huttenlocher, "Distance
//! Transforms of Sampled Functions", 2012), with the index of the nearest occupied cell for
//! every cell — the generating points the Voronoi graph is built from (thesis §2.3.1).
//!
//! Written here rather than taken from a crate: it must run on a fixed 300 × 300 grid every
//! scan without allocating, and return nearest-cell indices, which the crates we found do not.
//! `cargo bench --bench distance_grid` times it against the version before it.

/// Reusable buffers for transforms of one grid size; no allocation after construction.
pub struct DistanceTransform {
    width: usize,
    height: usize,
    /// Squared distance to the nearest occupied cell, in cells² ([`INF`] if none exists).
    dist2: Vec<f32>,
    /// Index (row · width + col) of the nearest occupied cell; [`NO_CELL`] if none exists.
    nearest: Vec<u32>,
    /// Phase 1, row-major: the nearest occupied row above (then: nearest in the column).
    col_nearest_row: Vec<u32>,
    /// Phase 1 of the row at hand: the squared distance to its column-nearest cell.
    row_dist2: Vec<f32>,
    /// Phase 1 scratch: per column, the last occupied row seen.
    last_row: Vec<u32>,
    /// 1 / (2·d) for d = 0..=max(width, height).
    inv: Vec<f32>,
    /// Phase 2 scratch: the lower envelope of the row at hand.
    envelope: Vec<Parabola>,
}

/// No occupied cell anywhere.
pub const NO_CELL: u32 = u32::MAX;
/// The squared distance of a cell that has no occupied cell to be near.
pub const INF: f32 = 1e20;
const FAR: u32 = u32::MAX;

impl DistanceTransform {
    pub fn new(width: usize, height: usize) -> Self {
        let n = width.max(height);
        Self {
            width,
            height,
            dist2: vec![0.0; width * height],
            nearest: vec![NO_CELL; width * height],
            row_dist2: vec![0.0; width],
            col_nearest_row: vec![0; width * height],
            last_row: vec![FAR; width],
            inv: (0..=n)
                .map(|d| if d == 0 { 0.0 } else { 1.0 / (2.0 * d as f32) })
                .collect(),
            envelope: vec![Parabola::default(); n],
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }

    /// Squared distances (cells²) of the last [`DistanceTransform::compute`].
    pub fn dist2(&self) -> &[f32] {
        &self.dist2
    }

    /// Nearest occupied cell of every cell of the last transform ([`NO_CELL`] if none).
    pub fn nearest(&self) -> &[u32] {
        &self.nearest
    }

    /// Distance in cells at `(col, row)`.
    pub fn distance(&self, col: usize, row: usize) -> f32 {
        self.dist2[row * self.width + col].sqrt()
    }

    /// Computes the transform of the cells for which `occupied(index)` holds.
    ///
    /// Phase 1 finds each cell's nearest occupied cell in its column: a pass down the grid,
    /// then one up, a whole row at a time, so every access is contiguous and the inner loops
    /// are branch-free across a row. As soon as the upward pass has finished a row, phase 2 —
    /// the lower envelope of parabolas along that row — turns it into the row's distances, in
    /// place. Nothing is transposed and the column distances never leave a one-row buffer.
    pub fn compute(&mut self, occupied: impl Fn(usize) -> bool) {
        self.rows_above(occupied);
        self.last_row.fill(FAR);
        for y in (0..self.height).rev() {
            self.row_column_distances(y);
            self.row_envelope(y);
        }
    }

    /// Phase 1, downwards: for every cell, the nearest occupied row above it in its column.
    /// The inner loops are branch-free selects across a row.
    fn rows_above(&mut self, occupied: impl Fn(usize) -> bool) {
        let w = self.width;
        self.last_row.fill(FAR);
        for y in 0..self.height {
            let near = &mut self.col_nearest_row[y * w..(y + 1) * w];
            let row = y as u32;
            for (x, (n, last)) in near.iter_mut().zip(self.last_row.iter_mut()).enumerate() {
                *last = if occupied(y * w + x) { row } else { *last };
                *n = *last;
            }
        }
    }

    /// Phase 1, upwards, one row (rows are taken from the bottom): `last_row` holds the next
    /// occupied row below; the nearer of the two is the cell's column-nearest cell. FAR − y
    /// wraps to a distance larger than any real one, so a missing neighbour never wins.
    fn row_column_distances(&mut self, y: usize) {
        let w = self.width;
        let near = &mut self.col_nearest_row[y * w..(y + 1) * w];
        let y = y as u32;
        for ((n, g), next) in near
            .iter_mut()
            .zip(self.row_dist2.iter_mut())
            .zip(self.last_row.iter_mut())
        {
            let above = *n;
            *next = if above == y { y } else { *next };
            let da = if above == FAR { FAR } else { y - above };
            let db = next.wrapping_sub(y);
            let (d, row) = if da <= db { (da, above) } else { (db, *next) };
            *n = row;
            let df = (d as i32) as f32; // exact below FAR / 2; i32 → f32 is one instruction
            *g = if d >= FAR / 2 { INF } else { df * df };
        }
    }

    /// Phase 2 on row `y`: `dist2[q] = min_p (q − p)² + g²[p]` over the row's columns p, and
    /// the nearest cell is the column-nearest cell of the minimising p. Each parabola of the
    /// envelope fills its whole stretch of the row at once.
    fn row_envelope(&mut self, y: usize) {
        let w = self.width;
        let range = y * w..(y + 1) * w;
        let f = &self.row_dist2;
        let rows = &self.col_nearest_row[range.clone()];
        let dist2 = &mut self.dist2[range.clone()];
        let nearest = &mut self.nearest[range];
        let k = build_envelope(f, &mut self.envelope, &self.inv);
        let Some(k) = k else {
            dist2.fill(INF);
            nearest.fill(NO_CELL);
            return;
        };
        let mut start = 0usize;
        for j in 0..=k {
            // Parabola j holds the columns before the next one's start not taken by an
            // earlier one (q = start stays with j; below 0 takes no column).
            let b = self.envelope.get(j + 1).map_or(f32::INFINITY, |e| e.start);
            let end = if j == k || b >= w as f32 {
                w
            } else if b < 0.0 {
                start
            } else {
                (b as usize + 1).max(start)
            };
            let p = self.envelope[j].apex as usize;
            let (fp, cell) = (f[p], rows[p] * w as u32 + p as u32);
            let first = start as i32 - p as i32;
            for (i, d) in dist2[start..end].iter_mut().enumerate() {
                let dq = (first + i as i32) as f32;
                *d = dq * dq + fp;
            }
            nearest[start..end].fill(cell);
            start = end;
        }
    }
}

/// One parabola of a lower envelope: `(q − apex)² + f[apex]`, lowest from `start` on.
#[derive(Clone, Copy, Default)]
struct Parabola {
    apex: u32,
    /// `f[apex] + apex²`: the intersections need it, and so it is computed once.
    height: f32,
    start: f32,
}

/// The lower envelope of the parabolas `(q − p)² + f[p]` over the finite `f[p]`, in
/// `env[0..=k]`, each parabola lowest from its `start` to the next one's; `None` if every `f`
/// is infinite. Divisions are a table of reciprocals `1 / (2·(q − p))`.
fn build_envelope(f: &[f32], env: &mut [Parabola], inv: &[f32]) -> Option<usize> {
    let first = f.iter().position(|&x| x < INF * 0.5)?;
    let mut k = 0usize;
    env[0] = Parabola {
        apex: first as u32,
        // i32 → f32 is one instruction; usize → f32 is not.
        height: f[first] + ((first * first) as i32) as f32,
        start: f32::NEG_INFINITY,
    };
    for (q, &fq) in f.iter().enumerate().skip(first + 1) {
        if fq >= INF * 0.5 {
            continue;
        }
        let height = fq + ((q * q) as i32) as f32;
        let cut = |top: &Parabola| (height - top.height) * inv[q - top.apex as usize];
        let mut s = cut(&env[k]);
        // env[0] starts at −∞, so k never steps below 0.
        while s <= env[k].start {
            k -= 1;
            s = cut(&env[k]);
        }
        k += 1;
        env[k] = Parabola {
            apex: q as u32,
            height,
            start: s,
        };
    }
    Some(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn equals_brute_force_on_random_grids_nearest_cells_included() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
        for (w, h, density) in [
            (37, 23, 0.02),
            (64, 64, 0.2),
            (50, 30, 0.5),
            (1, 9, 0.3),
            (9, 1, 0.3),
        ] {
            let occ: Vec<bool> = (0..w * h).map(|_| rng.gen_bool(density)).collect();
            let mut dt = DistanceTransform::new(w, h);
            dt.compute(|i| occ[i]);
            let cells: Vec<usize> = (0..w * h).filter(|&i| occ[i]).collect();
            for i in 0..w * h {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let best = cells
                    .iter()
                    .map(|&c| ((c % w) as f32 - x).powi(2) + ((c / w) as f32 - y).powi(2))
                    .fold(f32::INFINITY, f32::min);
                if cells.is_empty() {
                    assert_eq!(dt.nearest()[i], NO_CELL);
                    continue;
                }
                assert!(
                    (dt.dist2()[i] - best).abs() < 1e-3,
                    "{w}×{h} cell {i}: {} vs {best}",
                    dt.dist2()[i]
                );
                // The nearest index is a nearest cell (ties may pick any of them).
                let n = dt.nearest()[i] as usize;
                assert!(occ[n], "nearest of {i} is not occupied");
                let dn = ((n % w) as f32 - x).powi(2) + ((n / w) as f32 - y).powi(2);
                assert!(
                    (dn - best).abs() < 1e-3,
                    "cell {i}: nearest {n} at {dn}, best {best}"
                );
            }
        }
    }

    #[test]
    fn an_empty_grid_has_no_nearest_cell() {
        let mut dt = DistanceTransform::new(5, 4);
        dt.compute(|_| false);
        assert!(dt.nearest().iter().all(|&n| n == NO_CELL));
    }
}
