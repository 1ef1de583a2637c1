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
use crate::{curve_is_free, ContourChecker, Direction, DistanceField, Inflated, Squares};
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
    /// Turns on the spot by this much, rad (0: none), where the footprint allows.
    pub turn_rad: f64,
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
            turn_rad: std::f64::consts::FRAC_PI_8,
        }
    }
}

/// One pose of a manoeuvre: x, y, θ and the curvature of the way there (1/m, signed; 0 on
/// a turn on the spot).
pub type ManoeuvrePose = [f64; 4];

/// How the chair moves along a stretch of a manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    Drive(Direction),
    /// Turning on the spot.
    Turn,
}

/// A stretch of a manoeuvre in one kind of motion, ending at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct ManoeuvreSegment {
    pub motion: Motion,
    pub poses: Vec<ManoeuvrePose>,
}

/// What a search found: segments from the start to the goal, one per direction of motion.
#[derive(Debug, Clone, Default)]
pub struct Manoeuvre {
    pub segments: Vec<ManoeuvreSegment>,
    /// Length driven, m, and the number of changes of direction.
    pub length_m: f64,
    pub cusps: usize,
    /// It ends short of the goal, as near as the search got (the goal lies beyond the grid's
    /// edge or out of reach from here): drive it and search again from its end.
    pub partial: bool,
}

/// What the last search did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ManoeuvreStats {
    pub expansions: usize,
    pub finishing_curves: usize,
    /// Entries the heuristic's Dijkstra popped (bounded: see [`HEURISTIC_POPS`]), and the
    /// cells it settled from them (each at most once).
    pub heuristic_pops: usize,
    pub heuristic_settled: usize,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    pose: [f64; 3],
    kappa: f64,
    g: f64,
    parent: u32,
    motion: Motion,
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

