//! Algorithm 2 (thesis §3.1.2, A.4 §5.2): a description's route segments evaluated on the
//! global route graph by a depth-first branch and bound. A node of the search tree is a fuzzy
//! rated pose; its children are the places within c₂ of it whose route from it fits the next
//! segment's relations, each scoring at least c₁, their score the product down the tree; a
//! child no better than the best leaf found is not expanded.
//!
//! Where the thesis is silent: a segment's controllers ("along the corridor") judge the same
//! route as its router ("until the second junction"), not a place of their own (A.3 Table I
//! groups them in one *CoarseRouteSegmentDescription*); a segment that moves on (until,
//! through, along, past, after, a distance) must set off ahead of ego (the 4-clock *front*),
//! which is what a turn before it means; one that names its goal ("to the lift", "the kitchen
//! is on the right") or leaves a room need not.

use super::quadtree::QuadTree;
use super::{Description, DescriptionError, Element, Feature, Relation, Side};
use crate::relations::{self, Granularity, NatLangDir};
use crate::route_graph::{dist, joinable, xy, RouteGraph, START_CANDIDATES, START_RADIUS_M};
use crate::{annotation::RegionKind, GlobalVoronoi};
use rolland_world::OccupancyMap;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// c₁ and c₂ (A.4 §5.2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InterpretParams {
    /// A relation scoring less than this makes no node (c₁).
    pub min_single: f64,
    /// Relata are places within this distance of ego (c₂), m.
    pub radius_m: f64,
}

impl Default for InterpretParams {
    fn default() -> Self {
        Self {
            min_single: 0.25,
            radius_m: 15.0,
        }
    }
}

/// A route's heading at a place: the chord over this length of it, m.
const CHORD_M: f64 = 1.0;
/// A segment sets off ahead when the point this far along its route lies ahead of ego, m.
const AHEAD_M: f64 = 1.5;
/// A door counts at the route's place nearest it, if within this distance, m (a corridor's
/// half width and the wall).
const DOOR_AT_M: f64 = 1.6;
/// A branch leads through a door when its line passes within this distance of the door's
/// centre in its first [`BRANCH_LOOK_M`], m.
const BRANCH_DOOR_M: f64 = 0.6;
const BRANCH_LOOK_M: f64 = 3.0;
/// A branch's direction: the chord over this length of it, m.
const BRANCH_CHORD_M: f64 = 1.5;
/// A dead-end branch shorter than this is a spur of the diagram, not a junction, m.
const SPUR_M: f64 = 1.0;
/// Places closer than this along a route are one junction (a crossing's two places), m.
const MERGE_M: f64 = 0.8;
/// A place nearer the route's start than this is where ego stands, not a junction ahead, m.
const HERE_M: f64 = 0.5;
/// "The kitchen is on the right" holds in full within this distance, then falls off with
/// e^{-(d − NEAR_M)/BEYOND_C_M}, m.
const NEAR_M: f64 = 4.0;
/// A distance predicate's spread: σ = this share of the distance + 0.5 m.
const DISTANCE_SHARE: f64 = 0.25;

/// The target a description leads to.
#[derive(Debug, Clone, PartialEq)]
pub struct Interpretation {
    /// x, y (m) and heading (rad) on the map.
    pub target: [f64; 3],
    /// The product of the relations' scores along the best branch, (0, 1].
    pub score: f64,
    /// The poses of the best branch: the start, then one per route segment and turn.
    pub trail: Vec<[f64; 3]>,
    /// Nodes the search tree grew to.
    pub nodes: usize,
    /// The Voronoi place of the target (`None`: the description did not move the chair).
    pub place: Option<usize>,
}

/// A route segment leaving a place: where it goes, its direction, whether through a door.
#[derive(Debug, Clone, Copy)]
struct Branch {
    to: usize,
    dir: f64,
    door: bool,
}

/// A place a relation may end at: its Voronoi place, its position and its own heading.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    place: usize,
    at: [f64; 2],
    heading: Option<f64>,
}

/// A relation with its relata looked up on the floor plan.
#[derive(Debug, Clone)]
enum Rel {
    Until {
        index: usize,
        feature: Feature,
        side: Side,
    },
    Through(Vec<usize>),
    /// The regions (`None`: the room ego is in).
    OutOf(Option<Vec<usize>>),
    Along(Vec<usize>),
    After(Vec<[f64; 2]>),
    Pass(Vec<[f64; 2]>, Side),
    Between(Vec<[f64; 2]>, Vec<[f64; 2]>),
    To(Vec<Candidate>),
    Direction(NatLangDir, Vec<Candidate>),
    Distance(f64),
}

