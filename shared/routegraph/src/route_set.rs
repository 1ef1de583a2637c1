//! The navigable route set (thesis Alg. 1, §3.1.1, A.7 eq. 4): the routes the local Voronoi
//! graph offers from where the chair stands, each named by an ICAO word that stays with the
//! same physical route from frame to frame.
//!
//! Alg. 1 joins the chair's place to the Voronoi places within `maxDist2RouteStart` by
//! temporary route segments, searches a route to every place and keeps those whose target no
//! other route passes (P′ of A.7 eq. 4). One Dijkstra search from the chair gives the same
//! shortest routes as the thesis's A* to each place. Two things the thesis leaves open: a
//! temporary segment must be clear (a straight line through a wall joins nothing), and where no
//! place is that near, the nearest one a clear line reaches is joined instead.
//!
//! Names (§3.1.1): a route keeps the name of the route of a frame before whose target is
//! within `same_target_m` of its own — of where it was, or of where it would be had it moved
//! with the chair, as a target at the grid's edge does; a vanished route's name is remembered
//! for `remember_s` so that a route out of view for a while comes back under its name; a new
//! route takes the next word not in use, round the alphabet, so a word just freed is not
//! reused at once.

use rolland_messages::{
    Name, RouteOption, RouteSet, VoronoiGraph, MAX_GRAPH_EDGES, MAX_GRAPH_NODES, MAX_ROUTES,
    MAX_ROUTE_POINTS,
};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The ICAO spelling alphabet.
pub const ICAO: [&str; 26] = [
    "alfa", "bravo", "charlie", "delta", "echo", "foxtrot", "golf", "hotel", "india", "juliett",
    "kilo", "lima", "mike", "november", "oscar", "papa", "quebec", "romeo", "sierra", "tango",
    "uniform", "victor", "whiskey", "x-ray", "yankee", "zulu",
];

/// `[processes.routegraph.params.routes]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteSetParams {
    /// Alg. 1's maxDist2RouteStart: places this near the chair are joined to it, m.
    pub max_dist_to_route_start_m: f64,
    /// A route whose target is within this of a route's before is that route, m.
    pub same_target_m: f64,
    /// Shorter routes are not offered (a place under the chair is no destination), m.
    pub min_length_m: f64,
    /// How long the name of a vanished route is kept for it, s.
    pub remember_s: f64,
}

impl Default for RouteSetParams {
    fn default() -> Self {
        Self {
            max_dist_to_route_start_m: 1.5,
            same_target_m: 1.0,
            min_length_m: 1.0,
            remember_s: 5.0,
        }
    }
}

impl RouteSetParams {
    /// Every field finite and in its range, the field named in `section` if not.
    pub fn validate(&self, section: &str) -> Result<(), String> {
        let fields = [
            (
                "max_dist_to_route_start_m",
                self.max_dist_to_route_start_m,
                0.1,
                5.0,
            ),
            ("same_target_m", self.same_target_m, 0.05, 3.0),
            ("min_length_m", self.min_length_m, 0.0, 5.0),
            ("remember_s", self.remember_s, 0.0, 60.0),
        ];
        for (name, v, lo, hi) in fields {
            if !(lo..=hi).contains(&v) {
                return Err(format!("{section}.{name} = {v}: must be in {lo}..={hi}"));
            }
        }
        Ok(())
    }
}

/// A name given to a route, and where its target was when last offered.
#[derive(Debug, Clone, Copy)]
struct Named {
    word: usize,
    target: [f64; 2],
    /// Where the chair was then.
    ego: [f64; 2],
    seen_ns: u64,
    offered: bool,
}

/// One route found this frame, before naming.
#[derive(Debug, Clone, Copy)]
struct Found {
    /// The target place (graph index).
    place: usize,
    length: f64,
}

/// Computes route sets frame after frame, keeping the names (allocation-free once warm).
pub struct RouteSetBuilder {
    params: RouteSetParams,
    /// Adjacency (CSR) of the graph plus the chair's place, index `n`.
    start: Vec<usize>,
    adjacent: Vec<(usize, f64)>,
    dist: Vec<f64>,
    previous: Vec<usize>,
    interior: Vec<bool>,
    heap: BinaryHeap<Open>,
    found: Vec<Found>,
    pairs: Vec<(f64, usize, usize)>,
    word_of: Vec<Option<usize>>,
    /// Per `found`: its name was offered the frame before.
    kept: Vec<bool>,
    /// Scratch of the adjacency's fill.
    fill: Vec<usize>,
    named: Vec<Named>,
    next_word: usize,
}

const NONE: usize = usize::MAX;

