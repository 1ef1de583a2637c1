use rolland_chair::normalize_angle;

/// One scan as the map's users read it (localisation, door detection): the scanner's pose on
/// the chair (`base_link`: x, y, heading), its beams.
#[derive(Debug, Clone, Copy)]
pub struct ScanView<'a> {
    pub mount: [f64; 3],
    pub angle_min: f64,
    pub angle_increment: f64,
    pub range_max: f64,
    pub ranges: &'a [f32],
}

/// A static occupancy map of the world, row 0 at `origin_y`, column 0 at `origin_x`.
#[derive(Debug, Clone)]
pub struct OccupancyMap {
    pub width: usize,
    pub height: usize,
    pub resolution: f64,
    pub origin_x: f64,
    pub origin_y: f64,
    occupied: Vec<bool>,
    /// Euclidean distance from each cell centre to the nearest occupied cell centre, m.
    distance: Vec<f32>,
}

impl OccupancyMap {
    /// A map with every cell free; call [`OccupancyMap::finish`] after drawing into it.
    pub fn new(width: usize, height: usize, resolution: f64, origin_x: f64, origin_y: f64) -> Self {
        Self {
            width,
            height,
            resolution,
            origin_x,
            origin_y,
            occupied: vec![false; width * height],
            distance: Vec::new(),
        }
    }

    pub fn set_occupied(&mut self, col: usize, row: usize, occ: bool) {
        if col < self.width && row < self.height {
            self.occupied[row * self.width + col] = occ;
        }
    }

