//! The global route graph (thesis eq. 2.1–2.8): the Voronoi layer of the floor plan, the
//! topological layer of its annotated rooms and regions, the transitions between the two, and
//! the annotated places joined to the Voronoi layer — queried by name.

use crate::annotation::{Annotations, NamedPlace, RegionKind};
use crate::global::GlobalVoronoi;
use crate::voronoi::VoronoiParams;
use rolland_world::OccupancyMap;
use std::collections::BinaryHeap;

/// A place is joined to the Voronoi place nearest it that a straight line with this
/// clearance reaches (half the chair's width and a little), m.
pub const JOIN_CLEARANCE_M: f64 = 0.35;

/// A room or region of the topological layer.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TopologicalPlace {
    pub name: String,
    pub kind: RegionKind,
    /// The centre of its Voronoi places (the thesis: of their convex hull), m.
    pub centre: [f64; 2],
    /// Its Voronoi places (the transitions of eq. 2.8).
    pub voronoi: Vec<usize>,
}

/// As written to a file (`to_json`) and read back (`from_json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RouteGraph {
    pub voronoi: GlobalVoronoi,
    pub annotations: Annotations,
    pub topological: Vec<TopologicalPlace>,
    /// Pairs of topological places a Voronoi route segment joins.
    pub topological_segments: Vec<[usize; 2]>,
    /// Per annotated place, the Voronoi place it is joined to.
    pub joined: Vec<usize>,
}

/// Why the route graph could not be built, or a route not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// No annotated place or region has this name.
    #[error("no place named `{0}`")]
    UnknownPlace(String),
    /// The place is on the map but no clear line reaches the Voronoi layer from it.
    #[error(
        "`{0}` is not joined to the route graph (no clear line of {JOIN_CLEARANCE_M} m to it)"
    )]
    NotJoined(String),
    /// The start position is not joined to the route graph.
    #[error("the start ({0:.2}, {1:.2}) is not joined to the route graph")]
    StartNotJoined(f64, f64),
    /// No route segments lead from the start to the place.
    #[error("`{0}` cannot be reached from ({1:.2}, {2:.2})")]
    Unreachable(String, f64, f64),
}

/// Why a place could not be named on the spot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NamingError {
    /// The name is empty, too long, or already names a place, room, region or door.
    #[error("{0}")]
    Name(String),
    /// The chair stands where no clear line reaches the route graph (or off the free floor).
    #[error("`{0}` cannot be joined to the route graph from here")]
    NotJoined(String),
}

/// A route: the positions to pass, start to goal, and its length along them.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub waypoints: Vec<[f64; 2]>,
    /// The Voronoi places passed, in order.
    pub places: Vec<usize>,
    /// Per leg `waypoints[i] → waypoints[i + 1]`: the route segment (pair of Voronoi places,
    /// lower first) it lies on; `None` on the straight lines joining start and goal.
    pub legs: Vec<Option<[usize; 2]>>,
    pub length_m: f64,
    /// The heading to arrive with, if the place asks for one, rad.
    pub heading: Option<f64>,
}

impl RouteGraph {
    /// The route graph of `map` with its `annotations`; every annotated place must be joined.
    pub fn build(
        map: &OccupancyMap,
        annotations: Annotations,
        params: &VoronoiParams,
    ) -> Result<Self, RouteError> {
        let mut voronoi = GlobalVoronoi::of_map(map, params);
        let mut joined = Vec::with_capacity(annotations.places.len());
        for p in &annotations.places {
            let j = split_at_nearest(&mut voronoi, map, p.at)
                .or_else(|| join(&voronoi, map, p.at))
                .ok_or_else(|| RouteError::NotJoined(p.name.clone()))?;
            joined.push(j);
        }
        let topological = annotations
            .regions
            .iter()
            .map(|r| {
                let members: Vec<usize> = (0..voronoi.places.len())
                    .filter(|&i| crate::annotation::inside(&r.polygon, xy(&voronoi, i)))
                    .collect();
                let n = members.len().max(1) as f64;
                let sum = members.iter().fold([0.0, 0.0], |s, &i| {
                    let p = xy(&voronoi, i);
                    [s[0] + p[0], s[1] + p[1]]
                });
                TopologicalPlace {
                    name: r.name.clone(),
                    kind: r.kind,
                    centre: [sum[0] / n, sum[1] / n],
                    voronoi: members,
                }
            })
            .collect::<Vec<_>>();
        let region_of: Vec<Option<usize>> = (0..voronoi.places.len())
            .map(|i| topological.iter().position(|t| t.voronoi.contains(&i)))
            .collect();
        let mut topological_segments = Vec::new();
        for s in &voronoi.segments {
            if let (Some(a), Some(b)) = (region_of[s.from], region_of[s.to]) {
                let pair = [a.min(b), a.max(b)];
                if a != b && !topological_segments.contains(&pair) {
                    topological_segments.push(pair);
                }
            }
        }
        Ok(RouteGraph {
            voronoi,
            annotations,
            topological,
            topological_segments,
            joined,
        })
    }

