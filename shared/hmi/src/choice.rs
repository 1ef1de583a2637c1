//! Choosing a route without hands (thesis §3.1.1, §3.3, Alg. 4): from the offered route set
//! (`hmi/routes`) by stepping through it and confirming, or by directional commands — from the
//! head gestures or the BCI, whichever the user has. The chosen route's target goes to
//! planning as `nav/goal`, and follows the route as the set is renewed.
//!
//! Decided where the thesis is silent: routes are stepped through from left to right as the
//! chair sees them, and the one most straight ahead is highlighted first (one confirm drives
//! on); confirming the route being driven stops (so does cancel, at any time); "straight ahead"
//! given while driving straight ahead stops; a chosen route missing from the set for longer
//! than `vanished_s` stops the chair, as the thesis's did; a command no route fits is refused
//! with a note and the chair goes on as before.

use rolland_messages::*;
use rolland_routegraph::directional::{best_route, route_score, Command};

/// What the user said.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UserCommand {
    /// The route left of the highlighted one.
    Previous,
    /// The route right of it.
    Next,
    /// Drive the highlighted route (or stop, if it is the one being driven).
    Confirm,
    /// Stop.
    Cancel,
    /// Alg. 4's commands.
    Direction(Command),
}

/// How the user chooses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChoiceMode {
    /// Step through the route set and confirm (§3.1.1).
    Select,
    /// Directional commands (Alg. 4).
    Directions,
}

/// `[processes.hmi.params.choice]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChoiceParams {
    /// `select` or `directions`.
    pub mode: String,
    /// `head` (nods and the head tilted back) or `bci` (`hmi/bci`).
    pub source: String,
    /// A route scoring no more than this fits no directional command.
    pub min_score: f64,
    /// The goal is sent again when the route's target moved this far, m.
    pub resend_m: f64,
    /// A chosen route missing from the set this long stops the chair, s.
    pub vanished_s: f64,
    /// Straight ahead, the route driven is kept while it scores this share of the best.
    pub keep_share: f64,
    /// Planning finding no path to the chosen goal this long moves it back along the route
    /// to the place before it, s.
    pub fall_back_s: f64,
    /// The naming menu's names, in order (`rolland_hmi::naming_menu`; empty: no menu).
    pub names: Vec<String>,
    /// Two tilts back (BCI: two "turn around") this close together open the menu, s.
    pub menu_open_s: f64,
}

impl Default for ChoiceParams {
    fn default() -> Self {
        Self {
            mode: "select".into(),
            source: "head".into(),
            min_score: 0.1,
            resend_m: 0.3,
            vanished_s: 1.0,
            keep_share: 0.5,
            fall_back_s: 3.0,
            names: ["home", "bed", "table", "window", "kitchen", "bathroom"]
                .map(String::from)
                .to_vec(),
            menu_open_s: 2.0,
        }
    }
}

impl ChoiceParams {
    /// The mode, and whether the source is the BCI; the field named if not understood.
    pub fn check(&self) -> Result<(ChoiceMode, bool), String> {
        let mode = match self.mode.as_str() {
            "select" => ChoiceMode::Select,
            "directions" => ChoiceMode::Directions,
            m => {
                return Err(format!(
                    "choice.mode: `{m}` is not one of select, directions"
                ))
            }
        };
        let bci = match self.source.as_str() {
            "head" => false,
            "bci" => true,
            s => return Err(format!("choice.source: `{s}` is not one of head, bci")),
        };
        let fields = [
            ("min_score", self.min_score, 0.0, 1.0),
            ("resend_m", self.resend_m, 0.01, 2.0),
            ("vanished_s", self.vanished_s, 0.0, 30.0),
            ("keep_share", self.keep_share, 0.0, 1.0),
            ("menu_open_s", self.menu_open_s, 0.5, 10.0),
            ("fall_back_s", self.fall_back_s, 0.5, 60.0),
        ];
        for (name, v, lo, hi) in fields {
            if !(lo..=hi).contains(&v) {
                return Err(format!("choice.{name} = {v}: must be in {lo}..={hi}"));
            }
        }
        for (i, n) in self.names.iter().enumerate() {
            if n.trim().is_empty() || n.len() > NAME_LEN || self.names[..i].contains(n) {
                return Err(format!(
                    "choice.names[{i}] = `{n}`: names are 1 to {NAME_LEN} bytes, each once"
                ));
            }
        }
        Ok((mode, bci))
    }
}

