//! Head gestures for choosing without hands: the head joystick's calibration and tracker
//! health, a nod facing a direction (thesis §3.2.2, as planned there), and the head tilted
//! back, which stops. Shared by the gaze input and the route choice.

use rolland_chair::normalize_angle;
use rolland_head::gesture::{Direction, NodDetector, NodParams};
use rolland_head::{HeadJoystick, JoystickStatus};
use rolland_messages::{HeadOrientation, Odometry};

/// What the head did this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gesture {
    /// A nod facing this direction (relative to the chair).
    Nod(Direction),
    /// Tilted back beyond the cancel share (every cycle it stays there).
    TiltBack,
}

/// The head's posture relative to the chair, while the joystick drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadView {
    /// Yaw relative to the chair's heading, left positive, rad.
    pub yaw: f64,
    /// The pitch's share of its calibrated range (forward positive).
    pub pitch_share: f64,
}

pub struct HeadGestures {
    pub(crate) joystick: HeadJoystick,
    nod: NodDetector,
    cancel_pitch_share: f64,
    /// Tracker yaw minus the chair's odometry heading while the user looked ahead at rest
    /// (the thesis's "sync"): taken each time the joystick is armed.
    yaw_offset: Option<f64>,
}

impl HeadGestures {
    pub fn new(joystick: HeadJoystick, nod: NodParams, cancel_pitch_share: f64) -> Self {
        Self {
            joystick,
            nod: NodDetector::new(nod),
            cancel_pitch_share,
            yaw_offset: None,
        }
    }

    pub fn calibrate(&mut self) {
        self.joystick.calibrate();
    }

    /// One reading: the joystick's status, the head's view (`None` unless it drives and the
    /// chair's heading is known) and the gesture made, if any.
    pub fn step(
        &mut self,
        now_ns: u64,
        head: Option<&HeadOrientation>,
        odom: Option<&Odometry>,
    ) -> (JoystickStatus, Option<HeadView>, Option<Gesture>) {
        let (_, status) = self.joystick.step(now_ns, head.map(crate::reading));
        let heading = odom.map(|o| o.pose.theta).filter(|t| t.is_finite());
        let (Some(h), Some(heading), JoystickStatus::Driving) = (head, heading, status) else {
            self.yaw_offset = None;
            return (status, None, None);
        };
        let offset = *self.yaw_offset.get_or_insert(h.yaw - heading);
        let view = HeadView {
            yaw: normalize_angle(h.yaw - offset - heading),
            pitch_share: self.joystick.pitch_share(h.pitch),
        };
        if view.pitch_share < -self.cancel_pitch_share {
            return (status, Some(view), Some(Gesture::TiltBack));
        }
        let nod = self.nod.step(now_ns, view.pitch_share, view.yaw);
        let gesture = nod.and_then(Direction::of_yaw).map(Gesture::Nod);
        (status, Some(view), gesture)
    }
}