    /// Marks the axis-aligned rectangle `[x0, x1] × [y0, y1]` (m) occupied.
    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        self.set_rect(x0, y0, x1, y1, true);
    }

    /// Marks the rectangle free again (doors cut into walls).
    pub fn clear_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        self.set_rect(x0, y0, x1, y1, false);
    }

    fn set_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, occupied: bool) {
        let (c0, r0) = self.cell_of(x0.min(x1), y0.min(y1));
        let (c1, r1) = self.cell_of(x0.max(x1) - 1e-9, y0.max(y1) - 1e-9);
        for r in r0.max(0)..=r1.min(self.height as i64 - 1) {
            for c in c0.max(0)..=c1.min(self.width as i64 - 1) {
                self.occupied[r as usize * self.width + c as usize] = occupied;
            }
        }
    }

    /// Computes the distance transform; call once after the map is drawn.
    pub fn finish(mut self) -> Self {
        self.distance =
            distance_transform(&self.occupied, self.width, self.height, self.resolution);
        self
    }

    pub fn cell_of(&self, x: f64, y: f64) -> (i64, i64) {
        (
            ((x - self.origin_x) / self.resolution).floor() as i64,
            ((y - self.origin_y) / self.resolution).floor() as i64,
        )
    }

    /// Outside the map counts as occupied: the simulated chair cannot leave its world.
    pub fn is_occupied_cell(&self, col: i64, row: i64) -> bool {
        if col < 0 || row < 0 || col >= self.width as i64 || row >= self.height as i64 {
            return true;
        }
        self.occupied[row as usize * self.width + col as usize]
    }

    pub fn is_occupied(&self, x: f64, y: f64) -> bool {
        let (c, r) = self.cell_of(x, y);
        self.is_occupied_cell(c, r)
    }

    /// Distance from `(x, y)` to the nearest obstacle, m (0 inside or outside the map).
    pub fn distance_at(&self, x: f64, y: f64) -> f64 {
        let (c, r) = self.cell_of(x, y);
        if c < 0 || r < 0 || c >= self.width as i64 || r >= self.height as i64 {
            return 0.0;
        }
        self.distance
            .get(r as usize * self.width + c as usize)
            .copied()
            .unwrap_or(0.0) as f64
    }

    pub fn occupied_cells(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.occupied
            .iter()
            .enumerate()
            .filter(|(_, &o)| o)
            .map(|(i, _)| (i % self.width, i / self.width))
    }

    /// Range along a ray from `(x, y)` at `angle` to the first occupied cell, up to `max`
    /// (grid traversal after Amanatides & Woo: every cell the ray crosses is visited once).
    pub fn cast_ray(&self, x: f64, y: f64, angle: f64, max: f64) -> f64 {
        let (dx, dy) = (angle.cos(), angle.sin());
        let res = self.resolution;
        let gx = (x - self.origin_x) / res;
        let gy = (y - self.origin_y) / res;
        let (mut c, mut r) = (gx.floor() as i64, gy.floor() as i64);
        if self.is_occupied_cell(c, r) {
            return 0.0;
        }
        let (step_c, t_delta_c, mut t_max_c) = dda_axis(gx, c, dx);
        let (step_r, t_delta_r, mut t_max_r) = dda_axis(gy, r, dy);
        let max_cells = max / res;
        loop {
            let t = if t_max_c < t_max_r {
                let t = t_max_c;
                t_max_c += t_delta_c;
                c += step_c;
                t
            } else {
                let t = t_max_r;
                t_max_r += t_delta_r;
                r += step_r;
                t
            };
            if t >= max_cells {
                return max;
            }
            if self.is_occupied_cell(c, r) {
                return t * res;
            }
        }
    }

    /// Smallest distance between the footprint outline at `pose` and any obstacle, m.
    /// Zero means the footprint touches or overlaps an obstacle.
    pub fn footprint_clearance(&self, footprint: &Footprint, x: f64, y: f64, theta: f64) -> f64 {
        let (s, c) = theta.sin_cos();
        let mut min = f64::INFINITY;
        for &[px, py] in &footprint.outline_samples {
            let wx = x + c * px - s * py;
            let wy = y + s * px + c * py;
            let d = self.distance_at(wx, wy) - self.resolution * 0.5;
            min = min.min(d.max(0.0));
        }
        min
    }

    /// Whether the footprint at `pose` overlaps an obstacle: its outline is within half a cell
    /// of an occupied cell. (An obstacle wholly inside the outline cannot be reached without
    /// crossing the outline first, so the outline suffices for a moving chair.)
    pub fn footprint_collides(&self, footprint: &Footprint, x: f64, y: f64, theta: f64) -> bool {
        self.footprint_clearance(footprint, x, y, theta) <= 0.0
    }

    /// Whether an occupied cell's centre lies inside the footprint at `pose`: a chair placed
    /// there stands on the obstacle, though its outline may touch nothing (a table leg).
    pub fn obstacle_under(&self, footprint: &Footprint, x: f64, y: f64, theta: f64) -> bool {
        let (s, c) = theta.sin_cos();
        let world: Vec<[f64; 2]> = footprint
            .polygon
            .iter()
            .map(|&[px, py]| [x + c * px - s * py, y + s * px + c * py])
            .collect();
        let (lo, hi) = world.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        let ((c0, r0), (c1, r1)) = (self.cell_of(lo[0], lo[1]), self.cell_of(hi[0], hi[1]));
        let res = self.resolution;
        (r0..=r1).any(|r| {
            (c0..=c1).any(|col| {
                let centre = [
                    self.origin_x + (col as f64 + 0.5) * res,
                    self.origin_y + (r as f64 + 0.5) * res,
                ];
                self.is_occupied_cell(col, r)
                    && rolland_chair::plane::point_in_polygon(&world, centre)
            })
        })
    }

    /// The clearance of a chair placed at `pose`: as [`Self::footprint_clearance`], and zero
    /// when it would stand on an obstacle. For choosing and validating start poses.
    pub fn standing_clearance(&self, footprint: &Footprint, x: f64, y: f64, theta: f64) -> f64 {
        if self.obstacle_under(footprint, x, y, theta) {
            return 0.0;
        }
        self.footprint_clearance(footprint, x, y, theta)
    }

    /// A pose where the chair stands free, for validating scenario start poses.
    pub fn pose_is_free(&self, footprint: &Footprint, x: f64, y: f64, theta: f64) -> bool {
        self.standing_clearance(footprint, x, y, normalize_angle(theta)) > 0.0
    }
}

/// Grid-traversal set-up along one axis for a ray at grid coordinate `g` (in cell `cell`)
/// with direction component `d`: the cell step, the ray length per cell, and the ray length
/// to the first cell boundary (∞ when the ray runs parallel to this axis).
fn dda_axis(g: f64, cell: i64, d: f64) -> (i64, f64, f64) {
    let step = if d > 0.0 { 1 } else { -1 };
    if d == 0.0 {
        return (step, f64::INFINITY, f64::INFINITY);
    }
    let t_delta = (1.0 / d).abs();
    let to_boundary = if d > 0.0 {
        cell as f64 + 1.0 - g
    } else {
        g - cell as f64
    };
    (step, t_delta, to_boundary * t_delta)
}

/// The chair outline, sampled densely enough (≤ half a world cell) for collision checks.
#[derive(Debug, Clone)]
pub struct Footprint {
    pub polygon: Vec<[f64; 2]>,
    pub outline_samples: Vec<[f64; 2]>,
}

impl Footprint {
    pub fn new(polygon: &[[f64; 2]], spacing: f64) -> Self {
        let mut samples = Vec::new();
        for i in 0..polygon.len() {
            let [x0, y0] = polygon[i];
            let [x1, y1] = polygon[(i + 1) % polygon.len()];
            let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
            let n = (len / spacing).ceil().max(1.0) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                samples.push([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]);
            }
        }
        Self {
            polygon: polygon.to_vec(),
            outline_samples: samples,
        }
    }
}

