//! A simulated person driving by the BCI's four directional commands (thesis §3.3's pilot):
//! they look at the routes the display offers, want the one whose target is nearest the point
//! `AIM_AHEAD_M` along their course, and say which way its line on the display first turns
//! from the chair's heading — straight ahead, left, right or back (`first_turn`) — by looking at that command's flickering light until the
//! display shows a command counted (or for `GIVE_UP_S`), then rest their eyes on the
//! surroundings for a while. What the EEG makes of a look is the BCI's business.

use crate::route_person::{SeenRoute, GOOD_ENOUGH_M, NEARER_M};
use rolland_messages::*;

/// The person looks at the light to stop this far before the course's end: a command takes
/// about 2 s, m.
pub const STOP_BEFORE_M: f64 = 2.0;
/// A look at a light that the display has not counted by then is given up, s.
pub const GIVE_UP_S: f64 = 6.0;
/// After a look, the eyes rest on the surroundings this long at least, s.
pub const REST_S: f64 = 1.5;
/// Within this of straight ahead a route is "ahead"; beyond `BEHIND_RAD`, behind.
const AHEAD_RAD: f64 = 0.87;
const BEHIND_RAD: f64 = 2.36;

/// The BCI's four commands, as the lights are ordered (`rolland_bci::LIGHT_COMMANDS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Ahead = 0,
    Left = 1,
    Right = 2,
    TurnAround = 3,
}

impl Direction {
    /// The light standing for it.
    pub fn light(self) -> usize {
        self as usize
    }
}

/// The way `target` lies from the chair at `pose`.
pub fn direction_of(pose: [f64; 3], target: [f64; 2]) -> Direction {
    let b = (target[1] - pose[1]).atan2(target[0] - pose[0]) - pose[2];
    match rolland_chair::normalize_angle(b) {
        b if b.abs() <= AHEAD_RAD => Direction::Ahead,
        b if b.abs() >= BEHIND_RAD => Direction::TurnAround,
        b if b > 0.0 => Direction::Left,
        _ => Direction::Right,
    }
}

/// The way a route drawn through `points` (the chair's place first) first leaves the heading
/// of the chair at `pose`: its first segment of at least 0.4 m more than 50° off it, or
/// straight ahead if none is.
pub fn first_turn(points: impl Iterator<Item = [f64; 2]>, pose: [f64; 3]) -> Direction {
    let mut from = [pose[0], pose[1]];
    for p in points {
        let (dx, dy) = (p[0] - from[0], p[1] - from[1]);
        if dx.hypot(dy) < 0.4 {
            continue;
        }
        match direction_of([from[0], from[1], pose[2]], p) {
            Direction::Ahead => from = p,
            way => return way,
        }
    }
    Direction::Ahead
}

/// The command to give now (`None`: the chair does what the person wants, or nothing would
/// help). `arrived`: the person has come within `STOP_BEFORE_M` of the course's end and only wants
/// to stop.
pub fn wanted(
    routes: &[SeenRoute],
    pose: [f64; 3],
    aim: [f64; 2],
    arrived: bool,
    d: &HmiStatus,
) -> Option<Direction> {
    let driving = d.chosen != Name::default();
    if arrived {
        // Straight ahead given while driving straight ahead stops the chair.
        return driving.then_some(Direction::Ahead);
    }
    // Judged by where each route ends, not where its line passes (as the head-gesture
    // participant does): a BCI user says the way a route first turns, and a route passing the
    // aim to turn beyond it would have them say that turn too early.
    let off = |r: &SeenRoute| (r.target[0] - aim[0]).hypot(r.target[1] - aim[1]);
    let here = (pose[0] - aim[0]).hypot(pose[1] - aim[1]);
    if routes.iter().all(|r| off(r) + NEARER_M >= here) {
        return None;
    }
    let best = routes.iter().min_by(|a, b| off(a).total_cmp(&off(b)))?;
    let chosen = routes.iter().find(|r| driving && r.name == d.chosen);
    if chosen.is_some_and(|c| off(c) <= off(best) + GOOD_ENOUGH_M) {
        return None;
    }
    let way = best.way;
    // Straight ahead again would stop a chair that is already going straight ahead; any other
    // command is given again while the chair does not do what it should.
    let stops = driving && way == Direction::Ahead && d.choice_command == CHOICE_AHEAD;
    (!stops).then_some(way)
}

/// Where the person's eyes are.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Looking {
    /// At the surroundings, free to decide from `since`.
    #[default]
    Around,
    /// At a light since `since`; the display's command count then.
    AtLight {
        light: usize,
        since: f64,
        count: u32,
    },
    /// Resting their eyes until `until`.
    Resting { until: f64 },
}