impl RouteSetBuilder {
    /// Every buffer at the size the largest graph message needs: no allocation after this.
    pub fn new(params: RouteSetParams) -> Self {
        let (places, links) = (MAX_GRAPH_NODES + 2, 2 * (MAX_GRAPH_EDGES + MAX_GRAPH_NODES));
        Self {
            params,
            start: Vec::with_capacity(places),
            adjacent: Vec::with_capacity(links),
            dist: Vec::with_capacity(places),
            previous: Vec::with_capacity(places),
            interior: Vec::with_capacity(places),
            heap: BinaryHeap::with_capacity(links + 1),
            found: Vec::with_capacity(places),
            pairs: Vec::with_capacity(places * ICAO.len()),
            word_of: Vec::with_capacity(places),
            kept: Vec::with_capacity(places),
            fill: Vec::with_capacity(places),
            named: Vec::with_capacity(ICAO.len()),
            next_word: 0,
        }
    }

    pub fn params(&self) -> &RouteSetParams {
        &self.params
    }

    /// The route set of `graph` from the chair at `ego` (x, y, heading; the graph's frame) at
    /// `now_ns` into `out` (its header left alone). `clear(a, b)`: whether the straight line
    /// from a to b is free for the chair.
    pub fn build(
        &mut self,
        graph: &VoronoiGraph,
        ego: [f64; 3],
        now_ns: u64,
        clear: impl Fn([f64; 2], [f64; 2]) -> bool,
        out: &mut RouteSet,
    ) {
        let n = (graph.node_count as usize).min(graph.nodes.len());
        self.adjacency(graph, n, [ego[0], ego[1]], &clear);
        self.search(n);
        self.collect(n);
        self.name(graph, [ego[0], ego[1]], now_ns);
        self.write(graph, n, [ego[0], ego[1]], out);
    }

    /// Graph's edges both ways, and the chair's temporary segments (Alg. 1 lines 4–10).
    fn adjacency(
        &mut self,
        graph: &VoronoiGraph,
        n: usize,
        ego: [f64; 2],
        clear: &impl Fn([f64; 2], [f64; 2]) -> bool,
    ) {
        let place = |i: usize| [graph.nodes[i].x as f64, graph.nodes[i].y as f64];
        let edges = &graph.edges[..(graph.edge_count as usize).min(graph.edges.len())];
        let edges = edges
            .iter()
            .filter(|e| (e.from as usize) < n && (e.to as usize) < n);
        self.start.clear();
        self.start.resize(n + 2, 0);
        let mut count = |i: usize| self.start[i + 1] += 1;
        for e in edges.clone() {
            count(e.from as usize);
            count(e.to as usize);
        }
        // The chair's place joins what is near, or else the nearest reachable place.
        let near = |i: usize| dist(place(i), ego) < self.params.max_dist_to_route_start_m;
        let mut joined = (0..n).filter(|&i| near(i) && clear(ego, place(i))).count();
        let nearest = match joined {
            0 => (0..n)
                .filter(|&i| clear(ego, place(i)))
                .min_by(|&a, &b| dist(place(a), ego).total_cmp(&dist(place(b), ego))),
            _ => None,
        };
        // And the two ends of the edge the chair is on (a long corridor's segment has its
        // places far behind and far ahead): its routes set off both ways from the chair.
        let on = edge_beside(graph, n, ego)
            .filter(|&(a, b)| clear(ego, place(a)) && clear(ego, place(b)));
        let on_edge = |i: usize| on.is_some_and(|(a, b)| i == a || i == b);
        let is_joined =
            |i: usize| Some(i) == nearest || (near(i) && clear(ego, place(i))) || on_edge(i);
        joined = (0..n).filter(|&i| is_joined(i)).count();
        for i in (0..n).filter(|&i| is_joined(i)) {
            self.start[i + 1] += 1;
        }
        self.start[n + 1] += joined;
        for i in 1..self.start.len() {
            self.start[i] += self.start[i - 1];
        }
        self.adjacent.clear();
        self.adjacent.resize(self.start[n + 1], (0, 0.0));
        self.fill.clear();
        self.fill.extend_from_slice(&self.start);
        let mut put = |a: usize, b: usize, len: f64| {
            self.adjacent[self.fill[a]] = (b, len);
            self.fill[a] += 1;
        };
        for e in edges {
            let (a, b) = (e.from as usize, e.to as usize);
            let len = (e.length as f64).max(dist(place(a), place(b)));
            put(a, b, len);
            put(b, a, len);
        }
        for i in (0..n).filter(|&i| is_joined(i)) {
            let len = dist(place(i), ego);
            put(i, n, len);
            put(n, i, len);
        }
    }

