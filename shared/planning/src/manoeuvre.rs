//! Manoeuvres where no single curve fits: a Hybrid-A* search (Dolgov, Thrun, Montemerlo,
//! Diebel 2008; the search Nav2's Smac Hybrid-A* planner runs) over the local distance grid,
//! with the chair's footprint and motion primitives forwards and backwards — arcs of a few
//! curvatures, so forward–reverse–forward turns come out where the corridor is too narrow for
//! one curve. Every expanded pose near enough to the goal tries to finish with a cubic Bezier
//! curve of the CBCPP (the search's "analytic expansion"), so a manoeuvre ends in the thesis's
//! own kind of path. The heuristic is the distance to the goal over the free cells (a 2-D
//! Dijkstra on a coarse grid): it leads the search out of dead ends instead of into them.
//!
//! The search keeps its buffers between calls: planning allocates nothing once they have grown.

use crate::search::Ends;
use crate::{curve_is_free, ContourChecker, Direction, DistanceField, Inflated};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(Debug, Clone, PartialEq)]
pub struct ManoeuvreConfig {
    /// Length of a motion primitive, m.
    pub step_m: f64,
    /// Sharpest curvature of a primitive, 1/m; `curvature_steps` more per side below it.
    pub max_curvature: f64,
    pub curvature_steps: usize,
    /// Cell of the search's closed set, m, and headings per turn.
    pub cell_m: f64,
    pub heading_bins: usize,
    /// Cost of a metre backwards in metres forwards, and of each change of direction, m.
    pub reverse_factor: f64,
    pub cusp_cost_m: f64,
    /// The search gives up after this many expansions ("no path").
    pub max_expansions: usize,
    /// Clearance every pose keeps from occupied cell centres, m (as the CBCPP's).
    pub clearance_m: f64,
    /// Half side of the square around the start the search stays in, m.
    pub half_extent_m: f64,
    /// Points per finishing curve.
    pub samples: usize,
}

impl Default for ManoeuvreConfig {
    fn default() -> Self {
        Self {
            step_m: 0.2,
            max_curvature: 2.5,
            curvature_steps: 1,
            cell_m: 0.1,
            heading_bins: 72,
            reverse_factor: 1.5,
            cusp_cost_m: 0.5,
            max_expansions: 6000,
            clearance_m: 0.0,
            half_extent_m: 3.7,
            samples: 60,
        }
    }
}

/// One pose of a manoeuvre: x, y, θ and the curvature of the way there (1/m, signed).
pub type ManoeuvrePose = [f64; 4];

/// A stretch of a manoeuvre in one direction of motion, ending at rest.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ManoeuvreSegment {
    pub direction: Option<Direction>,
    pub poses: Vec<ManoeuvrePose>,
}

/// What a search found: segments from the start to the goal, one per direction of motion.
#[derive(Debug, Clone, Default)]
pub struct Manoeuvre {
    pub segments: Vec<ManoeuvreSegment>,
    /// Length driven, m, and the number of changes of direction.
    pub length_m: f64,
    pub cusps: usize,
}

/// What the last search did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ManoeuvreStats {
    pub expansions: usize,
    pub finishing_curves: usize,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    pose: [f64; 3],
    kappa: f64,
    g: f64,
    parent: u32,
    dir: Direction,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    node: u32,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(o.node.cmp(&self.node)) // a min-heap
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

const NO_NODE: u32 = u32::MAX;
/// The start pose keeps the clearance it has, up to the full one, within this of itself: a
/// chair left close to a wall may still get away from it.
const START_RELIEF_M: f64 = 0.4;
/// The base_link of a chair whose footprint is free lies at least this far from an obstacle
/// (the footprint's nearest edge to it); the heuristic's grid passes cells this clear.
const PASSABLE_M: f64 = 0.18;

pub struct ManoeuvrePlanner {
    pub config: ManoeuvreConfig,
    checker: ContourChecker,
    nodes: Vec<Node>,
    open: BinaryHeap<Open>,
    /// Closed set: per (x, y, heading) cell, the generation it was last written in and its g.
    seen: Vec<(u32, f32)>,
    generation: u32,
    /// The heuristic: distance to the goal over passable coarse cells, m (∞: none).
    to_goal: Vec<f32>,
    dijkstra: BinaryHeap<Open>,
    primitive: Vec<[f64; 3]>,
    chain: Vec<u32>,
}

