//! The user interfaces: the scenario's scripted user (who asks for `(v, ω)` at given times
//! and names navigation targets), the quantitative head joystick on the head tracker
//! (`imu/head`, thesis Alg. 3, through [`rolland_head`]) and a proportional hand joystick
//! (`joystick/hand`). Whatever the input, `cmd/user` is published every cycle and
//! `hmi/status` says what the interface is doing and why the chair does not move, if it
//! does not. Gaze targets, route sets, route descriptions and BCI commands arrive as further
//! inputs of this step.

pub mod params;

pub use params::{HandParams, HeadParams, HmiParams};
use rolland_head::{HeadJoystick, JoystickStatus, Reading};
use rolland_messages::*;
use rolland_process::{Needs, Setting, SetupError, StepError};
use rolland_world::scenario::{PersonModel, Scenario};

/// The input the user drives with.
pub enum Input {
    Script,
    Head(Box<HeadJoystick>),
    Hand(HandParams),
}

impl Input {
    /// The input `params.input` names for `scenario`.
    pub fn choose(params: &HmiParams, scenario: &Scenario) -> Result<Self, String> {
        let head = || -> Result<Self, String> {
            let (j, t, timing) = params.head.joystick()?;
            Ok(Self::Head(Box::new(HeadJoystick::new(j, t, timing))))
        };
        let hand = || -> Result<Self, String> {
            params.hand.check()?;
            Ok(Self::Hand(params.hand.clone()))
        };
        match params.input.as_str() {
            "scenario" => match scenario.person.as_ref().map(|p| p.model) {
                Some(PersonModel::Head) => head(),
                Some(PersonModel::Hand) => hand(),
                None => Ok(Self::Script),
            },
            "script" => Ok(Self::Script),
            "head" => head(),
            "hand" => hand(),
            other => Err(format!(
                "params.input: `{other}` is not one of scenario, script, head, hand"
            )),
        }
    }
}

pub struct HmiState {
    scenario: Scenario,
    epoch_ns: u64,
    goals_sent: usize,
    input: Input,
}

/// The newest reading of each input device, or `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct HmiInputs<'a> {
    pub head: Option<&'a HeadOrientation>,
    pub hand: Option<&'a HandJoystick>,
}

#[derive(Debug, Clone, Copy)]
pub struct HmiOutput {
    pub cmd_user: VelocityCommand,
    /// The current navigation target, republished every cycle (so a restarted planning
    /// process learns it), in the odometry frame; `None` before the first one.
    pub goal: Option<NavGoal>,
    pub status: HmiStatus,
}

impl HmiState {
    pub fn new(scenario: &Scenario, epoch_ns: u64) -> Self {
        Self::with_input(scenario, epoch_ns, Input::Script)
    }

    pub fn with_input(scenario: &Scenario, epoch_ns: u64, input: Input) -> Self {
        Self {
            scenario: scenario.clone(),
            epoch_ns,
            goals_sent: 0,
            input,
        }
    }

    /// A restarted hmi resumes at the scenario time `now_ns`, with the goal of that time.
    pub fn resume_at(&mut self, now_ns: u64) {
        let t = self.t(now_ns);
        self.goals_sent = self.scenario.goals.iter().take_while(|g| g.t < t).count();
    }

    fn t(&self, now_ns: u64) -> f64 {
        now_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9
    }

    pub fn step(&mut self, now_ns: u64, inputs: &HmiInputs) -> HmiOutput {
        let t = self.t(now_ns);
        let mut status = HmiStatus::default();
        // The input device's reading is the sensor stamp of the request.
        let (v, omega, origin_ns) = match &mut self.input {
            Input::Script => {
                let (v, omega) = self.scenario.user_command_at(t);
                (v, omega, now_ns)
            }
            Input::Head(j) => head_request(j, now_ns, inputs.head, &mut status),
            Input::Hand(p) => hand_request(p, now_ns, inputs.hand, &mut status),
        };
        let header = Header {
            seq: 0,
            stamp_ns: now_ns,
            origin_ns,
        };
        let cmd_user = VelocityCommand {
            header,
            v,
            omega,
            ..Default::default()
        };
        (status.header, status.v, status.omega) = (header, v, omega);
        HmiOutput {
            cmd_user,
            goal: self.goal(t, header),
            status,
        }
    }

