//! The qualitative head joystick as an input (thesis §3.2.2): the head joystick's calibration,
//! tracker health and re-arming, then the gaze target on the floor, confirmed by a dwell and
//! sent as `nav/goal` with the heading of the iso-distance line there. The chair is driven by
//! planning; the user stops it by tilting the head back (the goal is withdrawn), and a faulty
//! tracker withdraws it too: a user who cannot be heard must not be driven.

use crate::gestures::{Gesture, HeadGestures};
use crate::params::GazeParams;
use rolland_head::gaze::{floor_point, target_heading, Dwell, DwellDetector, EyePoint};
use rolland_head::gesture::Direction;
use rolland_head::{HeadJoystick, JoystickStatus};
use rolland_messages::*;

pub struct GazeInput {
    pub(crate) head: HeadGestures,
    p: GazeParams,
    eye: EyePoint,
    dwell: DwellDetector,
    /// The newest directional command (a nod facing a direction) and how many were given.
    direction: Option<Direction>,
    directions: u32,
    goal: Option<NavGoal>,
    next_goal_id: u32,
}

/// What the gaze input did this cycle, for `hmi/status`.
#[derive(Debug, Clone, Copy, Default)]
pub struct GazeOutcome {
    pub target: Option<[f64; 2]>,
    pub dwell: f64,
    /// The newest directional command, and the count so far (a new one raises it).
    pub direction: Option<Direction>,
    pub directions: u32,
}

impl GazeInput {
    pub fn new(joystick: HeadJoystick, p: GazeParams, eye: [f64; 3]) -> Self {
        Self {
            head: HeadGestures::new(joystick, p.nod(), p.cancel_pitch_share),
            dwell: DwellDetector::new(p.dwell()),
            direction: None,
            directions: 0,
            p,
            eye: EyePoint {
                x: eye[0],
                y: eye[1],
                height: eye[2],
            },
            goal: None,
            next_goal_id: 1,
        }
    }

    /// Calibrates again; the goal is withdrawn meanwhile.
    pub fn calibrate(&mut self) {
        self.head.calibrate();
        self.withdraw();
    }

    /// The goal being driven to, if any (republished every cycle).
    pub fn goal(&self) -> Option<NavGoal> {
        self.goal
    }

    pub fn step(
        &mut self,
        now_ns: u64,
        head: Option<&HeadOrientation>,
        odom: Option<&Odometry>,
        grid: Option<&DistanceGrid>,
    ) -> (JoystickStatus, GazeOutcome) {
        let (status, view, gesture) = self.head.step(now_ns, head, odom);
        let calibration = self.head.joystick.calibration();
        let odom = odom.filter(|o| o.pose.x.is_finite() && o.pose.y.is_finite());
        let (Some(view), Some(h), Some(cal), Some(o)) = (view, head, calibration, odom) else {
            self.dwell.reset();
            if matches!(status, JoystickStatus::TrackerFault(_)) {
                self.withdraw();
            }
            return (status, GazeOutcome::default());
        };
        match gesture {
            // Head tilted back: stop.
            Some(Gesture::TiltBack) => {
                self.withdraw();
                self.dwell.reset();
                return (status, GazeOutcome::default());
            }
            Some(Gesture::Nod(d)) => {
                (self.direction, self.directions) = (Some(d), self.directions + 1)
            }
            None => {}
        }
        let chair = [o.pose.x, o.pose.y, o.pose.theta];
        let yaw = view.yaw;
        let pitch_down = h.pitch - cal.pitch_rest();
        let target = floor_point(chair, self.eye, pitch_down, yaw, self.p.max_distance_m)
            .filter(|t| self.reachable(chair, *t, grid));
        let mut out = GazeOutcome {
            target,
            dwell: 0.0,
            direction: self.direction,
            directions: self.directions,
        };
        match self.dwell.step(now_ns, target) {
            Dwell::Idle => {}
            Dwell::Holding { fraction, .. } => out.dwell = fraction,
            Dwell::Confirmed { at } => {
                out.dwell = 1.0;
                self.confirm(now_ns, at, chair, grid);
            }
        }
        (status, out)
    }

