//! The chair itself: geometry, differential-drive kinematics, speed and acceleration limits,
//! and the base watchdog rule shared by the simulator and the real `base` driver.
//!
//! Rolland III (a Meyra Champ 1.594) turns about the midpoint of its driven rear axle, which is
//! `base_link` (thesis §4.1). The thesis gives no exact outline, only a contour of about
//! 1.05 m × 0.62 m; the defaults in `rt_config/chair.toml` are stated assumptions.

mod config;
mod geometry;
mod kinematics;
pub mod plane;
mod stop;
mod watchdog;

pub use config::ConfigError;
pub use geometry::{load_chair_file, ChairConfig, ChairError, Limits, ScannerConfig};
pub use kinematics::{integrate_pose, normalize_angle, ramp_towards, wheel_speeds};
pub use stop::{StopModel, DRIVES_PC_TIMEOUT_MS, QUICK_STOP_OUT_M};
pub use watchdog::{BaseCommand, BaseWatchdog};