impl ManoeuvrePlanner {
    pub fn new(config: ManoeuvreConfig, footprint: &[[f64; 2]], contour_spacing: f64) -> Self {
        Self {
            checker: ContourChecker::new(footprint, contour_spacing),
            config,
            nodes: Vec::new(),
            open: BinaryHeap::new(),
            seen: Vec::new(),
            generation: 0,
            to_goal: Vec::new(),
            dijkstra: BinaryHeap::new(),
            primitive: Vec::new(),
            chain: Vec::new(),
        }
    }

    fn side(&self) -> usize {
        (2.0 * self.config.half_extent_m / self.config.cell_m).ceil() as usize
    }

    /// The coarse cell of (x, y) in the square around `origin`, or `None` outside it.
    fn cell(&self, origin: [f64; 3], x: f64, y: f64) -> Option<usize> {
        let h = self.config.half_extent_m;
        let (c, r) = (
            (x - origin[0] + h) / self.config.cell_m,
            (y - origin[1] + h) / self.config.cell_m,
        );
        let n = self.side() as f64;
        (c >= 0.0 && r >= 0.0 && c < n && r < n).then(|| r as usize * self.side() + c as usize)
    }

    /// The manoeuvre from `start` to `goal` into `out`, or `false` ("no path").
    pub fn plan(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        out: &mut Manoeuvre,
    ) -> (bool, ManoeuvreStats) {
        let mut stats = ManoeuvreStats::default();
        out.segments.iter_mut().for_each(|s| s.poses.clear());
        out.segments.clear();
        if !self.fill_heuristic(field, start, goal) {
            return (false, stats);
        }
        let start_clear = self.checker.clearance(
            field,
            start[0],
            start[1],
            start[2].cos(),
            start[2].sin(),
            1.0,
        );
        let relief = self.config.clearance_m.min(start_clear - 0.002).max(0.0);
        self.generation = self.generation.wrapping_add(1);
        let cells = self.side() * self.side() * self.config.heading_bins;
        if self.seen.len() != cells {
            self.seen.clear();
            self.seen.resize(cells, (0, f32::INFINITY));
            self.generation = 1;
        }
        self.nodes.clear();
        self.open.clear();
        self.nodes.push(Node {
            pose: start,
            kappa: 0.0,
            g: 0.0,
            parent: NO_NODE,
            dir: Direction::Forward,
        });
        self.open.push(Open { f: 0.0, node: 0 });
        while let Some(Open { node, .. }) = self.open.pop() {
            if stats.expansions >= self.config.max_expansions {
                break;
            }
            stats.expansions += 1;
            let n = self.nodes[node as usize];
            let h = self.h(start, n.pose);
            let try_finish = h < 1.0 || stats.expansions % 8 == 1;
            if try_finish && h < 4.0 {
                stats.finishing_curves += 1;
                if let Some((dir, l1, l2)) = self.finishing_curve(field, n.pose, goal) {
                    self.build(node, Some((dir, l1, l2, goal)), out);
                    return (true, stats);
                }
            }
            self.expand(field, start, node, relief);
        }
        (false, stats)
    }

