//! The mode arbiter, path tracking and velocity control.
//!
//! Manual: the user's request (`cmd/user`) is passed on as the desired command. Autonomous:
//! the planned trajectory (`nav/trajectory`) is tracked — the trajectory point closest to the
//! chair, the tracking law of thesis eq. 4.4 (after Oriolo, De Luca, Vendittelli 2002), then a
//! PID loop on the measured velocities (eq. 4.5). The user always wins: any manual input
//! takes over at once and abandons the goal being driven to (a new goal resumes autonomy).
//! Anything missing, stale or not finite becomes a stop request.

use rolland_chair::normalize_angle;
use rolland_messages::*;
use rolland_process::age_ns;
use rolland_process::{Setting, SetupError, StepError};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// `cmd/user` older than this is ignored, ms.
    pub user_timeout_ms: f64,
    /// A trajectory older than this is not driven, ms (planning runs at 10 Hz).
    pub trajectory_timeout_ms: f64,
    pub odom_timeout_ms: f64,
    /// A user request above this (|v| m/s or |ω| rad/s) is manual input.
    pub manual_threshold: f64,
    /// The tracked reference is this far along the trajectory past the closest point, m.
    pub lookahead_m: f64,
    /// Eq. 4.4: lateral gain c2 (rad/s per m of lateral error) and heading gain c3 (1/s).
    pub c2: f64,
    pub c3: f64,
    /// Eq. 4.5 gains for v and ω: proportional, integral (1/s), derivative (s).
    pub kp_v: f64,
    pub ki_v: f64,
    pub kd_v: f64,
    pub kp_w: f64,
    pub ki_w: f64,
    pub kd_w: f64,
    /// Which form of eq. 4.5 corrects the velocities (eq. 4.4 as printed, at the closest
    /// point, is `lookahead_m = 0`).
    pub velocity_loop: VelocityLoop,
}

/// Eq. 4.5, the velocity loop: the project's form or the thesis's as printed.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum VelocityLoop {
    /// The PID corrects on top of the feed-forward of (v̂, ŵ), its integral bounded.
    #[default]
    FeedForward,
    /// As printed: the PID's output alone is the command, its integral unbounded.
    Printed,
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            user_timeout_ms: 150.0,
            trajectory_timeout_ms: 300.0,
            odom_timeout_ms: 100.0,
            manual_threshold: 0.02,
            lookahead_m: 0.05,
            c2: 3.0,
            c3: 2.0,
            kp_v: 0.3,
            ki_v: 0.5,
            kd_v: 0.0,
            kp_w: 0.3,
            ki_w: 0.5,
            kd_w: 0.0,
            velocity_loop: VelocityLoop::FeedForward,
        }
    }
}

/// A radian of heading counts as this far when following a turn on the spot, m.
const TURN_WEIGHT_M: f64 = 0.5;

/// What control did this cycle (for tests and logs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlVerdict {
    /// Manual: the user's request passed on.
    Forwarded,
    /// Autonomous: tracking the trajectory.
    Tracking,
    /// Autonomous, standing still: goal reached, no path, planning's inputs faulty, or no goal.
    Holding,
    NoUserInput,
    StaleUserInput,
    NotFinite,
    /// A trajectory to follow, but it (or odometry) is stale.
    StaleTrajectory,
}

/// The newest message of each input, or `None`.
#[derive(Default, Clone, Copy)]
pub struct ControlInputs<'a> {
    pub user: Option<&'a VelocityCommand>,
    pub trajectory: Option<&'a Trajectory>,
    pub odom: Option<&'a Odometry>,
}

/// One PID channel of eq. 4.5, on top of the feed-forward of the desired velocity.
#[derive(Debug, Clone, Copy, Default)]
struct Pid {
    integral: f64,
    last_error: Option<f64>,
}

/// The project's bound on a PID integral: a blocked chair does not wind up a lurch.
const INTEGRAL_BOUND: f64 = 0.5;

impl Pid {
    fn step(&mut self, error: f64, dt: f64, gains: [f64; 3], bound: f64) -> f64 {
        let [kp, ki, kd] = gains;
        self.integral = (self.integral + error * dt).clamp(-bound, bound);
        let derivative = match self.last_error {
            Some(e) if dt > 0.0 => (error - e) / dt,
            _ => 0.0,
        };
        self.last_error = Some(error);
        kp * error + ki * self.integral + kd * derivative
    }
}

pub struct ControlState {
    p: ControlParams,
    user_timeout_ns: u64,
    trajectory_timeout_ns: u64,
    odom_timeout_ns: u64,
    /// The goal the user took over from: its trajectories are not driven.
    abandoned_goal: Option<u32>,
    /// Tracking: the trajectory followed (stamp) and the index reached on it.
    tracked: Option<(u64, usize)>,
    pid_v: Pid,
    pid_w: Pid,
    last_ns: Option<u64>,
}

