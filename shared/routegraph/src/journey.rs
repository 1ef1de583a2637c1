//! Global navigation: a place asked for by name (or where a route description leads) → a route on the route graph → a chain of
//! local targets handed to planning one after another, each passed at speed but the last.
//!
//! The chain lives on the map; each target is put into the odometry frame by the newest
//! `map/correction` when it is handed out (planning keeps a goal as first given, and a
//! target is a couple of metres ahead, so the odometry's drift meanwhile is millimetres).
//! A target the local grid shows occupied is skipped; a leg planning finds no way along for
//! `blocked_s` is taken off the route graph and the route found again. No localisation, no
//! journey: the chair is held (the goal cancelled) until the localiser tracks again.

use crate::annotation::NamedPlace;
use crate::description::{InterpretParams, Interpreter};
use crate::route_graph::{Route, RouteError, RouteGraph};
use rolland_messages::*;
use rolland_world::OccupancyMap;
use std::sync::Arc;

/// `[processes.hmi.params.journey]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JourneyParams {
    /// Targets along the route this far apart at most, m (within the 7.5 m local grid).
    pub spacing_m: f64,
    /// Speed to pass a target on a straight, and where the route turns a right angle, m/s.
    pub cruise_mps: f64,
    pub turn_mps: f64,
    /// The next target is handed out once the chair is this near the current one, m.
    pub pass_radius_m: f64,
    /// Planning finds no way to the target this long: the leg is blocked, s.
    pub blocked_s: f64,
    /// Route found again at most this often per journey; then the place is unreachable.
    pub max_replans: u32,
    /// A correction older than this is no localisation, ms.
    pub correction_timeout_ms: f64,
    /// A target with less clearance than this on the local grid is skipped, m.
    pub clearance_m: f64,
}

impl Default for JourneyParams {
    fn default() -> Self {
        Self {
            spacing_m: 2.0,
            cruise_mps: 0.8,
            turn_mps: 0.3,
            pass_radius_m: 1.0,
            blocked_s: 6.0,
            max_replans: 5,
            correction_timeout_ms: 500.0,
            clearance_m: 0.3,
        }
    }
}

impl JourneyParams {
    /// The first field out of range, named under `section`.
    pub fn validate(&self, section: &str) -> Result<(), String> {
        let fields = [
            ("spacing_m", self.spacing_m, 0.2, 3.5),
            ("cruise_mps", self.cruise_mps, 0.05, 1.5),
            ("turn_mps", self.turn_mps, 0.0, 1.5),
            ("pass_radius_m", self.pass_radius_m, 0.1, 3.0),
            ("blocked_s", self.blocked_s, 0.5, 600.0),
            (
                "correction_timeout_ms",
                self.correction_timeout_ms,
                50.0,
                10_000.0,
            ),
            ("clearance_m", self.clearance_m, 0.0, 2.0),
        ];
        for (f, v, lo, hi) in fields {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("{section}.{f}: must be within [{lo}, {hi}]"));
            }
        }
        if self.turn_mps > self.cruise_mps {
            return Err(format!("{section}.turn_mps: must not exceed cruise_mps"));
        }
        Ok(())
    }
}

/// One local target on the map: pose, speed to pass it with, the route leg it lies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    pub pose: [f64; 3],
    pub speed: f64,
    pub leg: usize,
    /// In a narrow passage (a door): passed only once planning says so — heading for the
    /// next target from a metre before it would miss the door.
    pub precise: bool,
}

/// Less clearance than this on the map makes a target precise, m.
const NARROW_M: f64 = 0.6;