/// Why the chooser did not do what was asked, or what ended the route (`HmiStatus::choice_note`).
pub const NOTE_NONE: u32 = 0;
pub const NOTE_NO_ROUTE_THAT_WAY: u32 = 1;
pub const NOTE_ROUTE_VANISHED: u32 = 2;
pub const NOTE_ARRIVED: u32 = 3;
pub const NOTE_STOPPED: u32 = 4;
pub const NOTE_NO_ROUTES: u32 = 5;
/// Planning found no path to the chosen route's goal, nor to any of its places before it.
pub const NOTE_NO_PATH: u32 = 6;

#[derive(Debug, Clone, Copy)]
struct Chosen {
    name: Name,
    /// In the directions mode, the command it follows.
    command: Option<Command>,
    goal: NavGoal,
    missing_since_ns: Option<u64>,
    /// How far the goal has fallen back along the route (`fallback_goal`'s stage).
    back: usize,
    no_path_since_ns: Option<u64>,
}

/// What the chooser shows and sends this step.
#[derive(Debug, Clone, Copy, Default)]
pub struct ChoiceOutcome {
    pub goal: Option<NavGoal>,
    pub highlighted: Option<Name>,
    pub chosen: Option<Name>,
    pub note: u32,
}

pub struct RouteChooser {
    mode: ChoiceMode,
    p: ChoiceParams,
    highlighted: Option<Name>,
    chosen: Option<Chosen>,
    /// The last goal sent, kept (withdrawn) after a stop so planning hears it.
    last_goal: Option<NavGoal>,
    next_goal_id: u32,
    note: u32,
    set_stamp_ns: u64,
}

impl RouteChooser {
    pub fn new(mode: ChoiceMode, p: ChoiceParams) -> Self {
        Self {
            mode,
            p,
            highlighted: None,
            chosen: None,
            last_goal: None,
            next_goal_id: 1,
            note: NOTE_NONE,
            set_stamp_ns: 0,
        }
    }

    /// One step: `command` is what the user said since the last step, if anything.
    pub fn step(
        &mut self,
        now_ns: u64,
        set: Option<&RouteSet>,
        odom: Option<&Odometry>,
        trajectory: Option<&Trajectory>,
        command: Option<UserCommand>,
    ) -> ChoiceOutcome {
        let heading = odom.map(|o| o.pose.theta).filter(|h| h.is_finite());
        let set = set.filter(|_| heading.is_some());
        let fresh = set.is_some_and(|s| s.header.stamp_ns != self.set_stamp_ns);
        if let Some(s) = set {
            self.set_stamp_ns = s.header.stamp_ns;
        }
        let heading = heading.unwrap_or(0.0);
        self.keep_highlight(set, heading);
        if let Some(c) = command {
            self.on_command(now_ns, set, heading, c);
        }
        // Arrival first: planning's status is about the goal sent before this step.
        self.arrive(now_ns, set, heading, trajectory);
        self.fall_back(now_ns, set, trajectory);
        self.follow(now_ns, set, heading, fresh);
        self.keep_highlight(set, heading);
        ChoiceOutcome {
            goal: self.chosen.map(|c| c.goal).or(self.last_goal),
            highlighted: self.highlighted,
            chosen: self.chosen.map(|c| c.name),
            note: self.note,
        }
    }