impl ControlState {
    pub fn new(params: &ControlParams) -> Self {
        let ns = |ms: f64| (ms * 1e6) as u64;
        Self {
            p: params.clone(),
            user_timeout_ns: ns(params.user_timeout_ms),
            trajectory_timeout_ns: ns(params.trajectory_timeout_ms),
            odom_timeout_ns: ns(params.odom_timeout_ms),
            abandoned_goal: None,
            tracked: None,
            pid_v: Pid::default(),
            pid_w: Pid::default(),
            last_ns: None,
        }
    }

    /// The desired command at `now_ns` from the newest inputs.
    pub fn step(
        &mut self,
        now_ns: u64,
        inputs: &ControlInputs,
    ) -> (VelocityCommand, ControlVerdict) {
        let dt = self
            .last_ns
            .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.last_ns = Some(now_ns);
        let mut out = VelocityCommand::default();
        out.header.stamp_ns = now_ns;
        out.header.origin_ns = now_ns;
        // The user's channel must be alive for anything to move: it is how they take over.
        let Some(u) = inputs.user else {
            self.reset_tracking();
            return (out, ControlVerdict::NoUserInput);
        };
        if age_ns(now_ns, u.header.stamp_ns) > self.user_timeout_ns {
            self.reset_tracking();
            return (out, ControlVerdict::StaleUserInput);
        }
        if !(u.v.is_finite() && u.omega.is_finite()) {
            self.reset_tracking();
            return (out, ControlVerdict::NotFinite);
        }
        let manual = u.v.abs() > self.p.manual_threshold || u.omega.abs() > self.p.manual_threshold;
        let traj = inputs.trajectory.filter(|t| t.goal_id != 0);
        if manual {
            if let Some(t) = traj {
                self.abandoned_goal = Some(t.goal_id);
            }
        }
        let autonomous = traj.filter(|t| !manual && Some(t.goal_id) != self.abandoned_goal);
        let Some(t) = autonomous else {
            // Manual (or nothing to drive autonomously): the user's request, zero or not.
            self.reset_tracking();
            out.header.origin_ns = u.header.origin_ns;
            out.v = u.v;
            out.omega = u.omega;
            return (out, ControlVerdict::Forwarded);
        };
        // A goal passed at speed is reached with its run-out to follow until the next one.
        let drive = t.status == TRAJ_FOLLOW || t.status == TRAJ_REACHED;
        if !drive || t.count == 0 {
            self.reset_tracking();
            return (out, ControlVerdict::Holding);
        }
        let odom = inputs
            .odom
            .filter(|o| age_ns(now_ns, o.header.stamp_ns) <= self.odom_timeout_ns);
        let (Some(odom), true) = (
            odom,
            age_ns(now_ns, t.header.stamp_ns) <= self.trajectory_timeout_ns,
        ) else {
            self.reset_tracking();
            return (out, ControlVerdict::StaleTrajectory);
        };
        let (v, w) = self.track(t, odom, dt);
        if !(v.is_finite() && w.is_finite()) {
            self.reset_tracking();
            return (out, ControlVerdict::NotFinite);
        }
        out.header.origin_ns = t.header.origin_ns.min(odom.header.origin_ns);
        out.v = v;
        out.omega = w;
        (out, ControlVerdict::Tracking)
    }

    fn reset_tracking(&mut self) {
        self.tracked = None;
        self.pid_v = Pid::default();
        self.pid_w = Pid::default();
    }

    /// Eq. 4.4 at the reference point, then eq. 4.5 (see [`VelocityLoop`]).
    fn track(&mut self, t: &Trajectory, odom: &Odometry, dt: f64) -> (f64, f64) {
        let pose = odom.pose;
        let r = self.reference(t, pose, self.p.lookahead_m);
        let (s, c) = pose.theta.sin_cos();
        let heading_error = normalize_angle(r.theta - pose.theta);
        let lateral = (r.y - pose.y) * c - (r.x - pose.x) * s;
        let v_hat = r.v * heading_error.cos();
        let sgn = if r.v > 0.0 {
            1.0
        } else if r.v < 0.0 {
            -1.0
        } else {
            0.0
        };
        let w_hat = r.omega + self.p.c2 * sgn * lateral + self.p.c3 * heading_error;
        let p = &self.p;
        let (feed_forward, bound) = match p.velocity_loop {
            VelocityLoop::FeedForward => (1.0, INTEGRAL_BOUND),
            VelocityLoop::Printed => (0.0, f64::INFINITY),
        };
        let gains_v = [p.kp_v, p.ki_v, p.kd_v];
        let gains_w = [p.kp_w, p.ki_w, p.kd_w];
        let v = feed_forward * v_hat + self.pid_v.step(v_hat - odom.v, dt, gains_v, bound);
        let w = feed_forward * w_hat + self.pid_w.step(w_hat - odom.omega, dt, gains_w, bound);
        (v, w)
    }