/// The targets along `route`: every `spacing_m` along its line, and at the narrowest point
/// of every narrow passage (a door) — headed along the route, slower where it turns and in
/// doors; the last at rest with the place's heading (or the line's).
pub fn targets_of(route: &Route, map: &OccupancyMap, p: &JourneyParams) -> Vec<Target> {
    let line = resample(&route.waypoints, LINE_STEP_M);
    let clearance: Vec<f64> = line
        .iter()
        .map(|(q, _)| map.distance_at(q[0], q[1]))
        .collect();
    // Per narrow passage (a door): a target at its narrowest, headed along it, and one on
    // its axis before it, so the chair comes in straight.
    let mut forced: Vec<(usize, Option<f64>)> = Vec::new();
    for (start, end) in narrow_runs(&clearance) {
        let axis = heading(
            line[start.saturating_sub(4)].0,
            line[(end + 4).min(line.len() - 1)].0,
        );
        let door = (start..=end)
            .min_by(|&i, &j| clearance[i].total_cmp(&clearance[j]))
            .unwrap_or(start);
        let back = (APPROACH_M / LINE_STEP_M) as usize;
        if let Some(approach) = start.checked_sub(back).filter(|&a| a > 0) {
            forced.push((approach, Some(heading(line[approach].0, line[door].0))));
        }
        forced.push((door, Some(axis)));
    }
    let mut picked: Vec<(usize, Option<f64>)> = Vec::new();
    let mut since = 0.0;
    for k in 1..line.len() {
        since += dist(line[k - 1].0, line[k].0);
        let force = forced.iter().find(|f| f.0 == k).map(|f| f.1);
        let full = since + LINE_STEP_M > p.spacing_m;
        if force.is_some() || full || k + 1 == line.len() {
            picked.push((k, force.flatten()));
            since = 0.0;
        }
    }
    let mut out = Vec::with_capacity(picked.len());
    for (n, &(k, fixed)) in picked.iter().enumerate() {
        let (at, leg) = line[k];
        let before = line[n.checked_sub(1).map_or(0, |m| picked[m].0)].0;
        let after = picked.get(n + 1).map(|&(m, _)| line[m].0);
        let th_in = heading(before, at);
        let turn = after.map_or(0.0, |a| wrap(heading(at, a) - th_in));
        let th = fixed.unwrap_or(wrap(th_in + turn / 2.0));
        let share = (turn.abs() / std::f64::consts::FRAC_PI_2).min(1.0);
        let narrow = clearance[k] < NARROW_M;
        let mut speed = p.cruise_mps - (p.cruise_mps - p.turn_mps) * share;
        if narrow || fixed.is_some() {
            speed = speed.min(p.turn_mps.max(0.2));
        }
        out.push(Target {
            pose: [at[0], at[1], th],
            speed,
            leg,
            precise: narrow,
        });
    }
    if let Some(last) = out.last_mut() {
        last.speed = 0.0;
        if let Some(h) = route.heading {
            last.pose[2] = h;
        }
    }
    out
}

/// A door's approach target lies this far before the passage, m.
const APPROACH_M: f64 = 0.8;

fn heading(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// The runs (first, last index) of the line's points with less than [`NARROW_M`] of
/// clearance, the route's ends left out (a place may well be near a wall).
fn narrow_runs(clearance: &[f64]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut start = None;
    let n = clearance.len();
    for (k, &c) in clearance
        .iter()
        .enumerate()
        .take(n.saturating_sub(1))
        .skip(1)
    {
        match (c < NARROW_M, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                runs.push((s, k - 1));
                start = None;
            }
            _ => {}
        }
    }
    runs
}

/// The route's line is walked in steps of this, m.
const LINE_STEP_M: f64 = 0.05;

/// Points every `step` along the polyline `w` with the index of the leg each lies on.
fn resample(w: &[[f64; 2]], step: f64) -> Vec<([f64; 2], usize)> {
    let mut out: Vec<([f64; 2], usize)> = w.first().map(|&p| (p, 0)).into_iter().collect();
    for leg in 0..w.len().saturating_sub(1) {
        let (a, b) = (w[leg], w[leg + 1]);
        let n = (dist(a, b) / step).ceil().max(1.0) as usize;
        for k in 1..=n {
            let t = k as f64 / n as f64;
            out.push(([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])], leg));
        }
    }
    out
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn wrap(a: f64) -> f64 {
    wrap_angle(a)
}

/// Where a journey goes.
#[derive(Debug, Clone, PartialEq)]
enum Destination {
    /// A place, room or region by its annotated name.
    Named(Name),
    /// A route description, interpreted from where the chair is once it is localised.
    Described(String),
    /// A point on the map (a description's target): its Voronoi place, position, heading.
    Point(usize, [f64; 2], Option<f64>),
}

/// A journey under way.
#[derive(Debug, Clone)]
struct Journey {
    to: Destination,
    /// `None` until the chair knows where it is.
    route: Option<(Route, Vec<Target>)>,
    index: usize,
    goal_id: u32,
    blocked_since: Option<u64>,
    blocked: Vec<[usize; 2]>,
    replans: u32,
}