/// The heuristic's relaxation: the distance `d` through a neighbour, as stored, if it is
/// shorter than the one `stored`. Compared as stored (f32): an entry is pushed only when the
/// stored value falls, so no two entries of a cell carry the same value and each cell is
/// settled once. (Compared in f64, a distance that rounds up to the stored one pushed a twin,
/// each twin pushed its neighbours' twins, and the heap grew without end: a planning cycle
/// that never ended, in a cluttered room.)
fn relaxed(d: f64, stored: f32) -> Option<f32> {
    let d = d as f32;
    (d < stored).then_some(d)
}
/// The heuristic's Dijkstra pops at most this many entries per cell: a cell is pushed only
/// when its stored distance falls, by at most its 8 neighbours and once as a seed.
const HEURISTIC_POPS: usize = 9;
/// The clearance asked of a pose grows from what the start pose has (up to the full one) to
/// the full one over this distance from the start: a chair left close to a wall, or a little
/// off its plan in a door, may still get away — as the tracker brings it back gradually.
const RELIEF_RAMP_M: f64 = 1.2;
/// The base_link of a chair whose footprint is free lies at least this far from an obstacle
/// (the footprint's nearest edge to it); the heuristic's grid passes cells this clear.
const PASSABLE_M: f64 = 0.18;
/// A search that does not reach the goal drives to the nearest pose it found if that is at
/// least this much nearer than the start (by the heuristic's distance), m.
const PARTIAL_GAIN_M: f64 = 0.5;
/// … and ends no nearer to the goal than this, m.
const PARTIAL_SHORT_M: f64 = 0.3;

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

    /// The manoeuvre from `start` to `goal` into `out`, or `false` ("no path"). With a
    /// clearance, every distance is measured to the occupied cells' squares ([`Squares`]).
    pub fn plan(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        out: &mut Manoeuvre,
    ) -> (bool, ManoeuvreStats) {
        if self.config.clearance_m > 0.0 {
            return self.plan_on(&Squares(field), start, goal, out);
        }
        self.plan_on(field, start, goal, out)
    }

    fn plan_on(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        out: &mut Manoeuvre,
    ) -> (bool, ManoeuvreStats) {
        let mut stats = ManoeuvreStats::default();
        out.segments.iter_mut().for_each(|s| s.poses.clear());
        out.segments.clear();
        if !self.fill_heuristic(field, start, goal, &mut stats) {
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
            motion: Motion::Drive(Direction::Forward),
        });
        self.open.push(Open { f: 0.0, node: 0 });
        let h0 = self.h(start, start);
        let beyond = self.cell(start, goal[0], goal[1]).is_none();
        let mut nearest = (h0, 0);
        while let Some(Open { node, .. }) = self.open.pop() {
            if stats.expansions >= self.config.max_expansions {
                break;
            }
            stats.expansions += 1;
            let n = self.nodes[node as usize];
            let h = self.h(start, n.pose);
            if h < nearest.0 && h >= PARTIAL_SHORT_M {
                nearest = (h, node);
            }
            if !beyond && self.finishing_turn(field, n.pose, goal) {
                self.build(node, Some(Finish::Turn(goal)), out);
                return (true, stats);
            }
            let try_finish = h < 1.0 || stats.expansions % 8 == 1;
            if try_finish && h < 4.0 && !beyond {
                stats.finishing_curves += 1;
                if let Some((dir, l1, l2)) = self.finishing_curve(field, n.pose, goal) {
                    self.build(node, Some(Finish::Curve(dir, l1, l2, goal)), out);
                    return (true, stats);
                }
            }
            self.expand(field, start, node, relief);
        }
        // Not a partial path that ends on the goal's place (its heading would be wrong).
        if nearest.0 <= h0 - PARTIAL_GAIN_M {
            self.build(nearest.1, None, out);
            out.partial = true;
            return (true, stats);
        }
        (false, stats)
    }

    /// The heuristic's distances from the goal; `false` if the start cannot reach it (or,
    /// never expected, the search ran past its bound).
    fn fill_heuristic(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        stats: &mut ManoeuvreStats,
    ) -> bool {
        self.fill_heuristic_by(field, start, goal, stats, relaxed)
    }

    fn fill_heuristic_by(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        stats: &mut ManoeuvreStats,
        relax: fn(f64, f32) -> Option<f32>,
    ) -> bool {
        let side = self.side();
        self.to_goal.clear();
        self.to_goal.resize(side * side, f32::INFINITY);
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
        if let Some(g) = self.cell(start, goal[0], goal[1]) {
            self.to_goal[g] = 0.0;
            self.dijkstra.push(Open {
                f: 0.0,
                node: g as u32,
            });
        } else {
            // A goal beyond the search's square: through the passable cells of a ring half a
            // metre inside its edge (the grid's edge itself counts as occupied), each at its
            // straight distance to the goal.
            let m = ((0.5 / cm) as usize).min(side / 2 - 1);
            let (lo, hi) = (m, side - 1 - m);
            for k in lo..=hi {
                for i in [lo * side + k, hi * side + k, k * side + lo, k * side + hi] {
                    let (x, y) = centre(i);
                    if field.distance(x, y) < PASSABLE_M {
                        continue;
                    }
                    let d = (goal[0] - x).hypot(goal[1] - y) as f32;
                    if d < self.to_goal[i] {
                        self.to_goal[i] = d;
                        let f = d as f64;
                        self.dijkstra.push(Open { f, node: i as u32 });
                    }
                }
            }
        }
        let bound = HEURISTIC_POPS * side * side;
        while let Some(Open { f, node }) = self.dijkstra.pop() {
            stats.heuristic_pops += 1;
            if stats.heuristic_pops > bound {
                return false; // a planning cycle must end
            }
            let i = node as usize;
            if f > self.to_goal[i] as f64 {
                continue;
            }
            stats.heuristic_settled += 1;
            let (c, r) = ((i % side) as i64, (i / side) as i64);
            for (dc, dr, w) in NEIGHBOURS {
                let (nc, nr) = (c + dc, r + dr);
                if nc < 0 || nr < 0 || nc >= side as i64 || nr >= side as i64 {
                    continue;
                }
                let j = nr as usize * side + nc as usize;
                let Some(d) = relax(f + w * cm, self.to_goal[j]) else {
                    continue;
                };
                let (x, y) = centre(j);
                if field.distance(x, y) < PASSABLE_M {
                    continue;
                }
                self.to_goal[j] = d;
                self.dijkstra.push(Open {
                    f: d as f64,
                    node: j as u32,
                });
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
        let drives = [Direction::Forward, Direction::Backward]
            .into_iter()
            .flat_map(|dir| {
                (0..=2 * k)
                    .map(move |i| (Motion::Drive(dir), (i as f64 - k as f64) / k.max(1) as f64))
            });
        let turns = [(Motion::Turn, 1.0), (Motion::Turn, -1.0)]
            .into_iter()
            .filter(|_| self.config.turn_rad > 0.0);
        for (motion, share) in drives.chain(turns).collect::<SmallList>().iter() {
            let (motion, share) = (*motion, *share);
            let kappa = self.config.max_curvature * share;
            let Some(end) = self.primitive_free(field, start, n.pose, motion, kappa, share, relief)
            else {
                continue;
            };
            let mut g = n.g + self.primitive_cost(motion);
            if node != 0 && motion != n.motion {
                g += self.config.cusp_cost_m;
            }
            if let Motion::Drive(_) = motion {
                // Steering, and changing it, cost a little: paths that do not weave.
                let before = if n.motion == motion { n.kappa } else { 0.0 };
                let c = &self.config;
                g += STEER_COST * c.step_m * share.abs()
                    + STEER_CHANGE_COST * (kappa - before).abs() / c.max_curvature.max(1e-9);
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
                kappa: if motion == Motion::Turn { share } else { kappa },
                g,
                parent: node,
                motion,
            });
            self.open.push(Open {
                f: g + h,
                node: self.nodes.len() as u32 - 1,
            });
        }
    }

    /// Cost of one primitive in metres driven forwards.
    fn primitive_cost(&self, motion: Motion) -> f64 {
        let c = &self.config;
        match motion {
            Motion::Drive(Direction::Forward) => c.step_m,
            Motion::Drive(Direction::Backward) => c.step_m * c.reverse_factor,
            // As far as the footprint's far end moves, and as slow as reversing.
            Motion::Turn => c.turn_rad * self.checker.reach() * c.reverse_factor,
        }
    }

    fn key(&self, origin: [f64; 3], p: [f64; 3]) -> Option<usize> {
        let cell = self.cell(origin, p[0], p[1])?;
        let b = self.config.heading_bins;
        let t = p[2].rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * b as f64;
        Some(cell * b + (t as usize).min(b - 1))
    }

    /// The end pose of the primitive from `p`, if its footprint stays free all along.
    #[allow(clippy::too_many_arguments)]
    fn primitive_free(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        p: [f64; 3],
        motion: Motion,
        kappa: f64,
        share: f64,
        relief: f64,
    ) -> Option<[f64; 3]> {
        let spacing = field.resolution();
        let n = self.primitive_poses(p, motion, kappa, share, spacing);
        let far = self
            .primitive
            .iter()
            .map(|q| (q[0] - start[0]).hypot(q[1] - start[1]))
            .fold(0.0, f64::max);
        let full = self.config.clearance_m;
        let by = relief + (full - relief) * (far / RELIEF_RAMP_M).min(1.0);
        let inflated = Inflated { field, by };
        poses_are_free(self.primitive.iter().copied(), &self.checker, &inflated)
            .then(|| self.primitive[n])
    }

    /// The poses of a primitive from `p` into `primitive`, at most `spacing` apart at the
    /// footprint's far end; returns the index of the last.
    fn primitive_poses(
        &mut self,
        p: [f64; 3],
        motion: Motion,
        kappa: f64,
        share: f64,
        spacing: f64,
    ) -> usize {
        match motion {
            Motion::Drive(dir) => {
                let n = (self.config.step_m / spacing).ceil().max(1.0) as usize;
                arc_poses(p, dir, kappa, self.config.step_m, n, &mut self.primitive);
                n
            }
            Motion::Turn => {
                let turn = self.config.turn_rad * share;
                turn_poses(
                    p,
                    p[2] + turn,
                    self.checker.reach(),
                    spacing,
                    &mut self.primitive,
                )
            }
        }
    }

    /// Whether the chair is on the goal's position and can turn there to its heading.
    fn finishing_turn(&mut self, field: &impl DistanceField, p: [f64; 3], goal: [f64; 3]) -> bool {
        if self.config.turn_rad <= 0.0 || (goal[0] - p[0]).hypot(goal[1] - p[1]) > FINISH_TURN_M {
            return false;
        }
        let at = [goal[0], goal[1], p[2]];
        turn_poses(
            at,
            goal[2],
            self.checker.reach(),
            field.resolution(),
            &mut self.primitive,
        );
        let inflated = Inflated {
            field,
            by: self.config.clearance_m,
        };
        poses_are_free(self.primitive.iter().copied(), &self.checker, &inflated)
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
                if c.has_cusp(self.config.samples) || !self.drivable(&c, p, goal) {
                    continue;
                }
                if curve_is_free(&c, dir, self.config.samples, &self.checker, &inflated) {
                    return Some((dir, l1, l2));
                }
            }
        }
        None
    }

    /// A finishing curve the chair can follow: no sharper than twice the primitives, and
    /// turning in all no more than a quarter turn beyond the heading change it makes.
    fn drivable(&self, c: &crate::CubicBezier, p: [f64; 3], goal: [f64; 3]) -> bool {
        let n = self.config.samples;
        let mut turned = 0.0;
        let mut prev = c.heading(0.0);
        for i in 1..=n {
            let l = i as f64 / n as f64;
            if c.curvature(l).abs() > 2.0 * self.config.max_curvature {
                return false;
            }
            let h = c.heading(l);
            turned += rolland_chair::normalize_angle(h - prev).abs();
            prev = h;
        }
        let needed = rolland_chair::normalize_angle(goal[2] - p[2]).abs();
        turned <= needed + std::f64::consts::FRAC_PI_2
    }

    /// The segments of the node chain ending at `last`, then the finish.
    fn build(&mut self, last: u32, finish: Option<Finish>, out: &mut Manoeuvre) {
        self.chain.clear();
        let mut i = last;
        while i != NO_NODE {
            self.chain.push(i);
            i = self.nodes[i as usize].parent;
        }
        self.chain.reverse();
        out.length_m = 0.0;
        out.cusps = 0;
        out.partial = false;
        let res = 0.025;
        for w in 1..self.chain.len() {
            let (a, b) = (
                self.nodes[self.chain[w - 1] as usize],
                self.nodes[self.chain[w] as usize],
            );
            let share = b.kappa;
            let kappa = if b.motion == Motion::Turn {
                0.0
            } else {
                b.kappa
            };
            self.primitive_poses(a.pose, b.motion, b.kappa, share, res);
            for p in &self.primitive {
                push_pose(out, b.motion, [p[0], p[1], p[2], kappa]);
            }
        }
        let from = self.nodes[last as usize].pose;
        match finish {
            Some(Finish::Curve(dir, l1, l2, goal)) => {
                let c = Ends::new(from, goal).curve(dir, l1, l2, 0.0);
                let n = self.config.samples;
                for i in 0..=n {
                    let l = i as f64 / n as f64;
                    let (p, h) = (c.point(l), c.heading(l));
                    let th = match dir {
                        Direction::Forward => h,
                        Direction::Backward => h + std::f64::consts::PI,
                    };
                    let th = rolland_chair::normalize_angle(th);
                    push_pose(out, Motion::Drive(dir), [p[0], p[1], th, c.curvature(l)]);
                }
            }
            Some(Finish::Turn(goal)) => {
                if (goal[0] - from[0]).hypot(goal[1] - from[1]) > 1e-6 {
                    let toward = [goal[0], goal[1], from[2], 0.0];
                    push_pose(out, Motion::Drive(Direction::Forward), toward);
                }
                let at = [goal[0], goal[1], from[2]];
                turn_poses(at, goal[2], self.checker.reach(), res, &mut self.primitive);
                for p in &self.primitive {
                    push_pose(out, Motion::Turn, [p[0], p[1], p[2], 0.0]);
                }
            }
            None => {}
        }
    }
}