impl Rel {
    /// Moves on from ego, so must set off ahead of it.
    fn moves_on(&self) -> bool {
        !matches!(
            self,
            Rel::To(_) | Rel::Direction(..) | Rel::OutOf(_) | Rel::Between(..)
        )
    }

    /// Its relata are its own candidates (a named goal), not every place within c₂.
    fn goals(&self) -> Option<&[Candidate]> {
        match self {
            Rel::To(c) | Rel::Direction(_, c) => Some(c),
            _ => None,
        }
    }
}

#[derive(Debug, Clone)]
enum StepKind {
    Move {
        controllers: Vec<Rel>,
        router: Option<Rel>,
    },
    Turn(f64),
    Stop,
}

#[derive(Debug, Clone)]
struct Step {
    kind: StepKind,
    /// The phrase it came from.
    phrase: usize,
}

/// A node of the search tree: a fuzzy rated pose.
#[derive(Debug, Clone)]
struct Node {
    pose: [f64; 3],
    place: Option<usize>,
    score: f64,
    trail: Vec<[f64; 3]>,
}

struct Search {
    best: Option<Node>,
    nodes: usize,
    /// Per step, whether any node passed it.
    passed: Vec<bool>,
}

/// Ego's shortest routes: per place its cost and predecessor (`usize::MAX` at a seed), and
/// per seed the entry it was reached by.
struct Reach {
    cost: Vec<f64>,
    came: Vec<usize>,
    entry: Vec<usize>,
    entries: Vec<Entry>,
}

/// A place ego's routes start from: the line from ego to it (without it), and its length.
struct Entry {
    seed: usize,
    prefix: Vec<[f64; 2]>,
    cost: f64,
}

/// A candidate's route from ego: its line, and the Voronoi places on it with their index in
/// the line.
struct RouteLine {
    points: Vec<[f64; 2]>,
    places: Vec<(usize, usize)>,
}

/// The interpreter of one floor plan's route graph.
pub struct Interpreter<'a> {
    graph: &'a RouteGraph,
    map: &'a OccupancyMap,
    params: InterpretParams,
    points: Vec<[f64; 2]>,
    tree: QuadTree,
    adjacency: Vec<Vec<(usize, f64)>>,
    branches: Vec<Vec<Branch>>,
}

impl<'a> Interpreter<'a> {
    pub fn new(graph: &'a RouteGraph, map: &'a OccupancyMap, params: InterpretParams) -> Self {
        let g = &graph.voronoi;
        let points: Vec<[f64; 2]> = (0..g.places.len()).map(|i| xy(g, i)).collect();
        let mut adjacency = vec![Vec::new(); points.len()];
        for s in &g.segments {
            adjacency[s.from].push((s.to, s.length));
            adjacency[s.to].push((s.from, s.length));
        }
        Self {
            tree: QuadTree::new(&points),
            branches: branches(graph),
            graph,
            map,
            params,
            points,
            adjacency,
        }
    }

    /// The best target of `description` from the chair's pose `start` (x, y, heading).
    pub fn interpret(
        &self,
        start: [f64; 3],
        description: &Description,
    ) -> Result<Interpretation, DescriptionError> {
        let steps = self.steps(description)?;
        let at = [start[0], start[1]];
        if joinable(&self.graph.voronoi, self.map, at, 1).is_empty() {
            return Err(DescriptionError::StartNotJoined(start[0], start[1]));
        }
        let root = Node {
            pose: start,
            place: None,
            score: 1.0,
            trail: vec![start],
        };
        let mut s = Search {
            best: None,
            nodes: 1,
            passed: vec![false; steps.len()],
        };
        self.search(root, &steps, 0, &mut s);
        match s.best {
            Some(best) => Ok(Interpretation {
                target: best.pose,
                score: best.score,
                trail: best.trail,
                nodes: s.nodes,
                place: best.place,
            }),
            None => Err(no_match(description, &steps, &s.passed)),
        }
    }

