//! Turns what a run publishes into its report: ground truth from `sim/truth`, stops from
//! `supervisor/stop`, process figures from heartbeats and `supervisor/state`, and the
//! scan-to-`cmd/safe` latency from `origin_ns`.

use crate::report::*;
use rolland_messages::*;
use std::collections::{BTreeMap, BTreeSet};

/// Speeds below these count as "at rest".
const REST_V: f64 = 1e-3;
const REST_OMEGA: f64 = 1e-3;
/// Cap on stored per-cycle samples per process (a day-long run keeps its first samples).
const MAX_SAMPLES: usize = 2_000_000;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrailPoint {
    pub t_s: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
}

#[derive(Debug, Clone)]
struct PendingStop {
    report: StopReport,
    since_ns: u64,
    start_distance: Option<f64>,
    pose: [f64; 3],
}

#[derive(Debug, Default, Clone)]
struct ProcRecord {
    critical: bool,
    /// Per instance (pid): newest cycles and overruns.
    instances: BTreeMap<u32, (u64, u64)>,
    exec_ns: Vec<u64>,
    restarts: u32,
    state: u32,
    rt_refused: u32,
}

pub struct Recorder {
    epoch_ns: u64,
    truth: Option<SimTruth>,
    trail: Vec<TrailPoint>,
    last_trail_ns: u64,
    collision_points: Vec<[f64; 2]>,
    was_in_collision: bool,
    stop_seen: (u32, u32, u64),
    cleared_once: bool,
    pending: Vec<PendingStop>,
    stops: Vec<(StopReport, [f64; 3])>,
    scans: BTreeSet<u64>,
    faults: Vec<FaultReport>,
    last_check: Option<(u64, u32)>,
    /// The newest trajectory has points to drive (autonomous driving).
    autonomous: bool,
    was_backing_off: bool,
    safety: SafetyReport,
    hmi: HmiReport,
    bci: BciReport,
    devices: BTreeMap<String, DeviceReport>,
    /// The light looked at (`sim/truth`), since when, and whether its command came.
    bci_look: (u32, u64, bool),
    bci_answer_s: Vec<f64>,
    /// The newest `hmi/status` (stamp, state).
    hmi_last: Option<(u64, u32)>,
    /// The route choice's newest note.
    hmi_note: Option<u32>,
    latencies_ns: Vec<u64>,
    procs: BTreeMap<String, ProcRecord>,
    navigation: NavigationReport,
    moving_forward: Option<bool>,
    odom_pose: Option<[f64; 3]>,
    /// Faults whose outcome is still open: index into `faults`, injection time, progress.
    watching: Vec<WatchedFault>,
    decel_max: f64,
    walkers: Vec<Vec<[f64; 2]>>,
    /// The floor plan's doors, how near the chair came to each, m, and the newest doors found.
    annotated_doors: Vec<(rolland_routegraph::Door, f64)>,
    doors_found: Vec<FoundDoor>,
    desired_moving: bool,
    /// Stamp of the newest `supervisor/stop` seen.
    last_stop_ns: u64,
    /// Per process: (pid, series) of resident-set samples.
    memory: BTreeMap<String, (u32, MemoryReport)>,
    voronoi: Vec<VoronoiFrame>,
    route_sets: Vec<RouteSetFrame>,
    localisation: LocalisationRecord,
    /// Per journey: its report, the truth's distance when it began, the newest stamp.
    journeys: Vec<(u32, JourneyReport, f64, u64)>,
}

/// Sums over the corrections of a run, and the newest one's stamp and status.
#[derive(Debug, Default, Clone)]
struct LocalisationRecord {
    report: LocalisationReport,
    tracked: u64,
    error_sum: f64,
    heading_sum: f64,
    last: Option<(u64, u32)>,
}

/// One `graph/voronoi` as published, with the chair's odometry and true pose when it came:
/// its places (odometry frame) can be put on the world (`world = truth · odom⁻¹ · place`).
#[derive(Debug, Clone)]
pub struct VoronoiFrame {
    pub t_s: f64,
    pub odom: [f64; 3],
    pub truth: [f64; 3],
    pub places: Vec<GraphNode>,
    pub segments: Vec<GraphEdge>,
}

impl VoronoiFrame {
    /// Its places that are not frontiers, and the chair, on the world: `truth · odom⁻¹ · p`.
    pub fn observed(&self) -> rolland_routegraph::Observed {
        let places = self
            .places
            .iter()
            .filter(|p| p.frontier == 0)
            .map(|p| on_world(self.odom, self.truth, [p.x as f64, p.y as f64]))
            .collect();
        rolland_routegraph::Observed {
            chair: [self.truth[0], self.truth[1]],
            places,
        }
    }
}

/// `p` of the odometry frame on the world, the chair being at `odom` and truly at `truth`.
fn on_world(odom: [f64; 3], truth: [f64; 3], p: [f64; 2]) -> [f64; 2] {
    let (s, c) = (truth[2] - odom[2]).sin_cos();
    let (dx, dy) = (p[0] - odom[0], p[1] - odom[1]);
    [truth[0] + c * dx - s * dy, truth[1] + s * dx + c * dy]
}