/// How a search reached the goal after its last node.
#[derive(Debug, Clone, Copy)]
enum Finish {
    Curve(Direction, f64, f64, [f64; 3]),
    /// On the goal's position: turn on the spot to its heading.
    Turn([f64; 3]),
}

/// Cost of steering at the sharpest curvature, per metre driven, and of a full change of
/// steering, m.
const STEER_COST: f64 = 0.3;
const STEER_CHANGE_COST: f64 = 0.1;

/// A goal within this of an expanded pose's position is finished by turning on the spot, m.
const FINISH_TURN_M: f64 = 0.04;

/// The primitives of one expansion, without allocating.
struct SmallList([(Motion, f64); 16], usize);

impl FromIterator<(Motion, f64)> for SmallList {
    fn from_iter<I: IntoIterator<Item = (Motion, f64)>>(it: I) -> Self {
        let mut l = SmallList([(Motion::Turn, 0.0); 16], 0);
        for x in it.into_iter().take(16) {
            l.0[l.1] = x;
            l.1 += 1;
        }
        l
    }
}

impl SmallList {
    fn iter(&self) -> impl Iterator<Item = &(Motion, f64)> {
        self.0[..self.1].iter()
    }
}

impl Manoeuvre {
    /// Empties it, keeping the buffers.
    pub fn clear(&mut self) {
        self.segments.iter_mut().for_each(|s| s.poses.clear());
        self.segments.clear();
        self.length_m = 0.0;
        self.cusps = 0;
        self.partial = false;
    }