    /// Far enough from the eye to be meant, and a free spot the chair fits on.
    fn reachable(&self, chair: [f64; 3], t: [f64; 2], grid: Option<&DistanceGrid>) -> bool {
        let near = (t[0] - chair[0]).hypot(t[1] - chair[1]) < self.p.min_distance_m;
        !near
            && grid
                .and_then(|g| g.distance_at(t[0], t[1]))
                .is_some_and(|d| d >= self.p.clearance_m)
    }

    fn confirm(&mut self, now_ns: u64, at: [f64; 2], chair: [f64; 3], grid: Option<&DistanceGrid>) {
        let heading = target_heading(
            |x, y| grid.and_then(|g| g.distance_at(x, y)),
            at,
            [chair[0], chair[1]],
            0.1,
        );
        self.goal = Some(NavGoal {
            header: Header {
                seq: 0,
                stamp_ns: now_ns,
                origin_ns: now_ns,
            },
            pose: Pose2::new(at[0], at[1], heading),
            goal_id: self.next_goal_id,
            active: 1,
            speed: 0.0,
        });
        self.next_goal_id += 1;
    }

    fn withdraw(&mut self) {
        if let Some(g) = self.goal.as_mut() {
            g.active = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::HeadParams;

    const MS: u64 = 1_000_000;

    fn input() -> GazeInput {
        let (j, t, timing) = HeadParams::default().joystick().unwrap();
        GazeInput::new(
            HeadJoystick::new(j, t, timing),
            GazeParams::default(),
            [0.25, 0.0, 1.2],
        )
    }

    /// A grid around the origin with a wall along y = −1.5 (distance = y + 1.5).
    fn wall_grid() -> Box<DistanceGrid> {
        let mut g = DistanceGrid::boxed();
        let side = GRID_SIDE;
        (g.origin_x, g.origin_y, g.resolution, g.side) = (-3.75, -3.75, 0.025, side as u32);
        for row in 0..side {
            let y = -3.75 + (row as f64 + 0.5) * 0.025;
            let d = ((y + 1.5).max(0.0) * 1000.0) as u16;
            g.cells_mm[row * side..(row + 1) * side].fill(d);
        }
        g
    }

    fn odom() -> Odometry {
        Odometry::default()
    }

    /// The head at (pitch, yaw) in degrees from `from_ms` for `ms` at 50 Hz; the last status.
    fn look(
        g: &mut GazeInput,
        grid: &DistanceGrid,
        from_ms: u64,
        ms: u64,
        pitch: f64,
        roll: f64,
        yaw: f64,
    ) -> (JoystickStatus, GazeOutcome) {
        let mut out = (JoystickStatus::Rearming, GazeOutcome::default());
        for t in (from_ms..from_ms + ms).step_by(20) {
            let jitter = 1e-5 * ((t / 20) % 5) as f64;
            let h = HeadOrientation {
                header: Header {
                    seq: t,
                    stamp_ns: t * MS,
                    origin_ns: t * MS,
                },
                pitch: pitch.to_radians() + jitter,
                roll: roll.to_radians() + jitter,
                yaw: yaw.to_radians() + jitter,
            };
            out = g.step(t * MS, Some(&h), Some(&odom()), Some(grid));
        }
        out
    }

    /// Calibrated (±40°) and rested; the time after.
    fn ready(g: &mut GazeInput, grid: &DistanceGrid) -> u64 {
        let mut t = 0;
        for (p, r) in [(40.0, 0.0), (-40.0, 0.0), (0.0, 40.0), (0.0, -40.0)] {
            look(g, grid, t, 2020, p, r, 0.0);
            t += 2020;
        }
        let (s, _) = look(g, grid, t, 600, 0.0, 0.0, 0.0);
        assert_eq!(s, JoystickStatus::Driving);
        t + 600
    }

    #[test]
    fn a_held_gaze_sends_the_spot_with_the_walls_heading_and_tilting_back_stops() {
        let grid = wall_grid();
        let mut g = input();
        let t = ready(&mut g, &grid);
        // 30° down, 20° to the left: the eye (0.25, 0, 1.2) sees the floor 2.078 m away.
        let d = 1.2 / 30f64.to_radians().tan();
        let want = [
            0.25 + d * 20f64.to_radians().cos(),
            d * 20f64.to_radians().sin(),
        ];
        // 1.5 s is not enough (negative control of the dwell).
        let (_, o) = look(&mut g, &grid, t, 1500, 30.0, 0.0, 20.0);
        assert!(g.goal().is_none() && o.dwell > 0.6, "{o:?}");
        let (_, o) = look(&mut g, &grid, t + 1500, 1000, 30.0, 0.0, 20.0);
        let goal = g.goal().expect("the dwell confirmed a goal");
        assert!((goal.pose.x - want[0]).abs() < 0.01 && (goal.pose.y - want[1]).abs() < 0.01);
        // Along the wall (iso-distance lines along x), pointing away from the chair: +x.
        assert!(goal.pose.theta.abs() < 0.05, "{goal:?}");
        assert_eq!((goal.active, goal.goal_id), (1, 1));
        assert!(o.target.is_some());
        // Tilting the head back withdraws it.
        look(&mut g, &grid, t + 2500, 200, -30.0, 0.0, 0.0);
        assert_eq!(g.goal().map(|g| g.active), Some(0));
    }

    #[test]
    fn a_spot_at_the_chairs_feet_is_not_a_target_and_a_fault_withdraws_the_goal() {
        let grid = wall_grid();
        let mut g = input();
        let t = ready(&mut g, &grid);
        // Looking 60° down and 90° right: the floor 0.69 m to the right, under 1 m away.
        let (_, o) = look(&mut g, &grid, t, 3000, 60.0, 0.0, -90.0);
        assert!(o.target.is_none() && g.goal().is_none(), "{o:?}");
        // A goal, then the tracker falls silent: withdrawn.
        look(&mut g, &grid, t + 3000, 2600, 30.0, 0.0, 0.0);
        assert_eq!(g.goal().map(|g| g.active), Some(1));
        let (s, _) = g.step((t + 5800) * MS, None, Some(&odom()), Some(&grid));
        assert!(matches!(s, JoystickStatus::TrackerFault(_)));
        assert_eq!(g.goal().map(|g| g.active), Some(0));
    }

    #[test]
    fn a_nod_facing_a_direction_is_a_directional_command() {
        let grid = wall_grid();
        let mut g = input();
        let t = ready(&mut g, &grid);
        // Facing 90° left, a nod: down to 35° beyond rest (share 0.83) for 0.3 s and back.
        look(&mut g, &grid, t, 200, 0.0, 0.0, 90.0);
        look(&mut g, &grid, t + 200, 300, 35.0, 0.0, 90.0);
        let (_, o) = look(&mut g, &grid, t + 500, 100, 0.0, 0.0, 90.0);
        assert_eq!((o.direction, o.directions), (Some(Direction::Left), 1));
        // Looking down at the floor for 2 s is no command (and no second one).
        look(&mut g, &grid, t + 600, 2000, 35.0, 0.0, 0.0);
        let (_, o) = look(&mut g, &grid, t + 2600, 100, 0.0, 0.0, 0.0);
        assert_eq!(o.directions, 1);
        for (d, code) in [
            (Direction::Left, DIRECTION_LEFT),
            (Direction::FrontLeft, DIRECTION_FRONT_LEFT),
            (Direction::Front, DIRECTION_FRONT),
            (Direction::FrontRight, DIRECTION_FRONT_RIGHT),
            (Direction::Right, DIRECTION_RIGHT),
        ] {
            assert_eq!(d.code(), code);
        }
    }
}
