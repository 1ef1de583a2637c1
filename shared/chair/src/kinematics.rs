use std::f64::consts::PI;

/// Wraps an angle into (−π, π].
pub fn normalize_angle(a: f64) -> f64 {
    let mut r = a.rem_euclid(2.0 * PI);
    if r > PI {
        r -= 2.0 * PI;
    }
    r
}

/// Integrates a differential drive turning about `base_link` for `dt` seconds at constant
/// `(v, ω)`: exact arc, not Euler, so long steps stay on the circle.
pub fn integrate_pose(x: f64, y: f64, theta: f64, v: f64, omega: f64, dt: f64) -> (f64, f64, f64) {
    let dth = omega * dt;
    if dth.abs() < 1e-9 {
        let (s, c) = (theta + dth / 2.0).sin_cos();
        (x + v * dt * c, y + v * dt * s, normalize_angle(theta + dth))
    } else {
        let r = v / omega;
        let th1 = theta + dth;
        (
            x + r * (th1.sin() - theta.sin()),
            y - r * (th1.cos() - theta.cos()),
            normalize_angle(th1),
        )
    }
}

/// Left and right wheel ground speeds for `(v, ω)` and axle width `b`.
pub fn wheel_speeds(v: f64, omega: f64, b: f64) -> (f64, f64) {
    (v - omega * b / 2.0, v + omega * b / 2.0)
}

/// Moves `current` towards `target` by at most `max_step`.
pub fn ramp_towards(current: f64, target: f64, max_step: f64) -> f64 {
    let d = target - current;
    if d.abs() <= max_step {
        target
    } else {
        current + max_step * d.signum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_half_open_interval() {
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(-PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_full_circle_returns_home() {
        let (mut x, mut y, mut th) = (1.0, 2.0, 0.3);
        for _ in 0..1000 {
            (x, y, th) = integrate_pose(x, y, th, 0.5, 2.0 * PI / 10.0, 0.01);
        }
        assert!((x - 1.0).abs() < 1e-9 && (y - 2.0).abs() < 1e-9, "{x} {y}");
        assert!((normalize_angle(th - 0.3)).abs() < 1e-9);
    }

    #[test]
    fn straight_line_and_turning_in_place() {
        let (x, y, _) = integrate_pose(0.0, 0.0, PI / 2.0, 1.0, 0.0, 2.0);
        assert!(x.abs() < 1e-12 && (y - 2.0).abs() < 1e-12);
        let (x, y, th) = integrate_pose(0.0, 0.0, 0.0, 0.0, 1.0, 1.0);
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12 && (th - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ramp_is_bounded() {
        assert_eq!(ramp_towards(0.0, 1.0, 0.1), 0.1);
        assert_eq!(ramp_towards(0.0, -1.0, 0.1), -0.1);
        assert_eq!(ramp_towards(0.95, 1.0, 0.1), 1.0);
    }
}