/// What the navigator reads each step.
#[derive(Debug, Clone, Copy, Default)]
pub struct NavigatorInputs<'a> {
    pub correction: Option<&'a MapCorrection>,
    pub odom: Option<&'a Odometry>,
    pub trajectory: Option<&'a Trajectory>,
    pub grid: Option<&'a DistanceGrid>,
}

/// The floor plan a navigator drives on: its map and route graph, built once (and the doors
/// found while driving that it did not have, added as they come).
#[derive(Debug, Clone)]
pub struct FloorPlan {
    pub map: OccupancyMap,
    pub graph: RouteGraph,
}

/// The navigator of the journeys to named places; pure, the clock passed in.
pub struct Navigator {
    plan: Arc<FloorPlan>,
    params: JourneyParams,
    journey: Option<Journey>,
    status: RouteStatus,
    /// Goal ids of targets: from here up (scenario goals count from 1).
    next_goal_id: u32,
}

/// Doors found in the scans this near one the floor plan has are that one, m.
pub const SAME_DOOR_M: f64 = 0.4;

impl Navigator {
    /// Adds the doors of `found` the floor plan does not have to its route graph (named
    /// `found door N`); how many were new. The plan is copied once, at the first new door
    /// (others may hold the one built at start).
    pub fn learn_doors(&mut self, found: &DoorList) -> usize {
        let known = |plan: &FloorPlan, at: [f64; 2]| {
            let doors = &plan.graph.annotations.doors;
            doors
                .iter()
                .any(|d| (d.at[0] - at[0]).hypot(d.at[1] - at[1]) <= SAME_DOOR_M)
        };
        let mut added = 0;
        for f in &found.doors[..(found.count as usize).min(MAX_DOORS)] {
            if f.annotated != 0 || known(&self.plan, [f.x, f.y]) {
                continue;
            }
            let doors = &mut Arc::make_mut(&mut self.plan).graph.annotations.doors;
            doors.push(crate::Door {
                name: format!("found door {}", doors.len() + 1),
                at: [f.x, f.y],
                width_m: f.width_m,
            });
            added += 1;
        }
        added
    }

    /// The floor plan journeys drive on.
    pub fn plan(&self) -> &FloorPlan {
        &self.plan
    }
}

/// A route leads to a named place whose position is this near its target, m.
pub const PLACE_OF_ROUTE_M: f64 = 1.5;

/// Goal ids of journeys start here, apart from the scenario's own goals.
pub const JOURNEY_GOAL_IDS: u32 = 1 << 20;

impl Journey {
    fn new(to: Destination) -> Self {
        Self {
            to,
            route: None,
            index: 0,
            goal_id: 0,
            blocked_since: None,
            blocked: Vec::new(),
            replans: 0,
        }
    }
}

impl Navigator {
    pub fn new(plan: Arc<FloorPlan>, params: JourneyParams) -> Self {
        Self {
            plan,
            params,
            journey: None,
            status: RouteStatus::default(),
            next_goal_id: JOURNEY_GOAL_IDS,
        }
    }

    /// Starts a journey to `place` (the route is found on the next step). An unknown name is
    /// refused at once.
    pub fn go_to(&mut self, place: &str) {
        self.start(Name::new(place));
        if self.plan.graph.knows(place).is_err() {
            self.status.state = ROUTE_UNKNOWN_PLACE;
            return;
        }
        self.journey = Some(Journey::new(Destination::Named(Name::new(place))));
    }

    /// Starts a journey where a route description leads (thesis §3.1.2), interpreted from
    /// where the chair is once it is localised. Words outside the grammar are refused at once.
    pub fn describe(&mut self, text: &str) {
        self.start(Name::new("description"));
        if let Err(e) = crate::description::parse(text) {
            self.refuse(ROUTE_NOT_UNDERSTOOD, &e.to_string());
            return;
        }
        self.journey = Some(Journey::new(Destination::Described(text.to_string())));
    }

    /// A new journey's status: driving, nothing done yet.
    fn start(&mut self, place: Name) {
        self.status.journey += 1;
        self.status.place = place;
        (self.status.target, self.status.targets, self.status.replans) = (0, 0, 0);
        self.status.remaining_m = 0.0;
        self.status.note = Text::default();
        self.status.state = ROUTE_DRIVING;
        self.journey = None;
    }

