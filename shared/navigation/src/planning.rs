//! `planning`: every cycle, a trajectory from the chair's pose to the goal on the newest
//! distance grid (CBCPP, thesis chapter 4), in the odometry frame in which the goal is held.
//! What it publishes always says what to do: follow these points, or stand still because the
//! goal is reached, there is no path, there is no goal, or an input is missing or stale — a
//! trajectory is never left standing for control to drive on.

use crate::recovery::{write_plan, Decision, Recovery, RecoveryConfig};
use rolland_chair::{normalize_angle, ChairConfig};
use rolland_messages::*;
use rolland_planning::{
    arc_pose, dwa_command, nd_command, ContourChecker, DwaConfig, ExtendedSpace, ManoeuvreConfig,
    MillimetreGrid, NdConfig, PlanStats, Planner, PlannerConfig, ProfileLimits, SearchSpace,
    Squares, StopSweep,
};
use rolland_process::age_ns;
use rolland_process::{Setting, SetupError, StepError};
use serde::Deserialize;

/// Which planner a deployment runs: the CBCPP, or one of the baselines it is compared with.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum PlannerKind {
    /// The CBCPP with the safety layer's clearance, manoeuvres where no curve fits, and
    /// backing off when the chair makes no progress ([`crate::recovery`]).
    #[default]
    Combined,
    /// The thesis's CBCPP alone, as the thesis plans (no clearance beyond the footprint, no
    /// manoeuvre): the Table 4.1 reproduction.
    Cbcpp,
    /// Dynamic Window Approach (Fox, Burgard, Thrun 1997).
    Dwa,
    /// Nearness-Diagram navigation (Minguez & Montano 2004).
    Nd,
}

impl PlannerKind {
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Combined => "combined",
            PlannerKind::Cbcpp => "cbcpp",
            PlannerKind::Dwa => "dwa",
            PlannerKind::Nd => "nd",
        }
    }
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PlanningParams {
    pub planner: PlannerKind,
    /// ND: robot circle radius about the footprint centre and security distance D_s, m.
    pub nd_radius_m: f64,
    pub nd_security_m: f64,
    /// Search space (eq. 4.2), m.
    pub l1_max: f64,
    pub l2_max: f64,
    pub delta: f64,
    /// Extended search space (A.5 eq. 7), m.
    pub l3_max: f64,
    pub l3_step: f64,
    pub extended_delta: f64,
    /// Points per curve.
    pub samples: usize,
    /// Autonomous speed limits (within the chair's).
    pub v_max: f64,
    pub v_reverse_max: f64,
    pub omega_max: f64,
    pub accel_max: f64,
    pub decel_max: f64,
    pub alpha_max: f64,
    /// Speed per metre of clearance, 1/s.
    pub clearance_gain: f64,
    /// Whether curves backwards are searched.
    pub backward: bool,
    /// Arrival: position within this, m, and heading within `heading_tolerance_deg`.
    pub position_tolerance_m: f64,
    pub heading_tolerance_deg: f64,
    /// A distance grid older than this is stale, ms (the grid arrives every 20 ms).
    pub grid_timeout_ms: f64,
    pub odom_timeout_ms: f64,
    /// The safety layer's margin and reaction time (at least its `margin_m` and
    /// `reaction_time_s`): the combined planner leaves room for its full stop.
    pub safety_margin_m: f64,
    pub reaction_time_s: f64,
    /// How far the chair may stray from a planned pose while tracking it, m.
    pub tracking_allowance_m: f64,
    /// Following without moving on for this long starts a back-off, s.
    pub stalled_after_s: f64,
    pub back_off_m: f64,
    /// Speed limit of manoeuvres and backing off, m/s.
    pub manoeuvre_v_max: f64,
    /// The manoeuvre search gives up after this many expansions.
    pub manoeuvre_expansions: usize,
}

