//! The user interface. For now one input kind: the scenario's scripted user, who asks for
//! `(v, ω)` at given times (and names navigation targets). Head joystick, gaze target, route
//! sets, route descriptions and BCI commands arrive as further input kinds of this step.

use crate::scenario::Scenario;
use rolland_messages::*;

pub struct HmiState {
    scenario: Scenario,
    epoch_ns: u64,
    goals_sent: usize,
}

#[derive(Debug, Clone, Copy)]
pub struct HmiOutput {
    pub cmd_user: VelocityCommand,
    /// A navigation target whose time has come (each is sent once).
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

    /// A restarted hmi must not resend old goals: it resumes at the scenario time `now_ns`.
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
        let goal = match self.scenario.goals.get(self.goals_sent) {
            Some(g) if g.t <= t => {
                self.goals_sent += 1;
                Some(NavGoal {
                    header,
                    pose: Pose2::new(g.pose[0], g.pose[1], g.pose[2]),
                    goal_id: self.goals_sent as u32,
                    active: 1,
                })
            }
            _ => None,
        };
        HmiOutput { cmd_user, goal }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn plays_the_script_and_sends_each_goal_once() {
        let s = Scenario::parse(
            "duration_s = 5\n[world]\nbuiltin = \"office\"\n[start]\npose = [2, 6, 0]\n[[user]]\nt = 1\nv = 0.5\nomega = 0\n[[goal]]\nt = 2\npose = [5, 6, 0]\n",
            Path::new("s.toml"),
        )
        .unwrap();
        let mut h = HmiState::new(&s, 1_000);
        assert_eq!(h.step(1_000 + 500_000_000).cmd_user.v, 0.0);
        assert_eq!(h.step(1_000 + 1_500_000_000).cmd_user.v, 0.5);
        assert!(h.step(1_000 + 1_900_000_000).goal.is_none());
        assert!(h.step(1_000 + 2_000_000_000).goal.is_some());
        assert!(h.step(1_000 + 2_100_000_000).goal.is_none());
        let mut h2 = HmiState::new(&s, 1_000);
        h2.resume_at(1_000 + 3_000_000_000);
        assert!(h2.step(1_000 + 3_000_000_000).goal.is_none());
    }
}