    fn refuse(&mut self, state: u32, why: &str) {
        self.status.state = state;
        self.status.note = Text::new(why);
        self.journey = None;
    }

    /// A description's journey, once the chair's pose on the map is known: its target (and
    /// the room or place it is in), or the refusal naming the phrase that failed. False when
    /// the description was refused.
    fn interpret(&mut self, chair: [f64; 3]) -> bool {
        let Some(Destination::Described(text)) = self.journey.as_ref().map(|j| j.to.clone()) else {
            return true;
        };
        let plan = &self.plan;
        let it = Interpreter::new(&plan.graph, &plan.map, InterpretParams::default());
        let found = crate::description::parse(&text).and_then(|d| it.interpret(chair, &d));
        let (i, place) = match found {
            Ok(i) => match i.place {
                Some(p) => (i, p),
                None => {
                    self.refuse(ROUTE_NOT_UNDERSTOOD, "it leads nowhere");
                    return false;
                }
            },
            Err(e) => {
                self.refuse(ROUTE_NOT_UNDERSTOOD, &e.to_string());
                return false;
            }
        };
        let [x, y, heading] = i.target;
        let a = &plan.graph.annotations;
        let name = a
            .region_of([x, y])
            .map_or("its target", |r| a.regions[r].name.as_str());
        self.status.place = Name::new(name);
        let note = format!(
            "target ({x:.1}, {y:.1}, {:.0}°), score {:.2}",
            heading.to_degrees(),
            i.score
        );
        self.status.note = Text::new(&note);
        if let Some(j) = &mut self.journey {
            j.to = Destination::Point(place, [x, y], Some(heading));
        }
        true
    }

    /// Ends the journey; the chair stops (the goal is cancelled).
    pub fn cancel(&mut self) {
        if self.journey.take().is_some() {
            self.status.state = ROUTE_CANCELLED;
        }
    }

    /// A journey is under way (driving, or waiting for localisation).
    pub fn under_way(&self) -> bool {
        self.journey.is_some()
    }

    pub fn status(&self) -> &RouteStatus {
        &self.status
    }

    /// Names the place where the chair stands `name` (A.1 §8's annotation), headed as the
    /// chair is: at once a place `go_to`, descriptions and the route choice know. Refused
    /// while the chair is not localised, and as [`RouteGraph::add_place`] refuses.
    pub fn name_here(
        &mut self,
        name: &str,
        now_ns: u64,
        inputs: &NavigatorInputs,
    ) -> Result<NamedPlace, String> {
        let [x, y, heading] = self
            .chair_on_map(now_ns, inputs)
            .ok_or("the chair does not know where it is on the map")?;
        let place = NamedPlace {
            name: name.trim().to_string(),
            at: [x, y],
            heading_deg: Some(heading.to_degrees()),
        };
        let plan = Arc::make_mut(&mut self.plan);
        plan.graph
            .add_place(&plan.map, place.clone())
            .map_err(|e| e.to_string())?;
        Ok(place)
    }

    /// What each offered route leads to on the floor plan, in the set's order: the named
    /// place within [`PLACE_OF_ROUTE_M`] of its target (the nearest), else the room or region
    /// it is in; empty where none, and all empty while the chair is not localised.
    pub fn places_of(
        &self,
        now_ns: u64,
        inputs: &NavigatorInputs,
        routes: &RouteSet,
    ) -> [Name; MAX_ROUTES] {
        let mut names = [Name::default(); MAX_ROUTES];
        let (Some(_), Some(c)) = (self.chair_on_map(now_ns, inputs), inputs.correction) else {
            return names;
        };
        let a = &self.plan.graph.annotations;
        let n = (routes.count as usize).min(MAX_ROUTES);
        for (name, r) in names.iter_mut().zip(&routes.routes[..n]) {
            let [x, y, _] = on_map(&c.correction, &r.target);
            let d = |p: &&NamedPlace| (p.at[0] - x).hypot(p.at[1] - y);
            let place = a.places.iter().filter(|p| d(p) <= PLACE_OF_ROUTE_M);
            let place = place.min_by(|p, q| d(p).total_cmp(&d(q)));
            let region = || a.region_of([x, y]).map(|i| a.regions[i].name.as_str());
            *name = Name::new(place.map(|p| p.name.as_str()).or_else(region).unwrap_or(""));
        }
        names
    }