/// Exact Euclidean distance from every cell to the nearest occupied one, in metres.
fn distance_transform(occ: &[bool], w: usize, h: usize, res: f64) -> Vec<f32> {
    let mut dt = rolland_grids::DistanceTransform::new(w, h);
    dt.compute(|i| occ[i]);
    dt.dist2()
        .iter()
        .map(|&d2| ((d2 as f64).sqrt() * res).min(f32::MAX as f64) as f32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_world() -> OccupancyMap {
        // 4 m × 4 m room with 5 cm walls.
        let mut m = OccupancyMap::new(160, 160, 0.025, 0.0, 0.0);
        m.fill_rect(0.0, 0.0, 4.0, 0.05);
        m.fill_rect(0.0, 3.95, 4.0, 4.0);
        m.fill_rect(0.0, 0.0, 0.05, 4.0);
        m.fill_rect(3.95, 0.0, 4.0, 4.0);
        m.finish()
    }

    #[test]
    fn rays_hit_the_walls_at_the_right_range() {
        let m = box_world();
        let r = m.cast_ray(2.0, 2.0, 0.0, 50.0);
        assert!((r - 1.95).abs() < 0.03, "{r}");
        let r = m.cast_ray(2.0, 2.0, std::f64::consts::PI, 50.0);
        assert!((r - 1.95).abs() < 0.03, "{r}");
        let r = m.cast_ray(2.0, 2.0, std::f64::consts::FRAC_PI_4, 50.0);
        assert!((r - 1.95 * 2f64.sqrt()).abs() < 0.05, "{r}");
        assert_eq!(m.cast_ray(2.0, 2.0, 0.0, 1.0), 1.0);
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let mut m = OccupancyMap::new(40, 30, 0.1, 0.0, 0.0);
        for (c, r) in [(3, 4), (20, 25), (39, 0), (10, 10)] {
            m.set_occupied(c, r, true);
        }
        let m = m.finish();
        for r in 0..30 {
            for c in 0..40 {
                let mut best = f64::INFINITY;
                for (oc, or) in m.occupied_cells() {
                    let d = (((c as f64 - oc as f64).powi(2) + (r as f64 - or as f64).powi(2))
                        .sqrt())
                        * 0.1;
                    best = best.min(d);
                }
                let got = m.distance_at(c as f64 * 0.1 + 0.05, r as f64 * 0.1 + 0.05);
                assert!((got - best).abs() < 1e-4, "({c},{r}) {got} vs {best}");
            }
        }
    }

    #[test]
    fn footprint_collides_only_when_touching() {
        let m = box_world();
        let fp = Footprint::new(
            &[[0.5, -0.3], [0.5, 0.3], [-0.5, 0.3], [-0.5, -0.3]],
            0.0125,
        );
        assert!(!m.footprint_collides(&fp, 2.0, 2.0, 0.0));
        let c = m.footprint_clearance(&fp, 2.0, 2.0, 0.0);
        assert!((c - 1.45).abs() < 0.04, "{c}");
        assert!(m.footprint_collides(&fp, 3.5, 2.0, 0.0));
        assert!(m.footprint_collides(&fp, 2.0, 3.7, 0.0));
    }

    #[test]
    fn a_chair_standing_on_a_table_leg_is_not_free_though_its_outline_touches_nothing() {
        let mut m = OccupancyMap::new(40, 40, 0.1, 0.0, 0.0);
        m.fill_rect(2.0, 2.0, 2.05, 2.05);
        let m = m.finish();
        let fp = Footprint::new(
            &[[0.5, -0.3], [0.5, 0.3], [-0.5, 0.3], [-0.5, -0.3]],
            0.0125,
        );
        assert!(
            !m.footprint_collides(&fp, 2.0, 2.0, 0.3),
            "the outline is clear"
        );
        assert!(m.obstacle_under(&fp, 2.0, 2.0, 0.3));
        assert!(!m.pose_is_free(&fp, 2.0, 2.0, 0.3));
        assert_eq!(m.standing_clearance(&fp, 2.0, 2.0, 0.3), 0.0);
        // The control: a metre away the chair stands free, with the same clearance either way.
        assert!(m.pose_is_free(&fp, 3.0, 3.0, 0.0));
        let c = m.standing_clearance(&fp, 3.0, 3.0, 0.0);
        assert_eq!(c, m.footprint_clearance(&fp, 3.0, 3.0, 0.0));
        assert!(c > 0.1, "{c}");
    }
}
