//! What planning does when one curve is not enough (the default planner): the CBCPP first,
//! as the thesis plans; where it has no free curve, a manoeuvre (Hybrid-A*, forwards and
//! backwards, finishing with a CBCPP curve); and when the chair makes no progress on what it
//! follows — the safety layer holds it — it backs off along its own way and searches a
//! manoeuvre from there. What it does is said on every `nav/trajectory` (`activity`,
//! `stalled_s`); it reports `no path` only when no manoeuvre exists either.

use rolland_chair::normalize_angle;
use rolland_messages::*;
use rolland_planning::{
    poses_are_free, poses_profile_into, turn_profile_into, ContourChecker, Direction,
    DistanceField, Inflated, Manoeuvre, ManoeuvreConfig, ManoeuvrePlanner, ManoeuvrePose, Motion,
    Plan, Planner, ProfileLimits, TrajectorySample,
};

/// Settings of the recovery (from the planning parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryConfig {
    pub manoeuvre: ManoeuvreConfig,
    /// Limits of manoeuvres and backing off (slower than a curve's).
    pub forward: ProfileLimits,
    pub backward: ProfileLimits,
    /// Turns on the spot: `omega_max` and `alpha_max` count.
    pub turn: ProfileLimits,
    /// Following without moving 5 cm or turning 5° for this long is a stall, s.
    pub stalled_after_s: f64,
    /// How far to back off along the chair's own way, m.
    pub back_off_m: f64,
    /// Where neither a curve nor a manoeuvre was found, both are tried again after this
    /// long, s.
    pub retry_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Curve,
    /// Driving segment `.0` of the manoeuvre (or of the way back, when backing off).
    Manoeuvre(usize),
    /// Search a manoeuvre without trying a curve first (after backing off).
    Search,
}

/// What the recovery decided this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// `nav/trajectory` holds the points to follow; the activity is `NAV_*`.
    Follow(u32),
    NoPath,
    Blocked,
}

/// The chair's way so far: a pose every few centimetres or degrees, newest last.
#[derive(Debug, Default)]
struct Trail {
    poses: Vec<[f64; 3]>,
}

const TRAIL_SPACING_M: f64 = 0.025;
const TRAIL_SPACING_RAD: f64 = 0.05;
const TRAIL_POSES: usize = 240;
/// Between two trail poses closer than this the chair turned on the spot, m.
const TRAIL_TURN_M: f64 = 0.01;

impl Trail {
    fn record(&mut self, p: [f64; 3]) {
        let far = self.poses.last().is_none_or(|q| {
            (p[0] - q[0]).hypot(p[1] - q[1]) >= TRAIL_SPACING_M
                || normalize_angle(p[2] - q[2]).abs() >= TRAIL_SPACING_RAD
        });
        if far {
            if self.poses.len() == TRAIL_POSES {
                self.poses.remove(0);
            }
            self.poses.push(p);
        }
    }
}

/// The pose progress is measured from, and since when the chair has not left it.
#[derive(Debug, Clone, Copy)]
struct Progress {
    mark: [f64; 3],
    since_ns: u64,
}

const PROGRESS_M: f64 = 0.05;
const PROGRESS_RAD: f64 = 0.087;
/// A segment is done when the chair is this close to its end, at rest.
const SEGMENT_END_M: f64 = 0.10;
/// A turn on the spot is done within this of its heading, rad.
const TURN_END_RAD: f64 = 0.05;
/// A radian of heading counts as this far when the nearest pose of a turn is looked for, m.
const TURN_WEIGHT_M: f64 = 0.5;
const AT_REST_V: f64 = 0.03;

pub struct Recovery {
    config: RecoveryConfig,
    planner: ManoeuvrePlanner,
    /// The manoeuvre driven, or the way back when `backing_off`.
    manoeuvre: Manoeuvre,
    backing_off: bool,
    mode: Mode,
    trail: Trail,
    progress: Option<Progress>,
    /// The last cycle sent something to follow.
    following: bool,
    /// No search before this (one found nothing).
    search_after_ns: u64,
    /// The index reached on the segment driven (the chair only moves on along it).
    reached: usize,
    samples: Vec<TrajectorySample>,
    clearance: Vec<f64>,
    /// The poses followed this cycle (the chair's own, then the rest of the segment).
    way: Vec<ManoeuvrePose>,
    /// Counts for the report: manoeuvres found, back-offs started.
    pub manoeuvres: u32,
    pub back_offs: u32,
}