    /// The chair's pose on the map, while the localiser tracks it.
    pub fn chair_on_map(&self, now_ns: u64, inputs: &NavigatorInputs) -> Option<[f64; 3]> {
        let timeout = (self.params.correction_timeout_ms * 1e6) as u64;
        let c = inputs.correction.filter(|c| {
            c.status == LOC_TRACKING
                && now_ns.saturating_sub(c.header.stamp_ns) <= timeout
                && c.correction.is_finite()
        })?;
        let o = inputs.odom.filter(|o| o.pose.is_finite())?;
        Some(on_map(&c.correction, &o.pose))
    }

    /// One step: the goal for planning (a cancel while the chair waits for localisation)
    /// and the journey's status. `None` when there is no journey.
    pub fn step(&mut self, now_ns: u64, inputs: &NavigatorInputs) -> Option<NavGoal> {
        let journey = self.journey.as_ref()?;
        let (Some(chair), Some(c)) = (self.chair_on_map(now_ns, inputs), inputs.correction) else {
            self.status.state = ROUTE_NOT_LOCALISED;
            return Some(cancel(journey.goal_id, now_ns));
        };
        self.status.state = ROUTE_DRIVING;
        if !self.interpret(chair) {
            return Some(cancel(0, now_ns));
        }
        let journey = self.journey.as_mut()?;
        let plan = &self.plan;
        let outcome = step_journey(journey, plan, &self.params, chair, now_ns, inputs);
        match outcome {
            Err(state) => {
                self.status.state = state;
                self.journey = None;
                Some(cancel(0, now_ns))
            }
            Ok(None) => {
                self.status.state = ROUTE_ARRIVED;
                self.journey = None;
                None
            }
            Ok(Some(target)) => {
                let j = self.journey.as_mut()?;
                if j.goal_id == 0 {
                    j.goal_id = self.next_goal_id;
                    self.next_goal_id += 1;
                }
                let s = &mut self.status;
                let (_, targets) = j.route.as_ref()?;
                (s.target, s.targets, s.replans) =
                    (j.index as u32, targets.len() as u32, j.replans);
                s.remaining_m = remaining(chair, targets, j.index);
                Some(goal(j.goal_id, &c.correction, target, now_ns))
            }
        }
    }
}

/// Advances `j` for the chair at `chair` (map): the target to drive to, `None` once
/// arrived, or the state that ends the journey.
fn step_journey(
    j: &mut Journey,
    plan: &FloorPlan,
    p: &JourneyParams,
    chair: [f64; 3],
    now_ns: u64,
    inputs: &NavigatorInputs,
) -> Result<Option<Target>, u32> {
    if j.route.is_none() {
        let from = [chair[0], chair[1]];
        let r = match route_to(plan, from, &j.to, &j.blocked) {
            // The blocked legs were the only way: try it again (someone may have moved).
            Err(RouteError::Unreachable(..)) if !j.blocked.is_empty() => {
                j.blocked.clear();
                route_to(plan, from, &j.to, &[])
            }
            r => r,
        }
        .map_err(refusal)?;
        let targets = targets_of(&r, &plan.map, p);
        (j.route, j.index, j.goal_id) = (Some((r, targets)), 0, 0);
    }
    let (route, targets) = j.route.as_ref().ok_or(ROUTE_UNREACHABLE)?;
    let last = targets.len().saturating_sub(1);
    let ours = inputs
        .trajectory
        .filter(|t| t.goal_id == j.goal_id && j.goal_id != 0);
    let reached = ours.is_some_and(|t| t.status == TRAJ_REACHED);
    if j.index == last && reached {
        return Ok(None);
    }
    // Passed (or skipped, when something stands on it): the next target.
    let mut reached = reached;
    while j.index < last {
        let t = &targets[j.index];
        let passed = match t.precise {
            true => reached,
            false => near(chair, t.pose, p.pass_radius_m),
        };
        if !(passed || occupied(inputs, t.pose, p.clearance_m)) {
            break;
        }
        (j.index, j.goal_id, j.blocked_since, reached) = (j.index + 1, 0, None, false);
    }
    let stuck = ours.is_some_and(|t| matches!(t.status, TRAJ_NO_PATH | TRAJ_BLOCKED));
    match (stuck, j.blocked_since) {
        (false, _) => j.blocked_since = None,
        (true, None) => j.blocked_since = Some(now_ns),
        (true, Some(since)) if now_ns.saturating_sub(since) as f64 * 1e-9 >= p.blocked_s => {
            if j.replans >= p.max_replans {
                return Err(ROUTE_UNREACHABLE);
            }
            if let Some(seg) = graph_segment(route, targets[j.index].leg) {
                j.blocked.push(seg);
            }
            (j.route, j.replans, j.blocked_since) = (None, j.replans + 1, None);
            return step_journey(j, plan, p, chair, now_ns, inputs);
        }
        (true, Some(_)) => {}
    }
    Ok(targets.get(j.index).copied())
}