    /// Names a place on the spot (A.1 §8's annotation): `place` joins the graph as the
    /// annotation file's places do, and its region (if any) gains the Voronoi place it is
    /// joined to. Refused, the graph unchanged: a name already given, or a place no clear
    /// line joins.
    pub fn add_place(&mut self, map: &OccupancyMap, place: NamedPlace) -> Result<(), NamingError> {
        let mut named = self.annotations.clone();
        named.places.push(place.clone());
        named.check().map_err(|(_, why)| NamingError::Name(why))?;
        let [x, y] = place.at;
        if map.is_occupied(x, y) || map.distance_at(x, y) <= 0.0 {
            return Err(NamingError::NotJoined(place.name));
        }
        let before = self.voronoi.places.len();
        let j = split_at_nearest(&mut self.voronoi, map, place.at)
            .or_else(|| join(&self.voronoi, map, place.at))
            .ok_or_else(|| NamingError::NotJoined(place.name.clone()))?;
        if j >= before {
            let at = xy(&self.voronoi, j);
            let regions = self.topological.iter_mut();
            let mut holding = regions.zip(&self.annotations.regions);
            if let Some((t, _)) = holding.find(|(_, r)| crate::annotation::inside(&r.polygon, at)) {
                t.voronoi.push(j);
            }
        }
        self.annotations = named;
        self.joined.push(j);
        Ok(())
    }

    /// The graph as JSON, to be read back with [`RouteGraph::from_json`].
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// A graph written by [`RouteGraph::to_json`]; `path` names the file in the error.
    pub fn from_json(
        text: &str,
        path: &std::path::Path,
    ) -> Result<Self, rolland_chair::ConfigError> {
        let g: RouteGraph =
            serde_json::from_str(text).map_err(|e| rolland_chair::ConfigError::Parse {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        let n = g.voronoi.places.len();
        let bad_segment = g
            .voronoi
            .segments
            .iter()
            .position(|s| s.from >= n || s.to >= n);
        let bad_join =
            g.joined.iter().any(|&j| j >= n) || g.joined.len() != g.annotations.places.len();
        if bad_segment.is_some() || bad_join {
            return Err(rolland_chair::ConfigError::Invalid {
                path: path.display().to_string(),
                field: if bad_join {
                    "joined"
                } else {
                    "voronoi.segments"
                }
                .into(),
                message: "refers to a place the graph does not have".into(),
            });
        }
        Ok(g)
    }

    /// The route from `from` (m, on the map) to the place or region named `to`.
    pub fn route(&self, map: &OccupancyMap, from: [f64; 2], to: &str) -> Result<Route, RouteError> {
        self.route_avoiding(map, from, to, &[])
    }

    /// As [`RouteGraph::route`], not along the route segments between the pairs of Voronoi
    /// places in `blocked` (found blocked on the way).
    pub fn route_avoiding(
        &self,
        map: &OccupancyMap,
        from: [f64; 2],
        to: &str,
        blocked: &[[usize; 2]],
    ) -> Result<Route, RouteError> {
        let (target, at, heading) = self.target(to)?;
        self.route_to_point(map, from, (target, at, heading), blocked)
            .map_err(|e| match e {
                RouteError::Unreachable(_, x, y) => RouteError::Unreachable(to.to_string(), x, y),
                e => e,
            })
    }

    /// As [`RouteGraph::route_avoiding`] to a point on the map: `to` is the Voronoi place it
    /// is joined to, the point, and the heading to arrive with (if any).
    pub fn route_to_point(
        &self,
        map: &OccupancyMap,
        from: [f64; 2],
        to: (usize, [f64; 2], Option<f64>),
        blocked: &[[usize; 2]],
    ) -> Result<Route, RouteError> {
        let (target, at, heading) = to;
        if target >= self.voronoi.places.len() {
            return Err(RouteError::NotJoined(format!(
                "({:.2}, {:.2})",
                at[0], at[1]
            )));
        }
        let starts = joinable(&self.voronoi, map, from, START_CANDIDATES);
        if starts.is_empty() {
            return Err(RouteError::StartNotJoined(from[0], from[1]));
        }
        // Of the places a clear line reaches, at either end, the pair that makes the route
        // shortest: the nearest may lie behind the chair, or beyond the place.
        let mut ends = joinable(&self.voronoi, map, at, START_CANDIDATES);
        if !ends.contains(&target) {
            ends.push(target);
        }
        let g = &self.voronoi;
        let pairs = starts
            .iter()
            .flat_map(|&s| ends.iter().map(move |&e| (s, e)));
        let routes = pairs.filter_map(|(s, e)| {
            let path = self.a_star(s, e, blocked)?;
            let ways = dist(from, xy(g, s)) + dist(xy(g, e), at);
            Some((ways + self.length(&path), path))
        });
        let places = routes
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, p)| p)
            .ok_or_else(|| {
                let name = format!("({:.2}, {:.2})", at[0], at[1]);
                RouteError::Unreachable(name, from[0], from[1])
            })?;
        let (waypoints, legs) = self.line_of(from, &places, at);
        let length_m = waypoints.windows(2).map(|w| dist(w[0], w[1])).sum();
        Ok(Route {
            waypoints,
            places,
            legs,
            length_m,
            heading,
        })
    }

