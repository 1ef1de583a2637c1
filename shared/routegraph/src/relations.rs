//! Fuzzy spatial relations (thesis §2.3.2; A.3 §V-A eq. 4–6; A.4 §5.1 eq. 6–8): how well a
//! configuration of the chair's pose (*ego*), a place (*relatum*) and possibly a landmark or a
//! route (*referent*) is described by a preposition, as a score in [0, 1].
//!
//! The thesis gives the forms, not its normalising constants `c` (only the interpreter's
//! c₁ = 0.25 and c₂ = 15 m). Ours: a direction scores 0.5 on the border of its sector, so the
//! neighbouring directions of one granularity cross at 0.5 ([`Granularity::c`]); a length
//! beyond a landmark halves the score every [`BEYOND_C_M`]·ln 2 ≈ 1.4 m.
//!
//! Routes are polylines, start first (the route ρ from the place nearest ego).

use rolland_chair::plane::{point_in_polygon, segment_distance};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_6, PI};

/// The normalising constant of the length beyond a landmark (eq. 5, 7): e^{-λ/c}, m.
pub const BEYOND_C_M: f64 = 2.0;
/// A landmark is passed by a route within this distance at full score (passBy), m.
pub const PASS_NEAR_M: f64 = 1.0;
/// … and the score falls as a Gaussian of the distance beyond it with this constant, m.
pub const PASS_C_M: f64 = 1.0;
/// A route "passes" a landmark only with at least this much of it left after its closest
/// point (else it ends there: that is *until* or *to*, not *pass by*), m.
pub const PASS_ON_M: f64 = 0.5;
/// *after* a landmark: the route must come this close to it, m.
pub const AFTER_NEAR_M: f64 = 1.5;

/// The four resolutions of natural-language directions (A.3 Table I).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Granularity {
    /// Left, right.
    Clock2,
    /// Front, left, back, right.
    Clock4,
    /// The four and the four between them.
    Clock8,
    /// The hours of a watch, 12 o'clock ahead.
    Clock12,
}

impl Granularity {
    /// Half the width of one direction's sector, rad.
    pub fn half_sector(self) -> f64 {
        match self {
            Self::Clock2 => FRAC_PI_2,
            Self::Clock4 => FRAC_PI_4,
            Self::Clock8 => PI / 8.0,
            Self::Clock12 => PI / 12.0,
        }
    }

    /// The normalising constant c of eq. 4: the score is ½ on the sector's border.
    pub fn c(self) -> f64 {
        self.half_sector() / (2.0 * std::f64::consts::LN_2).sqrt()
    }
}

/// A natural-language direction with its granularity (NatLangDir::2Clock … ::12Clock).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NatLangDir {
    /// The most compatible angle β, counter-clockwise from ahead, rad.
    pub beta: f64,
    pub granularity: Granularity,
}

impl NatLangDir {
    pub const LEFT: Self = Self::new(FRAC_PI_2, Granularity::Clock4);
    pub const RIGHT: Self = Self::new(-FRAC_PI_2, Granularity::Clock4);
    pub const FRONT: Self = Self::new(0.0, Granularity::Clock4);
    pub const BACK: Self = Self::new(PI, Granularity::Clock4);
    pub const FRONT_LEFT: Self = Self::new(FRAC_PI_4, Granularity::Clock8);
    pub const FRONT_RIGHT: Self = Self::new(-FRAC_PI_4, Granularity::Clock8);
    pub const BACK_LEFT: Self = Self::new(3.0 * FRAC_PI_4, Granularity::Clock8);
    pub const BACK_RIGHT: Self = Self::new(-3.0 * FRAC_PI_4, Granularity::Clock8);

    pub const fn new(beta: f64, granularity: Granularity) -> Self {
        Self { beta, granularity }
    }

    /// Left or right of the 2-clock model (the only directions a route's sides allow).
    pub const fn side(left: bool) -> Self {
        let beta = if left { FRAC_PI_2 } else { -FRAC_PI_2 };
        Self::new(beta, Granularity::Clock2)
    }

    /// `hour` o'clock (1–12; 12 ahead, 3 right, 9 left); `None` outside 1–12.
    pub fn clock(hour: u32) -> Option<Self> {
        let h = (1..=12).contains(&hour).then_some(hour)?;
        Some(Self::new(
            (12 - h % 12) as f64 * FRAC_PI_6,
            Granularity::Clock12,
        ))
    }

    /// The same direction at another granularity (a 4-clock "left" as a 2-clock one).
    pub const fn at(self, granularity: Granularity) -> Self {
        Self::new(self.beta, granularity)
    }