impl Default for PlanningParams {
    fn default() -> Self {
        let p = PlannerConfig::default();
        let b = p.backward.clone().unwrap_or(p.forward.clone());
        let nd = NdConfig::default();
        Self {
            planner: PlannerKind::Combined,
            nd_radius_m: nd.radius,
            nd_security_m: nd.security,
            l1_max: p.space.l1_max,
            l2_max: p.space.l2_max,
            delta: p.space.delta,
            l3_max: p.extended.l3_max,
            l3_step: p.extended.l3_step,
            extended_delta: p.extended.delta,
            samples: p.samples,
            v_max: p.forward.v_max,
            v_reverse_max: b.v_max,
            omega_max: p.forward.omega_max,
            accel_max: p.forward.accel_max,
            decel_max: p.forward.decel_max,
            alpha_max: p.forward.alpha_max,
            clearance_gain: p.forward.clearance_gain,
            backward: true,
            position_tolerance_m: 0.08,
            heading_tolerance_deg: 4.0,
            grid_timeout_ms: 200.0,
            odom_timeout_ms: 100.0,
            safety_margin_m: 0.01,
            reaction_time_s: 0.1,
            tracking_allowance_m: 0.02,
            stalled_after_s: 2.0,
            back_off_m: 0.4,
            manoeuvre_v_max: 0.3,
            manoeuvre_expansions: ManoeuvreConfig::default().max_expansions,
        }
    }
}

