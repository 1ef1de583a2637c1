/// A cubic Bezier curve `bc(λ) = a λ³ + b λ² + c λ + cp0`, λ ∈ [0, 1] (thesis eq. 4.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicBezier {
    pub cp: [[f64; 2]; 4],
    a: [f64; 2],
    b: [f64; 2],
    c: [f64; 2],
}

impl CubicBezier {
    pub fn new(cp0: [f64; 2], cp1: [f64; 2], cp2: [f64; 2], cp3: [f64; 2]) -> Self {
        let c = [3.0 * (cp1[0] - cp0[0]), 3.0 * (cp1[1] - cp0[1])];
        let b = [
            3.0 * (cp2[0] - cp1[0]) - c[0],
            3.0 * (cp2[1] - cp1[1]) - c[1],
        ];
        let a = [cp3[0] - cp0[0] - b[0] - c[0], cp3[1] - cp0[1] - b[1] - c[1]];
        Self {
            cp: [cp0, cp1, cp2, cp3],
            a,
            b,
            c,
        }
    }

    pub fn point(&self, l: f64) -> [f64; 2] {
        let p0 = self.cp[0];
        [
            ((self.a[0] * l + self.b[0]) * l + self.c[0]) * l + p0[0],
            ((self.a[1] * l + self.b[1]) * l + self.c[1]) * l + p0[1],
        ]
    }

    /// d bc / dλ.
    pub fn tangent(&self, l: f64) -> [f64; 2] {
        [
            (3.0 * self.a[0] * l + 2.0 * self.b[0]) * l + self.c[0],
            (3.0 * self.a[1] * l + 2.0 * self.b[1]) * l + self.c[1],
        ]
    }

    /// d² bc / dλ².
    pub fn second(&self, l: f64) -> [f64; 2] {
        [
            6.0 * self.a[0] * l + 2.0 * self.b[0],
            6.0 * self.a[1] * l + 2.0 * self.b[1],
        ]
    }

    /// Direction of travel along increasing λ, rad.
    pub fn heading(&self, l: f64) -> f64 {
        let t = self.tangent(l);
        t[1].atan2(t[0])
    }

    /// Signed curvature at λ, 1/m (counter-clockwise positive); infinite where the tangent vanishes.
    pub fn curvature(&self, l: f64) -> f64 {
        self.curvature_at(l, self.tangent(l))
    }

    /// The radius of curvature 1/|κ| at λ with the tangent there known: ∞ where |κ| ≤ 1e-9
    /// (straight), 0 where the tangent vanishes.
    #[inline]
    pub fn radius_at(&self, l: f64, t: [f64; 2]) -> f64 {
        let s = self.second(l);
        let m2 = t[0] * t[0] + t[1] * t[1];
        let n = m2 * m2.sqrt();
        if n < 1e-12 {
            return 0.0;
        }
        let cross = (t[0] * s[1] - t[1] * s[0]).abs();
        if cross <= 1e-9 * n {
            f64::INFINITY
        } else {
            n / cross
        }
    }

    /// [`CubicBezier::curvature`] with the tangent at λ already known.
    #[inline]
    pub fn curvature_at(&self, l: f64, t: [f64; 2]) -> f64 {
        let s = self.second(l);
        let m2 = t[0] * t[0] + t[1] * t[1];
        let n = m2 * m2.sqrt();
        if n < 1e-12 {
            return f64::INFINITY;
        }
        (t[0] * s[1] - t[1] * s[0]) / n
    }

    /// Whether the direction of travel turns back (a cusp: the tangent vanishes or reverses)
    /// between two of `n + 1` samples. A chair cannot follow that facing along the tangent.
    pub fn has_cusp(&self, n: usize) -> bool {
        let mut prev = self.tangent(0.0);
        if prev == [0.0, 0.0] {
            return true;
        }
        for i in 1..=n {
            let t = self.tangent(i as f64 / n as f64);
            if t[0] * prev[0] + t[1] * prev[1] <= 0.0 {
                return true;
            }
            prev = t;
        }
        false
    }

    /// Length by sampling `n` segments, m.
    pub fn length(&self, n: usize) -> f64 {
        let mut len = 0.0;
        let mut prev = self.point(0.0);
        for i in 1..=n {
            let p = self.point(i as f64 / n as f64);
            len += ((p[0] - prev[0]).powi(2) + (p[1] - prev[1]).powi(2)).sqrt();
            prev = p;
        }
        len
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve() -> CubicBezier {
        CubicBezier::new([0.0, 0.75], [1.5, 0.75], [2.5, 0.5], [2.5, -1.0])
    }

    #[test]
    fn end_points_and_end_tangents() {
        let c = curve();
        assert_eq!(c.point(0.0), [0.0, 0.75]);
        let p = c.point(1.0);
        assert!((p[0] - 2.5).abs() < 1e-12 && (p[1] + 1.0).abs() < 1e-12);
        // Tangents point along cp1 − cp0 and cp3 − cp2 (3× their length).
        assert_eq!(c.tangent(0.0), [4.5, 0.0]);
        let t1 = c.tangent(1.0);
        assert!((t1[0]).abs() < 1e-12 && (t1[1] + 4.5).abs() < 1e-12);
        assert!((c.heading(1.0) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn curvature_is_continuous_away_from_the_cusp_case() {
        let c = curve();
        let mut prev = c.curvature(0.0);
        for i in 1..=1000 {
            let k = c.curvature(i as f64 / 1000.0);
            assert!(k.is_finite());
            assert!((k - prev).abs() < 0.05, "jump at {i}: {prev} → {k}");
            prev = k;
        }
        // The cusp: coinciding inner control points on a line back and forth.
        let cusp = CubicBezier::new([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]);
        assert!(cusp.curvature(0.5).is_infinite() || cusp.curvature(0.5).abs() > 1e6);
        assert!(cusp.has_cusp(100) && !c.has_cusp(100));
        // Forwards on a line, then back along it past the start.
        let back = CubicBezier::new([2.0, 0.0], [2.15, 0.0], [0.35, 0.0], [0.5, 0.0]);
        assert!(back.has_cusp(100));
    }

    #[test]
    fn a_straight_curve_has_zero_curvature_and_its_length() {
        let c = CubicBezier::new([0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]);
        assert!(c.curvature(0.3).abs() < 1e-12);
        assert!((c.length(100) - 3.0).abs() < 1e-9);
    }
}