    /// Shortest routes from the chair's place (index `n`) to every place.
    fn search(&mut self, n: usize) {
        self.dist.clear();
        self.dist.resize(n + 1, f64::INFINITY);
        self.previous.clear();
        self.previous.resize(n + 1, NONE);
        self.heap.clear();
        self.dist[n] = 0.0;
        self.heap.push(Open(0.0, n));
        while let Some(Open(d, i)) = self.heap.pop() {
            if d > self.dist[i] {
                continue;
            }
            for &(j, len) in &self.adjacent[self.start[i]..self.start[i + 1]] {
                if d + len < self.dist[j] {
                    self.dist[j] = d + len;
                    self.previous[j] = i;
                    self.heap.push(Open(d + len, j));
                }
            }
        }
    }

    /// The routes whose target no other route passes (A.7 eq. 4), long enough to offer.
    fn collect(&mut self, n: usize) {
        self.interior.clear();
        self.interior.resize(n + 1, false);
        for i in 0..n {
            let mut p = self.previous[i];
            while p != NONE && p != n {
                self.interior[p] = true;
                p = self.previous[p];
            }
        }
        self.found.clear();
        let min = self.params.min_length_m;
        for i in 0..n {
            let reached = self.dist[i].is_finite() && self.previous[i] != NONE;
            if reached && !self.interior[i] && self.dist[i] >= min {
                self.found.push(Found {
                    place: i,
                    length: self.dist[i],
                });
            }
        }
        // The longest first: beyond the alphabet, they are the ones named.
        self.found.sort_by(|a, b| b.length.total_cmp(&a.length));
    }

    /// Names for this frame's routes (`word_of`, per `found`), memory updated.
    fn name(&mut self, graph: &VoronoiGraph, ego: [f64; 2], now_ns: u64) {
        let target = |f: &Found| [graph.nodes[f.place].x as f64, graph.nodes[f.place].y as f64];
        let remember_ns = (self.params.remember_s * 1e9) as u64;
        self.named
            .retain(|m| now_ns.saturating_sub(m.seen_ns) <= remember_ns);
        self.pairs.clear();
        for (r, f) in self.found.iter().enumerate() {
            for (k, m) in self.named.iter().enumerate() {
                // Where it was, or where it is had it moved with the chair (a target at the
                // grid's edge does).
                let moved = [
                    m.target[0] + ego[0] - m.ego[0],
                    m.target[1] + ego[1] - m.ego[1],
                ];
                let d = dist(target(f), m.target).min(dist(target(f), moved));
                if d <= self.params.same_target_m {
                    // Offered last frame before remembered, then the nearest.
                    self.pairs
                        .push((d + if m.offered { 0.0 } else { 1e3 }, r, k));
                }
            }
        }
        self.pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.word_of.clear();
        self.word_of.resize(self.found.len(), None);
        self.kept.clear();
        self.kept.resize(self.found.len(), false);
        let mut taken = [false; ICAO.len()];
        for m in self.named.iter_mut() {
            m.offered = false;
        }
        for &(score, r, k) in &self.pairs {
            if self.word_of[r].is_none() && !taken[k] {
                self.word_of[r] = Some(self.named[k].word);
                self.kept[r] = score < 1e3;
                taken[k] = true;
                self.named[k].target = target(&self.found[r]);
                self.named[k].ego = ego;
                self.named[k].seen_ns = now_ns;
                self.named[k].offered = true;
            }
        }
        for r in 0..self.found.len() {
            if self.word_of[r].is_some() {
                continue;
            }
            let Some(word) = self.fresh_word() else {
                break;
            };
            self.word_of[r] = Some(word);
            self.named.push(Named {
                word,
                target: target(&self.found[r]),
                ego,
                seen_ns: now_ns,
                offered: true,
            });
        }
    }

    /// The next word round the alphabet not held by a route or a memory; with all 26 held,
    /// the memory seen longest ago gives its word up; `None` if every word is offered.
    fn fresh_word(&mut self) -> Option<usize> {
        for k in 0..ICAO.len() {
            let w = (self.next_word + k) % ICAO.len();
            if !self.named.iter().any(|m| m.word == w) {
                self.next_word = (w + 1) % ICAO.len();
                return Some(w);
            }
        }
        let oldest = (0..self.named.len())
            .filter(|&k| !self.named[k].offered)
            .min_by_key(|&k| self.named[k].seen_ns)?;
        Some(self.named.swap_remove(oldest).word)
    }

