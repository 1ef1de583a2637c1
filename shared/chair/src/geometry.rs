use serde::Deserialize;
use std::path::Path;

/// Why the chair file was refused (the one configuration error).
pub type ChairError = crate::ConfigError;

/// Speed and acceleration limits of the chair.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Forward speed limit, m/s.
    pub v_max: f64,
    /// Reverse speed limit (positive number), m/s.
    pub v_reverse_max: f64,
    /// Rotational speed limit, rad/s.
    pub omega_max: f64,
    /// Translational acceleration limit while driving, m/s².
    pub accel_max: f64,
    /// Braking deceleration of a stop, m/s².
    pub decel_max: f64,
    /// Rotational acceleration limit, rad/s².
    pub alpha_max: f64,
}

/// One laser scanner: mounting pose in `base_link` and its characteristics.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScannerConfig {
    /// `[x, y, θ]` in `base_link`, m and rad.
    pub pose: [f64; 3],
    pub fov_deg: f64,
    pub beams: usize,
    pub rate_hz: f64,
    pub range_max_m: f64,
    /// Standard deviation of the range noise, m.
    pub range_noise_m: f64,
    /// Phase of the scan clock, s (staggers front and rear scans).
    #[serde(default)]
    pub phase_s: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Footprint polygon in `base_link`, counter-clockwise, m.
    pub footprint: Vec<[f64; 2]>,
    /// Distance between the driven wheels, m.
    pub axle_width_m: f64,
    /// The user's eye point in `base_link` (x, y) and its height over the floor (z), m: where
    /// the gaze ray of the qualitative head joystick starts (thesis §3.2.2).
    #[serde(default = "default_eye")]
    pub eye: [f64; 3],
}