impl Recovery {
    pub fn new(config: RecoveryConfig, footprint: &[[f64; 2]], spacing: f64) -> Self {
        Self {
            planner: ManoeuvrePlanner::new(config.manoeuvre.clone(), footprint, spacing),
            config,
            manoeuvre: Manoeuvre::default(),
            backing_off: false,
            mode: Mode::Curve,
            trail: Trail {
                poses: Vec::with_capacity(TRAIL_POSES),
            },
            progress: None,
            following: false,
            search_after_ns: 0,
            reached: 0,
            samples: Vec::new(),
            clearance: Vec::new(),
            way: Vec::new(),
            manoeuvres: 0,
            back_offs: 0,
        }
    }

    /// A new goal: start with a curve again.
    pub fn reset(&mut self) {
        self.mode = Mode::Curve;
        self.backing_off = false;
        self.progress = None;
        self.search_after_ns = 0;
    }

    /// How long the chair has not moved on, s — counted while it is meant to follow.
    pub fn stalled_s(&self, now_ns: u64) -> f64 {
        self.progress
            .map_or(0.0, |p| now_ns.saturating_sub(p.since_ns) as f64 * 1e-9)
    }

    fn note_progress(&mut self, now_ns: u64, pose: [f64; 3]) {
        let moved = |p: &Progress| {
            (pose[0] - p.mark[0]).hypot(pose[1] - p.mark[1]) >= PROGRESS_M
                || normalize_angle(pose[2] - p.mark[2]).abs() >= PROGRESS_RAD
        };
        if self.progress.as_ref().is_none_or(moved) {
            self.progress = Some(Progress {
                mark: pose,
                since_ns: now_ns,
            });
        }
    }