    /// Appends a pose (see [`push_pose`]).
    pub fn push(&mut self, motion: Motion, pose: ManoeuvrePose) {
        push_pose(self, motion, pose);
    }
}

/// Appends a pose to the manoeuvre: to its last segment if the motion is the same (a pose
/// equal to the last one is not repeated), else to a new segment that starts where the last
/// one ended.
fn push_pose(out: &mut Manoeuvre, motion: Motion, pose: ManoeuvrePose) {
    let last_motion = out.segments.last().map(|s| s.motion);
    if last_motion != Some(motion) {
        let from = out.segments.last().and_then(|s| s.poses.last().copied());
        if !out.segments.is_empty() {
            out.cusps += 1;
        }
        let mut poses = Vec::new();
        poses.extend(from);
        out.segments.push(ManoeuvreSegment { motion, poses });
    }
    if let Some(seg) = out.segments.last_mut() {
        if let Some(q) = seg.poses.last() {
            let same = (pose[0] - q[0]).hypot(pose[1] - q[1]) < 1e-9
                && rolland_chair::normalize_angle(pose[2] - q[2]).abs() < 1e-9;
            if same {
                return;
            }
            out.length_m += (pose[0] - q[0]).hypot(pose[1] - q[1]);
        }
        seg.poses.push(pose);
    }
}