    fn search(&self, mut node: Node, steps: &[Step], k: usize, s: &mut Search) {
        let Some(step) = steps.get(k) else {
            return leaf(node, s);
        };
        match &step.kind {
            StepKind::Stop => leaf(node, s),
            StepKind::Turn(beta) => {
                node.pose[2] = wrap(node.pose[2] + beta);
                node.trail.push(node.pose);
                s.passed[k] = true;
                self.search(node, steps, k + 1, s);
            }
            StepKind::Move {
                controllers,
                router,
            } => {
                let mut children = self.children(&node, controllers, router.as_ref());
                children.sort_by(|a, b| b.score.total_cmp(&a.score));
                s.passed[k] |= !children.is_empty();
                for child in children {
                    // Bound: scores only fall further down the tree.
                    if s.best.as_ref().is_some_and(|b| child.score <= b.score) {
                        break;
                    }
                    s.nodes += 1;
                    self.search(child, steps, k + 1, s);
                }
            }
        }
    }

    /// The nodes a route segment leads to from `node` (each relation ≥ c₁).
    fn children(&self, node: &Node, controllers: &[Rel], router: Option<&Rel>) -> Vec<Node> {
        let Some(reach) = self.reach(node) else {
            return Vec::new();
        };
        let here = [node.pose[0], node.pose[1]];
        let candidates: Vec<Candidate> = match router.and_then(Rel::goals) {
            Some(goals) => goals.to_vec(),
            None => {
                let mut near = Vec::new();
                self.tree
                    .within(&self.points, here, self.params.radius_m, &mut near);
                let away = near.into_iter().filter(|&p| Some(p) != node.place);
                away.map(|p| Candidate {
                    place: p,
                    at: self.points[p],
                    heading: None,
                })
                .collect()
            }
        };
        let relations: Vec<&Rel> = controllers.iter().chain(router).collect();
        let mut out = Vec::new();
        for c in candidates {
            let Some(route) = self.route_to(&reach, c) else {
                continue;
            };
            let Some(score) = self.segment_score(node, &relations, &route, c) else {
                continue;
            };
            let heading = c
                .heading
                .unwrap_or_else(|| arrival(&route.points, node.pose[2]));
            let pose = [c.at[0], c.at[1], heading];
            let mut trail = node.trail.clone();
            trail.push(pose);
            out.push(Node {
                pose,
                place: Some(c.place),
                score: node.score * score,
                trail,
            });
        }
        out
    }

    /// The product of the segment's scores on `route`, or `None` if one is below c₁.
    fn segment_score(
        &self,
        node: &Node,
        relations: &[&Rel],
        route: &RouteLine,
        c: Candidate,
    ) -> Option<f64> {
        let c1 = self.params.min_single;
        let mut total = 1.0;
        if relations.iter().any(|r| r.moves_on()) {
            let ahead = point_along(&route.points, AHEAD_M);
            let front = NatLangDir::FRONT.at(Granularity::Clock4);
            let s = relations::nat_lang_dir(node.pose, ahead, front);
            (s >= c1).then_some(())?;
            total *= s;
        }
        if !relations.iter().any(|r| matches!(r, Rel::Along(_)))
            && relations.iter().any(|r| r.moves_on())
        {
            let s = straight(route);
            (s >= c1).then_some(())?;
            total *= s;
        }
        for r in relations {
            let s = self.relation(node, r, route, c);
            (s >= c1).then_some(())?;
            total *= s;
        }
        Some(total)
    }