/// One `hmi/routes` as published: names and targets (odometry frame), with the chair's
/// odometry and true pose when it came.
#[derive(Debug, Clone)]
pub struct RouteSetFrame {
    pub t_s: f64,
    pub odom: [f64; 3],
    pub truth: [f64; 3],
    pub routes: Vec<(String, [f64; 2])>,
}

impl RouteSetFrame {
    /// The names and targets on the world.
    pub fn named(&self) -> rolland_routegraph::NamedRoutes {
        rolland_routegraph::NamedRoutes {
            t_s: self.t_s,
            chair: [self.truth[0], self.truth[1]],
            routes: (self.routes.iter())
                .map(|(n, at)| (n.clone(), on_world(self.odom, self.truth, *at)))
                .collect(),
        }
    }
}

#[derive(Debug, Clone)]
struct WatchedFault {
    index: usize,
    t_ns: u64,
    detected_ns: Option<u64>,
    start_distance: Option<f64>,
    rest_ns: Option<u64>,
    /// Stop orders after this are not this fault's.
    window_end_ns: u64,
    /// Watching ends this long after rest without the chair driving again.
    done: bool,
}

/// Above this the chair counts as driving again after a fault, m/s.
const DRIVING_V: f64 = 0.05;
/// A stop order counts as a fault's detection only this soon after the fault ended, ns
/// (instantaneous faults: after the injection).
const DETECTION_WINDOW_NS: u64 = 1_000_000_000;

impl Recorder {
    pub fn new(epoch_ns: u64, processes: &[(String, bool)]) -> Self {
        let procs = processes
            .iter()
            .map(|(n, c)| {
                (
                    n.clone(),
                    ProcRecord {
                        critical: *c,
                        ..Default::default()
                    },
                )
            })
            .collect();
        Self {
            epoch_ns,
            truth: None,
            trail: Vec::new(),
            last_trail_ns: 0,
            collision_points: Vec::new(),
            was_in_collision: false,
            stop_seen: (1, CAUSE_NOT_STARTED, 0),
            cleared_once: false,
            pending: Vec::new(),
            stops: Vec::new(),
            scans: BTreeSet::new(),
            faults: Vec::new(),
            last_check: None,
            autonomous: false,
            was_backing_off: false,
            safety: SafetyReport::default(),
            hmi: HmiReport {
                input: "none".into(),
                ..Default::default()
            },
            bci: BciReport::default(),
            devices: BTreeMap::new(),
            bci_look: (0, 0, false),
            bci_answer_s: Vec::new(),
            hmi_last: None,
            hmi_note: None,
            latencies_ns: Vec::new(),
            procs,
            navigation: NavigationReport::default(),
            moving_forward: None,
            odom_pose: None,
            watching: Vec::new(),
            decel_max: 1.5,
            walkers: Vec::new(),
            annotated_doors: Vec::new(),
            doors_found: Vec::new(),
            desired_moving: false,
            last_stop_ns: 0,
            memory: BTreeMap::new(),
            voronoi: Vec::new(),
            route_sets: Vec::new(),
            localisation: LocalisationRecord::default(),
            journeys: Vec::new(),
        }
    }

    /// The deceleration limit the braking distance of a fault outcome is computed with.
    pub fn with_decel_max(mut self, decel_max: f64) -> Self {
        self.decel_max = decel_max;
        self
    }

    /// The scenario's people walking, drawn with the run.
    pub fn with_walkers(mut self, scenario: &rolland_world::scenario::Scenario) -> Self {
        self.walkers = scenario.walkers.iter().map(|w| w.path.clone()).collect();
        self
    }

    /// The floor plan's annotated doors, to score the doors found against.
    pub fn with_doors(mut self, doors: Vec<rolland_routegraph::Door>) -> Self {
        self.annotated_doors = doors.into_iter().map(|d| (d, f64::INFINITY)).collect();
        self
    }

    /// The doors found so far (`map/doors`).
    pub fn on_doors(&mut self, d: &DoorList) {
        self.doors_found.clear();
        let n = (d.count as usize).min(MAX_DOORS);
        self.doors_found.extend_from_slice(&d.doors[..n]);
    }

    fn door_report(&self) -> DoorReport {
        let mut r = DoorReport::default();
        for (i, (d, nearest)) in self.annotated_doors.iter().enumerate() {
            let seen = self
                .doors_found
                .iter()
                .any(|f| f.annotated as usize == i + 1);
            match (seen, *nearest <= DOOR_PASSED_M) {
                (true, _) => r.found.push(d.name.clone()),
                (false, true) => r.missed.push(d.name.clone()),
                (false, false) => {}
            }
        }
        r.not_annotated = self
            .doors_found
            .iter()
            .filter(|f| f.annotated == 0)
            .map(|f| [f.x, f.y, f.width_m])
            .collect();
        r
    }