impl PlanningParams {
    /// Checks the values, naming the field; the speeds are capped at the chair's limits.
    pub fn config(&self, chair: &ChairConfig, process: &str) -> Result<PlannerConfig, String> {
        let positive = [
            ("l1_max", self.l1_max),
            ("l2_max", self.l2_max),
            ("delta", self.delta),
            ("extended_delta", self.extended_delta),
            ("v_max", self.v_max),
            ("v_reverse_max", self.v_reverse_max),
            ("omega_max", self.omega_max),
            ("accel_max", self.accel_max),
            ("decel_max", self.decel_max),
            ("alpha_max", self.alpha_max),
            ("clearance_gain", self.clearance_gain),
            ("position_tolerance_m", self.position_tolerance_m),
            ("heading_tolerance_deg", self.heading_tolerance_deg),
            ("grid_timeout_ms", self.grid_timeout_ms),
            ("odom_timeout_ms", self.odom_timeout_ms),
            ("nd_radius_m", self.nd_radius_m),
            ("nd_security_m", self.nd_security_m),
            ("stalled_after_s", self.stalled_after_s),
            ("back_off_m", self.back_off_m),
            ("manoeuvre_v_max", self.manoeuvre_v_max),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "processes.{process}.params.{name}: must be a positive number, not {v}"
                ));
            }
        }
        for (name, v) in [
            ("l3_max", self.l3_max),
            ("l3_step", self.l3_step),
            ("safety_margin_m", self.safety_margin_m),
            ("reaction_time_s", self.reaction_time_s),
            ("tracking_allowance_m", self.tracking_allowance_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "processes.{process}.params.{name}: must be ≥ 0, not {v}"
                ));
            }
        }
        let curves = (self.l1_max / self.delta) * (self.l2_max / self.delta);
        if curves > 200_000.0 {
            return Err(format!(
                "processes.{process}.params.delta: {} m gives {curves:.0} curves per direction; at most 200000",
                self.delta
            ));
        }
        if !(2..=MAX_TRAJECTORY_POINTS - 1).contains(&self.samples) {
            return Err(format!(
                "processes.{process}.params.samples: {} outside 2..={}",
                self.samples,
                MAX_TRAJECTORY_POINTS - 1
            ));
        }
        if !(1..=1_000_000).contains(&self.manoeuvre_expansions) {
            return Err(format!(
                "processes.{process}.params.manoeuvre_expansions: {} outside 1..=1000000",
                self.manoeuvre_expansions
            ));
        }
        let l = &chair.limits;
        let combined = self.planner == PlannerKind::Combined;
        let clearance_m = if combined { self.clearance_m() } else { 0.0 };
        let stop = if combined {
            StopSweep {
                reaction_s: self.reaction_time_s,
                decel: l.decel_max,
                alpha: l.alpha_max,
                reach_m: reach(chair),
                // Contour points keep half a spacing more: the footprint between them.
                keep_m: self.stop_keep_m() + GRID_RESOLUTION_M as f64 / 2.0,
            }
        } else {
            StopSweep::NONE
        };
        let forward = ProfileLimits {
            v_max: self.v_max.min(l.v_max),
            omega_max: self.omega_max.min(l.omega_max),
            accel_max: self.accel_max.min(l.accel_max),
            decel_max: self.decel_max.min(l.decel_max),
            alpha_max: self.alpha_max.min(l.alpha_max),
            clearance_gain: self.clearance_gain,
            v_start: 0.0,
            stop,
            v_end: 0.0,
        };
        Ok(PlannerConfig {
            space: SearchSpace {
                l1_max: self.l1_max,
                l2_max: self.l2_max,
                delta: self.delta,
            },
            extended: ExtendedSpace {
                l3_max: self.l3_max,
                l3_step: self.l3_step,
                delta: self.extended_delta,
            },
            samples: self.samples,
            backward: self.backward.then(|| ProfileLimits {
                v_max: self.v_reverse_max.min(l.v_reverse_max),
                ..forward.clone()
            }),
            forward,
            clearance_m,
        })
    }

    /// The clearance the combined planner keeps from the occupied cells' squares on a
    /// footprint's contour points (on [`Squares`], which bounds the distance to the squares
    /// from below): the safety layer's margin (plus half its 2 mm sampling) and the tracking
    /// allowance, `k`, kept by every point between two contour points too — one at most `h`
    /// (a cell) from the nearer and off their line by at least √(d² − h²/4) when both keep
    /// d, so they keep √(k² + h²/4).
    pub fn clearance_m(&self) -> f64 {
        let k = self.stop_keep_m() + self.tracking_allowance_m;
        let h = GRID_RESOLUTION_M as f64;
        (k * k + h * h / 4.0).sqrt()
    }

    /// The clearance to the squares every point of the footprint keeps after any stop: the
    /// margin and half the 2 mm sampling. (The stop may use the tracking allowance: where a
    /// curve is tightest the chair is slow and on it.)
    fn stop_keep_m(&self) -> f64 {
        self.safety_margin_m + 0.001
    }

    /// The recovery's settings, beside the planner's `config`.
    pub fn recovery(&self, config: &PlannerConfig) -> RecoveryConfig {
        let slow = |l: &ProfileLimits| ProfileLimits {
            v_max: l.v_max.min(self.manoeuvre_v_max),
            ..l.clone()
        };
        let backward = config.backward.as_ref().unwrap_or(&config.forward);
        RecoveryConfig {
            manoeuvre: ManoeuvreConfig {
                clearance_m: config.clearance_m,
                max_expansions: self.manoeuvre_expansions,
                ..ManoeuvreConfig::default()
            },
            forward: slow(&config.forward),
            backward: slow(backward),
            turn: ProfileLimits {
                omega_max: config.forward.omega_max.min(TURN_OMEGA_MAX),
                alpha_max: config.forward.alpha_max.min(TURN_ALPHA_MAX),
                ..config.forward.clone()
            },
            stalled_after_s: self.stalled_after_s,
            back_off_m: self.back_off_m,
            retry_s: 1.0,
        }
    }
}

/// Turns on the spot are gentle: the footprint's far end moves at ≤ 0.45 m/s.
const TURN_OMEGA_MAX: f64 = 0.5;
const TURN_ALPHA_MAX: f64 = 0.8;

/// Distance of the footprint's farthest point from base_link, m.
fn reach(chair: &ChairConfig) -> f64 {
    let fp = &chair.geometry.footprint;
    fp.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max)
}

/// The newest message of each input, or `None`.
pub struct PlanningInputs<'a> {
    pub goal: Option<&'a NavGoal>,
    pub odom: Option<&'a Odometry>,
    pub grid: Option<&'a DistanceGrid>,
}

/// What one cycle decided, for logs and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanningOutcome {
    pub status: u32,
    /// `NAV_*`: curve, manoeuvre, backing off.
    pub activity: u32,
    pub stats: PlanStats,
    /// Distance and heading error to the goal, m and rad (when there is one).
    pub position_error: f64,
    pub heading_error: f64,
}