    /// The trajectory point `lookahead_m` past the one closest to the chair.
    fn reference(&mut self, t: &Trajectory, pose: Pose2, lookahead_m: f64) -> TrajectoryPoint {
        let n = (t.count as usize).min(MAX_TRAJECTORY_POINTS);
        let pts = &t.points[..n];
        // On the same trajectory the search goes on from the point reached (a path that
        // passes near itself must not send the chair back); a new one is searched whole.
        let from = match self.tracked {
            Some((stamp, i)) if stamp == t.header.stamp_ns => i.min(n - 1),
            _ => 0,
        };
        // A turn on the spot (all points at one place) is followed by its heading.
        let turning = n > 1 && (pts[0].x - pts[n - 1].x).hypot(pts[0].y - pts[n - 1].y) < 1e-6;
        let w = if turning { TURN_WEIGHT_M } else { 0.0 };
        let d2 = |p: &TrajectoryPoint| {
            let turn = normalize_angle(p.theta - pose.theta) * w;
            (p.x - pose.x).powi(2) + (p.y - pose.y).powi(2) + turn * turn
        };
        let mut k = from;
        for (i, p) in pts.iter().enumerate().skip(from) {
            if d2(p) < d2(&pts[k]) {
                k = i;
            }
        }
        self.tracked = Some((t.header.stamp_ns, k));
        // The project's reference is a little ahead of the closest point: a trajectory starts
        // at rest, and a chair at rest at its start must be given the speed of the way ahead
        // (at the closest point, as eq. 4.4 is printed, it never leaves the start).
        let mut ahead = 0.0;
        while k + 1 < n && ahead < lookahead_m {
            ahead += (pts[k + 1].x - pts[k].x).hypot(pts[k + 1].y - pts[k].y)
                + w * normalize_angle(pts[k + 1].theta - pts[k].theta).abs();
            k += 1;
        }
        pts[k]
    }
}

/// `control`: the mode arbiter — the user's request (`cmd/user`) or, autonomously, the planned
/// trajectory (`nav/trajectory`) tracked against odometry — published as `cmd/desired`.
impl rolland_process::Process for ControlState {
    const BINARY: &'static str = "rolland-control";
    type Params = ControlParams;
    type Resource = ();
    type Ports<B: Bus> = ControlPorts<B>;

    fn open<B: Bus>(bus: &mut B) -> Result<ControlPorts<B>, PortError> {
        Ok(ControlPorts {
            user: bus.reader(topics::CMD_USER)?,
            trajectory: bus.reader(topics::NAV_TRAJECTORY)?,
            odom: bus.reader(topics::ODOM)?,
            desired: bus.writer(topics::CMD_DESIRED)?,
        })
    }
    fn set_up(params: &ControlParams, _: &Setting, (): ()) -> Result<Self, SetupError> {
        Ok(ControlState::new(params))
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut ControlPorts<B>) -> Result<(), StepError> {
        p.user.refresh()?;
        p.trajectory.refresh()?;
        p.odom.refresh()?;
        let inputs = ControlInputs {
            user: p.user.latest(),
            trajectory: p.trajectory.latest(),
            odom: p.odom.latest(),
        };
        let (out, _verdict) = self.step(now_ns, &inputs);
        p.desired.write_copy(&out)?;
        Ok(())
    }
}

/// The ports of [`ControlState`] as a process.
pub struct ControlPorts<B: Bus> {
    user: B::Reader<VelocityCommand>,
    trajectory: B::Reader<Trajectory>,
    odom: B::Reader<Odometry>,
    desired: B::Writer<VelocityCommand>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn user(seq: u64, stamp: u64, v: f64) -> VelocityCommand {
        VelocityCommand {
            header: Header {
                seq,
                stamp_ns: stamp,
                origin_ns: stamp,
            },
            v,
            omega: 0.1,
            ..Default::default()
        }
    }

