//! A simulated person choosing routes from the display with head gestures (thesis A.7's
//! participants, with nods instead of speech): they look at the routes the display offers
//! (`hmi/routes`, chair-up, left to right) and want the one whose drawn line passes nearest
//! the point `AIM_AHEAD_M` along their course (`SeenRoute::off`); they nod toward it until it is highlighted, nod ahead to
//! drive it, and nod ahead again at the course's end to stop. A nod is the head pitched down
//! well beyond half its range and back within half a second, facing ±50° or ahead; after each,
//! the person waits until the display shows it counted (or gives up after 3 s) and a reaction
//! time more. An untrained person nods the wrong way now and then.

use rolland_messages::*;

/// How far along the course the person aims, m.
pub const AIM_AHEAD_M: f64 = 3.0;
/// A route being driven is kept while its target is no more than this further from the aim
/// than the best one's, m (a person does not change for a little).
pub const GOOD_ENOUGH_M: f64 = 1.0;
/// The person is at the end within this, m.
pub const END_M: f64 = 1.0;
/// The nod: down this share of the range for this long, facing this yaw.
const NOD_SHARE: f64 = 1.0;
const NOD_S: f64 = 0.3;
const NOD_YAW: f64 = 0.87;

/// A route as the person sees it, on the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenRoute {
    pub name: Name,
    pub target: [f64; 2],
    /// The way its drawn line first turns from the chair's heading (`bci_person::first_turn`).
    pub way: crate::bci_person::Direction,
    /// Its drawn line from the chair to where the chair would drive for it (`line_len`
    /// points; none: the target alone).
    pub line: [[f64; 2]; MAX_ROUTE_POINTS],
    pub line_len: usize,
}

impl SeenRoute {
    /// A route seen by its target alone.
    pub fn to(name: Name, target: [f64; 2], way: crate::bci_person::Direction) -> Self {
        Self {
            name,
            target,
            way,
            line: [[0.0; 2]; MAX_ROUTE_POINTS],
            line_len: 0,
        }
    }

    /// How far from `aim` driving it leaves the person: the nearest point of its line — a
    /// person reads the line drawn, and stops where it passes nearest (a route into a room
    /// that turns along it still leads into the room) — and a tenth of its target's distance,
    /// so that of two lines passing alike the one ending nearer is wanted.
    pub fn off(&self, aim: [f64; 2]) -> f64 {
        let d = |p: [f64; 2]| (p[0] - aim[0]).hypot(p[1] - aim[1]);
        let line = &self.line[..self.line_len.min(MAX_ROUTE_POINTS)];
        let passes = line.windows(2).map(|w| to_segment(aim, w[0], w[1]));
        let nearest = passes.fold(d(self.target), f64::min);
        nearest + 0.1 * d(self.target)
    }
}

/// The distance from `p` to the segment `a`–`b`.
fn to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = match len2 > 1e-12 {
        true => (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0),
        false => 0.0,
    };
    (a[0] + t * dx - p[0]).hypot(a[1] + t * dy - p[1])
}

/// Which way to nod.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodToward {
    Left,
    Ahead,
    Right,
}

impl NodToward {
    fn yaw(self) -> f64 {
        match self {
            Self::Left => NOD_YAW,
            Self::Ahead => 0.0,
            Self::Right => -NOD_YAW,
        }
    }
}

/// A route brings the person closer only by more than this, m.
pub const NEARER_M: f64 = 0.2;

/// Whether the chair is nearer the aim than every route leads (`SeenRoute::off`, by a margin
/// of `NEARER_M`): no route on offer brings the person closer.
pub fn no_route_nearer(routes: &[SeenRoute], pose: [f64; 3], aim: [f64; 2]) -> bool {
    let here = (pose[0] - aim[0]).hypot(pose[1] - aim[1]);
    routes.iter().all(|r| r.off(aim) + NEARER_M >= here)
}

/// The route to want, and the nod that gets closer to driving it (`None`: nothing to do).
pub fn decide(
    routes: &[SeenRoute],
    pose: [f64; 3],
    aim: [f64; 2],
    highlighted: Name,
    chosen: Name,
) -> Option<NodToward> {
    let off = |r: &SeenRoute| r.off(aim);
    let wanted = routes.iter().min_by(|a, b| off(a).total_cmp(&off(b)))?;
    if let Some(c) = routes
        .iter()
        .find(|r| r.name == chosen && chosen != Name::default())
    {
        if off(c) <= off(wanted) + GOOD_ENOUGH_M {
            return None;
        }
    }
    if highlighted == wanted.name {
        return Some(NodToward::Ahead);
    }
    // Left to right as the display shows them, from the chair.
    let bearing = |r: &SeenRoute| {
        let b = (r.target[1] - pose[1]).atan2(r.target[0] - pose[0]) - pose[2];
        rolland_chair::normalize_angle(b)
    };
    let mut order: Vec<&SeenRoute> = routes.iter().collect();
    order.sort_by(|a, b| bearing(b).total_cmp(&bearing(a)));
    let n = order.len() as i64;
    let w = order.iter().position(|r| r.name == wanted.name)? as i64;
    let Some(h) = order.iter().position(|r| r.name == highlighted) else {
        return Some(NodToward::Right);
    };
    let right = (w - h as i64).rem_euclid(n);
    let left = (h as i64 - w).rem_euclid(n);
    Some(if right <= left {
        NodToward::Right
    } else {
        NodToward::Left
    })
}