    /// The route's line: straight from `from` to the first place, along the diagram from
    /// place to place, straight on to `at`; with each leg's route segment.
    fn line_of(
        &self,
        from: [f64; 2],
        places: &[usize],
        at: [f64; 2],
    ) -> (Vec<[f64; 2]>, Vec<Option<[usize; 2]>>) {
        let g = &self.voronoi;
        let mut points = vec![from];
        let mut legs = Vec::new();
        let mut push = |p: [f64; 2], leg: Option<[usize; 2]>, points: &mut Vec<[f64; 2]>| {
            if points.last().is_some_and(|&q| dist(p, q) < 1e-6) {
                return;
            }
            points.push(p);
            legs.push(leg);
        };
        if let Some(&first) = places.first() {
            push(xy(g, first), None, &mut points);
        }
        for pair in places.windows(2) {
            let seg = Some([pair[0].min(pair[1]), pair[0].max(pair[1])]);
            let line = g
                .path_between(pair[0], pair[1])
                .unwrap_or_else(|| vec![xy(g, pair[0]), xy(g, pair[1])]);
            for p in line.into_iter().skip(1) {
                push(p, seg, &mut points);
            }
        }
        push(at, None, &mut points);
        (points, legs)
    }

    /// Whether a place, room or region has this name.
    pub fn knows(&self, name: &str) -> Result<(), RouteError> {
        self.target(name).map(|_| ())
    }

    /// The Voronoi place, position and heading of a named place or region.
    fn target(&self, name: &str) -> Result<(usize, [f64; 2], Option<f64>), RouteError> {
        let a = &self.annotations;
        if let Some(i) = a.places.iter().position(|p| p.name == name) {
            let p = &a.places[i];
            return Ok((self.joined[i], p.at, p.heading_deg.map(f64::to_radians)));
        }
        if let Some(t) = self.topological.iter().find(|t| t.name == name) {
            let centre = t.centre;
            let nearest = t
                .voronoi
                .iter()
                .copied()
                .min_by(|&a, &b| {
                    dist(xy(&self.voronoi, a), centre)
                        .total_cmp(&dist(xy(&self.voronoi, b), centre))
                })
                .ok_or_else(|| RouteError::NotJoined(name.to_string()))?;
            return Ok((nearest, xy(&self.voronoi, nearest), None));
        }
        Err(RouteError::UnknownPlace(name.to_string()))
    }

    /// The length of a chain of places along their route segments, m.
    fn length(&self, places: &[usize]) -> f64 {
        let g = &self.voronoi;
        let along = |a: usize, b: usize| {
            let joins = g
                .segments
                .iter()
                .filter(|s| (s.from, s.to) == (a, b) || (s.from, s.to) == (b, a));
            joins.map(|s| s.length).fold(f64::INFINITY, f64::min)
        };
        places.windows(2).map(|w| along(w[0], w[1]).min(1e6)).sum()
    }