    fn relation(&self, node: &Node, r: &Rel, route: &RouteLine, c: Candidate) -> f64 {
        let a = &self.graph.annotations;
        let line = &route.points;
        let here = [node.pose[0], node.pose[1]];
        let best = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0, f64::max);
        match r {
            Rel::Until {
                index,
                feature,
                side,
            } => relations::until(&self.feature_scores(node, route, *feature, *side), *index),
            // The first door passed: the least λ-score of the doors the route goes through.
            Rel::Through(doors) => {
                let near = |d: &&usize| near_line(line, a.doors[**d].at, a.doors[**d].width_m);
                let passed = doors.iter().filter(near).map(|&d| {
                    let door = &a.doors[d];
                    let h = door.width_m / 2.0;
                    relations::through(
                        line,
                        [door.at[0] - h, door.at[1]],
                        [door.at[0] + h, door.at[1]],
                    )
                });
                passed.filter(|&s| s > 0.0).reduce(f64::min).unwrap_or(0.0)
            }
            Rel::OutOf(regions) => {
                let own = a.regions.iter().position(|r| {
                    r.kind == RegionKind::Room && crate::annotation::inside(&r.polygon, here)
                });
                let regions = regions.clone().unwrap_or_else(|| own.into_iter().collect());
                best(
                    &mut regions
                        .iter()
                        .map(|&i| relations::out_of(line, &a.regions[i].polygon)),
                )
            }
            Rel::Along(regions) => best(
                &mut regions
                    .iter()
                    .map(|&i| relations::along(line, &a.regions[i].polygon)),
            ),
            Rel::After(ps) => best(&mut ps.iter().map(|&p| relations::after(line, p))),
            Rel::Pass(ps, side) => best(&mut ps.iter().map(|&p| match side {
                Some(left) => relations::pass_on(line, p, *left),
                None => relations::pass_by(line, p),
            })),
            Rel::Between(xs, ys) => best(
                &mut xs
                    .iter()
                    .flat_map(|&x| ys.iter().map(move |&y| relations::between(c.at, x, y))),
            ),
            Rel::To(_) => 1.0,
            Rel::Direction(dir, _) => {
                let d = dist(here, c.at);
                let near = (-(d - NEAR_M).max(0.0) / relations::BEYOND_C_M).exp();
                relations::nat_lang_dir(node.pose, c.at, *dir) * near
            }
            Rel::Distance(d) => {
                let sigma = DISTANCE_SHARE * d + 0.5;
                (-0.5 * ((relations::length(line) - d) / sigma).powi(2)).exp()
            }
        }
    }

    /// Per place on the route after where ego stands, the score that it has the feature on
    /// the side (the fr of eq. 6); the candidate last.
    fn feature_scores(&self, node: &Node, route: &RouteLine, f: Feature, side: Side) -> Vec<f64> {
        let line = &route.points;
        let along = cumulative(line);
        let doors = match f {
            Feature::Door => self.doors_along(route),
            Feature::Junction => Vec::new(),
        };
        let mut fr: Vec<f64> = Vec::new();
        let mut last_along = f64::NEG_INFINITY;
        for (l, &(p, i)) in route.places.iter().enumerate() {
            if along[i] < HERE_M {
                continue;
            }
            let heading = match i {
                0 => node.pose[2],
                _ => arrival(&line[..=i], node.pose[2]),
            };
            let s = match f {
                Feature::Junction => {
                    let prev = l.checked_sub(1).map(|k| route.places[k].0);
                    let next = route.places.get(l + 1).map(|q| q.0);
                    self.junction(p, heading, prev, next, side)
                }
                Feature::Door => {
                    let pose = [self.points[p][0], self.points[p][1], heading];
                    doors
                        .iter()
                        .filter(|(k, _)| *k == l)
                        .fold(0.0_f64, |m, &(_, d)| {
                            m.max(door_side(pose, self.graph.annotations.doors[d].at, side))
                        })
                }
            };
            // A crossing's two places are one junction: the pair counts once, at the later.
            if along[i] - last_along < MERGE_M && f == Feature::Junction {
                if let Some(prev) = fr.last_mut() {
                    let merged = prev.max(s);
                    *prev = 0.0;
                    fr.push(merged);
                    last_along = along[i];
                    continue;
                }
            }
            fr.push(s);
            last_along = along[i];
        }
        fr
    }

    /// The score that a branch leaves place `p` on `side` (not the route's own segments).
    fn junction(
        &self,
        p: usize,
        heading: f64,
        prev: Option<usize>,
        next: Option<usize>,
        side: Side,
    ) -> f64 {
        let left = NatLangDir::LEFT;
        let right = NatLangDir::RIGHT;
        self.branches[p]
            .iter()
            .filter(|b| !b.door && Some(b.to) != prev && Some(b.to) != next)
            .map(|b| match side {
                Some(true) => relations::turn(heading, b.dir, left),
                Some(false) => relations::turn(heading, b.dir, right),
                None => relations::turn(heading, b.dir, left)
                    .max(relations::turn(heading, b.dir, right)),
            })
            .fold(0.0, f64::max)
    }

    /// Each door within [`DOOR_AT_M`] of the route, with the index (in `route.places`) of the
    /// route's place nearest it.
    fn doors_along(&self, route: &RouteLine) -> Vec<(usize, usize)> {
        let doors = &self.graph.annotations.doors;
        (0..doors.len())
            .filter_map(|d| {
                let near =
                    |&(_, (p, _)): &(usize, &(usize, usize))| dist(self.points[*p], doors[d].at);
                let (l, _) = route
                    .places
                    .iter()
                    .enumerate()
                    .min_by(|a, b| near(a).total_cmp(&near(b)))?;
                (dist(self.points[route.places[l].0], doors[d].at) <= DOOR_AT_M).then_some((l, d))
            })
            .collect()
    }

    /// Shortest routes from ego along the route segments (Dijkstra) from where it joins them.
    fn reach(&self, node: &Node) -> Option<Reach> {
        let entries = self.entries(node);
        if entries.is_empty() {
            return None;
        }
        let n = self.points.len();
        let (mut cost, mut came) = (vec![f64::INFINITY; n], vec![usize::MAX; n]);
        let mut entry = vec![usize::MAX; n];
        let mut open = BinaryHeap::new();
        for (k, e) in entries.iter().enumerate() {
            if e.cost < cost[e.seed] {
                (cost[e.seed], entry[e.seed]) = (e.cost, k);
                open.push(Reverse(Cost(e.cost, e.seed)));
            }
        }
        while let Some(Reverse(Cost(c, p))) = open.pop() {
            if c > cost[p] {
                continue;
            }
            for &(q, len) in &self.adjacency[p] {
                if c + len < cost[q] {
                    (cost[q], came[q], entry[q]) = (c + len, p, usize::MAX);
                    open.push(Reverse(Cost(c + len, q)));
                }
            }
        }
        Some(Reach {
            cost,
            came,
            entry,
            entries,
        })
    }

    /// Where ego joins the route graph: at its place; else (the chair's own pose) both ends of
    /// the diagram's line nearest it, along that line — a place behind the chair is no start
    /// for a route ahead of it.
    fn entries(&self, node: &Node) -> Vec<Entry> {
        let here = [node.pose[0], node.pose[1]];
        if let Some(p) = node.place {
            let cost = dist(here, self.points[p]);
            return vec![Entry {
                seed: p,
                prefix: vec![here],
                cost,
            }];
        }
        let g = &self.graph.voronoi;
        let clear = |q: [f64; 2]| {
            crate::global::clear_line(self.map, here, q, crate::route_graph::JOIN_CLEARANCE_M)
        };
        let mut best: Option<(f64, usize, usize)> = None;
        for (k, line) in g.paths.iter().enumerate() {
            for (i, &q) in line.iter().enumerate() {
                let d = dist(q, here);
                if best.is_none_or(|b| d < b.0) && d <= START_RADIUS_M && clear(q) {
                    best = Some((d, k, i));
                }
            }
        }
        let Some((d, k, i)) = best else {
            let seeds = joinable(g, self.map, here, START_CANDIDATES);
            return seeds
                .into_iter()
                .map(|p| Entry {
                    seed: p,
                    prefix: vec![here],
                    cost: dist(here, self.points[p]),
                })
                .collect();
        };
        let (line, s) = (&g.paths[k], &g.segments[k]);
        let back: Vec<[f64; 2]> = line[..=i].iter().rev().copied().collect();
        let ahead: Vec<[f64; 2]> = line[i..].to_vec();
        [(s.from, back), (s.to, ahead)]
            .into_iter()
            .map(|(seed, part)| {
                let cost = d + relations::length(&part);
                let mut prefix = vec![here];
                prefix.extend(&part[..part.len().saturating_sub(1)]);
                Entry { seed, prefix, cost }
            })
            .collect()
    }

    /// The line from ego to candidate `c` along the shortest route, if it is reached.
    fn route_to(&self, reach: &Reach, c: Candidate) -> Option<RouteLine> {
        reach.cost.get(c.place).filter(|c| c.is_finite())?;
        let mut chain = vec![c.place];
        while let Some(&q) = chain.last().and_then(|&p| reach.came.get(p)) {
            if q == usize::MAX || chain.len() > reach.came.len() {
                break;
            }
            chain.push(q);
        }
        chain.reverse();
        let entry = reach.entries.get(*reach.entry.get(chain[0])?)?;
        Some(line_of(&self.graph.voronoi, &entry.prefix, &chain, c.at))
    }

    /// The description's route segments, turns and stop, their relata looked up.
    fn steps(&self, d: &Description) -> Result<Vec<Step>, DescriptionError> {
        let mut steps = Vec::new();
        let mut pending: Vec<Rel> = Vec::new();
        let flush = |pending: &mut Vec<Rel>, steps: &mut Vec<Step>, phrase: usize| {
            if !pending.is_empty() {
                let controllers = std::mem::take(pending);
                let kind = StepKind::Move {
                    controllers,
                    router: None,
                };
                steps.push(Step { kind, phrase });
            }
        };
        for (k, phrase) in d.phrases.iter().enumerate() {
            for e in &phrase.elements {
                match e {
                    Element::Controller(r) => pending.push(self.resolve(r, &phrase.text)?),
                    Element::Router(r) => {
                        let router = Some(self.resolve(r, &phrase.text)?);
                        let controllers = std::mem::take(&mut pending);
                        let kind = StepKind::Move {
                            controllers,
                            router,
                        };
                        steps.push(Step { kind, phrase: k });
                    }
                    Element::Turn(dir) => {
                        flush(&mut pending, &mut steps, k);
                        steps.push(Step {
                            kind: StepKind::Turn(dir.beta),
                            phrase: k,
                        });
                    }
                    Element::Stop => {
                        flush(&mut pending, &mut steps, k);
                        steps.push(Step {
                            kind: StepKind::Stop,
                            phrase: k,
                        });
                        return Ok(steps);
                    }
                }
            }
        }
        flush(&mut pending, &mut steps, d.phrases.len().saturating_sub(1));
        Ok(steps)
    }

    fn resolve(&self, r: &Relation, phrase: &str) -> Result<Rel, DescriptionError> {
        let look = |w: &str| Lookup::of(self.graph, w, phrase);
        let kind = |w: &str, wanted: &'static str| DescriptionError::WrongKind {
            phrase: phrase.into(),
            name: w.into(),
            wanted,
        };
        Ok(match r {
            Relation::Until {
                index,
                feature,
                side,
            } => Rel::Until {
                index: *index,
                feature: *feature,
                side: *side,
            },
            Relation::Through(w) => Rel::Through(
                look(w)?
                    .doors(self.graph)
                    .ok_or_else(|| kind(w, "a door"))?,
            ),
            Relation::OutOf(w) => Rel::OutOf(match look(w)? {
                Lookup::AnyRoom => None,
                l => Some(
                    l.regions(self.graph)
                        .ok_or_else(|| kind(w, "a room or region"))?,
                ),
            }),
            Relation::Along(w) => Rel::Along(
                look(w)?
                    .regions(self.graph)
                    .ok_or_else(|| kind(w, "a corridor or region"))?,
            ),
            Relation::After(w) => Rel::After(look(w)?.positions(self.graph)),
            Relation::Pass(w, side) => Rel::Pass(look(w)?.positions(self.graph), *side),
            Relation::Between(x, y) => Rel::Between(
                look(x)?.positions(self.graph),
                look(y)?.positions(self.graph),
            ),
            Relation::To(w) => Rel::To(look(w)?.candidates(self.graph)),
            Relation::Direction(dir, w) => Rel::Direction(*dir, look(w)?.candidates(self.graph)),
            Relation::Distance(m) => Rel::Distance(*m),
        })
    }
}