/// How the trajectory is found.
enum Method {
    /// The CBCPP, with the recovery of the combined planner (`None`: the thesis's alone).
    Cbcpp(Box<Planner>, Option<Box<Recovery>>),
    /// Reactive baselines: one (v, ω) per cycle, sent as the arc it drives for `ARC_S`.
    Dwa(DwaConfig, Box<ContourChecker>),
    Nd(NdConfig),
}

/// A reactive planner's command is sent as its arc over this long (it is replaced after
/// 100 ms and goes stale in control after 300 ms).
const ARC_S: f64 = 1.0;
const ARC_POINTS: usize = 26;

pub struct PlanningState {
    method: Method,
    position_tolerance: f64,
    heading_tolerance: f64,
    grid_timeout_ns: u64,
    odom_timeout_ns: u64,
    /// The goal being driven to (id, pose, speed), and whether it has been reached.
    goal: Option<(u32, Pose2, f64)>,
    reached: bool,
    /// Braking deceleration of a goal passed at speed (its run-out), m/s².
    run_out_decel: f64,
}

impl PlanningState {
    pub fn new(chair: &ChairConfig, params: &PlanningParams, config: PlannerConfig) -> Self {
        // The contour at the grid's cell size (thesis: 132 points at 2.5 cm).
        let res = GRID_RESOLUTION_M as f64;
        let f = &config.forward;
        let curves = || Box::new(Planner::new(config.clone(), &chair.geometry.footprint, res));
        let method = match params.planner {
            PlannerKind::Combined => Method::Cbcpp(
                curves(),
                Some(Box::new(Recovery::new(
                    params.recovery(&config),
                    &chair.geometry.footprint,
                    res,
                ))),
            ),
            PlannerKind::Cbcpp => Method::Cbcpp(curves(), None),
            PlannerKind::Dwa => Method::Dwa(
                DwaConfig {
                    v_max: f.v_max,
                    omega_max: f.omega_max,
                    accel: f.accel_max,
                    alpha: f.alpha_max,
                    brake_v: f.decel_max,
                    brake_omega: f.alpha_max,
                    ..DwaConfig::default()
                },
                Box::new(ContourChecker::new(&chair.geometry.footprint, res)),
            ),
            PlannerKind::Nd => {
                let [x0, x1, _, _] = chair.footprint_bounds();
                Method::Nd(NdConfig {
                    radius: params.nd_radius_m,
                    security: params.nd_security_m,
                    centre_x: (x0 + x1) / 2.0,
                    v_max: f.v_max,
                    omega_max: f.omega_max,
                    ..NdConfig::default()
                })
            }
        };
        Self {
            method,
            position_tolerance: params.position_tolerance_m,
            heading_tolerance: params.heading_tolerance_deg.to_radians(),
            grid_timeout_ns: (params.grid_timeout_ms * 1e6) as u64,
            odom_timeout_ns: (params.odom_timeout_ms * 1e6) as u64,
            goal: None,
            reached: false,
            run_out_decel: f.decel_max,
        }
    }

