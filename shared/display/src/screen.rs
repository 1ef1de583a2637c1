//! What the display shows, from the set's topics: pure, the clock passed in. Everything is put
//! into the chair's frame (x ahead, y left), so the page only draws: the map turns with the
//! chair ("chair-up"), as the thesis's participants saw the routes from their own seat.

use rolland_messages::*;
use serde::Serialize;

/// The newest message of each topic the display reads.
#[derive(Debug, Clone, Copy, Default)]
pub struct ScreenInputs<'a> {
    pub odom: Option<&'a Odometry>,
    pub grid: Option<&'a DistanceGrid>,
    pub routes: Option<&'a RouteSet>,
    pub status: Option<&'a HmiStatus>,
    pub check: Option<&'a SafetyCheck>,
    pub stop: Option<&'a SupervisorStop>,
    pub route: Option<&'a RouteStatus>,
}

/// The local map around the chair: `cells` × `cells` squares of `cell_m`, row 0 ahead,
/// column 0 on the left; `occupied` one character per square, row by row: `#` occupied,
/// `.` free, `?` off the grid.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LocalMap {
    pub cells: usize,
    pub cell_m: f64,
    pub occupied: String,
}

/// One offered route, in the chair's frame (m).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ShownRoute {
    pub name: String,
    /// The named place or room it leads to (empty: none known).
    pub place: String,
    pub points: Vec<[f64; 2]>,
    pub highlighted: bool,
    pub chosen: bool,
}

/// One frame of the display.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Screen {
    /// Frames built so far (the page shows it: a frozen number is a frozen display).
    pub frame: u64,
    /// Time since the run's start, s.
    pub t_s: f64,
    pub map: Option<LocalMap>,
    pub routes: Vec<ShownRoute>,
    /// Where the gaze meets the floor (chair frame), while the gaze input has one.
    pub gaze: Option<[f64; 2]>,
    /// The BCI's newest command: ahead, left, right, turn around, or none.
    pub bci: String,
    /// The safety layer's verdict: clear, slowing, braking, input fault, or no check.
    pub safety: String,
    pub safety_ok: bool,
    /// The supervisor: "running", or why the chair is stopped.
    pub supervisor: String,
    pub supervisor_ok: bool,
    /// A journey's state and place ("driving to kitchen"), empty without one.
    pub journey: String,
    /// The naming menu's highlighted name while it is open.
    pub menu: String,
    /// The newest naming's answer, or the route choice's note.
    pub note: String,
}

/// Builds frames; the map window is `window_m` across in squares of `cell_m`.
#[derive(Debug, Clone)]
pub struct ScreenBuilder {
    pub window_m: f64,
    pub cell_m: f64,
    /// A safety check or supervisor order older than this is shown as missing, ns.
    pub stale_ns: u64,
    pub epoch_ns: u64,
    frame: u64,
}

impl ScreenBuilder {
    pub fn new(window_m: f64, cell_m: f64, epoch_ns: u64) -> Self {
        Self {
            window_m,
            cell_m,
            stale_ns: 500_000_000,
            epoch_ns,
            frame: 0,
        }
    }

    /// The frame of `now_ns`.
    pub fn step(&mut self, now_ns: u64, i: &ScreenInputs) -> Screen {
        self.frame += 1;
        let pose = i.odom.map(|o| o.pose).filter(|p| p.is_finite());
        let status = i.status;
        let fresh = |stamp: u64| now_ns.saturating_sub(stamp) <= self.stale_ns;
        let (safety, safety_ok) = match i.check.filter(|c| fresh(c.header.stamp_ns)) {
            None => ("no safety check: stopped".to_string(), false),
            Some(c) => verdict(c.verdict),
        };
        let (supervisor, supervisor_ok) =
            supervisor_of(i.stop.filter(|s| fresh(s.header.stamp_ns)));
        Screen {
            frame: self.frame,
            t_s: now_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9,
            map: pose.zip(i.grid).map(|(p, g)| self.local_map(&p, g)),
            routes: pose.map_or(Vec::new(), |p| routes(&p, i.routes, status)),
            gaze: pose
                .zip(status.filter(|s| s.input == INPUT_GAZE))
                .and_then(|(p, s)| {
                    let g = [s.gaze_x, s.gaze_y];
                    g.iter().all(|v| v.is_finite()).then(|| chair_frame(&p, g))
                }),
            bci: status.map_or("none", |s| bci_name(s.bci_command)).into(),
            safety,
            safety_ok,
            supervisor,
            supervisor_ok,
            journey: i.route.map_or(String::new(), journey),
            menu: status.map_or(String::new(), |s| s.menu.as_str().into()),
            note: status.map_or(String::new(), note),
        }
    }