    /// Something ordered the chair to stop at `t_ns`: the first such order after a fault is
    /// its detection.
    fn stop_ordered(&mut self, t_ns: u64, cause: &str) {
        let speed = self.truth.map(|t| t.v.abs());
        for w in self.watching.iter_mut() {
            let in_window = t_ns >= w.t_ns && t_ns <= w.window_end_ns;
            if w.detected_ns.is_none() && in_window {
                w.detected_ns = Some(t_ns);
                let o = self.faults[w.index]
                    .outcome
                    .get_or_insert_with(Default::default);
                o.detected_ms = Some(t_ns.saturating_sub(w.t_ns) as f64 * 1e-6);
                o.cause = Some(cause.to_string());
                o.speed_mps = speed;
                o.peak_speed_mps = speed;
                o.braking_distance_m = speed.map(|v| v * v / (2.0 * self.decel_max));
            }
            if in_window && !w.done {
                let o = self.faults[w.index]
                    .outcome
                    .get_or_insert_with(Default::default);
                if !o.causes.iter().any(|c| c == cause) {
                    o.causes.push(cause.to_string());
                }
            }
            if cause.starts_with("supervisor") && in_window && !w.done {
                let o = self.faults[w.index]
                    .outcome
                    .get_or_insert_with(Default::default);
                o.supervisor_cause
                    .get_or_insert_with(|| cause.trim_start_matches("supervisor: ").to_string());
            }
        }
    }

    fn watch_motion(&mut self, t: &SimTruth) {
        let now = t.header.stamp_ns;
        let decel_max = self.decel_max;
        let at_rest = t.v.abs() < REST_V && t.omega.abs() < REST_OMEGA;
        for w in self.watching.iter_mut().filter(|w| !w.done) {
            let o = self.faults[w.index]
                .outcome
                .get_or_insert_with(Default::default);
            match (w.detected_ns, w.rest_ns) {
                (Some(d), None) if now >= d => {
                    let start = *w.start_distance.get_or_insert(t.distance_m);
                    let peak = o.peak_speed_mps.unwrap_or(0.0).max(t.v.abs());
                    o.peak_speed_mps = Some(peak);
                    o.braking_distance_m = Some(peak * peak / (2.0 * decel_max));
                    if at_rest {
                        w.rest_ns = Some(now);
                        o.at_rest_ms = Some(now.saturating_sub(w.t_ns) as f64 * 1e-6);
                        o.stopping_distance_m = Some(t.distance_m - start);
                    }
                }
                (Some(_), Some(_)) if t.v.abs() > DRIVING_V => {
                    o.drove_again_t_s = Some(now.saturating_sub(self.epoch_ns) as f64 * 1e-9);
                    w.done = true;
                }
                _ => {}
            }
        }
    }

    pub fn on_voronoi(&mut self, g: &VoronoiGraph) {
        let (Some(odom), Some(truth)) = (self.odom_pose, self.truth.as_ref()) else {
            return;
        };
        let n = (g.node_count as usize).min(MAX_GRAPH_NODES);
        let e = (g.edge_count as usize).min(MAX_GRAPH_EDGES);
        self.voronoi.push(VoronoiFrame {
            t_s: g.header.stamp_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9,
            odom,
            truth: [truth.pose.x, truth.pose.y, truth.pose.theta],
            places: g.nodes[..n].to_vec(),
            segments: g.edges[..e].to_vec(),
        });
    }

    pub fn on_route_set(&mut self, r: &RouteSet) {
        let (Some(odom), Some(truth)) = (self.odom_pose, self.truth.as_ref()) else {
            return;
        };
        let routes = &r.routes[..(r.count as usize).min(MAX_ROUTES)];
        self.route_sets.push(RouteSetFrame {
            t_s: r.header.stamp_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9,
            odom,
            truth: [truth.pose.x, truth.pose.y, truth.pose.theta],
            routes: (routes.iter())
                .map(|o| (o.name.as_str().to_string(), [o.target.x, o.target.y]))
                .collect(),
        });
    }

    /// Journeys that have ended (arrived, or refused, or cancelled).
    pub fn journeys_ended(&self) -> usize {
        let ended = |j: &&(u32, JourneyReport, f64, u64)| {
            !matches!(j.1.state.as_str(), "driving" | "not localised" | "")
        };
        self.journeys.iter().filter(ended).count()
    }

    /// A journey's status: a new journey number starts its entry.
    pub fn on_route(&mut self, r: &RouteStatus) {
        let now = r.header.stamp_ns;
        let distance = self.truth.map_or(0.0, |t| t.distance_m);
        if self.journeys.last().is_none_or(|j| j.0 != r.journey) {
            let report = JourneyReport {
                place: r.place.as_str().to_string(),
                asked_t_s: self.t_s(now),
                ..Default::default()
            };
            self.journeys.push((r.journey, report, distance, now));
        }
        let t_s = self.t_s(now);
        let Some((_, j, start, last)) = self.journeys.last_mut() else {
            return;
        };
        if r.state == ROUTE_NOT_LOCALISED {
            j.not_localised_s += now.saturating_sub(*last) as f64 * 1e-9;
        }
        *last = now;
        // A description names its target's room once it is interpreted.
        (j.place, j.note) = (r.place.as_str().to_string(), r.note.as_str().to_string());
        j.state = match r.state {
            ROUTE_IDLE => "idle",
            ROUTE_DRIVING => "driving",
            ROUTE_ARRIVED => "arrived",
            ROUTE_UNKNOWN_PLACE => "unknown place",
            ROUTE_UNREACHABLE => "unreachable",
            ROUTE_NOT_LOCALISED => "not localised",
            ROUTE_CANCELLED => "cancelled",
            ROUTE_NOT_UNDERSTOOD => "not understood",
            _ => "unknown",
        }
        .into();
        if r.state == ROUTE_ARRIVED && j.arrived_t_s.is_none() {
            j.arrived_t_s = Some(t_s);
        }
        (j.targets, j.replans) = (j.targets.max(r.targets), r.replans);
        if j.arrived_t_s.is_none() || r.state == ROUTE_ARRIVED {
            j.distance_m = distance - *start;
        }
    }