/// A landmark's words looked up on the floor plan: a name, else a class.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lookup {
    Place(usize),
    Region(usize),
    Door(usize),
    AnyDoor,
    AnyRoom,
    AnyCorridor,
}

impl Lookup {
    fn of(g: &RouteGraph, words: &str, phrase: &str) -> Result<Self, DescriptionError> {
        let a = &g.annotations;
        let bare = ["my ", "your "].iter().find_map(|p| words.strip_prefix(p));
        let same = |name: &str| {
            let is = |w: &str| {
                name.eq_ignore_ascii_case(w) || name.eq_ignore_ascii_case(w.trim_end_matches('s'))
            };
            is(words) || bare.is_some_and(is)
        };
        if let Some(i) = a.places.iter().position(|p| same(&p.name)) {
            return Ok(Lookup::Place(i));
        }
        if let Some(i) = a.regions.iter().position(|r| same(&r.name)) {
            return Ok(Lookup::Region(i));
        }
        if let Some(i) = a.doors.iter().position(|d| same(&d.name)) {
            return Ok(Lookup::Door(i));
        }
        match words.rsplit(' ').next().unwrap_or("") {
            "door" | "doors" | "doorway" => Ok(Lookup::AnyDoor),
            "room" | "office" => Ok(Lookup::AnyRoom),
            "corridor" | "hallway" | "hall" | "passage" => Ok(Lookup::AnyCorridor),
            _ => Err(DescriptionError::UnknownPlace {
                phrase: phrase.into(),
                name: words.into(),
            }),
        }
    }

