//! The head interfaces of thesis §3.2 on a 3-DOF head orientation tracker (XSens MTx, Euler
//! angles, A.6 eq. 1): its calibration (A.6 §4.1), the quantitative head joystick (Alg. 3,
//! A.6 eq. 2–4, A.5 eq. 4), the tracker's health, and the qualitative head joystick's gaze
//! target (§3.2.2, A.5 §5.1: ray of view, iso-distance heading, dwell). Pure: the clock is passed in.
//!
//! Angles are radians. Pitch is positive with the head tilted forward (nose down: drive
//! forward), roll positive with the head tilted to the left (left ear down: turn left,
//! counter-clockwise), yaw free (looking around never moves the chair).

pub mod calibration;
pub mod gaze;
pub mod gesture;
pub mod head_joystick;
pub mod joystick;
pub mod tracker;

pub use calibration::{Calibration, CalibrationError, CalibrationPhase, Calibrator, Progress};
pub use head_joystick::{HeadJoystick, JoystickStatus, Timing};
pub use joystick::{Damper, JoystickParams, Transfer};
pub use tracker::{Reading, TrackerFault, TrackerMonitor, TrackerParams};

/// Degrees to radians, for parameters given in degrees.
pub fn deg(d: f64) -> f64 {
    d.to_radians()
}