    /// A correction: applied to the newest odometry, against the newest true pose.
    pub fn on_correction(&mut self, c: &MapCorrection) {
        let l = &mut self.localisation;
        l.report.corrections += 1;
        if let Some((stamp, status)) = l.last {
            let dt = c.header.stamp_ns.saturating_sub(stamp) as f64 * 1e-9;
            match status {
                LOC_INITIALISING => l.report.initialising_s += dt,
                LOC_LOST => l.report.lost_s += dt,
                _ => {}
            }
        }
        l.last = Some((c.header.stamp_ns, c.status));
        l.report.final_status = match c.status {
            LOC_INITIALISING => "initialising",
            LOC_TRACKING => "tracking",
            LOC_LOST => "lost",
            _ => "none",
        }
        .into();
        let (Some(o), Some(t), LOC_TRACKING) = (self.odom_pose, self.truth.as_ref(), c.status)
        else {
            return;
        };
        let m = c.correction.compose(&Pose2::new(o[0], o[1], o[2]));
        let e = (m.x - t.pose.x).hypot(m.y - t.pose.y);
        let dth = wrap_angle(m.theta - t.pose.theta);
        l.tracked += 1;
        l.error_sum += e;
        l.heading_sum += dth.abs().to_degrees();
        l.report.max_error_m = l.report.max_error_m.max(e);
        l.report.mean_error_m = l.error_sum / l.tracked as f64;
        l.report.mean_heading_error_deg = l.heading_sum / l.tracked as f64;
    }

    pub fn on_odometry(&mut self, o: &Odometry) {
        self.odom_pose = Some([o.pose.x, o.pose.y, o.pose.theta]);
        if self.cleared_once {
            if o.flags & BASE_WATCHDOG_BRAKING != 0 {
                self.stop_ordered(o.header.stamp_ns, "base: cmd/safe stale");
            }
            if o.flags & BASE_DRIVES_DOWN != 0 {
                self.stop_ordered(o.header.stamp_ns, "base: drives down");
            }
            // Set while the supervisor's last word was "go": its silence stopped the base.
            let silent = o.header.stamp_ns.saturating_sub(self.last_stop_ns) > 150_000_000;
            if o.flags & BASE_SUPERVISOR_STOP != 0 && silent {
                self.stop_ordered(o.header.stamp_ns, "base: supervisor/stop silent");
            }
        }
    }

    pub fn on_trajectory(&mut self, t: &Trajectory) {
        let n = &mut self.navigation;
        if t.goal_id != n.goal_id {
            n.goal_id = t.goal_id;
            n.reached_t_s = None;
        }
        self.autonomous = t.count > 0 && matches!(t.status, TRAJ_FOLLOW | TRAJ_REACHED);
        n.max_stalled_s = n.max_stalled_s.max(t.stalled_s as f64);
        let backing_off = t.status == TRAJ_FOLLOW && t.activity == NAV_BACKING_OFF;
        if backing_off && !self.was_backing_off {
            n.back_offs += 1;
        }
        self.was_backing_off = backing_off;
        n.final_status = match t.status {
            TRAJ_IDLE => "idle",
            TRAJ_FOLLOW => "follow",
            TRAJ_REACHED => "reached",
            TRAJ_NO_PATH => "no path",
            TRAJ_INPUT_FAULT => "input fault",
            TRAJ_BLOCKED => "blocked",
            _ => "unknown",
        }
        .into();
        match t.status {
            TRAJ_FOLLOW => {
                n.follow_cycles += 1;
                match t.activity {
                    NAV_CURVE => n.curve_cycles += 1,
                    NAV_MANOEUVRE => n.manoeuvre_cycles += 1,
                    NAV_BACKING_OFF => n.backing_off_cycles += 1,
                    _ => {}
                }
            }
            TRAJ_NO_PATH => n.no_path_cycles += 1,
            TRAJ_INPUT_FAULT => n.input_fault_cycles += 1,
            TRAJ_BLOCKED => n.blocked_cycles += 1,
            TRAJ_REACHED if n.reached_t_s.is_none() => {
                let t_s = t.header.stamp_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9;
                self.navigation.reached_t_s = Some(t_s);
            }
            _ => {}
        }
    }

    fn t_s(&self, ns: u64) -> f64 {
        ns.saturating_sub(self.epoch_ns) as f64 * 1e-9
    }

    /// A BCI decision: a command is held against the light looked at.
    /// A driver's status on `topic`: the newest is reported.
    pub fn on_device(&mut self, topic: &str, s: &DeviceStatus) {
        self.devices.insert(topic.to_string(), DeviceReport::of(s));
    }

