//! A copy of the distance transform as it was before the issue-11 rewrite (commit 3b566c3),
//! kept only so that `cargo bench --bench distance_grid` can time today's against it in the same run.
#![allow(dead_code)]

/// Reusable buffers for transforms of one grid size; no allocation after construction.
pub struct DistanceTransform {
    width: usize,
    height: usize,
    /// Squared distance to the nearest occupied cell, in cells².
    dist2: Vec<f32>,
    /// Index (row · width + col) of the nearest occupied cell; `u32::MAX` if none exists.
    nearest: Vec<u32>,
    col_nearest_row: Vec<u32>,
    /// Scratch: the column-major intermediate.
    transposed: Vec<f32>,
    /// 1 / (2·d) for d = 0..max(width, height).
    inv: Vec<f32>,
    d: Vec<f32>,
    arg: Vec<u32>,
    v: Vec<usize>,
    z: Vec<f32>,
}

/// No occupied cell anywhere.
pub const NO_CELL: u32 = u32::MAX;
const INF: f32 = 1e20;

impl DistanceTransform {
    pub fn new(width: usize, height: usize) -> Self {
        let n = width.max(height);
        Self {
            width,
            height,
            dist2: vec![0.0; width * height],
            nearest: vec![NO_CELL; width * height],
            col_nearest_row: vec![0; width * height],
            transposed: vec![0.0; width * height],
            inv: (0..=n)
                .map(|d| if d == 0 { 0.0 } else { 1.0 / (2.0 * d as f32) })
                .collect(),
            d: vec![0.0; 16 * n],
            arg: vec![0; 16 * n],
            v: vec![0; n],
            z: vec![0.0; n + 1],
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
    /// Phase 1 runs along the rows (contiguous): for a binary input the 1-D distance is two
    /// sweeps, no parabolas. Its result is stored transposed, so phase 2 — the lower envelope
    /// of parabolas along the columns — also reads contiguous memory.
    pub fn compute(&mut self, occupied: impl Fn(usize) -> bool) {
        let (w, h) = (self.width, self.height);
        const FAR: u32 = u32::MAX;
        let gt = &mut self.transposed; // g², column-major: [x · h + y]
        let near_col = &mut self.col_nearest_row; // nearest occupied column of each row, [y · w + x]
        for y in 0..h {
            let row = y * w;
            let mut last = FAR;
            for x in 0..w {
                if occupied(row + x) {
                    last = x as u32;
                }
                near_col[row + x] = last;
            }
            let mut next = FAR;
            for x in (0..w).rev() {
                let left = near_col[row + x];
                if left == x as u32 {
                    next = x as u32;
                }
                let dl = if left == FAR {
                    u32::MAX
                } else {
                    x as u32 - left
                };
                let dr = if next == FAR {
                    u32::MAX
                } else {
                    next - x as u32
                };
                let (d, c) = if dl <= dr { (dl, left) } else { (dr, next) };
                near_col[row + x] = c;
                gt[x * h + y] = if d == u32::MAX {
                    INF
                } else {
                    (d as f32) * (d as f32)
                };
            }
        }
        // Columns in blocks, so that the row-major results are written a cache line at a time.
        const BLOCK: usize = 16;
        let mut x0 = 0;
        while x0 < w {
            let bw = BLOCK.min(w - x0);
            for b in 0..bw {
                let x = x0 + b;
                lower_envelope(
                    &gt[x * h..x * h + h],
                    &mut self.d[b * h..(b + 1) * h],
                    &mut self.arg[b * h..(b + 1) * h],
                    &mut self.v,
                    &mut self.z,
                    &self.inv,
                );
            }
            for y in 0..h {
                let row = y * w;
                for b in 0..bw {
                    let x = x0 + b;
                    let d = self.d[b * h + y];
                    self.dist2[row + x] = d;
                    self.nearest[row + x] = if d >= INF * 0.5 {
                        NO_CELL
                    } else {
                        let ny = self.arg[b * h + y] as usize;
                        (ny * w) as u32 + near_col[ny * w + x]
                    };
                }
            }
            x0 += bw;
        }
    }
}

/// 1-D squared-distance transform: `d[q] = min_p (q − p)² + f[p]`, `arg[q]` the minimising p.
/// Parabolas whose apex is infinite (no occupied cell) are skipped; divisions are replaced by
/// a table of reciprocals `1 / (2·(q − p))`.
// `q` is both the index and the coordinate of the parabola: a range loop says so best.
#[allow(clippy::needless_range_loop)]
fn lower_envelope(
    f: &[f32],
    d: &mut [f32],
    arg: &mut [u32],
    v: &mut [usize],
    z: &mut [f32],
    inv: &[f32],
) {
    let n = f.len();
    let first = match f.iter().position(|&x| x < INF * 0.5) {
        Some(p) => p,
        None => {
            d[..n].fill(INF);
            arg[..n].fill(0);
            return;
        }
    };
    let cut = |q: usize, p: usize| ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) * inv[q - p];
    let mut k = 0usize;
    v[0] = first;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    for q in first + 1..n {
        if f[q] >= INF * 0.5 {
            continue;
        }
        let mut s = cut(q, v[k]);
        // z[0] is −∞, so k never steps below 0.
        while s <= z[k] {
            k -= 1;
            s = cut(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    k = 0;
    for q in 0..n {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f32 - p as f32;
        d[q] = dq * dq + f[p];
        arg[q] = p as u32;
    }
}
