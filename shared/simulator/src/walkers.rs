//! People walking in the simulated world (`[[walker]]` in a scenario): moving obstacles the
//! scanners see and the chair can hit.
//!
//! A walker goes back and forth along its path at its own speed. People give way to a
//! wheelchair: a walker who finds the chair in its way within [`LOOK_AHEAD_M`] (its path
//! ahead passing the chair's outline closer than [`SIDE_GAP_M`]) waits there, and after
//! [`WAIT_BEFORE_TURNING_S`] turns back — so a chair that stopped for a person facing it is
//! not held for ever. A person beside the chair's way walks past it. A walker never steps
//! into the chair, so every contact is the chair's doing.

use rolland_chair::plane::{point_in_polygon, segment_distance};
use rolland_world::scenario::WalkerSpec;
use rolland_world::Footprint;

/// How far ahead along its path a walker looks for the chair, m.
pub const LOOK_AHEAD_M: f64 = 1.0;
/// The chair is in a walker's way where its path ahead passes the chair's outline closer
/// than this, m (people pass a wheelchair a hand's breadth apart).
pub const SIDE_GAP_M: f64 = 0.1;
/// How long a walker waits for the chair before it turns back, s.
pub const WAIT_BEFORE_TURNING_S: f64 = 3.0;

/// One person walking.
#[derive(Debug, Clone)]
pub struct Walker {
    /// Shared: the look-ahead walks a copy of the walker, and a copy must not allocate.
    spec: std::sync::Arc<WalkerSpec>,
    /// Segment of the path the walker is on, and how far along it, m.
    segment: usize,
    along_m: f64,
    /// Walking towards the path's end (`true`) or back towards its start.
    forward: bool,
    waited_s: f64,
}

impl Walker {
    pub fn new(spec: &WalkerSpec) -> Self {
        Self {
            spec: std::sync::Arc::new(spec.clone()),
            segment: 0,
            along_m: 0.0,
            forward: true,
            waited_s: 0.0,
        }
    }

    /// Where the walker is, if it has set out by `t` (s since the scenario's start).
    pub fn at(&self, t: f64) -> Option<[f64; 2]> {
        (t >= self.spec.t).then(|| self.position())
    }

    pub fn radius(&self) -> f64 {
        self.spec.radius
    }

    fn position(&self) -> [f64; 2] {
        let (a, b) = (
            self.spec.path[self.segment],
            self.spec.path[self.segment + 1],
        );
        let len = dist(a, b).max(1e-9);
        let f = (self.along_m / len).clamp(0.0, 1.0);
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    }

    /// Walks `dt` seconds at `t`, giving way to the chair at `chair` (its true pose).
    pub fn step(&mut self, t: f64, dt: f64, chair: [f64; 3], footprint: &Footprint) {
        if t < self.spec.t {
            return;
        }
        if !self.chair_in_the_way(chair, footprint) {
            self.waited_s = 0.0;
            self.walk(self.spec.speed * dt);
            return;
        }
        self.waited_s += dt;
        if self.waited_s >= WAIT_BEFORE_TURNING_S {
            self.forward = !self.forward;
            self.waited_s = 0.0;
        }
    }

    /// Whether the walker's path ahead, within [`LOOK_AHEAD_M`], meets the chair.
    fn chair_in_the_way(&self, chair: [f64; 3], footprint: &Footprint) -> bool {
        let mut ahead = self.clone();
        let steps = (LOOK_AHEAD_M / 0.1).round() as usize;
        (0..steps).any(|_| {
            ahead.walk(0.1);
            let gap = clearance_to(footprint, chair, ahead.position(), self.spec.radius);
            gap < SIDE_GAP_M
        })
    }

    /// Moves `d` metres along the path, turning at its ends.
    fn walk(&mut self, mut d: f64) {
        let last = self.spec.path.len() - 2;
        while d > 0.0 {
            let len = dist(
                self.spec.path[self.segment],
                self.spec.path[self.segment + 1],
            );
            if self.forward {
                let step = d.min(len - self.along_m);
                (self.along_m, d) = (self.along_m + step, d - step);
                if d > 0.0 {
                    match self.segment < last {
                        true => (self.segment, self.along_m) = (self.segment + 1, 0.0),
                        false => self.forward = false,
                    }
                }
            } else {
                let step = d.min(self.along_m);
                (self.along_m, d) = (self.along_m - step, d - step);
                if d > 0.0 {
                    match self.segment > 0 {
                        true => {
                            self.segment -= 1;
                            self.along_m = dist(
                                self.spec.path[self.segment],
                                self.spec.path[self.segment + 1],
                            )
                        }
                        false => self.forward = true,
                    }
                }
            }
        }
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Distance from the chair's outline at `pose` to a person at `p` of radius `r` (0 when
/// they overlap).
pub fn clearance_to(footprint: &Footprint, pose: [f64; 3], p: [f64; 2], r: f64) -> f64 {
    let (s, c) = pose[2].sin_cos();
    let (dx, dy) = (p[0] - pose[0], p[1] - pose[1]);
    let q = [c * dx + s * dy, -s * dx + c * dy];
    let poly = &footprint.polygon;
    if point_in_polygon(poly, q) {
        return 0.0;
    }
    let edges = (0..poly.len()).map(|i| segment_distance(q, poly[i], poly[(i + 1) % poly.len()]));
    let nearest = edges.fold(f64::INFINITY, f64::min);
    (nearest - r).max(0.0)
}

/// Range along the ray from `o` at angle `a` to a person at `p` of radius `r`, if the ray
/// meets it within `max`.
pub fn ray_to(o: [f64; 2], a: f64, p: [f64; 2], r: f64, max: f64) -> Option<f64> {
    let (s, c) = a.sin_cos();
    let (dx, dy) = (p[0] - o[0], p[1] - o[1]);
    let b = dx * c + dy * s;
    let h2 = dx * dx + dy * dy - b * b;
    if b <= 0.0 || h2 > r * r {
        return None;
    }
    let t = (b - (r * r - h2).sqrt()).max(0.0);
    (t < max).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(path: Vec<[f64; 2]>) -> WalkerSpec {
        WalkerSpec {
            t: 0.0,
            path,
            speed: 1.0,
            radius: 0.25,
        }
    }

    fn square() -> Footprint {
        Footprint::new(&[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]], 0.05)
    }

    #[test]
    fn a_walker_goes_back_and_forth_along_its_path() {
        let mut w = Walker::new(&spec(vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]));
        let far = [50.0, 50.0, 0.0];
        let mut seen = Vec::new();
        for k in 0..60 {
            w.step(k as f64 * 0.1, 0.1, far, &square());
            seen.push(w.at(k as f64 * 0.1).unwrap());
        }
        // 6 m walked on a 3 m path: out to its end and back to the start.
        let end = seen
            .iter()
            .position(|p| dist(*p, [2.0, 1.0]) < 1e-6)
            .unwrap();
        assert_eq!(end, 29);
        assert!(dist(seen[59], [0.0, 0.0]) < 1e-6, "{:?}", seen[59]);
        assert!(seen
            .iter()
            .all(|p| p[1] == 0.0 || (p[0] - 2.0).abs() < 1e-9));
    }