    fn doors(self, g: &RouteGraph) -> Option<Vec<usize>> {
        match self {
            Lookup::Door(i) => Some(vec![i]),
            Lookup::AnyDoor => Some((0..g.annotations.doors.len()).collect()),
            _ => None,
        }
    }

    fn regions(self, g: &RouteGraph) -> Option<Vec<usize>> {
        let of_kind = |k: RegionKind| {
            let r = &g.annotations.regions;
            (0..r.len()).filter(|&i| r[i].kind == k).collect()
        };
        match self {
            Lookup::Region(i) => Some(vec![i]),
            Lookup::AnyRoom => Some(of_kind(RegionKind::Room)),
            Lookup::AnyCorridor => Some(of_kind(RegionKind::Region)),
            _ => None,
        }
    }

    fn positions(self, g: &RouteGraph) -> Vec<[f64; 2]> {
        let a = &g.annotations;
        match self {
            Lookup::Place(i) => vec![a.places[i].at],
            Lookup::Door(i) => vec![a.doors[i].at],
            Lookup::AnyDoor => a.doors.iter().map(|d| d.at).collect(),
            _ => self
                .regions(g)
                .unwrap_or_default()
                .iter()
                .map(|&i| g.topological[i].centre)
                .collect(),
        }
    }

    fn candidates(self, g: &RouteGraph) -> Vec<Candidate> {
        let v = &g.voronoi;
        let at_place = |p: usize| Candidate {
            place: p,
            at: xy(v, p),
            heading: None,
        };
        let nearest = |at: [f64; 2]| v.nearest_place(at).map(at_place);
        let a = &g.annotations;
        match self {
            Lookup::Place(i) => vec![Candidate {
                place: g.joined[i],
                at: a.places[i].at,
                heading: a.places[i].heading_deg.map(f64::to_radians),
            }],
            Lookup::Door(i) => nearest(a.doors[i].at).into_iter().collect(),
            Lookup::AnyDoor => a.doors.iter().filter_map(|d| nearest(d.at)).collect(),
            _ => {
                let regions = self.regions(g).unwrap_or_default();
                regions
                    .iter()
                    .flat_map(|&r| g.topological[r].voronoi.iter().map(|&p| at_place(p)))
                    .collect()
            }
        }
    }
}