    /// The heuristic's distances from the goal; `false` if the start cannot reach it.
    fn fill_heuristic(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> bool {
        let side = self.side();
        self.to_goal.clear();
        self.to_goal.resize(side * side, f32::INFINITY);
        let Some(g) = self.cell(start, goal[0], goal[1]) else {
            return false;
        };
        let cm = self.config.cell_m;
        let h = self.config.half_extent_m;
        let centre = |i: usize| {
            let (c, r) = (i % side, i / side);
            (
                start[0] - h + (c as f64 + 0.5) * cm,
                start[1] - h + (r as f64 + 0.5) * cm,
            )
        };
        self.dijkstra.clear();
        self.to_goal[g] = 0.0;
        self.dijkstra.push(Open {
            f: 0.0,
            node: g as u32,
        });
        while let Some(Open { f, node }) = self.dijkstra.pop() {
            let i = node as usize;
            if f > self.to_goal[i] as f64 {
                continue;
            }
            let (c, r) = ((i % side) as i64, (i / side) as i64);
            for (dc, dr, w) in NEIGHBOURS {
                let (nc, nr) = (c + dc, r + dr);
                if nc < 0 || nr < 0 || nc >= side as i64 || nr >= side as i64 {
                    continue;
                }
                let j = nr as usize * side + nc as usize;
                let d = f + w * cm;
                if d >= self.to_goal[j] as f64 {
                    continue;
                }
                let (x, y) = centre(j);
                if field.distance(x, y) < PASSABLE_M {
                    continue;
                }
                // Kept as stored, so that the pop compares equal values.
                self.to_goal[j] = d as f32;
                let f = self.to_goal[j] as f64;
                self.dijkstra.push(Open { f, node: j as u32 });
            }
        }
        self.cell(start, start[0], start[1])
            .is_some_and(|s| self.to_goal[s].is_finite())
    }

    fn h(&self, origin: [f64; 3], p: [f64; 3]) -> f64 {
        self.cell(origin, p[0], p[1])
            .map_or(f64::INFINITY, |i| self.to_goal[i] as f64)
    }

    fn expand(&mut self, field: &impl DistanceField, start: [f64; 3], node: u32, relief: f64) {
        let n = self.nodes[node as usize];
        let k = self.config.curvature_steps;
        for dir in [Direction::Forward, Direction::Backward] {
            for i in 0..=2 * k {
                let kappa = self.config.max_curvature * (i as f64 - k as f64) / k.max(1) as f64;
                let Some(end) = self.primitive_free(field, start, n.pose, dir, kappa, relief)
                else {
                    continue;
                };
                let mut g = n.g
                    + self.config.step_m
                        * if dir == Direction::Backward {
                            self.config.reverse_factor
                        } else {
                            1.0
                        };
                if node != 0 && dir != n.dir {
                    g += self.config.cusp_cost_m;
                }
                let h = self.h(start, end);
                if !h.is_finite() {
                    continue;
                }
                let Some(key) = self.key(start, end) else {
                    continue;
                };
                let (gen, best) = self.seen[key];
                if gen == self.generation && best as f64 <= g {
                    continue;
                }
                self.seen[key] = (self.generation, g as f32);
                self.nodes.push(Node {
                    pose: end,
                    kappa,
                    g,
                    parent: node,
                    dir,
                });
                self.open.push(Open {
                    f: g + h,
                    node: self.nodes.len() as u32 - 1,
                });
            }
        }
    }

    fn key(&self, origin: [f64; 3], p: [f64; 3]) -> Option<usize> {
        let cell = self.cell(origin, p[0], p[1])?;
        let b = self.config.heading_bins;
        let t = p[2].rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * b as f64;
        Some(cell * b + (t as usize).min(b - 1))
    }

    /// The end pose of the primitive from `p`, if its footprint stays free all along.
    fn primitive_free(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        p: [f64; 3],
        dir: Direction,
        kappa: f64,
        relief: f64,
    ) -> Option<[f64; 3]> {
        let spacing = field.resolution();
        let n = (self.config.step_m / spacing).ceil().max(1.0) as usize;
        arc_poses(p, dir, kappa, self.config.step_m, n, &mut self.primitive);
        let near_start = |q: &[f64; 3]| (q[0] - start[0]).hypot(q[1] - start[1]) < START_RELIEF_M;
        let by = if self.primitive.iter().all(near_start) {
            relief
        } else {
            self.config.clearance_m
        };
        let inflated = Inflated { field, by };
        poses_are_free(&self.primitive, &self.checker, &inflated).then(|| self.primitive[n])
    }

    /// A free CBCPP curve from `p` to the goal among a few control-point lengths.
    fn finishing_curve(
        &self,
        field: &impl DistanceField,
        p: [f64; 3],
        goal: [f64; 3],
    ) -> Option<(Direction, f64, f64)> {
        let d = (goal[0] - p[0]).hypot(goal[1] - p[1]);
        let ends = Ends::new(p, goal);
        let inflated = Inflated {
            field,
            by: self.config.clearance_m,
        };
        for dir in [Direction::Forward, Direction::Backward] {
            for (a, b) in [(0.4, 0.4), (0.25, 0.6), (0.6, 0.25), (0.6, 0.6)] {
                let (l1, l2) = ((a * d).max(0.05), (b * d).max(0.05));
                let c = ends.curve(dir, l1, l2, 0.0);
                if c.has_cusp(self.config.samples) {
                    continue;
                }
                if curve_is_free(&c, dir, self.config.samples, &self.checker, &inflated) {
                    return Some((dir, l1, l2));
                }
            }
        }
        None
    }

    /// The segments of the node chain ending at `last`, then the finishing curve.
    fn build(
        &mut self,
        last: u32,
        finish: Option<(Direction, f64, f64, [f64; 3])>,
        out: &mut Manoeuvre,
    ) {
        self.chain.clear();
        let mut i = last;
        while i != NO_NODE {
            self.chain.push(i);
            i = self.nodes[i as usize].parent;
        }
        self.chain.reverse();
        out.length_m = 0.0;
        out.cusps = 0;
        let push = |out: &mut Manoeuvre, dir: Direction, pose: ManoeuvrePose| {
            if out.segments.last().and_then(|s| s.direction) != Some(dir) {
                let from = out.segments.last().and_then(|s| s.poses.last().copied());
                if !out.segments.is_empty() {
                    out.cusps += 1;
                }
                let mut s = ManoeuvreSegment {
                    direction: Some(dir),
                    poses: Vec::new(),
                };
                s.poses.extend(from);
                out.segments.push(s);
            }
            let seg = out.segments.last_mut().map(|s| &mut s.poses);
            if let Some(poses) = seg {
                if let Some(q) = poses.last() {
                    out.length_m += (pose[0] - q[0]).hypot(pose[1] - q[1]);
                }
                poses.push(pose);
            }
        };
        let step = self.config.step_m;
        for w in 1..self.chain.len() {
            let (a, b) = (
                self.nodes[self.chain[w - 1] as usize],
                self.nodes[self.chain[w] as usize],
            );
            let n = (step / 0.025).ceil() as usize;
            arc_poses(a.pose, b.dir, b.kappa, step, n, &mut self.primitive);
            if w == 1 {
                let p = self.primitive[0];
                push(out, b.dir, [p[0], p[1], p[2], b.kappa]);
            }
            for p in &self.primitive[1..] {
                push(out, b.dir, [p[0], p[1], p[2], b.kappa]);
            }
        }
        if let Some((dir, l1, l2, goal)) = finish {
            let from = self.nodes[last as usize].pose;
            let c = Ends::new(from, goal).curve(dir, l1, l2, 0.0);
            let n = self.config.samples;
            for i in 0..=n {
                let l = i as f64 / n as f64;
                if i == 0
                    && !out.segments.is_empty()
                    && out.segments.last().and_then(|s| s.direction) == Some(dir)
                {
                    continue;
                }
                let p = c.point(l);
                let h = c.heading(l);
                let th = match dir {
                    Direction::Forward => h,
                    Direction::Backward => h + std::f64::consts::PI,
                };
                let k = c.curvature(l);
                push(
                    out,
                    dir,
                    [p[0], p[1], rolland_chair::normalize_angle(th), k],
                );
            }
        }
    }
}

const NEIGHBOURS: [(i64, i64, f64); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f64::consts::SQRT_2),
    (1, -1, std::f64::consts::SQRT_2),
    (-1, 1, std::f64::consts::SQRT_2),
    (-1, -1, std::f64::consts::SQRT_2),
];