    /// One cycle at `now_ns`: writes `nav/trajectory` into `out` (header stamped `now_ns`).
    pub fn step(
        &mut self,
        now_ns: u64,
        inputs: &PlanningInputs,
        out: &mut Trajectory,
    ) -> PlanningOutcome {
        out.header = Header {
            seq: 0,
            stamp_ns: now_ns,
            origin_ns: now_ns,
        };
        out.count = 0;
        out.duration_s = 0.0;
        out.activity = NAV_NONE;
        out.stalled_s = 0.0;
        let mut outcome = PlanningOutcome {
            status: TRAJ_IDLE,
            activity: NAV_NONE,
            stats: PlanStats::default(),
            position_error: f64::NAN,
            heading_error: f64::NAN,
        };
        if let Some(g) = inputs.goal {
            let known = self.goal.map(|(id, ..)| id);
            if g.active == 0 {
                self.goal = None;
            } else if known != Some(g.goal_id) && pose_finite(&g.pose) {
                let speed = if g.speed.is_finite() {
                    g.speed.max(0.0)
                } else {
                    0.0
                };
                self.goal = Some((g.goal_id, g.pose, speed));
                self.reached = false;
                if let Method::Cbcpp(_, Some(r)) = &mut self.method {
                    r.reset();
                }
            }
        }
        let Some((goal_id, goal, goal_speed)) = self.goal else {
            out.goal_id = 0;
            out.status = TRAJ_IDLE;
            return outcome;
        };
        out.goal_id = goal_id;
        let status = |out: &mut Trajectory, outcome: &mut PlanningOutcome, s: u32| {
            out.status = s;
            outcome.status = s;
        };
        let Some(odom) = inputs
            .odom
            .filter(|o| age_ns(now_ns, o.header.stamp_ns) <= self.odom_timeout_ns)
            .filter(|o| pose_finite(&o.pose) && o.v.is_finite())
        else {
            status(out, &mut outcome, TRAJ_INPUT_FAULT);
            return outcome;
        };
        let pose = odom.pose;
        let (dx, dy) = (goal.x - pose.x, goal.y - pose.y);
        outcome.position_error = (dx * dx + dy * dy).sqrt();
        outcome.heading_error = normalize_angle(goal.theta - pose.theta);
        // The reactive baselines do not steer the heading: for them arrival is the position.
        let heading_ok = match self.method {
            Method::Cbcpp(..) => outcome.heading_error.abs() <= self.heading_tolerance,
            _ => true,
        };
        // A goal passed at speed is reached on the way through it, a little more loosely,
        // and the chair runs out straight along its heading until the next goal comes.
        if goal_speed > 0.0 {
            let passed = outcome.position_error <= self.position_tolerance.max(PASS_TOLERANCE_M)
                && outcome.heading_error.abs() <= self.heading_tolerance.max(PASS_HEADING_RAD);
            if self.reached || passed {
                self.reached = true;
                let v = odom.v.abs();
                let from = [pose.x, pose.y, goal.theta];
                out.count = run_out(from, v, self.run_out_decel, &mut out.points, 0) as u32;
                out.header.origin_ns = odom.header.origin_ns;
                status(out, &mut outcome, TRAJ_REACHED);
                return outcome;
            }
        }
        // Arrived: within the tolerances and at rest. A chair that enters the tolerances still
        // moving is given the goal itself, at standstill, to settle on (a new curve from a
        // few centimetres away would be all loops; a bare stop would overshoot).
        let within = outcome.position_error <= self.position_tolerance && heading_ok;
        let at_rest = odom.v.abs() <= 0.02 && odom.omega.abs() <= 0.05;
        if goal_speed <= 0.0 && (self.reached || (within && at_rest)) {
            self.reached = true;
            status(out, &mut outcome, TRAJ_REACHED);
            return outcome;
        }
        if within && goal_speed <= 0.0 {
            out.points[0] = TrajectoryPoint {
                x: goal.x,
                y: goal.y,
                theta: goal.theta,
                v: 0.0,
                omega: 0.0,
            };
            out.count = 1;
            out.header.origin_ns = odom.header.origin_ns;
            status(out, &mut outcome, TRAJ_FOLLOW);
            return outcome;
        }
        let field = inputs
            .grid
            .filter(|g| age_ns(now_ns, g.header.stamp_ns) <= self.grid_timeout_ns)
            .and_then(|g| {
                MillimetreGrid::new(
                    &g.cells_mm,
                    g.side as usize,
                    g.side as usize,
                    [g.origin_x, g.origin_y],
                    g.resolution as f64,
                )
                .filter(|_| g.side as usize == GRID_SIDE)
                .map(|f| (f, g.header.origin_ns))
            });
        let Some((field, grid_origin)) = field else {
            status(out, &mut outcome, TRAJ_INPUT_FAULT);
            return outcome;
        };
        out.header.origin_ns = grid_origin.min(odom.header.origin_ns);
        let start = [pose.x, pose.y, pose.theta];
        let command = match &mut self.method {
            Method::Cbcpp(..) => None,
            Method::Dwa(cfg, checker) => Some(dwa_command(
                cfg,
                checker,
                &field,
                start,
                (odom.v, odom.omega),
                [goal.x, goal.y],
            )),
            Method::Nd(cfg) => Some(nd_command(cfg, &field, start, [goal.x, goal.y]).map(|c| c.0)),
        };
        if let Some(command) = command {
            let Some((v, w)) = command.filter(|(v, w)| v.is_finite() && w.is_finite()) else {
                status(out, &mut outcome, TRAJ_NO_PATH);
                return outcome;
            };
            for (k, p) in out.points.iter_mut().take(ARC_POINTS).enumerate() {
                let t = ARC_S * k as f64 / (ARC_POINTS - 1) as f64;
                let [x, y, theta] = arc_pose(start, v, w, t);
                *p = TrajectoryPoint {
                    x,
                    y,
                    theta: normalize_angle(theta),
                    v,
                    omega: w,
                };
            }
            out.count = ARC_POINTS as u32;
            out.duration_s = ARC_S as f32;
            status(out, &mut outcome, TRAJ_FOLLOW);
            return outcome;
        }
        let Method::Cbcpp(planner, recovery) = &mut self.method else {
            return outcome;
        };
        let goal3 = [goal.x, goal.y, goal.theta];
        planner.config.forward.v_end = goal_speed.min(planner.config.forward.v_max);
        let decision = match recovery {
            Some(r) => {
                // The combined planner measures to the cells' squares, as the safety layer.
                let squares = Squares(&field);
                let d = r.step(now_ns, planner, &squares, start, odom.v, goal3, out);
                out.stalled_s = r.stalled_s(now_ns) as f32;
                d
            }
            None => {
                let (plan, stats) = planner.plan_moving(&field, start, odom.v, goal3);
                outcome.stats = stats;
                match plan {
                    Some(plan) => {
                        write_plan(&plan, out);
                        planner.recycle(plan);
                        Decision::Follow(NAV_CURVE)
                    }
                    None => Decision::NoPath,
                }
            }
        };
        match decision {
            Decision::Follow(activity) => {
                if goal_speed > 0.0 && activity == NAV_CURVE {
                    let n = out.count as usize;
                    let last = out.points[n.saturating_sub(1)];
                    let from = [last.x, last.y, last.theta];
                    let more = run_out(from, last.v, self.run_out_decel, &mut out.points, n);
                    out.count = more as u32;
                }
                out.activity = activity;
                outcome.activity = activity;
                status(out, &mut outcome, TRAJ_FOLLOW);
            }
            Decision::NoPath => status(out, &mut outcome, TRAJ_NO_PATH),
            Decision::Blocked => status(out, &mut outcome, TRAJ_BLOCKED),
        }
        outcome
    }
}