fn leaf(node: Node, s: &mut Search) {
    if s.best.as_ref().is_none_or(|b| node.score > b.score) {
        s.best = Some(node);
    }
}

/// The error for a search that found no leaf: the first phrase no node passed.
fn no_match(d: &Description, steps: &[Step], passed: &[bool]) -> DescriptionError {
    let k = passed.iter().position(|p| !p).unwrap_or(0);
    let phrase = steps.get(k).map_or(0, |s| s.phrase);
    let text = |p: &super::Phrase| p.text.trim().to_string();
    DescriptionError::NoMatch {
        phrase: d.phrases.get(phrase).map(text).unwrap_or_default(),
        after: d.phrases[..phrase]
            .iter()
            .map(text)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Every place's branches: its route segments' directions and whether each leads through a
/// door; spurs left out.
fn branches(graph: &RouteGraph) -> Vec<Vec<Branch>> {
    let g = &graph.voronoi;
    let mut out = vec![Vec::new(); g.places.len()];
    for (k, s) in g.segments.iter().enumerate() {
        let mut line = g
            .paths
            .get(k)
            .filter(|p| p.len() >= 2)
            .cloned()
            .unwrap_or_else(|| vec![xy(g, s.from), xy(g, s.to)]);
        for (from, to) in [(s.from, s.to), (s.to, s.from)] {
            if from == s.to {
                line.reverse();
            }
            let spur =
                s.length < SPUR_M && (g.places[to].degree <= 1 || g.places[from].degree <= 1);
            if spur || from == to {
                continue;
            }
            let ahead = point_along(&line, BRANCH_CHORD_M);
            let dir = (ahead[1] - line[0][1]).atan2(ahead[0] - line[0][0]);
            let look = prefix(&line, BRANCH_LOOK_M);
            let door = graph
                .annotations
                .doors
                .iter()
                .any(|d| look.iter().any(|&p| dist(p, d.at) <= BRANCH_DOOR_M));
            out[from].push(Branch { to, dir, door });
        }
    }
    out
}

/// The line from `here` through the places of `chain` along their segments to `at`.
fn line_of(g: &GlobalVoronoi, prefix: &[[f64; 2]], chain: &[usize], at: [f64; 2]) -> RouteLine {
    let mut r = RouteLine {
        points: prefix.to_vec(),
        places: Vec::new(),
    };
    let push = |r: &mut RouteLine, p: [f64; 2]| {
        if r.points.last().is_none_or(|&q| dist(p, q) > 1e-6) {
            r.points.push(p);
        }
    };
    for (k, &p) in chain.iter().enumerate() {
        match k {
            0 => push(&mut r, xy(g, p)),
            _ => {
                let line = g
                    .path_between(chain[k - 1], p)
                    .unwrap_or_else(|| vec![xy(g, chain[k - 1]), xy(g, p)]);
                line.into_iter().skip(1).for_each(|q| push(&mut r, q));
                push(&mut r, xy(g, p));
            }
        }
        r.places.push((p, r.points.len() - 1));
    }
    push(&mut r, at);
    r
}

/// Whether `p` lies within `margin` of the polyline's bounding box (a cheap test before
/// sampling the line against a door).
fn near_line(line: &[[f64; 2]], p: [f64; 2], margin: f64) -> bool {
    let (lo, hi) = line.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), q| {
            (
                [lo[0].min(q[0]), lo[1].min(q[1])],
                [hi[0].max(q[0]), hi[1].max(q[1])],
            )
        },
    );
    p[0] >= lo[0] - margin
        && p[0] <= hi[0] + margin
        && p[1] >= lo[1] - margin
        && p[1] <= hi[1] + margin
}