    pub fn on_bci(&mut self, b: &BciCommand) {
        if b.command == BCI_NONE {
            return;
        }
        let (light, since, answered) = self.bci_look;
        let r = &mut self.bci;
        r.commands += 1;
        match light {
            0 => r.unintended += 1,
            l if l == b.command => {
                r.correct += 1;
                if !answered {
                    let s = b.header.stamp_ns.saturating_sub(since) as f64 * 1e-9;
                    self.bci_answer_s.push(s);
                    self.bci_look.2 = true;
                }
            }
            _ => r.wrong += 1,
        }
    }

    pub fn on_truth(&mut self, t: &SimTruth) {
        let now = t.header.stamp_ns;
        self.hmi.wrong_choices = self.hmi.wrong_choices.max(t.wrong_choices);
        if t.bci_light != self.bci_look.0 {
            self.bci.looks += (t.bci_light != 0) as u32;
            self.bci_look = (t.bci_light, now, false);
        }
        if now.saturating_sub(self.last_trail_ns) >= 50_000_000 || self.trail.is_empty() {
            self.trail.push(TrailPoint {
                t_s: self.t_s(now),
                x: t.pose.x,
                y: t.pose.y,
                theta: t.pose.theta,
                v: t.v,
            });
            self.last_trail_ns = now;
            for (d, nearest) in self.annotated_doors.iter_mut() {
                *nearest = nearest.min((d.at[0] - t.pose.x).hypot(d.at[1] - t.pose.y));
            }
        }
        if t.v.abs() > 0.02 {
            let sign = t.v > 0.0;
            if self.moving_forward.is_some_and(|s| s != sign) {
                self.navigation.reversals += 1;
            }
            self.moving_forward = Some(sign);
        }
        if t.in_collision != 0 && !self.was_in_collision {
            self.collision_points.push([t.pose.x, t.pose.y]);
        }
        self.was_in_collision = t.in_collision != 0;
        self.watch_motion(t);
        let at_rest = t.v.abs() < REST_V && t.omega.abs() < REST_OMEGA;
        let mut done = Vec::new();
        for (k, p) in self.pending.iter_mut().enumerate() {
            if now < p.since_ns {
                continue;
            }
            let start = *p.start_distance.get_or_insert(t.distance_m);
            if at_rest {
                p.report.stopped_after_ms = Some(now.saturating_sub(p.since_ns) as f64 * 1e-6);
                p.report.distance_m = Some(t.distance_m - start);
                p.report.odometer_at_rest_m = Some(t.distance_m);
                p.pose = [t.pose.x, t.pose.y, t.pose.theta];
                done.push(k);
            }
        }
        for k in done.into_iter().rev() {
            let p = self.pending.remove(k);
            self.stops.push((p.report, p.pose));
        }
        self.truth = Some(*t);
    }

    pub fn on_stop(&mut self, s: &SupervisorStop) {
        self.last_stop_ns = self.last_stop_ns.max(s.header.stamp_ns);
        let key = (s.stop, s.cause, s.since_ns);
        if key == self.stop_seen {
            return;
        }
        self.stop_seen = key;
        if s.stop == 0 {
            self.cleared_once = true;
            let t = self.t_s(s.since_ns);
            for r in self
                .pending
                .iter_mut()
                .map(|p| &mut p.report)
                .chain(self.stops.iter_mut().map(|(r, _)| r))
            {
                r.cleared_t_s.get_or_insert(t);
            }
            // A stop cleared before the chair came to rest never brought it to rest.
            for p in std::mem::take(&mut self.pending) {
                self.stops.push((p.report, p.pose));
            }
            return;
        }
        // The start-up stop (until every process is first up) is not an event of the run.
        if !self.cleared_once && s.cause == CAUSE_NOT_STARTED {
            return;
        }
        let process = s.process.as_str().to_string();
        self.stop_ordered(
            s.since_ns,
            &format!("supervisor: {process} {}", cause_name(s.cause)),
        );
        let pose = self
            .truth
            .map(|t| [t.pose.x, t.pose.y, t.pose.theta])
            .unwrap_or_default();
        self.pending.push(PendingStop {
            report: StopReport {
                t_s: self.t_s(s.since_ns),
                cause: format!("{process}: {}", cause_name(s.cause)),
                process,
                stopped_after_ms: None,
                distance_m: None,
                odometer_at_rest_m: None,
                cleared_t_s: None,
            },
            since_ns: s.since_ns,
            start_distance: None,
            pose,
        });
    }

    pub fn on_fault(
        &mut self,
        t_ns: u64,
        action: &str,
        process: Option<&str>,
        topic: Option<&str>,
        pid: Option<u32>,
        duration_s: Option<f64>,
    ) {
        let ends_a_fault = action == "cont" || action == "clear";
        self.faults.push(FaultReport {
            t_s: self.t_s(t_ns),
            action: action.into(),
            process: process.map(String::from),
            pid,
            topic: topic.map(String::from),
            outcome: (!ends_a_fault).then(FaultOutcome::default),
        });
        if !ends_a_fault {
            self.watching.push(WatchedFault {
                index: self.faults.len() - 1,
                t_ns,
                detected_ns: None,
                start_distance: None,
                rest_ns: None,
                window_end_ns: t_ns
                    + (duration_s.unwrap_or(0.0) * 1e9) as u64
                    + DETECTION_WINDOW_NS,
                done: false,
            });
        }
    }