/// Where the person is in giving one command.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Gesturing {
    #[default]
    Looking,
    /// Nodding since `since` toward `toward`.
    Nodding { since: f64, toward: NodToward },
    /// Waiting for the display to count it (its count before), from `since`.
    Waiting { since: f64, count: u32 },
}

/// The head's (pitch share, yaw relative to the chair) this tick, and the next state. `next`
/// is the nod to give if the person is free to (decided by the caller).
pub fn gesture(
    state: Gesturing,
    t: f64,
    display_count: u32,
    reaction_s: f64,
    next: impl FnOnce() -> Option<NodToward>,
) -> ((f64, f64), Gesturing) {
    match state {
        Gesturing::Looking => match next() {
            Some(toward) => ((0.0, toward.yaw()), Gesturing::Nodding { since: t, toward }),
            None => ((0.0, 0.0), Gesturing::Looking),
        },
        Gesturing::Nodding { since, toward } if t - since < NOD_S => {
            ((NOD_SHARE, toward.yaw()), state)
        }
        Gesturing::Nodding { toward, .. } => (
            (0.0, toward.yaw()),
            Gesturing::Waiting {
                since: t,
                count: display_count,
            },
        ),
        Gesturing::Waiting { since, count } => {
            let counted = display_count > count;
            let done = (counted && t - since > 0.6 + reaction_s) || t - since > 3.0;
            let state = if done { Gesturing::Looking } else { state };
            ((0.0, 0.0), state)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(name: &str, x: f64, y: f64) -> SeenRoute {
        SeenRoute::to(Name::new(name), [x, y], crate::bci_person::Direction::Ahead)
    }

    #[test]
    fn the_person_steps_toward_the_wanted_route_confirms_it_and_keeps_it() {
        let routes = [
            seen("alfa", 4.0, 0.0),
            seen("bravo", 1.0, 3.0),
            seen("charlie", 1.0, -3.0),
        ];
        let pose = [0.0, 0.0, 0.0];
        let (aim, none) = ([1.0, 3.5], Name::default());
        // Highlighted ahead (alfa); bravo is to its left.
        let d = decide(&routes, pose, aim, Name::new("alfa"), none);
        assert_eq!(d, Some(NodToward::Left));
        assert_eq!(
            decide(&routes, pose, aim, Name::new("charlie"), none),
            Some(NodToward::Right)
        );
        assert_eq!(
            decide(&routes, pose, aim, Name::new("bravo"), none),
            Some(NodToward::Ahead)
        );
        let driving = Name::new("bravo");
        assert_eq!(decide(&routes, pose, aim, driving, driving), None);
        // Driving a route far worse than the wanted one: change.
        assert!(decide(&routes, pose, [4.0, 0.5], driving, driving).is_some());
        assert_eq!(decide(&[], pose, aim, none, none), None);
        // At the aim already: nothing on offer is nearer; 3 m short of it, bravo is.
        assert!(no_route_nearer(&routes, [1.0, 3.4, 0.0], aim));
        assert!(!no_route_nearer(&routes, pose, aim));
    }

    #[test]
    fn a_drawn_line_passing_the_aim_is_read_by_where_it_passes() {
        // Into a room through its door at (2, 0): the line turns along the room's far wall.
        let mut into_room = seen("alfa", 2.0, 3.0);
        into_room.line[..3].copy_from_slice(&[[0.0, 0.0], [2.0, 0.0], [2.0, 3.0]]);
        into_room.line_len = 3;
        let aim = [2.5, 1.0];
        let to_end = 0.5f64.hypot(2.0);
        // Passing 0.5 m from the aim, plus a tenth of its end's distance.
        assert!((into_room.off(aim) - (0.5 + 0.1 * to_end)).abs() < 1e-9);
        // Negative control: seen by its target alone, the same route looks 2.06 m off and
        // loses to a route ending 1 m from the aim.
        let by_target = seen("alfa", 2.0, 3.0);
        assert!((by_target.off(aim) - 1.1 * to_end).abs() < 1e-9);
        let near = seen("bravo", 3.5, 1.0);
        assert!(into_room.off(aim) < near.off(aim));
        assert!(by_target.off(aim) > near.off(aim));
    }

    #[test]
    fn a_nod_goes_down_and_back_and_then_waits_for_the_display() {
        let next = || Some(NodToward::Right);
        let (head, s) = gesture(Gesturing::Looking, 0.0, 0, 0.3, next);
        assert_eq!(head.1, -NOD_YAW);
        let (head, s) = gesture(s, 0.1, 0, 0.3, || None);
        assert_eq!(head.0, NOD_SHARE);
        let (head, s) = gesture(s, 0.4, 0, 0.3, || None);
        assert_eq!(head.0, 0.0);
        assert!(matches!(s, Gesturing::Waiting { count: 0, .. }));
        // Not counted yet: waits; counted and a reaction time later: free again.
        let (_, s2) = gesture(s, 1.0, 0, 0.3, || None);
        assert!(matches!(s2, Gesturing::Waiting { .. }));
        let (_, s3) = gesture(s, 1.5, 1, 0.3, || None);
        assert_eq!(s3, Gesturing::Looking);
        let (_, s4) = gesture(s, 3.5, 0, 0.3, || None);
        assert_eq!(s4, Gesturing::Looking, "gives up after 3 s");
    }
}