    fn on_command(&mut self, now_ns: u64, set: Option<&RouteSet>, heading: f64, c: UserCommand) {
        let driving = |cmd| self.chosen.is_some_and(|ch| ch.command == Some(cmd));
        match (self.mode, c) {
            (_, UserCommand::Cancel) => self.stop(NOTE_STOPPED),
            (ChoiceMode::Select, UserCommand::Previous) => self.step_highlight(set, heading, -1),
            (ChoiceMode::Select, UserCommand::Next) => self.step_highlight(set, heading, 1),
            (ChoiceMode::Select, UserCommand::Confirm) => {
                let again = self.chosen.map(|c| c.name) == self.highlighted;
                match (again, self.highlighted.and_then(|h| find(set, h))) {
                    (true, _) if self.chosen.is_some() => self.stop(NOTE_STOPPED),
                    (_, Some(r)) => self.choose(now_ns, r, None),
                    _ => self.note = NOTE_NO_ROUTES,
                }
            }
            (ChoiceMode::Directions, UserCommand::Direction(Command::Ahead))
                if driving(Command::Ahead) =>
            {
                self.stop(NOTE_STOPPED)
            }
            (ChoiceMode::Directions, UserCommand::Direction(cmd)) => {
                let best = set.and_then(|s| best_route(s, heading, cmd, self.p.min_score));
                match best.and_then(|(i, ..)| set.map(|s| s.routes[i])) {
                    Some(r) => self.choose(now_ns, r, Some(cmd)),
                    None => self.note = NOTE_NO_ROUTE_THAT_WAY,
                }
            }
            // The other mode's commands mean nothing here.
            _ => {}
        }
    }

    fn choose(&mut self, now_ns: u64, r: RouteOption, command: Option<Command>) {
        let goal = self.goal_to(now_ns, &r);
        self.chosen = Some(Chosen {
            name: r.name,
            command,
            goal,
            missing_since_ns: None,
            back: 0,
            no_path_since_ns: None,
        });
        self.highlighted = Some(r.name);
        self.note = NOTE_NONE;
    }

    fn goal_to(&mut self, now_ns: u64, r: &RouteOption) -> NavGoal {
        self.goal_at(now_ns, rolland_routegraph::route_set::goal_of(r))
    }

    fn goal_at(&mut self, now_ns: u64, pose: Pose2) -> NavGoal {
        let id = self.next_goal_id;
        self.next_goal_id += 1;
        NavGoal {
            header: Header {
                seq: 0,
                stamp_ns: now_ns,
                origin_ns: now_ns,
            },
            pose,
            goal_id: id,
            active: 1,
            speed: 0.0,
        }
    }

    fn stop(&mut self, note: u32) {
        if let Some(c) = self.chosen.take() {
            self.last_goal = Some(NavGoal {
                active: 0,
                ..c.goal
            });
        }
        self.note = note;
    }

    /// The chosen route as the set renews it: its target followed, straight ahead the best
    /// route taken when the one driven falls behind, a vanished one stopped.
    fn follow(&mut self, now_ns: u64, set: Option<&RouteSet>, heading: f64, fresh: bool) {
        let Some(c) = self.chosen else {
            return;
        };
        if fresh && c.command == Some(Command::Ahead) {
            if let Some(best) = self.better_ahead(set, heading, c.name) {
                self.choose(now_ns, best, Some(Command::Ahead));
                return;
            }
        }
        match find(set, c.name) {
            Some(r) => {
                let Some(to) = fallback_goal(&r, c.back) else {
                    return self.stop(NOTE_NO_PATH);
                };
                let moved = (to.x - c.goal.pose.x).hypot(to.y - c.goal.pose.y);
                let goal = match moved >= self.p.resend_m {
                    true => self.goal_at(now_ns, to),
                    false => c.goal,
                };
                self.chosen = Some(Chosen {
                    goal,
                    missing_since_ns: None,
                    ..c
                });
            }
            None if c.command == Some(Command::Ahead)
                && self.ahead_route(set, heading).is_some() =>
            {
                // Straight ahead lasts until the next command: the route most ahead now.
                if let Some(r) = self.ahead_route(set, heading) {
                    self.choose(now_ns, r, Some(Command::Ahead));
                }
            }
            None => {
                let since = c.missing_since_ns.unwrap_or(now_ns);
                if now_ns.saturating_sub(since) as f64 * 1e-9 > self.p.vanished_s {
                    self.stop(NOTE_ROUTE_VANISHED);
                } else {
                    self.chosen = Some(Chosen {
                        missing_since_ns: Some(since),
                        ..c
                    });
                }
            }
        }
    }