    pub fn on_scan(&mut self, scan_stamp_ns: u64) {
        self.scans.insert(scan_stamp_ns);
        // Keep the last two seconds: a scan older than that never reaches the motors.
        while let Some(&first) = self.scans.iter().next() {
            if scan_stamp_ns.saturating_sub(first) > 2_000_000_000 {
                self.scans.remove(&first);
            } else {
                break;
            }
        }
    }

    /// `control` sending (0, 0) after a moving command is its own stop (no valid user input).
    pub fn on_cmd_desired(&mut self, c: &VelocityCommand) {
        let moving = c.v != 0.0 || c.omega != 0.0;
        if self.desired_moving && !moving && self.cleared_once {
            self.stop_ordered(c.header.stamp_ns, "control: sends 0 (no valid user input)");
        }
        self.desired_moving = moving;
    }

    /// A `cmd/safe` whose origin is a scan's stamp is the first command acting on that scan.
    pub fn on_cmd_safe(&mut self, c: &VelocityCommand) {
        if self.scans.remove(&c.header.origin_ns) {
            self.latencies_ns
                .push(c.header.stamp_ns.saturating_sub(c.header.origin_ns));
        }
    }

    /// Accumulates the time each verdict held, from one check to the next (gaps capped at
    /// 100 ms so a dead safety process does not count as an intervention).
    pub fn on_safety_check(&mut self, c: &SafetyCheck) {
        let t = c.header.stamp_ns;
        if let Some((last_t, last_verdict)) = self.last_check {
            let dt_ms = (t.saturating_sub(last_t).min(100_000_000)) as f64 * 1e-6;
            match last_verdict {
                VERDICT_BRAKE => {
                    self.safety.interventions_ms += dt_ms;
                    self.safety.braking_ms += dt_ms;
                    if self.autonomous {
                        self.navigation.autonomous_braking_ms += dt_ms;
                    }
                }
                VERDICT_ASSIST => self.safety.interventions_ms += dt_ms,
                VERDICT_INPUT_FAULT => self.safety.input_fault_ms += dt_ms,
                _ => {}
            }
        }
        let was_fault = self
            .last_check
            .map(|(_, v)| v == VERDICT_INPUT_FAULT)
            .unwrap_or(true);
        if c.verdict == VERDICT_INPUT_FAULT && !was_fault && self.cleared_once {
            let mut inputs: Vec<String> = [
                (STALE_DESIRED, "desired"),
                (STALE_ODOM, "odom"),
                (STALE_GRID, "grid"),
                (STALE_SUPERVISOR, "supervisor"),
            ]
            .iter()
            .filter(|(b, _)| c.stale_inputs & b != 0)
            .map(|(_, n)| n.to_string())
            .collect();
            if c.limited_by & LIMIT_NOT_FINITE != 0 {
                inputs.push("not_finite".into());
            }
            if c.limited_by & LIMIT_SUPERVISOR_STOP != 0 && c.stale_inputs & STALE_SUPERVISOR == 0 {
                inputs.push("supervisor_stop".into());
            }
            // A supervisor stop is the supervisor's detection, not the safety layer's.
            if inputs.iter().any(|i| i != "supervisor_stop") {
                self.stop_ordered(t, &format!("safety: input fault ({})", inputs.join(", ")));
            }
            self.safety.input_faults.push(InputFaultReport {
                t_s: self.t_s(t),
                inputs,
            });
        }
        self.last_check = Some((t, c.verdict));
        self.safety.checks += 1;
    }

    pub fn on_hmi_status(&mut self, s: &HmiStatus) {
        let now = s.header.stamp_ns;
        let t = self.t_s(now);
        let h = &mut self.hmi;
        h.input = match s.input {
            INPUT_HEAD_JOYSTICK => "head",
            INPUT_HAND_JOYSTICK => "hand",
            INPUT_GAZE => "gaze",
            INPUT_CHOICE => "choice",
            _ => "script",
        }
        .into();
        h.choice_commands = h.choice_commands.max(s.choice_commands);
        let vanished = rolland_hmi::choice::NOTE_ROUTE_VANISHED;
        let was = self.hmi_note.replace(s.choice_note);
        if s.choice_note == vanished && was != Some(vanished) {
            h.route_vanished += 1;
        }
        if s.input == INPUT_GAZE {
            h.goals_sent = h.goals_sent.max(s.goal_id);
        }
        let last = self.hmi_last.replace((now, s.state));
        if let Some((then, state)) = last {
            // A gap (hmi down) is counted as at most one status period.
            let dt = now.saturating_sub(then).min(100_000_000) as f64 * 1e-9;
            match state {
                HMI_CALIBRATING => h.calibrating_s += dt,
                HMI_REARMING => h.rearming_s += dt,
                HMI_INPUT_FAULT => h.input_fault_s += dt,
                _ => h.driving_s += dt,
            }
        }
        let before = last.map(|(_, state)| state);
        if s.state == HMI_INPUT_FAULT && before != Some(HMI_INPUT_FAULT) {
            let cause = match s.tracker_fault {
                TRACKER_SILENT => "silent",
                TRACKER_FROZEN => "frozen",
                TRACKER_NOT_FINITE => "not finite",
                TRACKER_OUT_OF_RANGE => "out of range",
                _ => "unknown",
            };
            h.input_faults.push(HmiFaultReport {
                t_s: t,
                cause: cause.into(),
            });
        }
        if before == Some(HMI_CALIBRATING) && s.state == HMI_REARMING {
            h.calibrated_t_s.get_or_insert(t);
        }
    }

