//! The likelihood field: per map cell the probability density of a beam ending there.

use rolland_world::OccupancyMap;

#[derive(Debug, Clone)]
pub struct LikelihoodField {
    width: usize,
    height: usize,
    resolution: f64,
    origin: [f64; 2],
    /// `exp(−d² / 2σ²)` per cell (0 off the map).
    hit: Vec<f32>,
    /// Cells a chair's centre can stand on (≥ `free_m` from walls): where random particles go.
    free: Vec<u32>,
}

impl LikelihoodField {
    /// The field of `map` for beams of deviation `sigma_m`; free floor ≥ `free_m` from walls.
    pub fn new(map: &OccupancyMap, sigma_m: f64, free_m: f64) -> Self {
        let (w, h, res) = (map.width, map.height, map.resolution);
        let centre = |i: usize| {
            let (c, r) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            (map.origin_x + c * res, map.origin_y + r * res)
        };
        let mut hit = Vec::with_capacity(w * h);
        let mut free = Vec::new();
        for i in 0..w * h {
            let (x, y) = centre(i);
            let d = map.distance_at(x, y);
            hit.push((-(d * d) / (2.0 * sigma_m * sigma_m)).exp() as f32);
            if d >= free_m {
                free.push(i as u32);
            }
        }
        Self {
            width: w,
            height: h,
            resolution: res,
            origin: [map.origin_x, map.origin_y],
            hit,
            free,
        }
    }

    /// `exp(−d² / 2σ²)` at (x, y); 0 off the map.
    #[inline]
    pub fn hit(&self, x: f64, y: f64) -> f32 {
        let c = ((x - self.origin[0]) / self.resolution).floor();
        let r = ((y - self.origin[1]) / self.resolution).floor();
        if c < 0.0 || r < 0.0 || c >= self.width as f64 || r >= self.height as f64 {
            return 0.0;
        }
        self.hit[r as usize * self.width + c as usize]
    }

    /// The free floor's cell count, and the centre of its `k`-th cell.
    pub fn free_cells(&self) -> usize {
        self.free.len()
    }
    pub fn free_cell(&self, k: usize) -> [f64; 2] {
        let i = self.free[k] as usize;
        let (c, r) = ((i % self.width) as f64 + 0.5, (i / self.width) as f64 + 0.5);
        [
            self.origin[0] + c * self.resolution,
            self.origin[1] + r * self.resolution,
        ]
    }
}
