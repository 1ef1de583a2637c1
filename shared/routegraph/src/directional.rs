//! Directional route commands (thesis Alg. 4, §3.3): "go straight ahead", "go left", "go
//! right", "turn around" scored against the offered route set.
//!
//! A route's score Σ is the product over its consecutive segments of σ_front (the angle between
//! them judged by NatLangDir front); for a turn, one place of the route — the branching place,
//! the best one — scores σ_turn of the commanded direction instead. Decided where the
//! algorithm is silent: the chair's heading is the segment before the first (so "straight
//! ahead" means ahead of the chair, and turning at the chair's own place is turning on the
//! spot); "turn around" is the turn back at the chair's place; places closer than
//! [`MIN_SEGMENT_M`] to the one before are skipped (a few centimetres' jog of the diagram has
//! no direction worth judging); and "go left" is the *next* left: a turn further along the
//! route than [`NEAR_TURN_M`] scores less by e^{−(d − NEAR_TURN_M)/TURN_DECAY_M} (a later
//! left that happens to end straight must not win over the door beside the chair).

use crate::relations::{turn, NatLangDir};
use rolland_messages::{RouteOption, RouteSet, MAX_ROUTES, MAX_ROUTE_POINTS};

/// Segments shorter than this are merged into the next, m.
pub const MIN_SEGMENT_M: f64 = 0.4;
/// A route's first place this near the chair is where the chair is, m: a junction passed by
/// half a metre when a command comes still has its left and right.
pub const HERE_M: f64 = 0.8;
/// A turn this far along the route is as good as at the chair, m; beyond, it decays by
/// `TURN_DECAY_M`.
pub const NEAR_TURN_M: f64 = 1.5;
pub const TURN_DECAY_M: f64 = 3.0;

/// The four commands of the BCI and of the head gestures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    Ahead,
    Left,
    Right,
    TurnAround,
}

impl Command {
    pub const ALL: [Self; 4] = [Self::Ahead, Self::Left, Self::Right, Self::TurnAround];

    pub fn name(self) -> &'static str {
        match self {
            Self::Ahead => "go straight ahead",
            Self::Left => "go left",
            Self::Right => "go right",
            Self::TurnAround => "turn around",
        }
    }

    /// The direction σ_turn judges, and whether the turn may be anywhere along the route
    /// (turn around is at the chair only); `None` for straight ahead.
    fn turn(self) -> Option<(NatLangDir, bool)> {
        match self {
            Self::Ahead => None,
            Self::Left => Some((NatLangDir::LEFT, true)),
            Self::Right => Some((NatLangDir::RIGHT, true)),
            Self::TurnAround => Some((NatLangDir::BACK, false)),
        }
    }
}

/// The score of one route for `cmd` from the chair heading `heading`, and the branching place
/// (index into the route's points: 0 is the chair's place) for a turn.
pub fn route_score(route: &RouteOption, heading: f64, cmd: Command) -> (f64, usize) {
    let mut headings = [0.0; MAX_ROUTE_POINTS + 1];
    let mut at = [0usize; MAX_ROUTE_POINTS + 1];
    let n = segment_headings(route, heading, &mut headings, &mut at);
    // σ_front at every place: between segment k and k + 1 (k = 0: the chair's heading).
    let mut front = [1.0; MAX_ROUTE_POINTS];
    for k in 0..n.saturating_sub(1) {
        front[k] = turn(headings[k], headings[k + 1], NatLangDir::FRONT);
    }
    let places = n.saturating_sub(1);
    let all_front: f64 = front[..places].iter().product();
    let Some((dir, anywhere)) = cmd.turn() else {
        return (all_front, 0);
    };
    let choices = if anywhere { places } else { places.min(1) };
    let mut best = (0.0, 0);
    for b in 0..choices {
        let others: f64 = (0..places).filter(|&k| k != b).map(|k| front[k]).product();
        let far = (length_to(route, at[b]) - NEAR_TURN_M).max(0.0);
        let next = (-far / TURN_DECAY_M).exp();
        let score = others * turn(headings[b], headings[b + 1], dir) * next;
        if score > best.0 {
            best = (score, at[b]);
        }
    }
    best
}

/// The length of `route` from the chair to its point `i`, m.
fn length_to(route: &RouteOption, i: usize) -> f64 {
    let n = (route.point_count as usize).min(MAX_ROUTE_POINTS);
    route.points[..(i + 1).min(n)]
        .windows(2)
        .map(|w| ((w[1][0] - w[0][0]) as f64).hypot((w[1][1] - w[0][1]) as f64))
        .sum()
}

/// Headings of the chair and of the route's segments (short ones merged), and the point each
/// segment starts at; how many.
fn segment_headings(
    route: &RouteOption,
    heading: f64,
    out: &mut [f64; MAX_ROUTE_POINTS + 1],
    at: &mut [usize; MAX_ROUTE_POINTS + 1],
) -> usize {
    let points = &route.points[..(route.point_count as usize).min(MAX_ROUTE_POINTS)];
    out[0] = heading;
    let mut n = 1;
    let mut from = 0;
    for (i, p) in points.iter().enumerate().skip(1) {
        let q = points[from];
        let (dx, dy) = ((p[0] - q[0]) as f64, (p[1] - q[1]) as f64);
        let last = i + 1 == points.len();
        if from == 0 && n == 1 && dx.hypot(dy) < HERE_M && !last {
            // The chair stands on this place (a junction just passed or just ahead): the
            // route's directions are judged from it.
            from = i;
            continue;
        }
        if dx.hypot(dy) < MIN_SEGMENT_M && !last {
            continue;
        }
        if dx.hypot(dy) > 1e-6 {
            out[n] = dy.atan2(dx);
            at[n - 1] = from;
            n += 1;
        }
        from = i;
    }
    n
}

/// The route of `set` that best fits `cmd` (Alg. 4), with its score and branching point;
/// `None` if the set is empty or no route scores above `min_score`.
pub fn best_route(
    set: &RouteSet,
    heading: f64,
    cmd: Command,
    min_score: f64,
) -> Option<(usize, f64, usize)> {
    let routes = &set.routes[..(set.count as usize).min(MAX_ROUTES)];
    // A route that ends where the chair stands goes nowhere, whichever way it sets off.
    let goes = |r: &RouteOption| {
        let (p, t) = (r.points[0], r.target);
        (t.x - p[0] as f64).hypot(t.y - p[1] as f64) >= HERE_M
    };
    let scored = routes
        .iter()
        .enumerate()
        .filter(|(_, r)| goes(r))
        .map(|(i, r)| {
            let (s, b) = route_score(r, heading, cmd);
            (i, s, b)
        });
    scored
        .filter(|&(_, s, _)| s > min_score)
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

#[cfg(test)]
mod tests;