/// `n + 1` poses along the arc of curvature `kappa` and length `len` from `p`, driving `dir`.
fn arc_poses(p: [f64; 3], dir: Direction, kappa: f64, len: f64, n: usize, out: &mut Vec<[f64; 3]>) {
    out.clear();
    let sign = match dir {
        Direction::Forward => 1.0,
        Direction::Backward => -1.0,
    };
    for i in 0..=n {
        let s = sign * len * i as f64 / n as f64;
        let th = p[2] + kappa * s;
        let (x, y) = if (kappa * s).abs() < 1e-9 {
            (p[0] + s * p[2].cos(), p[1] + s * p[2].sin())
        } else {
            (
                p[0] + (th.sin() - p[2].sin()) / kappa,
                p[1] - (th.cos() - p[2].cos()) / kappa,
            )
        };
        out.push([x, y, rolland_chair::normalize_angle(th)]);
    }
}

/// Whether the footprint is free at every pose of a dense sequence, skipping the poses that
/// the last tested one's free margin proves free (as [`curve_is_free`] does along a curve).
pub fn poses_are_free(
    poses: &[[f64; 3]],
    checker: &ContourChecker,
    field: &impl DistanceField,
) -> bool {
    let mut budget = -1.0;
    let mut prev: Option<[f64; 3]> = None;
    for &p in poses {
        if let Some(q) = prev {
            let turn = rolland_chair::normalize_angle(p[2] - q[2]).abs();
            budget -= (p[0] - q[0]).hypot(p[1] - q[1]) + checker.reach() * turn;
        }
        prev = Some(p);
        if budget <= 0.0 {
            match checker.free_margin(field, p[0], p[1], p[2].cos(), p[2].sin()) {
                None => return false,
                Some(m) => budget = m,
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_world::World;
    use rolland_chair::ChairConfig;
    use rolland_world::DoorWorld;

    fn planner(clearance_m: f64) -> ManoeuvrePlanner {
        ManoeuvrePlanner::new(
            ManoeuvreConfig {
                clearance_m,
                ..ManoeuvreConfig::default()
            },
            &ChairConfig::rolland3().geometry.footprint,
            0.025,
        )
    }

    fn door(door_m: f64, corridor_m: f64, dead_end: Option<f64>) -> World {
        World(
            DoorWorld {
                door_m,
                corridor_m,
                side: rolland_world::DoorSide::Right,
                door_x_m: 2.0,
                dead_end_x_m: dead_end,
            }
            .map(),
        )
    }

    fn check_free(w: &World, m: &Manoeuvre) {
        let fp = rolland_world::Footprint::new(&ChairConfig::rolland3().geometry.footprint, 0.0125);
        for s in &m.segments {
            for p in &s.poses {
                assert!(!w.0.footprint_collides(&fp, p[0], p[1], p[2]), "{p:?}");
            }
        }
    }

    #[test]
    fn a_door_too_close_for_one_curve_is_entered_by_backing_up() {
        // The chair's axle level with the door's near jamb: its front is already past the
        // door, so it must back up before it can turn in.
        let w = door(0.9, 1.3, None);
        let mut p = planner(0.06);
        let mut m = Manoeuvre::default();
        let (ok, stats) = p.plan(
            &w,
            [2.0, 0.65, 0.0],
            [2.45, -1.0, -std::f64::consts::FRAC_PI_2],
            &mut m,
        );
        assert!(ok, "{stats:?}");
        assert!(m.cusps >= 1, "{m:?}");
        let last = m.segments.last().unwrap().poses.last().unwrap();
        assert!((last[0] - 2.45).abs() < 1e-6 && (last[1] + 1.0).abs() < 1e-6);
        check_free(&w, &m);
    }

    #[test]
    fn a_closed_corridor_has_no_manoeuvre_to_beyond_its_end() {
        let w = door(0.9, 1.3, Some(3.0));
        let mut p = planner(0.06);
        let mut m = Manoeuvre::default();
        // Beyond the dead end: nothing connects (the door leads into a room with no other).
        let (ok, _) = p.plan(&w, [0.0, 0.65, 0.0], [3.6, 0.65, 0.0], &mut m);
        assert!(!ok);
        // Negative control: without the dead end it is straight ahead.
        let open = door(0.9, 1.3, None);
        assert!(p.plan(&open, [0.0, 0.65, 0.0], [3.6, 0.65, 0.0], &mut m).0);
    }
}