    /// The route most straight ahead, if one fits.
    fn ahead_route(&self, set: Option<&RouteSet>, heading: f64) -> Option<RouteOption> {
        let s = set?;
        let (i, ..) = best_route(s, heading, Command::Ahead, self.p.min_score)?;
        Some(s.routes[i])
    }

    /// Straight ahead: the best route, if the one driven scores less than `keep_share` of it.
    fn better_ahead(
        &self,
        set: Option<&RouteSet>,
        heading: f64,
        driven: Name,
    ) -> Option<RouteOption> {
        let s = set?;
        let (i, best, _) = best_route(s, heading, Command::Ahead, self.p.min_score)?;
        let kept = find(set, driven).map_or(0.0, |r| route_score(&r, heading, Command::Ahead).0);
        (s.routes[i].name != driven && kept < self.p.keep_share * best).then_some(s.routes[i])
    }

    /// Planning reached the chosen route's target: a route chosen from the set ends there; a
    /// turn goes on straight ahead (Alg. 4), straight ahead takes the best route on.
    fn arrive(
        &mut self,
        now_ns: u64,
        set: Option<&RouteSet>,
        heading: f64,
        t: Option<&Trajectory>,
    ) {
        let Some(c) = self.chosen else {
            return;
        };
        let reached = t.is_some_and(|t| t.goal_id == c.goal.goal_id && t.status == TRAJ_REACHED);
        if !reached {
            return;
        }
        if c.command.is_none() {
            return self.stop(NOTE_ARRIVED);
        }
        let on = set
            .and_then(|s| best_route(s, heading, Command::Ahead, self.p.min_score))
            .and_then(|(i, ..)| set.map(|s| s.routes[i]))
            // Not the route just reached again, unless its target went on (a corridor's
            // frontier keeps its name as the grid moves along it).
            .filter(|r| {
                let to = rolland_routegraph::route_set::goal_of(r);
                let moved = (to.x - c.goal.pose.x).hypot(to.y - c.goal.pose.y) >= self.p.resend_m;
                r.name != c.name || c.command != Some(Command::Ahead) || moved
            });
        match on {
            Some(r) => self.choose(now_ns, r, Some(Command::Ahead)),
            None => self.stop(NOTE_ARRIVED),
        }
    }

    /// Planning finding no path to the chosen goal for `fall_back_s`: the goal turns round
    /// (the chair may back in where it cannot turn), then moves back to the route's place
    /// before it, and so on towards the chair; none left, the chair stops. A route whose end
    /// the chair cannot reach as drawn (a target in a shallow room beyond a narrow door)
    /// still takes it as far along as it goes, rather than holding it where it stands.
    fn fall_back(&mut self, now_ns: u64, set: Option<&RouteSet>, t: Option<&Trajectory>) {
        let Some(c) = self.chosen else {
            return;
        };
        let ours = t.filter(|t| t.goal_id == c.goal.goal_id);
        let since = match ours.map(|t| t.status) {
            Some(TRAJ_NO_PATH) => c.no_path_since_ns.unwrap_or(now_ns),
            Some(_) => {
                self.chosen = Some(Chosen {
                    no_path_since_ns: None,
                    ..c
                });
                return;
            }
            None => return,
        };
        let waited = now_ns.saturating_sub(since) as f64 * 1e-9;
        if waited < self.p.fall_back_s {
            self.chosen = Some(Chosen {
                no_path_since_ns: Some(since),
                ..c
            });
            return;
        }
        let Some(pose) = find(set, c.name).and_then(|r| fallback_goal(&r, c.back + 1)) else {
            return self.stop(NOTE_NO_PATH);
        };
        let goal = self.goal_at(now_ns, pose);
        self.chosen = Some(Chosen {
            goal,
            back: c.back + 1,
            no_path_since_ns: None,
            ..c
        });
    }