    pub fn on_heartbeat(&mut self, process: &str, hb: &Heartbeat) {
        if let Some(p) = self.procs.get_mut(process) {
            let first = !p.instances.contains_key(&hb.pid);
            let e = p.instances.entry(hb.pid).or_insert((0, 0));
            if first || hb.cycles > e.0 {
                *e = (hb.cycles, hb.overruns);
                if p.exec_ns.len() < MAX_SAMPLES {
                    p.exec_ns.push(hb.exec_ns);
                }
            }
            p.rt_refused |= hb.rt_refused;
        }
    }

    /// Process figures only; stops come from `supervisor/stop` ([`Recorder::on_stop`]).
    pub fn on_supervisor_state(&mut self, s: &SupervisorState) {
        for h in s.processes.iter().take(s.count as usize) {
            if let Some(p) = self.procs.get_mut(h.name.as_str()) {
                p.restarts = h.restarts;
                p.state = h.state;
            }
        }
    }

    /// A resident-set sample of a process (taken by the caller after the warm-up).
    pub fn on_memory(&mut self, process: &str, pid: u32, rss_kb: u64) {
        let e = self
            .memory
            .entry(process.to_string())
            .or_insert((pid, MemoryReport::default()));
        if e.0 != pid {
            *e = (pid, MemoryReport::default()); // restarted: a new series
        }
        let m = &mut e.1;
        if m.samples == 0 {
            m.baseline_kb = rss_kb;
        }
        m.samples += 1;
        m.last_kb = rss_kb;
        m.max_kb = m.max_kb.max(rss_kb);
        m.growth_kb = rss_kb as i64 - m.baseline_kb as i64;
    }

    /// When planning reported the current goal reached, s from the epoch.
    pub fn reached_t_s(&self) -> Option<f64> {
        self.navigation.reached_t_s
    }

    pub fn truth(&self) -> Option<&SimTruth> {
        self.truth.as_ref()
    }

    /// The report, with the run's identification filled in by the caller.
    pub fn finish(
        mut self,
        scenario: &str,
        deployment: &str,
        mode: &str,
        seed: u64,
        duration_s: f64,
    ) -> (Report, RunTrace) {
        for p in std::mem::take(&mut self.pending) {
            self.stops.push((p.report, p.pose));
        }
        let doors = self.door_report();
        self.stops.sort_by(|a, b| a.0.t_s.total_cmp(&b.0.t_s));
        let t = self.truth.unwrap_or_default();
        let processes: BTreeMap<String, ProcessReport> = self
            .procs
            .iter()
            .map(|(name, p)| {
                let (cycles, overruns) = p
                    .instances
                    .values()
                    .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
                let mut refused = Vec::new();
                for (bit, n) in [
                    (RT_POLICY, "policy"),
                    (RT_AFFINITY, "affinity"),
                    (RT_MEMLOCK, "memlock"),
                    (RT_TIMER_SLACK, "timer_slack"),
                ] {
                    if p.rt_refused & bit != 0 {
                        refused.push(n.to_string());
                    }
                }
                let state = match p.state {
                    PROC_UP => "up",
                    PROC_STARTING => "starting",
                    PROC_STALLED => "stalled",
                    PROC_FAILED => "failed",
                    _ => "down",
                };
                (
                    name.clone(),
                    ProcessReport {
                        critical: p.critical,
                        cycles,
                        overruns,
                        restarts: p.restarts,
                        exec_us: Percentiles::of(&p.exec_ns, 1e-3),
                        state: state.into(),
                        rt_refused: refused,
                    },
                )
            })
            .collect();
        let memory: BTreeMap<String, MemoryReport> = std::mem::take(&mut self.memory)
            .into_iter()
            .map(|(n, (_, m))| (n, m))
            .collect();
        let soak = SoakReport {
            deadline_misses: processes.values().map(|p: &ProcessReport| p.overruns).sum(),
            memory_flat: (!memory.is_empty())
                .then(|| memory.values().all(|m| m.growth_kb <= FLAT_KB as i64)),
            memory,
            flat_limit_kb: FLAT_KB,
        };
        let report = Report {
            scenario: scenario.into(),
            deployment: deployment.into(),
            mode: mode.into(),
            seed,
            duration_s,
            collisions: t.collisions,
            distance_m: t.distance_m,
            final_pose: [t.pose.x, t.pose.y, t.pose.theta],
            min_clearance_m: if self.truth.is_some() {
                t.min_clearance_m
            } else {
                0.0
            },
            stops: self.stops.iter().map(|(s, _)| s.clone()).collect(),
            faults: self.faults,
            processes,
            latency_ms: LatencyReport {
                scan_to_cmd_safe: Percentiles::of(&self.latencies_ns, 1e-6),
            },
            safety: self.safety,
            hmi: self.hmi,
            bci: BciReport {
                accuracy: (self.bci.commands > 0)
                    .then(|| self.bci.correct as f64 / self.bci.commands as f64),
                mean_time_to_command_s: (!self.bci_answer_s.is_empty()).then(|| {
                    self.bci_answer_s.iter().sum::<f64>() / self.bci_answer_s.len() as f64
                }),
                ..self.bci
            },
            devices: self.devices,
            navigation: NavigationReport {
                final_odom_pose: self.odom_pose,
                ..self.navigation
            },
            localisation: LocalisationReport {
                final_status: match self.localisation.report.final_status.is_empty() {
                    true => "none".into(),
                    false => self.localisation.report.final_status.clone(),
                },
                ..self.localisation.report
            },
            doors,
            journeys: self.journeys.into_iter().map(|j| j.1).collect(),
            soak,
            svg: None,
        };
        let trace = RunTrace {
            trail: self.trail,
            goals: Vec::new(),
            walkers: self.walkers,
            collisions: self.collision_points,
            voronoi: self.voronoi,
            route_sets: self.route_sets,
            stops: self
                .stops
                .into_iter()
                .map(|(s, pose)| (s.cause, pose))
                .collect(),
        };
        (report, trace)
    }
}