    /// The grid around the chair, turned with it.
    fn local_map(&self, p: &Pose2, g: &DistanceGrid) -> LocalMap {
        let n = (self.window_m / self.cell_m).round().max(1.0) as usize;
        let half = n as f64 * self.cell_m / 2.0;
        let (s, c) = p.theta.sin_cos();
        // A square is drawn occupied when an obstacle is within its circumscribed circle: the
        // distance grid's value at its centre says so, and no thin wall falls between samples.
        let occupied_within = self.cell_m * std::f64::consts::FRAC_1_SQRT_2;
        let mut occupied = String::with_capacity(n * n);
        for row in 0..n {
            let ahead = half - (row as f64 + 0.5) * self.cell_m;
            for col in 0..n {
                let left = half - (col as f64 + 0.5) * self.cell_m;
                let (x, y) = (p.x + c * ahead - s * left, p.y + s * ahead + c * left);
                occupied.push(match g.distance_at(x, y) {
                    None => '?',
                    Some(d) if d <= occupied_within => '#',
                    Some(_) => '.',
                });
            }
        }
        LocalMap {
            cells: n,
            cell_m: self.cell_m,
            occupied,
        }
    }
}

/// `at` (odometry frame) in the frame of the chair at `p`.
fn chair_frame(p: &Pose2, at: [f64; 2]) -> [f64; 2] {
    let (s, c) = p.theta.sin_cos();
    let (dx, dy) = (at[0] - p.x, at[1] - p.y);
    [c * dx + s * dy, -s * dx + c * dy]
}

fn routes(p: &Pose2, set: Option<&RouteSet>, status: Option<&HmiStatus>) -> Vec<ShownRoute> {
    let Some(set) = set else {
        return Vec::new();
    };
    let n = (set.count as usize).min(MAX_ROUTES);
    let is = |a: Option<&Name>, b: &Name| a.is_some_and(|a| !a.as_str().is_empty() && a == b);
    set.routes[..n]
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let m = (r.point_count as usize).min(MAX_ROUTE_POINTS);
            let points = r.points[..m]
                .iter()
                .map(|q| chair_frame(p, [q[0] as f64, q[1] as f64]))
                .collect();
            ShownRoute {
                name: r.name.as_str().into(),
                place: status.map_or(String::new(), |s| s.route_places[k].as_str().into()),
                points,
                highlighted: is(status.map(|s| &s.highlighted), &r.name),
                chosen: is(status.map(|s| &s.chosen), &r.name),
            }
        })
        .collect()
}

fn verdict(v: u32) -> (String, bool) {
    let (text, ok) = match v {
        VERDICT_CLEAR => ("clear", true),
        VERDICT_ASSIST => ("slowing: obstacle ahead", true),
        VERDICT_BRAKE => ("braking: obstacle", false),
        VERDICT_INPUT_FAULT => ("sensor fault: stopped", false),
        _ => ("unknown verdict: stopped", false),
    };
    (text.into(), ok)
}

fn supervisor_of(stop: Option<&SupervisorStop>) -> (String, bool) {
    let Some(s) = stop else {
        return ("no supervisor: stopped".into(), false);
    };
    if s.stop == 0 {
        return ("running".into(), true);
    }
    let who = s.process.as_str();
    let why = match s.cause {
        CAUSE_DIED => format!("stopped: {who} died"),
        CAUSE_STALLED => format!("stopped: {who} stalled"),
        CAUSE_OVERRUN => format!("stopped: {who} too slow"),
        CAUSE_NOT_STARTED => "stopped: starting".to_string(),
        CAUSE_OPERATOR => "stopped by the attendant".to_string(),
        _ => "stopped".to_string(),
    };
    (why, false)
}

fn bci_name(c: u32) -> &'static str {
    match c {
        BCI_AHEAD => "ahead",
        BCI_LEFT => "left",
        BCI_RIGHT => "right",
        BCI_TURN_AROUND => "turn around",
        _ => "none",
    }
}

fn journey(r: &RouteStatus) -> String {
    let place = r.place.as_str();
    match r.state {
        ROUTE_DRIVING => format!("driving to {place}"),
        ROUTE_ARRIVED => format!("arrived at {place}"),
        ROUTE_UNKNOWN_PLACE => format!("no place named {place}"),
        ROUTE_UNREACHABLE => format!("{place} cannot be reached"),
        ROUTE_NOT_LOCALISED => format!("{place}: waiting for the map position"),
        ROUTE_CANCELLED => "journey cancelled".into(),
        ROUTE_NOT_UNDERSTOOD => format!("not understood: {}", r.note.as_str()),
        _ => String::new(),
    }
}