    fn goal(&mut self, t: f64, header: Header) -> Option<NavGoal> {
        while self
            .scenario
            .goals
            .get(self.goals_sent)
            .is_some_and(|g| g.t <= t)
        {
            self.goals_sent += 1;
        }
        self.goals_sent.checked_sub(1).map(|i| {
            let g = &self.scenario.goals[i];
            let [x, y, theta] = world_to_odom(self.scenario.start, g.pose);
            NavGoal {
                header,
                pose: Pose2::new(x, y, theta),
                goal_id: i as u32 + 1,
                active: 1,
            }
        })
    }
}

/// The head joystick's request and status for the newest tracker reading.
fn head_request(
    j: &mut HeadJoystick,
    now_ns: u64,
    head: Option<&HeadOrientation>,
    status: &mut HmiStatus,
) -> (f64, f64, u64) {
    let reading = head.map(|h| Reading {
        stamp_ns: h.header.stamp_ns,
        pitch: h.pitch,
        roll: h.roll,
        yaw: h.yaw,
    });
    let ((v, omega), s) = j.step(now_ns, reading);
    status.input = INPUT_HEAD_JOYSTICK;
    match s {
        JoystickStatus::Driving => status.state = HMI_DRIVING,
        JoystickStatus::Rearming => status.state = HMI_REARMING,
        JoystickStatus::TrackerFault(f) => {
            status.state = HMI_INPUT_FAULT;
            status.tracker_fault = f.code();
        }
        JoystickStatus::Calibrating {
            phase,
            fraction,
            refused,
        } => {
            status.state = HMI_CALIBRATING;
            status.calibration_phase = phase.code();
            status.calibration_progress = fraction;
            status.calibration_refused = match refused {
                Some(rolland_head::CalibrationError::TooSmall { axis: "pitch", .. }) => 1,
                Some(_) => 2,
                None => 0,
            };
        }
    }
    (v, omega, head.map_or(now_ns, |h| h.header.origin_ns))
}

/// The hand joystick's request: a silent, stale, non-finite or out-of-travel stick stops.
fn hand_request(
    p: &HandParams,
    now_ns: u64,
    hand: Option<&HandJoystick>,
    status: &mut HmiStatus,
) -> (f64, f64, u64) {
    status.input = INPUT_HAND_JOYSTICK;
    let fresh =
        hand.filter(|h| now_ns.saturating_sub(h.header.stamp_ns) as f64 <= p.timeout_ms * 1e6);
    let Some(h) = fresh else {
        status.state = HMI_INPUT_FAULT;
        status.tracker_fault = TRACKER_SILENT;
        return (0.0, 0.0, now_ns);
    };
    match p.request(h.forward, h.left) {
        Some((v, omega)) => (v, omega, h.header.origin_ns),
        None => {
            status.state = HMI_INPUT_FAULT;
            status.tracker_fault = if h.forward.is_finite() && h.left.is_finite() {
                TRACKER_OUT_OF_RANGE
            } else {
                TRACKER_NOT_FINITE
            };
            (0.0, 0.0, now_ns)
        }
    }
}

/// Scenario goals are given in the world frame; odometry starts at the origin of its own
/// frame at the start pose (as a localiser would, the scripted user knows where that was).
pub fn world_to_odom(start: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let (s, c) = start[2].sin_cos();
    let (dx, dy) = (p[0] - start[0], p[1] - start[1]);
    [
        c * dx + s * dy,
        -s * dx + c * dy,
        rolland_chair::normalize_angle(p[2] - start[2]),
    ]
}