/// A goal passed at speed is reached within this (or the planning tolerance if larger).
const PASS_TOLERANCE_M: f64 = 0.15;
const PASS_HEADING_RAD: f64 = 0.175;
/// Spacing of a run-out's points, m.
const RUN_OUT_STEP_M: f64 = 0.05;

/// The run-out past a goal passed at speed `v`: straight along its heading from `from`,
/// braking at `decel` to rest, written into `points` from index `first` on (the point at
/// `first` is `from` itself when `first` is 0). Returns the new count.
fn run_out(
    from: [f64; 3],
    v: f64,
    decel: f64,
    points: &mut [TrajectoryPoint; MAX_TRAJECTORY_POINTS],
    first: usize,
) -> usize {
    let v = v.abs();
    let length = v * v / (2.0 * decel.max(0.1));
    let steps = ((length / RUN_OUT_STEP_M).ceil() as usize).max(1);
    let (s, c) = from[2].sin_cos();
    let mut n = first;
    let start = if first == 0 { 0 } else { 1 };
    for k in start..=steps {
        if n >= MAX_TRAJECTORY_POINTS {
            break;
        }
        let d = length * k as f64 / steps as f64;
        let left = (v * v - 2.0 * decel.max(0.1) * d).max(0.0).sqrt();
        points[n] = TrajectoryPoint {
            x: from[0] + d * c,
            y: from[1] + d * s,
            theta: from[2],
            v: left,
            omega: 0.0,
        };
        n += 1;
    }
    n
}