    /// Eq. 4 / A.4 eq. 6 for an angle `alpha` seen from ahead (counter-clockwise, rad).
    pub fn score(self, alpha: f64) -> f64 {
        let d = angle_between(alpha, self.beta);
        (-0.5 * (d / self.granularity.c()).powi(2)).exp()
    }
}

/// |a − b| wrapped into [0, π].
pub fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI {
        2.0 * PI - d
    } else {
        d
    }
}

fn bearing(from: [f64; 2], to: [f64; 2]) -> f64 {
    (to[1] - from[1]).atan2(to[0] - from[0])
}

/// Binary natural-language direction (eq. 4): `relatum` seen from ego at `(x, y, heading)`.
pub fn nat_lang_dir(ego: [f64; 3], relatum: [f64; 2], dir: NatLangDir) -> f64 {
    dir.score(bearing([ego[0], ego[1]], relatum) - ego[2])
}

/// Ternary natural-language direction ("the door left of the lift", seen from ego): the
/// heading is ego's view of the `referent`, the angle that of `relatum` from the referent.
pub fn nat_lang_dir_of(
    ego: [f64; 2],
    referent: [f64; 2],
    relatum: [f64; 2],
    dir: NatLangDir,
) -> f64 {
    dir.score(bearing(referent, relatum) - bearing(ego, referent))
}

/// A turn at a place (the junction attribute of *until*, Alg. 4's σ): the angle between the
/// route segment arriving along `incoming` and the one leaving along `outgoing` (rad).
pub fn turn(incoming: f64, outgoing: f64, dir: NatLangDir) -> f64 {
    dir.score(outgoing - incoming)
}