    /// The Voronoi places from `a` to `b` along route segments, shortest first (A*).
    fn a_star(&self, a: usize, b: usize, blocked: &[[usize; 2]]) -> Option<Vec<usize>> {
        let g = &self.voronoi;
        let n = g.places.len();
        let (mut cost, mut came) = (vec![f64::INFINITY; n], vec![usize::MAX; n]);
        let goal = xy(g, b);
        let mut open = BinaryHeap::new();
        cost[a] = 0.0;
        open.push(Open(-dist(xy(g, a), goal), a));
        while let Some(Open(_, p)) = open.pop() {
            if p == b {
                let mut path = vec![b];
                while *path.last()? != a {
                    path.push(came[*path.last()?]);
                }
                path.reverse();
                return Some(path);
            }
            for s in g.segments.iter().filter(|s| s.from == p || s.to == p) {
                let q = if s.from == p { s.to } else { s.from };
                if blocked.contains(&[p.min(q), p.max(q)]) {
                    continue;
                }
                let c = cost[p] + s.length;
                if c < cost[q] {
                    (cost[q], came[q]) = (c, p);
                    open.push(Open(-(c + dist(xy(g, q), goal)), q));
                }
            }
        }
        None
    }
}

/// A* entry: the negated estimate (the heap is a max-heap), the place.
struct Open(f64, usize);
impl PartialEq for Open {
    fn eq(&self, o: &Self) -> bool {
        self.0 == o.0
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

pub(crate) fn xy(g: &GlobalVoronoi, i: usize) -> [f64; 2] {
    [g.places[i].x, g.places[i].y]
}

pub(crate) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Places a route may start from: the nearest this many that a clear line reaches, within
/// [`START_RADIUS_M`] (a line farther than the local grid sees is no route segment).
pub(crate) const START_CANDIDATES: usize = 6;
pub(crate) const START_RADIUS_M: f64 = 3.0;

/// A place on the diagram's line nearest `at` that a clear straight line reaches: the segment
/// it lies on is split there (a place of degree 2), so that a named place beside a long
/// segment is joined where it is, not at the segment's far ends. `None`: no line is reached.
fn split_at_nearest(g: &mut GlobalVoronoi, map: &OccupancyMap, at: [f64; 2]) -> Option<usize> {
    let mut best: Option<(f64, usize, usize)> = None;
    for (k, line) in g.paths.iter().enumerate() {
        for (i, &q) in line.iter().enumerate() {
            let d = dist(q, at);
            if best.is_none_or(|b| d < b.0) && d <= START_RADIUS_M && clear_line(map, at, q) {
                best = Some((d, k, i));
            }
        }
    }
    let (_, k, i) = best?;
    Some(g.split(map, k, i))
}

/// The Voronoi place nearest `at` that a straight line keeping [`JOIN_CLEARANCE_M`] reaches.
fn join(g: &GlobalVoronoi, map: &OccupancyMap, at: [f64; 2]) -> Option<usize> {
    joinable(g, map, at, 1).first().copied()
}

/// The `n` Voronoi places nearest `at` that a clear straight line reaches, nearest first.
pub(crate) fn joinable(
    g: &GlobalVoronoi,
    map: &OccupancyMap,
    at: [f64; 2],
    n: usize,
) -> Vec<usize> {
    let mut order: Vec<usize> = (0..g.places.len()).collect();
    order.sort_by(|&a, &b| dist(xy(g, a), at).total_cmp(&dist(xy(g, b), at)));
    let clear = |&i: &usize| clear_line(map, at, xy(g, i));
    let mut found: Vec<usize> = order.into_iter().filter(clear).take(n).collect();
    let near = |&i: &usize| dist(xy(g, i), at) <= START_RADIUS_M;
    let keep = found.iter().filter(|i| near(i)).count().max(1);
    found.truncate(keep);
    found
}

fn clear_line(map: &OccupancyMap, a: [f64; 2], b: [f64; 2]) -> bool {
    crate::global::clear_line(map, a, b, JOIN_CLEARANCE_M)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const OFFICE: &str = "builtin: office\nregions:\n  - name: corridor\n    kind: region\n    \
        polygon: [[0.1, 5.0], [23.9, 5.0], [23.9, 7.0], [0.1, 7.0]]\n  - name: room 1.01\n    \
        kind: room\n    polygon: [[0.1, 7.1], [5.95, 7.1], [5.95, 11.9], [0.1, 11.9]]\n\
        places:\n  - name: kitchen\n    at: [20.0, 3.5]\n    heading_deg: -90\n  - name: desk\n    at: [1.8, 10.3]\n";

    fn office() -> (RouteGraph, OccupancyMap) {
        let a = Annotations::parse(OFFICE, Path::new("office.yaml")).unwrap();
        let map = rolland_world::builtin_world("office").unwrap();
        (
            RouteGraph::build(&map, a, &VoronoiParams::default()).unwrap(),
            map,
        )
    }

    #[test]
    fn a_named_place_is_reached_along_the_corridor_and_through_its_door() {
        let (g, map) = office();
        let r = g.route(&map, [1.5, 6.0], "kitchen").unwrap();
        assert_eq!(r.heading, Some(-std::f64::consts::FRAC_PI_2));
        // Through the south-east room's door (x ∈ [19.5, 20.4], y = 5).
        let through = r.waypoints.windows(2).any(|w| {
            (w[0][1] - 5.0) * (w[1][1] - 5.0) <= 0.0
                && (19.4..20.5).contains(&((w[0][0] + w[1][0]) / 2.0))
        });
        assert!(through, "{r:?}");
        assert!(r.length_m > 20.0 && r.length_m < 26.0, "{r:?}");
        for w in r.waypoints.windows(2) {
            assert!(
                clear_line(&map, w[0], w[1]) || dist(w[0], w[1]) < 0.3,
                "{w:?} not clear"
            );
        }
        // A region by name: its centre's Voronoi place.
        let r = g.route(&map, [1.5, 6.0], "room 1.01").unwrap();
        assert!(r.waypoints.last().unwrap()[1] > 7.1, "{r:?}");
        assert!(
            g.topological_segments.contains(&[0, 1]),
            "{:?}",
            g.topological_segments
        );
    }

    #[test]
    fn a_place_named_on_the_spot_is_reached_by_its_name_and_a_name_given_twice_is_refused() {
        let (mut g, map) = office();
        let spot = |name: &str, at| NamedPlace {
            name: name.into(),
            at,
            heading_deg: Some(90.0),
        };
        // Negative control: before it is named, the name is unknown.
        let e = g.route(&map, [1.5, 6.0], "my window").unwrap_err();
        assert_eq!(e, RouteError::UnknownPlace("my window".into()));
        g.add_place(&map, spot("my window", [4.0, 9.0])).unwrap();
        let r = g.route(&map, [1.5, 6.0], "my window").unwrap();
        let end = *r.waypoints.last().unwrap();
        assert!(dist(end, [4.0, 9.0]) < 0.01, "{end:?}");
        assert_eq!(r.heading, Some(90f64.to_radians()));
        let room = g
            .topological
            .iter()
            .find(|t| t.name == "room 1.01")
            .unwrap();
        assert!(room.voronoi.contains(g.joined.last().unwrap()), "{room:?}");
        // The same name again, or a room's name: refused, the graph as it was.
        let before = g.clone();
        let e = g
            .add_place(&map, spot("my window", [3.0, 9.0]))
            .unwrap_err();
        assert!(e.to_string().contains("named twice"), "{e}");
        let e = g
            .add_place(&map, spot("room 1.01", [3.0, 9.0]))
            .unwrap_err();
        assert!(e.to_string().contains("named twice"), "{e}");
        let e = g
            .add_place(&map, spot("in the wall", [0.02, 6.0]))
            .unwrap_err();
        assert_eq!(e, NamingError::NotJoined("in the wall".into()));
        assert_eq!(g, before);
    }

    #[test]
    fn the_graph_written_as_json_reads_back_the_same_and_a_broken_file_is_refused() {
        let (g, _) = office();
        let text = g.to_json();
        let back = RouteGraph::from_json(&text, Path::new("g.json")).unwrap();
        assert_eq!(back, g);
        let broken = text.replacen("\"from\": 0", "\"from\": 99999", 1);
        assert_ne!(broken, text);
        let e = RouteGraph::from_json(&broken, Path::new("g.json"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("g.json") && e.contains("voronoi.segments"),
            "{e}"
        );
    }

    #[test]
    fn an_unknown_name_is_refused_with_the_name_and_a_walled_up_room_is_unreachable() {
        let (g, map) = office();
        let e = g.route(&map, [1.5, 6.0], "kitchenette").unwrap_err();
        assert_eq!(e, RouteError::UnknownPlace("kitchenette".into()));
        assert!(e.to_string().contains("kitchenette"));
        // Negative control: the same place with its room's door walled up.
        let mut walled = rolland_world::builtin_world("office").unwrap();
        walled.fill_rect(19.3, 4.85, 20.6, 5.05);
        let walled = walled.finish();
        let a = Annotations::parse(OFFICE, Path::new("office.yaml")).unwrap();
        let g = RouteGraph::build(&walled, a, &VoronoiParams::default()).unwrap();
        let e = g.route(&walled, [1.5, 6.0], "kitchen").unwrap_err();
        assert!(matches!(e, RouteError::Unreachable(..)), "{e:?}");
    }
}