fn note(s: &HmiStatus) -> String {
    if s.naming != 0 {
        return format!("{}: {}", s.named.as_str(), s.naming_note.as_str());
    }
    use rolland_hmi::choice::*;
    match s.choice_note {
        NOTE_NO_ROUTE_THAT_WAY => "no route that way".into(),
        NOTE_ROUTE_VANISHED => "the route vanished: stopped".into(),
        NOTE_ARRIVED => "arrived".into(),
        NOTE_STOPPED => "stopped".into(),
        NOTE_NO_ROUTES => "no routes here".into(),
        NOTE_NO_PATH => "no way along that route: stopped".into(),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000_000;

    fn stamped(ns: u64) -> Header {
        Header {
            seq: 1,
            stamp_ns: ns,
            origin_ns: ns,
        }
    }

    /// A 10 m grid at 5 cm, free, with one occupied square at (x, y).
    fn grid_with_obstacle(x: f64, y: f64) -> Box<DistanceGrid> {
        let mut g = DistanceGrid::boxed();
        (g.resolution, g.side, g.origin_x, g.origin_y) = (0.05, 200, -5.0, -5.0);
        let (col, row) = (((x + 5.0) / 0.05) as usize, ((y + 5.0) / 0.05) as usize);
        for r in 0..200 {
            for c in 0..200 {
                let d = (c as f64 - col as f64).hypot(r as f64 - row as f64) * 0.05;
                g.cells_mm[r * 200 + c] = (d * 1000.0) as u16;
            }
        }
        g
    }

    #[test]
    fn the_map_and_routes_turn_with_the_chair_ahead_up() {
        // The chair at (1, 2) facing +y; an obstacle 2 m ahead of it, a route 1 m to its left.
        let odom = Odometry {
            header: stamped(S),
            pose: Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2),
            ..Default::default()
        };
        let grid = grid_with_obstacle(1.02, 4.02);
        let mut set = RouteSet::zeroed();
        set.count = 1;
        set.routes[0].name = Name::new("alfa");
        set.routes[0].point_count = 2;
        set.routes[0].points[..2].copy_from_slice(&[[1.0, 2.0], [0.0, 2.0]]);
        let mut status = HmiStatus {
            highlighted: Name::new("alfa"),
            ..Default::default()
        };
        status.route_places[0] = Name::new("kitchen");
        let i = ScreenInputs {
            odom: Some(&odom),
            grid: Some(&grid),
            routes: Some(&set),
            status: Some(&status),
            ..Default::default()
        };
        let s = ScreenBuilder::new(8.0, 0.1, 0).step(S, &i);
        let m = s.map.expect("a map");
        let at = |row: usize, col: usize| m.occupied.as_bytes()[row * m.cells + col] as char;
        // 2 m ahead: 20 squares above the centre row (40), the centre column.
        let hits: Vec<usize> = m.occupied.match_indices('#').map(|(k, _)| k).collect();
        let hits: Vec<(usize, usize)> = hits.iter().map(|k| (k / m.cells, k % m.cells)).collect();
        assert!(
            hits.contains(&(19, 39)) || hits.contains(&(19, 40)),
            "{hits:?}"
        );
        assert!(m.occupied.matches('#').count() <= 4, "{}", m.occupied);
        // Negative control: the same obstacle drawn north-up would be elsewhere.
        assert_eq!(at(40 - 1, 40 + 20 - 1), '.');
        let r = &s.routes[0];
        assert_eq!((r.name.as_str(), r.place.as_str()), ("alfa", "kitchen"));
        assert!(r.highlighted && !r.chosen);
        let end = r.points[1];
        assert!(
            end[0].abs() < 1e-9 && (end[1] - 1.0).abs() < 1e-9,
            "{end:?}"
        );
        // Off the grid: unknown.
        let far = Odometry {
            pose: Pose2::new(4.0, 2.0, 0.0),
            ..odom
        };
        let s = ScreenBuilder::new(8.0, 0.1, 0).step(
            S,
            &ScreenInputs {
                odom: Some(&far),
                ..i
            },
        );
        assert!(s.map.unwrap().occupied.contains('?'));
    }

    #[test]
    fn a_missing_or_stale_safety_check_or_supervisor_shows_a_stop() {
        let check = SafetyCheck {
            header: stamped(S),
            verdict: VERDICT_CLEAR,
            ..SafetyCheck::zeroed()
        };
        let stop = SupervisorStop {
            header: stamped(S),
            ..Default::default()
        };
        let i = ScreenInputs {
            check: Some(&check),
            stop: Some(&stop),
            ..Default::default()
        };
        let mut b = ScreenBuilder::new(8.0, 0.1, 0);
        let s = b.step(S, &i);
        assert!(s.safety_ok && s.supervisor_ok, "{s:?}");
        assert_eq!(
            (s.safety.as_str(), s.supervisor.as_str()),
            ("clear", "running")
        );
        // Two seconds later, nothing new: both shown as stops.
        let s = b.step(3 * S, &i);
        assert!(!s.safety_ok && !s.supervisor_ok, "{s:?}");
        assert_eq!(s.frame, 2);
        let s = b.step(S, &ScreenInputs::default());
        assert!(
            !s.safety_ok && s.safety.contains("no safety check"),
            "{s:?}"
        );
        let stop = SupervisorStop {
            header: stamped(S),
            stop: 1,
            cause: CAUSE_DIED,
            process: Name::new("mapping"),
            ..Default::default()
        };
        let braking = SafetyCheck {
            verdict: VERDICT_BRAKE,
            ..check
        };
        let s = b.step(
            S,
            &ScreenInputs {
                check: Some(&braking),
                stop: Some(&stop),
                ..i
            },
        );
        assert_eq!(s.supervisor, "stopped: mapping died");
        assert!(!s.safety_ok && s.safety.starts_with("braking"), "{s:?}");
    }
}