/// The light looked at this tick and the next state; `decide` is asked only when the person
/// is free to.
pub fn look(
    state: Looking,
    t: f64,
    display_count: u32,
    reaction_s: f64,
    decide: impl FnOnce() -> Option<Direction>,
) -> (Option<usize>, Looking) {
    match state {
        Looking::Around => match decide() {
            Some(d) => (
                Some(d.light()),
                Looking::AtLight {
                    light: d.light(),
                    since: t,
                    count: display_count,
                },
            ),
            None => (None, state),
        },
        Looking::AtLight {
            light,
            since,
            count,
        } => {
            if display_count > count || t - since > GIVE_UP_S {
                let until = t + reaction_s + REST_S;
                return (None, Looking::Resting { until });
            }
            (Some(light), state)
        }
        Looking::Resting { until } if t < until => (None, state),
        Looking::Resting { .. } => (None, Looking::Around),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn route(name: &str, x: f64, y: f64) -> SeenRoute {
        SeenRoute::to(
            Name::new(name),
            [x, y],
            direction_of([0.0, 0.0, 0.0], [x, y]),
        )
    }

    fn status(chosen: &str, last: u32) -> HmiStatus {
        HmiStatus {
            chosen: Name::new(chosen),
            choice_command: last,
            ..Default::default()
        }
    }

    #[test]
    fn the_way_a_route_lies_is_its_command() {
        let pose = [0.0, 0.0, 0.0];
        assert_eq!(direction_of(pose, [3.0, 0.5]), Direction::Ahead);
        assert_eq!(direction_of(pose, [0.5, 3.0]), Direction::Left);
        assert_eq!(direction_of(pose, [0.5, -3.0]), Direction::Right);
        assert_eq!(direction_of(pose, [-3.0, 0.2]), Direction::TurnAround);
        // The chair's heading counts: facing north, east is right.
        assert_eq!(direction_of([0.0, 0.0, 1.57], [3.0, 0.0]), Direction::Right);
    }

    #[test]
    fn a_route_s_way_is_its_first_turn() {
        let pose = [0.0, 0.0, 0.0];
        let way = |pts: &[[f64; 2]]| first_turn(pts.iter().copied(), pose);
        // Along the corridor, then left through a door 2.5 m on: left, from the start.
        assert_eq!(way(&[[0.0, 0.0], [2.5, 0.1], [2.5, 3.0]]), Direction::Left);
        assert_eq!(
            way(&[[0.0, 0.0], [2.5, 0.1], [2.5, -3.0]]),
            Direction::Right
        );
        assert_eq!(way(&[[0.0, 0.0], [0.2, 0.1], [5.0, 0.3]]), Direction::Ahead);
        // A junction behind the chair first: turn around.
        assert_eq!(
            way(&[[0.0, 0.0], [-1.4, 0.1], [-1.4, 3.0]]),
            Direction::TurnAround
        );
    }

    #[test]
    fn a_person_asks_for_the_route_toward_their_aim_once() {
        let routes = [route("alfa", 4.0, 0.0), route("bravo", 0.5, 4.0)];
        let (pose, aim) = ([0.0, 0.0, 0.0], [0.5, 5.0]);
        let stopped = status("", 0);
        assert_eq!(
            wanted(&routes, pose, aim, false, &stopped),
            Some(Direction::Left)
        );
        // Already turning left onto it: nothing more.
        let turning = status("bravo", CHOICE_LEFT);
        assert_eq!(wanted(&routes, pose, aim, false, &turning), None);
        // Driving alfa straight ahead while bravo is wanted: left.
        let ahead = status("alfa", CHOICE_AHEAD);
        assert_eq!(
            wanted(&routes, pose, aim, false, &ahead),
            Some(Direction::Left)
        );
        // At the end, driving: straight ahead (to stop); stopped there: nothing.
        let at_end = [0.5, 8.5, 1.57];
        assert_eq!(
            wanted(&routes, at_end, aim, true, &ahead),
            Some(Direction::Ahead)
        );
        assert_eq!(wanted(&routes, at_end, aim, true, &stopped), None);
    }

    #[test]
    fn a_look_lasts_until_counted_then_the_eyes_rest() {
        let (light, s) = look(Looking::Around, 0.0, 3, 0.4, || Some(Direction::Right));
        assert_eq!(light, Some(2));
        let (light, s) = look(s, 2.0, 3, 0.4, || unreachable!());
        assert_eq!(light, Some(2), "not counted yet: still looking");
        let (light, s) = look(s, 2.5, 4, 0.4, || unreachable!());
        assert_eq!((light, s), (None, Looking::Resting { until: 4.4 }));
        let (_, s) = look(s, 4.5, 4, 0.4, || unreachable!());
        assert_eq!(s, Looking::Around);
        // A look the BCI never counts is given up.
        let (_, s) = look(Looking::Around, 0.0, 0, 0.4, || Some(Direction::Ahead));
        let (light, _) = look(s, GIVE_UP_S + 0.1, 0, 0.4, || unreachable!());
        assert_eq!(light, None);
    }
}