/// A seated adult's eyes: 0.25 m ahead of the rear axle, 1.2 m over the floor.
fn default_eye() -> [f64; 3] {
    [0.25, 0.0, 1.2]
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BaseConfig {
    /// `cmd/safe` older than this → the base brakes on its own.
    pub cmd_timeout_ms: f64,
    /// `supervisor/stop` older than this → the base brakes (a silent supervisor is a stop).
    pub stop_timeout_ms: f64,
    /// Relative standard deviation of each encoder's speed reading.
    pub encoder_noise: f64,
    /// Relative standard deviation of wheel slip (true speed vs commanded).
    pub slip: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scanners {
    pub front: ScannerConfig,
    pub rear: ScannerConfig,
}

/// The whole chair file (`rt_config/chair.toml`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ChairConfig {
    pub geometry: Geometry,
    pub limits: Limits,
    pub scanners: Scanners,
    pub base: BaseConfig,
}

impl ChairConfig {
    /// Parses and validates; `path` only names the source in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, ChairError> {
        let cfg: ChairConfig = toml::from_str(text).map_err(|e| ChairError::Parse {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate(path)?;
        Ok(cfg)
    }

    fn validate(&self, path: &str) -> Result<(), ChairError> {
        let bad = |field: &str, message: &str| ChairError::Invalid {
            path: path.to_string(),
            field: field.to_string(),
            message: message.to_string(),
        };
        let fp = &self.geometry.footprint;
        if !(3..=256).contains(&fp.len()) {
            return Err(bad("geometry.footprint", "needs 3 to 256 points"));
        }
        if fp
            .iter()
            .flatten()
            .any(|v| !(v.is_finite() && v.abs() <= 3.0))
        {
            return Err(bad(
                "geometry.footprint",
                "coordinates must be finite and within ±3 m",
            ));
        }
        if signed_area(&self.geometry.footprint) <= 0.0 {
            return Err(bad(
                "geometry.footprint",
                "must be counter-clockwise with positive area",
            ));
        }
        let [ex, ey, ez] = self.geometry.eye;
        if !(ex.abs() <= 3.0 && ey.abs() <= 3.0 && ez > 0.2 && ez <= 3.0) {
            return Err(bad(
                "geometry.eye",
                "x, y must be within ±3 m and the height within (0.2, 3] m",
            ));
        }
        // (0, upper]: upper bounds far beyond any powered chair, so that a typo (1e30 m/s)
        // is refused here instead of sizing the safety layer's table by it.
        let positive = [
            ("geometry.axle_width_m", self.geometry.axle_width_m, 3.0),
            ("limits.v_max", self.limits.v_max, 5.0),
            ("limits.v_reverse_max", self.limits.v_reverse_max, 5.0),
            ("limits.omega_max", self.limits.omega_max, 10.0),
            ("limits.accel_max", self.limits.accel_max, 20.0),
            ("limits.decel_max", self.limits.decel_max, 20.0),
            ("limits.alpha_max", self.limits.alpha_max, 50.0),
            ("base.cmd_timeout_ms", self.base.cmd_timeout_ms, 10_000.0),
            ("base.stop_timeout_ms", self.base.stop_timeout_ms, 10_000.0),
        ];
        for (field, v, upper) in positive {
            if !(v.is_finite() && v > 0.0 && v <= upper) {
                return Err(bad(field, &format!("must be within (0, {upper}] (is {v})")));
            }
        }
        for (field, v) in [
            ("base.encoder_noise", self.base.encoder_noise),
            ("base.slip", self.base.slip),
        ] {
            if !(v.is_finite() && (0.0..0.5).contains(&v)) {
                return Err(bad(field, "must be in [0, 0.5)"));
            }
        }
        for (name, s) in [
            ("front", &self.scanners.front),
            ("rear", &self.scanners.rear),
        ] {
            let f = |x: &str| format!("scanners.{name}.{x}");
            let [x, y, theta] = s.pose;
            if !(x.abs() <= 3.0 && y.abs() <= 3.0 && theta.abs() <= 7.0) {
                return Err(bad(&f("pose"), "x, y must be within ±3 m, θ within ±7 rad"));
            }
            if !(s.phase_s.is_finite() && (0.0..=1.0).contains(&s.phase_s)) {
                return Err(bad(&f("phase_s"), "must be within [0, 1] s"));
            }
            if !(s.fov_deg > 0.0 && s.fov_deg <= 360.0) {
                return Err(bad(&f("fov_deg"), "must be in (0, 360]"));
            }
            if s.beams < 2 || s.beams > rolland_max_beams() {
                return Err(bad(
                    &f("beams"),
                    &format!("must be in [2, {}]", rolland_max_beams()),
                ));
            }
            if !(s.rate_hz > 0.0 && s.rate_hz <= 100.0) {
                return Err(bad(&f("rate_hz"), "must be in (0, 100]"));
            }
            if !(s.range_max_m > 0.0 && s.range_max_m <= 200.0) {
                return Err(bad(&f("range_max_m"), "must be within (0, 200] m"));
            }
            if !(s.range_noise_m >= 0.0 && s.range_noise_m < 1.0) {
                return Err(bad(&f("range_noise_m"), "must be in [0, 1)"));
            }
        }
        Ok(())
    }

    /// Footprint length along x and width along y, m.
    pub fn footprint_extent(&self) -> (f64, f64) {
        let [x0, x1, y0, y1] = self.footprint_bounds();
        (x1 - x0, y1 - y0)
    }

    /// The footprint's bounding box in the chair frame: [x_min, x_max, y_min, y_max], m.
    pub fn footprint_bounds(&self) -> [f64; 4] {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for [x, y] in &self.geometry.footprint {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        [x0, x1, y0, y1]
    }

    /// Rolland III defaults (`rt_config/chair.toml`, embedded for tests and benches).
    pub fn rolland3() -> Self {
        // The embedded copy is checked by a unit test, so this cannot fail at run time.
        Self::from_toml(ROLLAND3_TOML, "rt_config/chair.toml").unwrap_or_else(|e| panic!("{e}"))
    }
}

/// The Rolland III chair file as shipped.
pub const ROLLAND3_TOML: &str = include_str!("../../../rt_config/chair.toml");

const fn rolland_max_beams() -> usize {
    528
}

fn signed_area(poly: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..poly.len() {
        let [x0, y0] = poly[i];
        let [x1, y1] = poly[(i + 1) % poly.len()];
        a += x0 * y1 - x1 * y0;
    }
    a / 2.0
}

/// Reads and validates a chair file, naming it in every error.
pub fn load_chair_file(path: &Path) -> Result<ChairConfig, ChairError> {
    let text = std::fs::read_to_string(path).map_err(|source| ChairError::Read {
        path: path.display().to_string(),
        source,
    })?;
    ChairConfig::from_toml(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_chair_file_is_valid_and_about_the_thesis_size() {
        let c = ChairConfig::rolland3();
        let (l, w) = c.footprint_extent();
        assert!((l - 1.05).abs() < 0.05, "length {l}");
        assert!((w - 0.62).abs() < 0.05, "width {w}");
        assert_eq!(c.scanners.front.beams, 528);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let text = ROLLAND3_TOML.replace("v_max = 1.5", "v_max = -1.0");
        let e = ChairConfig::from_toml(&text, "x/chair.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x/chair.toml") && e.contains("limits.v_max"),
            "{e}"
        );
        let text = ROLLAND3_TOML.replace("axle_width_m", "axle_widht_m");
        let e = ChairConfig::from_toml(&text, "x/chair.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x/chair.toml") && e.contains("axle_widht_m"),
            "{e}"
        );
    }

    #[test]
    fn clockwise_footprint_is_refused() {
        let mut c = ChairConfig::rolland3();
        c.geometry.footprint.reverse();
        assert!(c.validate("f").is_err());
    }
}