    /// A highlight that left the set falls back to the route most straight ahead.
    fn keep_highlight(&mut self, set: Option<&RouteSet>, heading: f64) {
        if self.highlighted.is_some_and(|h| find(set, h).is_some()) {
            return;
        }
        self.highlighted = set
            .and_then(|s| best_route(s, heading, Command::Ahead, 0.0))
            .and_then(|(i, ..)| set.map(|s| s.routes[i].name));
    }

    /// The highlight `by` routes to the right (+) or left (−), round the set.
    fn step_highlight(&mut self, set: Option<&RouteSet>, heading: f64, by: i32) {
        let Some(s) = set.filter(|s| s.count > 0) else {
            self.note = NOTE_NO_ROUTES;
            return;
        };
        let mut order = [0usize; MAX_ROUTES];
        let n = (s.count as usize).min(MAX_ROUTES);
        for (k, o) in order.iter_mut().enumerate().take(n) {
            *o = k;
        }
        // Left to right: the bearing of each target from the chair, left positive.
        let bearing = |r: &RouteOption| {
            let p = r.points[0];
            let b = ((r.target.y - p[1] as f64).atan2(r.target.x - p[0] as f64)) - heading;
            rolland_chair::normalize_angle(b)
        };
        order[..n].sort_by(|&a, &b| bearing(&s.routes[b]).total_cmp(&bearing(&s.routes[a])));
        let at = self
            .highlighted
            .and_then(|h| order[..n].iter().position(|&i| s.routes[i].name == h));
        let next = match at {
            Some(k) => (k as i32 + by).rem_euclid(n as i32) as usize,
            None if by > 0 => 0,
            None => n - 1,
        };
        self.highlighted = Some(s.routes[order[next]].name);
        self.note = NOTE_NONE;
    }
}

fn find(set: Option<&RouteSet>, name: Name) -> Option<RouteOption> {
    let s = set?;
    s.routes[..(s.count as usize).min(MAX_ROUTES)]
        .iter()
        .find(|r| r.name == name)
        .copied()
}

/// Where to drive for `route` at fall-back `stage`: even stages are `goal_back(stage / 2)`
/// headed along the route, odd ones the same place with the heading turned round.
pub fn fallback_goal(route: &RouteOption, stage: usize) -> Option<Pose2> {
    let p = goal_back(route, stage / 2)?;
    let turned = rolland_chair::normalize_angle(p.theta + std::f64::consts::PI);
    Some(match stage % 2 {
        0 => p,
        _ => Pose2::new(p.x, p.y, turned),
    })
}

/// Where to drive for `route` fallen `back` places from its goal: the goal itself, else its
/// `back`-th place before the target, headed along the route into it; `None` once only the
/// chair's own position would be left.
fn goal_back(route: &RouteOption, back: usize) -> Option<Pose2> {
    if back == 0 {
        return Some(rolland_routegraph::route_set::goal_of(route));
    }
    let n = (route.point_count as usize).min(MAX_ROUTE_POINTS);
    let k = n.checked_sub(1 + back).filter(|&k| k >= 1)?;
    let (a, b) = (route.points[k - 1], route.points[k]);
    let heading = ((b[1] - a[1]) as f64).atan2((b[0] - a[0]) as f64);
    Some(Pose2::new(b[0] as f64, b[1] as f64, heading))
}

#[cfg(test)]
mod tests;