/// Length of `route` after the last point where `inside` holds; `None` if it never does.
/// Each leg is sampled every 2 cm from its end, the crossing refined by bisection, so any
/// region (circle, polygon) works.
fn length_after(route: &[[f64; 2]], inside: impl Fn([f64; 2]) -> bool) -> Option<f64> {
    const STEP_M: f64 = 0.02;
    let at =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    let mut after = 0.0;
    for i in (1..route.len()).rev() {
        let (a, b) = (route[i - 1], route[i]);
        let len = dist(a, b);
        let n = (len / STEP_M).ceil().max(1.0) as usize;
        if let Some(k) = (0..=n)
            .rev()
            .find(|&k| inside(at(a, b, k as f64 / n as f64)))
        {
            let (mut lo, mut hi) = (k as f64 / n as f64, ((k + 1) as f64 / n as f64).min(1.0));
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                if inside(at(a, b, mid)) {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            return Some(after + (1.0 - lo) * len);
        }
        after += len;
    }
    route.first().filter(|&&p| inside(p)).map(|_| after)
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// *Through* / *via* (eq. 5, A.4 eq. 7): the route passes through the circle χ whose diameter
/// joins the two landmarks (a door's jambs, two cabinets); e^{-λ/c} with λ the route's length
/// after χ; 0 if it never enters χ.
pub fn through(route: &[[f64; 2]], lm1: [f64; 2], lm2: [f64; 2]) -> f64 {
    let centre = [0.5 * (lm1[0] + lm2[0]), 0.5 * (lm1[1] + lm2[1])];
    let r = 0.5 * dist(lm1, lm2);
    length_after(route, |p| dist(p, centre) <= r).map_or(0.0, |l| (-l / BEYOND_C_M).exp())
}

/// *Out of* a region ("leave the room"): the route starts in `region` (a polygon) and ends
/// outside it; e^{-λ/c} with λ its length after it left; 0 if it does not start inside or
/// never leaves.
pub fn out_of(route: &[[f64; 2]], region: &[[f64; 2]]) -> f64 {
    let inside = |p| point_in_polygon(region, p);
    match (route.first(), route.last()) {
        (Some(&s), Some(&e)) if inside(s) && !inside(e) => {
            length_after(route, inside).map_or(0.0, |l| (-l / BEYOND_C_M).exp())
        }
        _ => 0.0,
    }
}

/// *After* a landmark ("the kitchen is after the lift"): the route comes within
/// [`AFTER_NEAR_M`] of it; e^{-λ/c} with λ the length after its closest approach.
pub fn after(route: &[[f64; 2]], landmark: [f64; 2]) -> f64 {
    match closest_point(route, landmark) {
        Some(c) if c.distance <= AFTER_NEAR_M => (-(length(route) - c.along) / BEYOND_C_M).exp(),
        _ => 0.0,
    }
}

/// *Along* a region (a corridor's polygon): the share of the route's length inside it.
pub fn along(route: &[[f64; 2]], region: &[[f64; 2]]) -> f64 {
    const STEP_M: f64 = 0.1;
    let (mut inside, mut total) = (0.0, 0.0);
    for w in route.windows(2) {
        let len = dist(w[0], w[1]);
        let n = (len / STEP_M).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = (k as f64 + 0.5) / n as f64;
            let p = [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
            inside += f64::from(u8::from(point_in_polygon(region, p))) * len / n as f64;
        }
        total += len;
    }
    if total > 0.0 {
        inside / total
    } else {
        0.0
    }
}

/// *Between* two landmarks: a Gaussian of the relatum's distance from the segment joining
/// them, with c the radius of χ (at least 0.5 m) — beyond either end as much as beside it.
pub fn between(relatum: [f64; 2], lm1: [f64; 2], lm2: [f64; 2]) -> f64 {
    let c = (0.5 * dist(lm1, lm2)).max(0.5);
    (-0.5 * (segment_distance(relatum, lm1, lm2) / c).powi(2)).exp()
}

/// *Pass by* a landmark: it is beside the route, which goes on past it — within
/// [`PASS_NEAR_M`] at full score, a Gaussian beyond; 0 where the route ends at it.
pub fn pass_by(route: &[[f64; 2]], landmark: [f64; 2]) -> f64 {
    match closest_point(route, landmark) {
        Some(c) if length(route) - c.along >= PASS_ON_M => {
            let beyond = (c.distance - PASS_NEAR_M).max(0.0);
            (-0.5 * (beyond / PASS_C_M).powi(2)).exp()
        }
        _ => 0.0,
    }
}

/// *Pass on* a side: [`pass_by`] with the landmark on the route's `left` (or right) side
/// where it passes it (the 2-clock direction from the route's closest point, along its
/// heading there).
pub fn pass_on(route: &[[f64; 2]], landmark: [f64; 2], left: bool) -> f64 {
    let Some(c) = closest_point(route, landmark) else {
        return 0.0;
    };
    let ego = [c.point[0], c.point[1], c.heading];
    pass_by(route, landmark) * nat_lang_dir(ego, landmark, NatLangDir::side(left))
}

/// *Until* the i-th place with an attribute (eq. 6, A.4 eq. 8): `fr[l]` is the score that
/// the route's l-th place (after its start) has it, the last one the candidate. The sum runs
/// over the combinations in which the candidate is the i-th: it has the attribute and exactly
/// i − 1 of the places before it do. Computed by the Poisson-binomial recursion rather than by
/// listing the C(n, i) subsets. `i` counts from 1; 0 or more than the places scores 0.
pub fn until(fr: &[f64], i: usize) -> f64 {
    let Some((&last, before)) = fr.split_last() else {
        return 0.0;
    };
    if i == 0 || i > fr.len() {
        return 0.0;
    }
    // exactly[k]: the chance that k of the places so far have the attribute.
    let mut exactly = vec![0.0; i];
    exactly[0] = 1.0;
    for &p in before {
        let p = p.clamp(0.0, 1.0);
        for k in (0..i).rev() {
            let from_below = if k > 0 { exactly[k - 1] * p } else { 0.0 };
            exactly[k] = exactly[k] * (1.0 - p) + from_below;
        }
    }
    last.clamp(0.0, 1.0) * exactly[i - 1]
}

/// Total length of a polyline.
pub fn length(route: &[[f64; 2]]) -> f64 {
    route.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Where a route comes closest to a point.
struct Closest {
    point: [f64; 2],
    distance: f64,
    /// Length along the route to `point`, m.
    along: f64,
    /// The heading of the leg `point` is on, rad.
    heading: f64,
}

fn closest_point(route: &[[f64; 2]], p: [f64; 2]) -> Option<Closest> {
    let i = (0..route.len().saturating_sub(1)).min_by(|&i, &j| {
        let di = segment_distance(p, route[i], route[i + 1]);
        let dj = segment_distance(p, route[j], route[j + 1]);
        di.total_cmp(&dj)
    })?;
    let (a, b) = (route[i], route[i + 1]);
    let leg = dist(a, b);
    let t = match leg > 0.0 {
        true => (((p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])) / (leg * leg))
            .clamp(0.0, 1.0),
        false => 0.0,
    };
    let point = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    Some(Closest {
        point,
        distance: dist(point, p),
        along: length(&route[..=i]) + t * leg,
        heading: bearing(a, b),
    })
}

#[cfg(test)]
mod tests;