/// How straight a route segment runs (A.3 §IV: "along a route segment without directional
/// changes"; following a corridor may bend): the least 4-clock *front* score of its turns at
/// the places it passes.
fn straight(route: &RouteLine) -> f64 {
    let line = &route.points;
    let inner = route
        .places
        .iter()
        .filter(|&&(_, i)| i > 0 && i + 1 < line.len());
    inner.fold(1.0, |m: f64, &(_, i)| {
        let back = arrival(&line[..=i], 0.0);
        let on = point_along(&line[i..], CHORD_M);
        let out = (on[1] - line[i][1]).atan2(on[0] - line[i][0]);
        m.min(NatLangDir::FRONT.at(Granularity::Clock4).score(out - back))
    })
}

/// The point `d` along a polyline (its end if shorter).
fn point_along(line: &[[f64; 2]], d: f64) -> [f64; 2] {
    let mut left = d;
    for w in line.windows(2) {
        let l = dist(w[0], w[1]);
        if l >= left && l > 0.0 {
            let t = left / l;
            return [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
        }
        left -= l;
    }
    line.last().copied().unwrap_or([0.0, 0.0])
}

/// The polyline's first `d` metres.
fn prefix(line: &[[f64; 2]], d: f64) -> Vec<[f64; 2]> {
    let along = cumulative(line);
    line.iter()
        .zip(along)
        .take_while(|(_, a)| *a <= d)
        .map(|(p, _)| *p)
        .collect()
}

/// The heading a polyline arrives with: the chord over its last [`CHORD_M`] (or `otherwise`
/// if it has no length).
fn arrival(line: &[[f64; 2]], otherwise: f64) -> f64 {
    let Some(&end) = line.last() else {
        return otherwise;
    };
    let mut back: Vec<[f64; 2]> = line.to_vec();
    back.reverse();
    let from = point_along(&back, CHORD_M);
    match dist(from, end) > 1e-6 {
        true => (end[1] - from[1]).atan2(end[0] - from[0]),
        false => otherwise,
    }
}

fn cumulative(line: &[[f64; 2]]) -> Vec<f64> {
    let mut s = 0.0;
    let mut out = Vec::with_capacity(line.len());
    for (i, p) in line.iter().enumerate() {
        if i > 0 {
            s += dist(line[i - 1], *p);
        }
        out.push(s);
    }
    out
}

/// A door on a side of the pose (the 4-clock left or right); any side scores 1.
fn door_side(pose: [f64; 3], door: [f64; 2], side: Side) -> f64 {
    match side {
        Some(left) => {
            relations::nat_lang_dir(pose, door, NatLangDir::side(left).at(Granularity::Clock4))
        }
        None => 1.0,
    }
}

fn wrap(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    (a + pi).rem_euclid(2.0 * pi) - pi
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Cost(f64, usize);
impl Eq for Cost {}
impl PartialOrd for Cost {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cost {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