    /// The named routes into the message: those offered the frame before first (a set
    /// beyond the message's size must not swap them out), then the longest.
    fn write(&mut self, graph: &VoronoiGraph, n: usize, ego: [f64; 2], out: &mut RouteSet) {
        let place = |i: usize| [graph.nodes[i].x as f64, graph.nodes[i].y as f64];
        let mut order: [usize; ICAO.len()] = [0; ICAO.len()];
        let mut count = 0;
        for r in (0..self.found.len()).filter(|&r| self.word_of[r].is_some()) {
            order[count] = r;
            count += 1;
        }
        order[..count].sort_by(|&a, &b| {
            let (fa, fb) = (&self.found[a], &self.found[b]);
            (self.kept[b], fb.length)
                .partial_cmp(&(self.kept[a], fa.length))
                .unwrap_or(Ordering::Equal)
        });
        // Named but not shown: not offered, so not preferred next frame.
        for &r in order[..count].iter().skip(MAX_ROUTES) {
            let word = self.word_of[r];
            for m in self.named.iter_mut().filter(|m| Some(m.word) == word) {
                m.offered = false;
            }
        }
        out.count = 0;
        for &r in order[..count].iter().take(MAX_ROUTES) {
            let (f, word) = (self.found[r], self.word_of[r].unwrap_or_default());
            let o = &mut out.routes[out.count as usize];
            *o = RouteOption {
                name: Name::new(ICAO[word]),
                length: f.length,
                ..RouteOption::default()
            };
            // Points target first (walking the search's predecessors), then reversed.
            let mut k = 0;
            let mut p = f.place;
            while p != NONE && k < MAX_ROUTE_POINTS - 1 {
                let at = if p == n { ego } else { place(p) };
                o.points[k] = [at[0] as f32, at[1] as f32];
                k += 1;
                if p == n {
                    break;
                }
                p = self.previous[p];
            }
            if p != n {
                o.points[k] = [ego[0] as f32, ego[1] as f32];
                k += 1;
            }
            o.points[..k].reverse();
            o.point_count = k as u32;
            o.frontier = graph.nodes[f.place].frontier;
            let (a, b) = (o.points[k - 2], o.points[k - 1]);
            let heading = ((b[1] - a[1]) as f64).atan2((b[0] - a[0]) as f64);
            let t = place(f.place);
            o.target = rolland_messages::Pose2::new(t[0], t[1], heading);
            o.goal = goal_along(o);
            out.count += 1;
        }
    }
}

/// A route ending at the grid's edge (a frontier) is driven to this much before it: the chair
/// must fit on the grid at its goal, m.
pub const FRONTIER_BACK_M: f64 = 1.0;

/// Where to drive for `route`, as its set says (`RouteOption::goal`).
pub fn goal_of(route: &RouteOption) -> rolland_messages::Pose2 {
    route.goal
}

/// Where to drive for a route by its points: its target, or, for a route to the grid's edge,
/// the point [`FRONTIER_BACK_M`] before it along the route (heading along the last segment).
pub fn goal_along(route: &RouteOption) -> rolland_messages::Pose2 {
    let k = (route.point_count as usize).min(MAX_ROUTE_POINTS);
    if route.frontier == 0 || k < 2 {
        return route.target;
    }
    let (mut k, mut left) = (k, FRONTIER_BACK_M);
    let p = &route.points;
    let mut end = p[k - 1];
    while k >= 2 {
        let a = p[k - 2];
        let leg = ((end[0] - a[0]) as f64).hypot((end[1] - a[1]) as f64);
        if leg > left || k == 2 {
            let f = (left / leg.max(1e-9)).min(1.0) as f32;
            end = [end[0] - f * (end[0] - a[0]), end[1] - f * (end[1] - a[1])];
            break;
        }
        left -= leg;
        k -= 1;
        end = a;
    }
    rolland_messages::Pose2::new(end[0] as f64, end[1] as f64, route.target.theta)
}

/// How near the middle of an edge the chair must be to stand on it, m.
const ON_EDGE_M: f64 = 0.6;

/// The ends of the graph's edge nearest the chair, if it passes within `ON_EDGE_M`.
fn edge_beside(graph: &VoronoiGraph, n: usize, ego: [f64; 2]) -> Option<(usize, usize)> {
    let place = |i: usize| [graph.nodes[i].x as f64, graph.nodes[i].y as f64];
    let edges = &graph.edges[..(graph.edge_count as usize).min(graph.edges.len())];
    edges
        .iter()
        .map(|e| (e.from as usize, e.to as usize))
        .filter(|&(a, b)| a < n && b < n)
        .map(|(a, b)| ((a, b), segment_distance(ego, place(a), place(b))))
        .filter(|&(_, d)| d < ON_EDGE_M)
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(e, _)| e)
}

/// The distance of `p` from the segment `a`–`b`.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = match len2 > 1e-12 {
        true => (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0),
        false => 0.0,
    };
    dist(p, [a[0] + t * dx, a[1] + t * dy])
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A place to expand, nearest first.
#[derive(PartialEq)]
struct Open(f64, usize);

impl Eq for Open {}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
    }
}

#[cfg(test)]
mod tests;