    /// One cycle: the trajectory to follow into `out`, or why there is none.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        now_ns: u64,
        curves: &mut Planner,
        field: &impl DistanceField,
        pose: [f64; 3],
        v: f64,
        goal: [f64; 3],
        out: &mut Trajectory,
    ) -> Decision {
        self.trail.record(pose);
        // A stall is counted only while there is something to follow.
        if !self.following {
            self.progress = None;
        }
        self.note_progress(now_ns, pose);
        let d = self.decide(now_ns, curves, field, pose, v, goal, out);
        self.following = matches!(d, Decision::Follow(_));
        d
    }

    #[allow(clippy::too_many_arguments)]
    fn decide(
        &mut self,
        now_ns: u64,
        curves: &mut Planner,
        field: &impl DistanceField,
        pose: [f64; 3],
        v: f64,
        goal: [f64; 3],
        out: &mut Trajectory,
    ) -> Decision {
        if self.stalled_s(now_ns) >= self.config.stalled_after_s {
            self.progress = None;
            if self.backing_off {
                // Backing off made no progress either: stand, and start again with a curve.
                self.backing_off = false;
                self.mode = Mode::Curve;
                return Decision::Blocked;
            }
            return self.start_back_off(curves.checker(), field, pose, v, out);
        }
        let c = Cycle {
            field,
            pose,
            v,
            goal,
        };
        match self.mode {
            Mode::Manoeuvre(i) => self.manoeuvre_step(now_ns, curves, &c, i, out),
            // Neither a curve nor a manoeuvre a moment ago: both are tried again once the
            // retry time is up (a planning cycle that finds nothing costs the most).
            Mode::Curve if now_ns < self.search_after_ns => Decision::NoPath,
            Mode::Curve => match self.curve(curves, &c, out) {
                Some(d) => d,
                None => self.search(now_ns, curves, &c, out),
            },
            Mode::Search => self.search(now_ns, curves, &c, out),
        }
    }

    fn manoeuvre_step<F: DistanceField>(
        &mut self,
        now_ns: u64,
        curves: &mut Planner,
        c: &Cycle<F>,
        i: usize,
        out: &mut Trajectory,
    ) -> Decision {
        let Some(seg) = self.manoeuvre.segments.get(i) else {
            if std::mem::take(&mut self.backing_off) {
                self.mode = Mode::Search;
                self.search_after_ns = 0;
                return self.search(now_ns, curves, c, out);
            }
            // The manoeuvre is done (or went as far as it could): a curve, or a new search
            // next cycle.
            self.mode = Mode::Curve;
            self.search_after_ns = 0;
            return self.curve(curves, c, out).unwrap_or(Decision::NoPath);
        };
        let (pose, v) = (c.pose, c.v);
        let finished = |e: ManoeuvrePose| match seg.motion {
            Motion::Turn => {
                normalize_angle(e[2] - pose[2]).abs() <= TURN_END_RAD && v.abs() <= AT_REST_V
            }
            Motion::Drive(_) => {
                (e[0] - pose[0]).hypot(e[1] - pose[1]) <= SEGMENT_END_M && v.abs() <= AT_REST_V
            }
        };
        if seg.poses.last().copied().is_some_and(finished) {
            // A manoeuvre to the goal is driven to its end (a curve tried at every change of
            // motion took the chair back and forth between the two in tight doors).
            self.mode = Mode::Manoeuvre(i + 1);
            self.reached = 0;
            return self.manoeuvre_step(now_ns, curves, c, i + 1, out);
        }
        // One that only gets nearer gives way to the first curve.
        if self.manoeuvre.partial && !self.backing_off {
            if let Some(d) = self.curve(curves, c, out) {
                return d;
            }
        }
        let segments = std::mem::take(&mut self.manoeuvre.segments);
        let seg = &segments[i];
        let free = self.follow(curves.checker(), c, &seg.poses, seg.motion, out);
        self.manoeuvre.segments = segments;
        match (free, self.backing_off) {
            (true, false) => Decision::Follow(NAV_MANOEUVRE),
            (true, true) => Decision::Follow(NAV_BACKING_OFF),
            (false, true) => {
                self.backing_off = false;
                self.mode = Mode::Curve;
                Decision::Blocked
            }
            (false, false) => {
                // Something new on the way: search again from here.
                self.search_after_ns = 0;
                self.search(now_ns, curves, c, out)
            }
        }
    }

    /// The CBCPP's curve, written out, or `None` when it has no free curve.
    fn curve<F: DistanceField>(
        &mut self,
        curves: &mut Planner,
        c: &Cycle<F>,
        out: &mut Trajectory,
    ) -> Option<Decision> {
        let (plan, _) = curves.plan_moving(c.field, c.pose, c.v, c.goal);
        let plan = plan?;
        write_plan(&plan, out);
        curves.recycle(plan);
        self.mode = Mode::Curve;
        Some(Decision::Follow(NAV_CURVE))
    }

    fn search<F: DistanceField>(
        &mut self,
        now_ns: u64,
        curves: &mut Planner,
        c: &Cycle<F>,
        out: &mut Trajectory,
    ) -> Decision {
        if now_ns < self.search_after_ns {
            return Decision::NoPath;
        }
        let (found, _) = self
            .planner
            .plan(c.field, c.pose, c.goal, &mut self.manoeuvre);
        if !found {
            self.search_after_ns = now_ns + (self.config.retry_s * 1e9) as u64;
            self.mode = Mode::Curve;
            return Decision::NoPath;
        }
        self.manoeuvres += 1;
        self.backing_off = false;
        self.mode = Mode::Manoeuvre(0);
        self.reached = 0;
        self.manoeuvre_step(now_ns, curves, c, 0, out)
    }

    fn start_back_off(
        &mut self,
        checker: &ContourChecker,
        field: &impl DistanceField,
        pose: [f64; 3],
        v: f64,
        out: &mut Trajectory,
    ) -> Decision {
        if !self.way_back(pose) {
            self.mode = Mode::Curve;
            return Decision::Blocked;
        }
        self.back_offs += 1;
        self.backing_off = true;
        self.mode = Mode::Manoeuvre(0);
        self.reached = 0;
        let c = Cycle {
            field,
            pose,
            v,
            goal: pose,
        };
        let segments = std::mem::take(&mut self.manoeuvre.segments);
        let seg = &segments[0];
        let free = self.follow(checker, &c, &seg.poses, seg.motion, out);
        self.manoeuvre.segments = segments;
        if free {
            Decision::Follow(NAV_BACKING_OFF)
        } else {
            self.backing_off = false;
            self.mode = Mode::Curve;
            Decision::Blocked
        }
    }

    /// The chair's own way back from `pose`, up to `back_off_m` driven, as a manoeuvre (its
    /// turns on the spot turned back on the spot); `false` if there is none.
    fn way_back(&mut self, pose: [f64; 3]) -> bool {
        self.manoeuvre.clear();
        let t = &self.trail.poses;
        let mut last = [pose[0], pose[1], pose[2], 0.0];
        let mut length = 0.0;
        for q in t.iter().rev() {
            let ds = (q[0] - last[0]).hypot(q[1] - last[1]);
            let turn = normalize_angle(q[2] - last[2]);
            if ds < 1e-3 && turn.abs() < 1e-3 {
                continue;
            }
            let motion = if ds < TRAIL_TURN_M {
                Motion::Turn
            } else {
                // Back the way it came: against the heading if it came forwards.
                let along = (q[0] - last[0]) * last[2].cos() + (q[1] - last[1]) * last[2].sin();
                Motion::Drive(if along < 0.0 {
                    Direction::Backward
                } else {
                    Direction::Forward
                })
            };
            if self.manoeuvre.segments.is_empty() {
                self.manoeuvre.push(motion, last);
            }
            let kappa = match motion {
                Motion::Turn => 0.0,
                Motion::Drive(Direction::Forward) => turn / ds,
                Motion::Drive(Direction::Backward) => -turn / ds,
            };
            let p = [q[0], q[1], q[2], kappa];
            self.manoeuvre.push(motion, p);
            last = p;
            length += ds;
            if length >= self.config.back_off_m {
                break;
            }
        }
        length >= 0.05
    }

    /// The rest of `poses` from the chair on, with its speed profile, into `out`; `false` if
    /// it is no longer free (the chair's own clearance kept where it has less).
    fn follow<F: DistanceField>(
        &mut self,
        checker: &ContourChecker,
        c: &Cycle<F>,
        poses: &[ManoeuvrePose],
        motion: Motion,
        out: &mut Trajectory,
    ) -> bool {
        let (field, pose, v) = (c.field, c.pose, c.v);
        // Nearest by position and, on a turn, by heading.
        let d2 = |p: &ManoeuvrePose| {
            let turn = normalize_angle(p[2] - pose[2]) * TURN_WEIGHT_M;
            (p[0] - pose[0]).powi(2) + (p[1] - pose[1]).powi(2) + turn * turn
        };
        let from = self.reached.min(poses.len().saturating_sub(1));
        let mut k = from;
        for (i, p) in poses.iter().enumerate().skip(from) {
            if d2(p) < d2(&poses[k]) {
                k = i;
            }
        }
        self.reached = k;
        let rest = &poses[k..];
        let (s, co) = pose[2].sin_cos();
        let own = checker.clearance(field, pose[0], pose[1], co, s, 1.0);
        let by = self.config.manoeuvre.clearance_m.min(own - 0.002).max(0.0);
        let xyz = rest.iter().map(|p| [p[0], p[1], p[2]]);
        if !poses_are_free(xyz, checker, &Inflated { field, by }) {
            return false;
        }
        let dir = match motion {
            Motion::Turn => {
                self.clearance.clear();
                self.clearance
                    .extend(rest.iter().map(|p| {
                        checker.clearance(field, p[0], p[1], p[2].cos(), p[2].sin(), 1.0)
                    }));
                turn_profile_into(rest, &self.clearance, &self.config.turn, &mut self.samples);
                write_samples(&self.samples, out);
                return true;
            }
            Motion::Drive(dir) => dir,
        };
        let mut limits = match dir {
            Direction::Forward => self.config.forward.clone(),
            Direction::Backward => self.config.backward.clone(),
        };
        let moving_along = match dir {
            Direction::Forward => v,
            Direction::Backward => -v,
        };
        limits.v_start = moving_along.max(0.0);
        // The way from where the chair is: its own pose first, so that a chair at rest short
        // of the first point is given the speed of the way ahead.
        self.way.clear();
        let behind = rest.first().is_some_and(|p| {
            let ahead = (p[0] - pose[0]) * p[2].cos() + (p[1] - pose[1]) * p[2].sin();
            match dir {
                Direction::Forward => ahead > 0.005,
                Direction::Backward => ahead < -0.005,
            }
        });
        if behind {
            self.way.push([pose[0], pose[1], pose[2], rest[0][3]]);
        }
        self.way.extend_from_slice(rest);
        self.clearance.clear();
        self.clearance.extend(
            self.way
                .iter()
                .map(|p| checker.clearance(field, p[0], p[1], p[2].cos(), p[2].sin(), 1.0)),
        );
        poses_profile_into(&self.way, &self.clearance, dir, &limits, &mut self.samples);
        write_samples(&self.samples, out);
        true
    }
}