/// Poses turning on the spot at `p` to heading `to`, the footprint's far end (at `reach`)
/// moving at most `spacing` between two; returns the index of the last.
fn turn_poses(p: [f64; 3], to: f64, reach: f64, spacing: f64, out: &mut Vec<[f64; 3]>) -> usize {
    out.clear();
    let turn = rolland_chair::normalize_angle(to - p[2]);
    let n = ((turn.abs() * reach / spacing).ceil() as usize).max(1);
    for i in 0..=n {
        let th = p[2] + turn * i as f64 / n as f64;
        out.push([p[0], p[1], rolland_chair::normalize_angle(th)]);
    }
    n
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
    poses: impl IntoIterator<Item = [f64; 3]>,
    checker: &ContourChecker,
    field: &impl DistanceField,
) -> bool {
    let mut budget = -1.0;
    let mut prev: Option<[f64; 3]> = None;
    for p in poses {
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

    /// Random blocked cells on a 10 cm lattice around the origin (outside: blocked).
    struct Blobs(Vec<bool>);
    impl DistanceField for Blobs {
        fn resolution(&self) -> f64 {
            0.1
        }
        fn distance(&self, x: f64, y: f64) -> f64 {
            let (c, r) = ((x + 10.0) / 0.1, (y + 10.0) / 0.1);
            if !(c >= 0.0 && r >= 0.0 && c < 200.0 && r < 200.0) {
                return 0.0;
            }
            if self.0[r as usize * 200 + c as usize] {
                0.0
            } else {
                1.0
            }
        }
    }

    /// Over random rooms and goals (in the search's square and beyond it): how many cells
    /// were settled more often than once, in all, with `relax` as the heuristic's rule.
    fn twice_settled(relax: fn(f64, f32) -> Option<f32>) -> usize {
        use rand::{Rng, SeedableRng};
        let mut p = planner(0.0);
        let mut twice = 0;
        for seed in 0..300u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let density = rng.gen_range(0.0..0.3);
            let field = Blobs((0..40_000).map(|_| rng.gen_bool(density)).collect());
            let start = [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0), 0.0];
            let to = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)];
            let goal = [start[0] + to[0], start[1] + to[1], 0.0];
            let mut stats = ManoeuvreStats::default();
            p.fill_heuristic_by(&field, start, goal, &mut stats, relax);
            let reached = p.to_goal.iter().filter(|d| d.is_finite()).count();
            assert!(stats.heuristic_pops <= HEURISTIC_POPS * p.to_goal.len());
            twice += stats.heuristic_settled.saturating_sub(reached);
        }
        twice
    }

    #[test]
    fn the_heuristic_settles_every_cell_once() {
        assert_eq!(twice_settled(relaxed), 0);
        // Negative control: compared in f64, twins of a cell are settled again (and each
        // pushes its neighbours' twins: the planning cycle that never ended).
        let in_f64: fn(f64, f32) -> Option<f32> =
            |d, stored| (d < stored as f64).then_some(d as f32);
        assert!(twice_settled(in_f64) > 0);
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