    #[test]
    fn a_walker_waits_for_the_chair_then_turns_back() {
        let mut w = Walker::new(&spec(vec![[0.0, 0.0], [6.0, 0.0]]));
        let chair = [3.0, 0.0, 0.0];
        let mut t = 0.0;
        while t < 5.0 {
            w.step(t, 0.05, chair, &square());
            let p = w.position();
            assert!(clearance_to(&square(), chair, p, 0.25) >= SIDE_GAP_M);
            t += 0.05;
        }
        // It came up to the chair, stopped about a metre short of it, waited 3 s and went
        // back towards its start.
        assert!(!w.forward, "turned back");
        assert!(w.position()[0] < 0.8, "{:?}", w.position());
        // Negative control: without the chair in the way it walks on to the end.
        let mut free = Walker::new(&spec(vec![[0.0, 0.0], [6.0, 0.0]]));
        for k in 0..55 {
            free.step(k as f64 * 0.1, 0.1, [3.0, 5.0, 0.0], &square());
        }
        assert!(free.position()[0] > 5.4, "{:?}", free.position());
    }

    #[test]
    fn a_walker_the_chair_came_too_close_to_walks_away() {
        // The chair stands 0.1 m from the walker's way back: it turns and leaves.
        let mut w = Walker::new(&spec(vec![[0.0, 0.0], [6.0, 0.0]]));
        w.walk(2.0);
        let chair = [2.8, 0.0, 0.0];
        assert!(clearance_to(&square(), chair, w.position(), 0.25) < SIDE_GAP_M);
        for k in 0..100 {
            w.step(k as f64 * 0.05, 0.05, chair, &square());
        }
        assert!(w.position()[0] < 0.5, "walked away: {:?}", w.position());
    }

    #[test]
    fn a_walker_beside_the_chair_walks_past_it() {
        // The chair stands beside the walker's lane, 0.15 m from it: the walker passes.
        let mut w = Walker::new(&spec(vec![[0.0, 0.0], [6.0, 0.0]]));
        let chair = [3.0, 0.9, 0.0];
        for k in 0..50 {
            w.step(k as f64 * 0.1, 0.1, chair, &square());
        }
        assert!(w.position()[0] > 4.9, "{:?}", w.position());
        // Negative control: 0.1 m nearer the lane, the chair is in its way.
        let mut w = Walker::new(&spec(vec![[0.0, 0.0], [6.0, 0.0]]));
        for k in 0..20 {
            w.step(k as f64 * 0.1, 0.1, [3.0, 0.75, 0.0], &square());
        }
        assert!(w.position()[0] < 2.0, "{:?}", w.position());
    }

    #[test]
    fn clearance_and_rays_meet_the_person_where_it_is() {
        let f = square();
        assert!((clearance_to(&f, [0.0, 0.0, 0.0], [1.5, 0.0], 0.25) - 0.75).abs() < 1e-9);
        // Turned by 45°, the corner is nearer.
        let d = clearance_to(
            &f,
            [0.0, 0.0, std::f64::consts::FRAC_PI_4],
            [1.5, 0.0],
            0.25,
        );
        assert!((d - (1.5 - 0.5 * 2f64.sqrt() - 0.25)).abs() < 1e-3, "{d}");
        assert_eq!(clearance_to(&f, [0.0, 0.0, 0.0], [0.2, 0.1], 0.25), 0.0);
        let r = ray_to([0.0, 0.0], 0.0, [3.0, 0.0], 0.25, 10.0).unwrap();
        assert!((r - 2.75).abs() < 1e-9);
        assert_eq!(ray_to([0.0, 0.0], 0.3, [3.0, 0.0], 0.25, 10.0), None);
        assert_eq!(ray_to([0.0, 0.0], 0.0, [3.0, 0.0], 0.25, 2.0), None);
        assert_eq!(ray_to([0.0, 0.0], 3.1, [3.0, 0.0], 0.25, 10.0), None);
    }
}