fn pose_finite(p: &Pose2) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()
}

/// `planning`: the CBCPP (thesis chapter 4) — every cycle a trajectory from the chair's pose to
/// the current goal (`nav/goal`) on the newest distance grid (`grid/distance`), published as
/// `nav/trajectory`; or, just as explicitly, why there is none.
impl rolland_process::Process for PlanningState {
    const BINARY: &'static str = "rolland-planning";
    type Params = PlanningParams;
    type Resource = ();
    type Ports<B: Bus> = PlanningPorts<B>;

    fn check(params: &PlanningParams, setting: &Setting) -> Result<(), SetupError> {
        let config = params.config(setting.chair, setting.name);
        config.map(|_| ()).map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<PlanningPorts<B>, PortError> {
        Ok(PlanningPorts {
            goal: bus.reader(topics::NAV_GOAL)?,
            odom: bus.reader(topics::ODOM)?,
            grid: bus.reader(topics::GRID_DISTANCE)?,
            trajectory: bus.writer(topics::NAV_TRAJECTORY)?,
        })
    }
    fn set_up(params: &PlanningParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let config = params.config(setting.chair, setting.name);
        let config = config.map_err(SetupError::Params)?;
        Ok(PlanningState::new(setting.chair, params, config))
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut PlanningPorts<B>) -> Result<(), StepError> {
        p.goal.refresh()?;
        p.odom.refresh()?;
        p.grid.refresh()?;
        let inputs = PlanningInputs {
            goal: p.goal.latest(),
            odom: p.odom.latest(),
            grid: p.grid.latest(),
        };
        p.trajectory.write(None, |t| {
            self.step(now_ns, &inputs, t);
        })?;
        Ok(())
    }
}

/// The ports of [`PlanningState`] as a process.
pub struct PlanningPorts<B: Bus> {
    goal: B::Reader<NavGoal>,
    odom: B::Reader<Odometry>,
    grid: B::Reader<DistanceGrid>,
    trajectory: B::Writer<Trajectory>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An empty 7.5 m square around the chair, stamped `stamp`.
    fn open_grid(stamp: u64) -> Box<DistanceGrid> {
        let mut g = DistanceGrid::boxed();
        g.header.stamp_ns = stamp;
        g.header.origin_ns = stamp;
        g.side = GRID_SIDE as u32;
        g.resolution = GRID_RESOLUTION_M;
        g.origin_x = -3.75;
        g.origin_y = -3.75;
        g.cells_mm.fill(5000);
        g.nearest.fill(NO_CELL);
        g
    }

    fn odom(stamp: u64) -> Odometry {
        Odometry {
            header: Header {
                seq: 1,
                stamp_ns: stamp,
                origin_ns: stamp,
            },
            ..Default::default()
        }
    }

    fn goal(id: u32, x: f64) -> NavGoal {
        NavGoal {
            pose: Pose2::new(x, 0.5, 0.0),
            goal_id: id,
            active: 1,
            ..Default::default()
        }
    }

    fn state() -> PlanningState {
        let chair = ChairConfig::rolland3();
        let params = PlanningParams {
            delta: 0.25,
            ..PlanningParams::default()
        };
        let config = params.config(&chair, "planning").unwrap();
        PlanningState::new(&chair, &params, config)
    }

