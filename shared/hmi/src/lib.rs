//! The user interface. For now one input kind: the scenario's scripted user, who asks for
//! `(v, ω)` at given times and names navigation targets. Head joystick, gaze target, route
//! sets, route descriptions and BCI commands arrive as further input kinds of this step.

use rolland_messages::*;
use rolland_process::{Needs, NoParams, Setting, SetupError, StepError};
use rolland_world::scenario::Scenario;

pub struct HmiState {
    scenario: Scenario,
    epoch_ns: u64,
    goals_sent: usize,
}

#[derive(Debug, Clone, Copy)]
pub struct HmiOutput {
    pub cmd_user: VelocityCommand,
    /// The current navigation target, republished every cycle (so a restarted planning
    /// process learns it), in the odometry frame; `None` before the first one.
    pub goal: Option<NavGoal>,
}

impl HmiState {
    pub fn new(scenario: &Scenario, epoch_ns: u64) -> Self {
        Self {
            scenario: scenario.clone(),
            epoch_ns,
            goals_sent: 0,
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

    pub fn step(&mut self, now_ns: u64) -> HmiOutput {
        let t = self.t(now_ns);
        let (v, omega) = self.scenario.user_command_at(t);
        // The scripted user is the input device: its reading is the sensor stamp.
        let header = Header {
            seq: 0,
            stamp_ns: now_ns,
            origin_ns: now_ns,
        };
        let cmd_user = VelocityCommand {
            header,
            v,
            omega,
            ..Default::default()
        };
        while self
            .scenario
            .goals
            .get(self.goals_sent)
            .is_some_and(|g| g.t <= t)
        {
            self.goals_sent += 1;
        }
        let goal = self.goals_sent.checked_sub(1).map(|i| {
            let g = &self.scenario.goals[i];
            let [x, y, theta] = world_to_odom(self.scenario.start, g.pose);
            NavGoal {
                header,
                pose: Pose2::new(x, y, theta),
                goal_id: i as u32 + 1,
                active: 1,
            }
        });
        HmiOutput { cmd_user, goal }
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

/// `hmi`: the user interfaces; for now the scenario's scripted user, publishing `cmd/user`
/// and `nav/goal`. A restarted hmi resumes the script where the run is.
impl rolland_process::Process for HmiState {
    const BINARY: &'static str = "rolland-hmi";
    const NEEDS: Needs = Needs {
        scenario: true,
        world: false,
    };
    type Params = NoParams;
    type Resource = ();
    type Ports<B: Bus> = HmiPorts<B>;

    fn open<B: Bus>(bus: &mut B) -> Result<HmiPorts<B>, PortError> {
        Ok(HmiPorts {
            user: bus.writer(topics::CMD_USER)?,
            goal: bus.writer(topics::NAV_GOAL)?,
        })
    }
    fn set_up(_: &NoParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let mut hmi = HmiState::new(setting.scenario()?, setting.epoch_ns);
        hmi.resume_at(setting.now_ns);
        Ok(hmi)
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut HmiPorts<B>) -> Result<(), StepError> {
        let out = self.step(now_ns);
        p.user.write_copy(&out.cmd_user)?;
        if let Some(g) = out.goal {
            p.goal.write_copy(&g)?;
        }
        Ok(())
    }
}

/// The ports of [`HmiState`] as a process.
pub struct HmiPorts<B: Bus> {
    user: B::Writer<VelocityCommand>,
    goal: B::Writer<NavGoal>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn plays_the_script_and_holds_the_current_goal_in_the_odometry_frame() {
        let s = Scenario::parse(
            "duration_s = 5\n[world]\nbuiltin = \"office\"\n[start]\npose = [2, 6, 0]\n[[user]]\nt = 1\nv = 0.5\nomega = 0\n[[goal]]\nt = 2\npose = [5, 6, 0]\n",
            Path::new("s.toml"),
        )
        .unwrap();
        let mut h = HmiState::new(&s, 1_000);
        assert_eq!(h.step(1_000 + 500_000_000).cmd_user.v, 0.0);
        assert_eq!(h.step(1_000 + 1_500_000_000).cmd_user.v, 0.5);
        assert!(h.step(1_000 + 1_900_000_000).goal.is_none());
        let g = h.step(1_000 + 2_000_000_000).goal.expect("the goal");
        // In the odometry frame: 3 m ahead of the start.
        assert_eq!((g.pose.x, g.pose.y, g.goal_id), (3.0, 0.0, 1));
        assert_eq!(
            h.step(1_000 + 2_100_000_000).goal.map(|g| g.goal_id),
            Some(1)
        );
        let mut h2 = HmiState::new(&s, 1_000);
        h2.resume_at(1_000 + 3_000_000_000);
        assert_eq!(
            h2.step(1_000 + 3_000_000_000).goal.map(|g| g.goal_id),
            Some(1)
        );
    }
}