/// `hmi`: the user interfaces (script, head joystick, hand joystick), publishing `cmd/user`,
/// `nav/goal` and `hmi/status`. A restarted hmi resumes the script where the run is; a
/// restarted head joystick calibrates again (the chair stands meanwhile).
impl rolland_process::Process for HmiState {
    const BINARY: &'static str = "rolland-hmi";
    const NEEDS: Needs = Needs {
        scenario: true,
        world: false,
    };
    type Params = HmiParams;
    type Resource = ();
    type Ports<B: Bus> = HmiPorts<B>;

    fn open<B: Bus>(bus: &mut B) -> Result<HmiPorts<B>, PortError> {
        Ok(HmiPorts {
            head: bus.reader(topics::IMU_HEAD)?,
            hand: bus.reader(topics::JOYSTICK_HAND)?,
            user: bus.writer(topics::CMD_USER)?,
            goal: bus.writer(topics::NAV_GOAL)?,
            status: bus.writer(topics::HMI_STATUS)?,
        })
    }
    fn check(params: &HmiParams, setting: &Setting) -> Result<(), SetupError> {
        let scenario = setting.scenario()?;
        Input::choose(params, scenario)
            .map(|_| ())
            .map_err(|e| SetupError::Params(format!("processes.{}.{e}", setting.name)))
    }
    fn set_up(params: &HmiParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let scenario = setting.scenario()?;
        let input = Input::choose(params, scenario)
            .map_err(|e| SetupError::Params(format!("processes.{}.{e}", setting.name)))?;
        let mut hmi = HmiState::with_input(scenario, setting.epoch_ns, input);
        hmi.resume_at(setting.now_ns);
        Ok(hmi)
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut HmiPorts<B>) -> Result<(), StepError> {
        p.head.refresh()?;
        p.hand.refresh()?;
        let inputs = HmiInputs {
            head: p.head.latest(),
            hand: p.hand.latest(),
        };
        let out = self.step(now_ns, &inputs);
        p.user.write_copy(&out.cmd_user)?;
        p.status.write_copy(&out.status)?;
        if let Some(g) = out.goal {
            p.goal.write_copy(&g)?;
        }
        Ok(())
    }
}

/// The ports of [`HmiState`] as a process.
pub struct HmiPorts<B: Bus> {
    head: B::Reader<HeadOrientation>,
    hand: B::Reader<HandJoystick>,
    user: B::Writer<VelocityCommand>,
    goal: B::Writer<NavGoal>,
    status: B::Writer<HmiStatus>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    impl HmiState {
        fn step0(&mut self, now_ns: u64) -> HmiOutput {
            self.step(now_ns, &HmiInputs::default())
        }
    }

    #[test]
    fn plays_the_script_and_holds_the_current_goal_in_the_odometry_frame() {
        let s = Scenario::parse(
            "duration_s = 5\n[world]\nbuiltin = \"office\"\n[start]\npose = [2, 6, 0]\n[[user]]\nt = 1\nv = 0.5\nomega = 0\n[[goal]]\nt = 2\npose = [5, 6, 0]\n",
            Path::new("s.toml"),
        )
        .unwrap();
        let mut h = HmiState::new(&s, 1_000);
        assert_eq!(h.step0(1_000 + 500_000_000).cmd_user.v, 0.0);
        assert_eq!(h.step0(1_000 + 1_500_000_000).cmd_user.v, 0.5);
        assert!(h.step0(1_000 + 1_900_000_000).goal.is_none());
        let g = h.step0(1_000 + 2_000_000_000).goal.expect("the goal");
        // In the odometry frame: 3 m ahead of the start.
        assert_eq!((g.pose.x, g.pose.y, g.goal_id), (3.0, 0.0, 1));
        assert_eq!(
            h.step0(1_000 + 2_100_000_000).goal.map(|g| g.goal_id),
            Some(1)
        );
        let mut h2 = HmiState::new(&s, 1_000);
        h2.resume_at(1_000 + 3_000_000_000);
        assert_eq!(
            h2.step0(1_000 + 3_000_000_000).goal.map(|g| g.goal_id),
            Some(1)
        );
    }
}