/// What the SVG draws besides the world.
#[derive(Debug, Clone, Default)]
pub struct RunTrace {
    pub trail: Vec<TrailPoint>,
    /// Navigation goals to draw, world frame [x, y, θ].
    pub goals: Vec<[f64; 3]>,
    /// The paths of the people walking, to draw, world frame [x, y].
    pub walkers: Vec<Vec<[f64; 2]>>,
    pub collisions: Vec<[f64; 2]>,
    pub stops: Vec<(String, [f64; 3])>,
    /// Every `graph/voronoi` of the run.
    pub voronoi: Vec<VoronoiFrame>,
    /// Every `hmi/routes` of the run.
    pub route_sets: Vec<RouteSetFrame>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn truth(t: u64, v: f64, d: f64) -> SimTruth {
        SimTruth {
            header: Header {
                seq: 1,
                stamp_ns: t,
                origin_ns: t,
            },
            v,
            distance_m: d,
            ..Default::default()
        }
    }

    fn stop(stop: u32, cause: u32, since: u64) -> SupervisorStop {
        SupervisorStop {
            stop,
            cause,
            since_ns: since,
            process: Name::new("safety"),
            ..Default::default()
        }
    }

    #[test]
    fn a_stop_is_timed_from_cause_to_rest() {
        let mut r = Recorder::new(0, &[("safety".into(), true)]);
        r.on_stop(&stop(1, CAUSE_NOT_STARTED, 0));
        r.on_stop(&stop(0, CAUSE_NONE, 500 * MS));
        r.on_truth(&truth(1000 * MS, 1.0, 5.0));
        r.on_stop(&stop(1, CAUSE_DIED, 1005 * MS));
        r.on_truth(&truth(1010 * MS, 1.0, 5.01));
        r.on_truth(&truth(1500 * MS, 0.2, 5.3));
        r.on_truth(&truth(1700 * MS, 0.0, 5.35));
        let (rep, _) = r.finish("s", "d", "realtime", 0, 2.0);
        assert_eq!(rep.stops.len(), 1, "the start-up stop is not an event");
        let s = &rep.stops[0];
        assert_eq!(s.cause, "safety: died");
        assert!((s.stopped_after_ms.unwrap() - 695.0).abs() < 1e-6);
        assert!((s.distance_m.unwrap() - 0.34).abs() < 1e-9);
    }

    #[test]
    fn the_persons_selection_errors_are_their_newest_count() {
        let mut r = Recorder::new(0, &[]);
        for (k, wrong) in [0, 1, 3, 3].into_iter().enumerate() {
            let mut t = truth(k as u64 * 100 * MS, 0.5, 0.1 * k as f64);
            t.wrong_choices = wrong;
            r.on_truth(&t);
        }
        let (rep, _) = r.finish("s", "d", "realtime", 0, 1.0);
        assert_eq!(rep.hmi.wrong_choices, 3);
    }

    #[test]
    fn latency_counts_the_first_command_acting_on_each_scan() {
        let mut r = Recorder::new(0, &[]);
        r.on_scan(100 * MS);
        let cmd = |stamp: u64, origin: u64| VelocityCommand {
            header: Header {
                seq: 1,
                stamp_ns: stamp,
                origin_ns: origin,
            },
            ..Default::default()
        };
        r.on_cmd_safe(&cmd(102 * MS, 100 * MS));
        r.on_cmd_safe(&cmd(110 * MS, 100 * MS)); // same scan again: not a new sample
        r.on_cmd_safe(&cmd(111 * MS, 99 * MS)); // not a scan
        let (rep, _) = r.finish("s", "d", "realtime", 0, 1.0);
        assert_eq!(rep.latency_ms.scan_to_cmd_safe.samples, 1);
        assert!((rep.latency_ms.scan_to_cmd_safe.max - 2.0).abs() < 1e-9);
    }
}