/// The inputs of one cycle.
struct Cycle<'a, F: DistanceField> {
    field: &'a F,
    pose: [f64; 3],
    v: f64,
    goal: [f64; 3],
}

/// A plan's trajectory into `out` (its points and duration).
pub fn write_plan(plan: &Plan, out: &mut Trajectory) {
    let n = plan.trajectory.len().min(MAX_TRAJECTORY_POINTS);
    for (dst, s) in out.points.iter_mut().zip(&plan.trajectory[..n]) {
        *dst = point(s);
    }
    out.count = n as u32;
    out.duration_s = plan.cost as f32;
}

/// Samples into `out`, every k-th when there are more than it holds (the last always).
fn write_samples(samples: &[TrajectorySample], out: &mut Trajectory) {
    let n = samples.len();
    if n == 0 {
        out.count = 0;
        return;
    }
    let stride = n.div_ceil(MAX_TRAJECTORY_POINTS - 1).max(1);
    let mut count = 0;
    for s in samples.iter().step_by(stride) {
        out.points[count] = point(s);
        count += 1;
    }
    if !(n - 1).is_multiple_of(stride) {
        out.points[count] = point(&samples[n - 1]);
        count += 1;
    }
    out.count = count as u32;
    out.duration_s = samples[n - 1].t as f32;
}

fn point(s: &TrajectorySample) -> TrajectoryPoint {
    TrajectoryPoint {
        x: s.x,
        y: s.y,
        theta: s.theta,
        v: s.v,
        omega: s.omega,
    }
}