    #[test]
    fn a_stale_grid_or_odometry_gives_no_trajectory_and_says_why() {
        let mut s = state();
        let mut out = Trajectory::boxed();
        let now = 1_000_000_000;
        let g = goal(1, 2.0);
        let fresh = open_grid(now - 20_000_000);
        let o = odom(now - 5_000_000);
        let inputs = PlanningInputs {
            goal: Some(&g),
            odom: Some(&o),
            grid: Some(&fresh),
        };
        // Negative control: fresh inputs give a trajectory to the goal.
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_FOLLOW);
        assert!(out.count > 2 && out.status == TRAJ_FOLLOW && out.goal_id == 1);
        let last = out.points[out.count as usize - 1];
        assert!((last.x - 2.0).abs() < 1e-9 && (last.y - 0.5).abs() < 1e-9);
        let stale = open_grid(now - 300_000_000);
        for inputs in [
            PlanningInputs {
                grid: Some(&stale),
                ..inputs
            },
            PlanningInputs {
                grid: None,
                ..inputs
            },
            PlanningInputs {
                odom: None,
                ..inputs
            },
        ] {
            let outcome = s.step(now, &inputs, &mut out);
            assert_eq!(
                (outcome.status, out.status, out.count),
                (TRAJ_INPUT_FAULT, TRAJ_INPUT_FAULT, 0)
            );
        }
        let mut bad = open_grid(now);
        bad.resolution = f32::NAN;
        let outcome = s.step(
            now,
            &PlanningInputs {
                grid: Some(&bad),
                ..inputs
            },
            &mut out,
        );
        assert_eq!(outcome.status, TRAJ_INPUT_FAULT);
    }

    #[test]
    fn no_goal_is_idle_a_reached_goal_holds_and_a_cancel_ends_it() {
        let mut s = state();
        let mut out = Trajectory::boxed();
        let now = 1_000_000_000;
        let grid = open_grid(now);
        let o = odom(now);
        let mut inputs = PlanningInputs {
            goal: None,
            odom: Some(&o),
            grid: Some(&grid),
        };
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_IDLE);
        let here = NavGoal {
            pose: Pose2::new(0.03, 0.0, 0.02),
            ..goal(2, 0.0)
        };
        inputs.goal = Some(&here);
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_REACHED);
        let cancel = NavGoal { active: 0, ..here };
        inputs.goal = Some(&cancel);
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_IDLE);
        assert_eq!(out.count, 0);
    }

    #[test]
    fn a_goal_passed_at_speed_is_approached_at_speed_and_run_out_past() {
        let mut s = state();
        let mut out = Trajectory::boxed();
        let now = 1_000_000_000;
        let grid = open_grid(now);
        let o = odom(now);
        let moving = NavGoal {
            speed: 0.5,
            ..goal(3, 2.0)
        };
        let inputs = PlanningInputs {
            goal: Some(&moving),
            odom: Some(&o),
            grid: Some(&grid),
        };
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_FOLLOW);
        let pts = &out.points[..out.count as usize];
        let at_goal = pts
            .iter()
            .position(|p| (p.x - 2.0).abs() < 1e-9 && (p.y - 0.5).abs() < 1e-9)
            .expect("the goal is on the way");
        assert!(pts[at_goal].v > 0.3, "passed at speed: {:?}", pts[at_goal]);
        let last = pts[pts.len() - 1];
        assert!(
            last.x > 2.05 && last.v == 0.0,
            "a run-out past it: {last:?}"
        );
        // Passing it counts as reached, with the run-out still to follow.
        let there = Odometry {
            pose: Pose2::new(2.02, 0.5, 0.0),
            v: 0.5,
            ..odom(now)
        };
        let inputs = PlanningInputs {
            odom: Some(&there),
            ..inputs
        };
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_REACHED);
        assert!(out.count > 1 && out.points[0].v > 0.3);
        // Negative control: a goal to stop at is approached to rest.
        let mut s = state();
        let stop = goal(4, 2.0);
        let inputs = PlanningInputs {
            goal: Some(&stop),
            odom: Some(&o),
            grid: Some(&grid),
        };
        assert_eq!(s.step(now, &inputs, &mut out).status, TRAJ_FOLLOW);
        let last = out.points[out.count as usize - 1];
        assert!((last.x - 2.0).abs() < 1e-9 && last.v == 0.0, "{last:?}");
    }

    #[test]
    fn bad_parameters_name_their_field() {
        let chair = ChairConfig::rolland3();
        let e = PlanningParams {
            delta: 0.0,
            ..PlanningParams::default()
        }
        .config(&chair, "planning")
        .unwrap_err();
        assert!(e.contains("processes.planning.params.delta"), "{e}");
        let e = PlanningParams {
            samples: 1000,
            ..PlanningParams::default()
        }
        .config(&chair, "planning")
        .unwrap_err();
        assert!(e.contains("samples"), "{e}");
    }
}