/// The route to a journey's destination, not along the `blocked` route segments.
fn route_to(
    plan: &FloorPlan,
    from: [f64; 2],
    to: &Destination,
    blocked: &[[usize; 2]],
) -> Result<Route, RouteError> {
    let g = &plan.graph;
    match to {
        Destination::Named(n) => g.route_avoiding(&plan.map, from, n.as_str(), blocked),
        Destination::Point(p, at, heading) => {
            g.route_to_point(&plan.map, from, (*p, *at, *heading), blocked)
        }
        Destination::Described(_) => Err(RouteError::UnknownPlace(
            "a description not interpreted".into(),
        )),
    }
}

/// The route segment (pair of Voronoi places) of leg `leg`, if both its ends are places.
fn graph_segment(route: &Route, leg: usize) -> Option<[usize; 2]> {
    let (a, b) = (
        *route.places.get(leg.checked_sub(1)?)?,
        *route.places.get(leg)?,
    );
    Some([a.min(b), a.max(b)])
}

fn refusal(e: RouteError) -> u32 {
    match e {
        RouteError::UnknownPlace(_) => ROUTE_UNKNOWN_PLACE,
        _ => ROUTE_UNREACHABLE,
    }
}

fn near(a: [f64; 3], b: [f64; 3], r: f64) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= r
}

/// The local grid holds `target` (map) with less clearance than `clearance_m`. Needs the
/// correction to put it on the grid; without a grid nothing is occupied.
fn occupied(inputs: &NavigatorInputs, target: [f64; 3], clearance_m: f64) -> bool {
    let (Some(g), Some(c)) = (inputs.grid, inputs.correction) else {
        return false;
    };
    let [x, y, _] = to_odom(&c.correction, target);
    let res = g.resolution as f64;
    let (col, row) = ((x - g.origin_x) / res, (y - g.origin_y) / res);
    let side = g.side as f64;
    if !(col >= 0.0 && row >= 0.0 && col < side && row < side) || g.side as usize != GRID_SIDE {
        return false;
    }
    let i = row as usize * GRID_SIDE + col as usize;
    (g.cells_mm[i] as f64 / 1000.0) < clearance_m
}

fn remaining(chair: [f64; 3], targets: &[Target], index: usize) -> f64 {
    let mut at = [chair[0], chair[1]];
    let mut sum = 0.0;
    for t in &targets[index.min(targets.len())..] {
        sum += (t.pose[0] - at[0]).hypot(t.pose[1] - at[1]);
        at = [t.pose[0], t.pose[1]];
    }
    sum
}

fn on_map(c: &Pose2, p: &Pose2) -> [f64; 3] {
    let m = c.compose(p);
    [m.x, m.y, m.theta]
}

fn to_odom(c: &Pose2, p: [f64; 3]) -> [f64; 3] {
    let o = c.inverse_compose(&Pose2::new(p[0], p[1], p[2]));
    [o.x, o.y, o.theta]
}

fn header(now_ns: u64) -> Header {
    Header {
        seq: 0,
        stamp_ns: now_ns,
        origin_ns: now_ns,
    }
}

fn goal(goal_id: u32, c: &Pose2, t: Target, now_ns: u64) -> NavGoal {
    let [x, y, theta] = to_odom(c, t.pose);
    NavGoal {
        header: header(now_ns),
        pose: Pose2::new(x, y, theta),
        goal_id,
        active: 1,
        speed: t.speed,
    }
}

fn cancel(goal_id: u32, now_ns: u64) -> NavGoal {
    NavGoal {
        header: header(now_ns),
        goal_id,
        active: 0,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests;