    fn inputs(u: Option<&VelocityCommand>) -> ControlInputs<'_> {
        ControlInputs {
            user: u,
            ..Default::default()
        }
    }

    #[test]
    fn forwards_fresh_user_commands_and_stops_on_stale_or_bad_ones() {
        let mut c = ControlState::new(&ControlParams::default());
        let (o, v) = c.step(10_000_000, &inputs(Some(&user(1, 5_000_000, 0.8))));
        assert_eq!((o.v, o.omega, v), (0.8, 0.1, ControlVerdict::Forwarded));
        assert_eq!(o.header.origin_ns, 5_000_000);
        let (o, v) = c.step(500_000_000, &inputs(Some(&user(1, 5_000_000, 0.8))));
        assert_eq!((o.v, v), (0.0, ControlVerdict::StaleUserInput));
        let (o, v) = c.step(600_000_000, &inputs(Some(&user(2, 590_000_000, f64::NAN))));
        assert_eq!((o.v, o.omega, v), (0.0, 0.0, ControlVerdict::NotFinite));
        let (o, v) = c.step(600_000_000, &inputs(None));
        assert_eq!((o.v, v), (0.0, ControlVerdict::NoUserInput));
    }

    fn straight_trajectory(stamp: u64, goal_id: u32) -> Box<Trajectory> {
        let mut t = Trajectory::boxed();
        t.header.stamp_ns = stamp;
        t.goal_id = goal_id;
        t.status = TRAJ_FOLLOW;
        t.count = 101;
        for i in 0..101 {
            t.points[i] = TrajectoryPoint {
                x: i as f64 * 0.03,
                y: 0.0,
                theta: 0.0,
                v: if i == 0 || i == 100 { 0.0 } else { 0.5 },
                omega: 0.0,
            };
        }
        t
    }

    fn odom(stamp: u64, x: f64, y: f64, theta: f64) -> Odometry {
        Odometry {
            header: Header {
                seq: 1,
                stamp_ns: stamp,
                origin_ns: stamp,
            },
            pose: Pose2::new(x, y, theta),
            ..Default::default()
        }
    }

    #[test]
    fn tracking_steers_back_onto_the_path_and_manual_input_wins_and_abandons_the_goal() {
        let mut c = ControlState::new(&ControlParams::default());
        let t = straight_trajectory(1_000, 7);
        let quiet = user(1, 1_000, 0.0);
        let quiet = VelocityCommand {
            omega: 0.0,
            ..quiet
        };
        // Left of the path, heading along it: drive on and turn right (ω < 0).
        let o = odom(1_000, 1.0, 0.2, 0.0);
        let i = ControlInputs {
            user: Some(&quiet),
            trajectory: Some(&t),
            odom: Some(&o),
        };
        let (cmd, verdict) = c.step(2_000, &i);
        assert_eq!(verdict, ControlVerdict::Tracking);
        assert!(cmd.v > 0.3 && cmd.omega < -0.1, "{cmd:?}");
        // Right of it: turn left.
        let o = odom(1_000, 1.0, -0.2, 0.0);
        let (cmd, _) = c.step(
            3_000,
            &ControlInputs {
                odom: Some(&o),
                ..i
            },
        );
        assert!(cmd.omega > 0.1, "{cmd:?}");
        // The user pushes: their request goes out, and the goal is dropped for good.
        let push = user(2, 3_000, -0.3);
        let (cmd, verdict) = c.step(
            4_000,
            &ControlInputs {
                user: Some(&push),
                ..i
            },
        );
        assert_eq!((cmd.v, verdict), (-0.3, ControlVerdict::Forwarded));
        let (cmd, verdict) = c.step(5_000, &i);
        assert_eq!((cmd.v, verdict), (0.0, ControlVerdict::Forwarded));
        // A new goal is driven again.
        let t8 = straight_trajectory(5_000, 8);
        let (_, verdict) = c.step(
            6_000,
            &ControlInputs {
                trajectory: Some(&t8),
                ..i
            },
        );
        assert_eq!(verdict, ControlVerdict::Tracking);
    }

    #[test]
    fn a_stale_or_finished_trajectory_is_not_driven() {
        let mut c = ControlState::new(&ControlParams::default());
        let t = straight_trajectory(1_000, 3);
        let quiet = VelocityCommand {
            omega: 0.0,
            ..user(1, 400_000_000, 0.0)
        };
        let o = odom(400_000_000, 1.0, 0.0, 0.0);
        let i = ControlInputs {
            user: Some(&quiet),
            trajectory: Some(&t),
            odom: Some(&o),
        };
        let (cmd, verdict) = c.step(400_000_000, &i);
        assert_eq!(
            (cmd.v, cmd.omega, verdict),
            (0.0, 0.0, ControlVerdict::StaleTrajectory)
        );
        // Negative control: the same trajectory, fresh, is driven.
        let fresh = straight_trajectory(390_000_000, 3);
        let (cmd, verdict) = c.step(
            400_000_000,
            &ControlInputs {
                trajectory: Some(&fresh),
                ..i
            },
        );
        assert_eq!(verdict, ControlVerdict::Tracking);
        assert!(cmd.v > 0.1);
        let mut reached = straight_trajectory(390_000_000, 3);
        reached.status = TRAJ_REACHED;
        reached.count = 0;
        let (cmd, verdict) = c.step(
            400_000_000,
            &ControlInputs {
                trajectory: Some(&reached),
                ..i
            },
        );
        assert_eq!((cmd.v, verdict), (0.0, ControlVerdict::Holding));
    }
}
