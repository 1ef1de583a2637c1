//! The route graph (thesis chapter 2): its Voronoi layer of the chair's surroundings, built
//! from every distance grid and published on `graph/voronoi`, and the route set the chair
//! offers from it (Alg. 1, `hmi/routes`), both per grid.
//!
//! Its own process rather than part of mapping: mapping's evidence grid feeds the safety layer
//! every scan, and nothing the graph costs may delay it; the graph is not safety-relevant
//! (planning checks every curve on the grid itself), so `routegraph` is not critical either.

pub mod annotation;
pub mod description;
pub mod directional;
pub mod door_detection;
pub mod fit;
pub mod global;
pub mod journey;
pub mod relations;
pub mod route_graph;
pub mod route_set;
pub mod stability;
pub mod svg;
pub mod voronoi;

pub use annotation::{Annotations, Door, NamedPlace, Region, RegionKind};
pub use global::GlobalVoronoi;
pub use journey::{targets_of, FloorPlan, JourneyParams, Navigator, NavigatorInputs, Target};
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};
pub use route_graph::{NamingError, Route, RouteError, RouteGraph, TopologicalPlace};
pub use route_set::{RouteSetBuilder, RouteSetParams, ICAO};
pub use stability::{
    name_stability, stability, KnownPlace, NameStability, NamedRoutes, Observed, Stability,
    StabilityParams,
};
pub use svg::route_graph_svg;
pub use voronoi::{GridView, Place, Segment, VoronoiBuilder, VoronoiParams};

/// `[processes.routegraph.params]`.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteGraphParams {
    pub voronoi: VoronoiParams,
    pub routes: RouteSetParams,
}

/// Odometry older than this against the grid gives no route set (the chair's place is not
/// known), ns.
pub const ODOM_MAX_AGE_NS: u64 = 500_000_000;

/// A temporary route segment from the chair must keep this clearance (or the clearance where
/// the chair stands, if less), m.
pub const TEMPORARY_SEGMENT_CLEARANCE_M: f64 = 0.3;

/// The `routegraph` process: the Voronoi graph of each new distance grid and its route set.
pub struct RouteGraphState {
    params: RouteGraphParams,
    builder: VoronoiBuilder,
    /// The evidence grid moved onto the distance grid's window (they can be a scan apart).
    evidence: Vec<u8>,
    last_grid: u64,
    routes: RouteSetBuilder,
    /// The chair's outline, for the heading it fits at a route's goal (none: as built).
    outline: Option<fit::Outline>,
}

impl RouteGraphState {
    pub fn new(params: RouteGraphParams) -> Self {
        Self {
            routes: RouteSetBuilder::new(params.routes.clone()),
            params,
            builder: VoronoiBuilder::new(),
            evidence: vec![EVIDENCE_UNKNOWN; GRID_CELLS],
            last_grid: 0,
            outline: None,
        }
    }

    /// Goals offered are headed so that a chair of this footprint fits there (`fit`).
    pub fn with_footprint(mut self, footprint: &[[f64; 2]]) -> Self {
        self.outline = Some(fit::Outline::new(footprint));
        self
    }

    /// The graph of `grid`, its cells known from `evidence`, into `out`; `None` if `grid` is
    /// the one seen last, else how many places did not fit into the message (at least 1 when
    /// the graph itself was cut at its limits).
    pub fn step(
        &mut self,
        grid: &DistanceGrid,
        evidence: &EvidenceGrid,
        out: &mut VoronoiGraph,
    ) -> Option<usize> {
        if grid.header.seq == self.last_grid {
            return None;
        }
        self.last_grid = grid.header.seq;
        align(evidence, grid, &mut self.evidence);
        let view = GridView {
            width: GRID_SIDE,
            height: GRID_SIDE,
            resolution: grid.resolution as f64,
            origin: [grid.origin_x, grid.origin_y],
            dist_mm: &grid.cells_mm,
            nearest: &grid.nearest,
            evidence: &self.evidence,
        };
        let (places, segments) = self.builder.build(&view, &self.params.voronoi);
        let left_out = write_graph(places, segments, out);
        Some(left_out + usize::from(self.builder.truncated()))
    }

    /// The route set of `graph` (the one `step` wrote for `grid`) from the chair at `odom`,
    /// into `out`; empty if odometry is missing, not finite or a grid's age apart.
    pub fn route_set(
        &mut self,
        graph: &VoronoiGraph,
        grid: &DistanceGrid,
        odom: Option<&Odometry>,
        out: &mut RouteSet,
    ) {
        out.count = 0;
        let stamp = grid.header.stamp_ns;
        let Some(o) = odom.filter(|o| o.header.stamp_ns.abs_diff(stamp) <= ODOM_MAX_AGE_NS) else {
            return;
        };
        let ego = [o.pose.x, o.pose.y, o.pose.theta];
        if !ego.iter().all(|v| v.is_finite()) {
            return;
        }
        let here = grid.distance_at(ego[0], ego[1]).unwrap_or(0.0);
        let needed = TEMPORARY_SEGMENT_CLEARANCE_M.min(here);
        let clear = |a: [f64; 2], b: [f64; 2]| line_clear(grid, a, b, needed);
        self.routes.build(graph, ego, stamp, clear, out);
        let Some(outline) = self.outline.as_ref() else {
            return;
        };
        let n = (out.count as usize).min(MAX_ROUTES);
        for r in &mut out.routes[..n] {
            r.goal = outline.fitting_goal(grid, r);
        }
    }
}

/// Every 5 cm along a → b keeps `clearance` on `grid`.
fn line_clear(grid: &DistanceGrid, a: [f64; 2], b: [f64; 2], clearance: f64) -> bool {
    let n = ((a[0] - b[0]).hypot(a[1] - b[1]) / 0.05).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let t = k as f64 / n as f64;
        let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
        grid.distance_at(x, y).is_some_and(|d| d >= clearance)
    })
}

/// `evidence` re-indexed onto `grid`'s window (unknown where it does not reach).
fn align(evidence: &EvidenceGrid, grid: &DistanceGrid, out: &mut [u8]) {
    let res = grid.resolution as f64;
    let dx = ((grid.origin_x - evidence.origin_x) / res).round() as i64;
    let dy = ((grid.origin_y - evidence.origin_y) / res).round() as i64;
    let side = GRID_SIDE as i64;
    let usable =
        evidence.side as i64 == side && (evidence.resolution - grid.resolution).abs() < 1e-6;
    for row in 0..side {
        let (r, line) = (row + dy, (row * side) as usize);
        let dst = &mut out[line..line + GRID_SIDE];
        if !usable || !(0..side).contains(&r) {
            dst.fill(EVIDENCE_UNKNOWN);
            continue;
        }
        for (col, d) in dst.iter_mut().enumerate() {
            let c = col as i64 + dx;
            *d = match (0..side).contains(&c) {
                true => evidence.cells[(r * side + c) as usize],
                false => EVIDENCE_UNKNOWN,
            };
        }
    }
}

/// The graph into the message (as many places as fit, and the segments between them); the
/// number of places left out.
pub fn write_graph(places: &[Place], segments: &[Segment], out: &mut VoronoiGraph) -> usize {
    let n = places.len().min(MAX_GRAPH_NODES);
    for (o, p) in out.nodes.iter_mut().zip(&places[..n]) {
        *o = GraphNode {
            x: p.x as f32,
            y: p.y as f32,
            clearance: p.clearance as f32,
            degree: p.degree,
            frontier: p.frontier as u32,
        };
    }
    let mut e = 0;
    for s in segments.iter().filter(|s| s.from < n && s.to < n) {
        if e == MAX_GRAPH_EDGES {
            break;
        }
        out.edges[e] = GraphEdge {
            from: s.from as u16,
            to: s.to as u16,
            length: s.length as f32,
            min_clearance: s.min_clearance as f32,
        };
        e += 1;
    }
    out.node_count = n as u32;
    out.edge_count = e as u32;
    places.len() - n
}

impl rolland_process::Process for RouteGraphState {
    const BINARY: &'static str = "rolland-routegraph";
    type Params = RouteGraphParams;
    type Resource = ();
    type Ports<B: Bus> = RouteGraphPorts<B>;

    fn check(params: &RouteGraphParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params.voronoi", setting.name);
        params
            .voronoi
            .validate(&section)
            .map_err(SetupError::Params)?;
        let section = format!("processes.{}.params.routes", setting.name);
        params.routes.validate(&section).map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<RouteGraphPorts<B>, PortError> {
        Ok(RouteGraphPorts {
            distance: bus.reader(topics::GRID_DISTANCE)?,
            evidence: bus.reader(topics::GRID_EVIDENCE)?,
            odom: bus.reader(topics::ODOM)?,
            graph: bus.writer(topics::GRAPH_VORONOI)?,
            routes: bus.writer(topics::HMI_ROUTES)?,
            route_set: RouteSet::boxed(),
        })
    }
    fn set_up(params: &RouteGraphParams, s: &Setting, (): ()) -> Result<Self, SetupError> {
        Ok(RouteGraphState::new(params.clone()).with_footprint(&s.chair.geometry.footprint))
    }
    fn cycle<B: Bus>(&mut self, _now_ns: u64, p: &mut RouteGraphPorts<B>) -> Result<(), StepError> {
        p.distance.refresh()?;
        p.evidence.refresh()?;
        p.odom.refresh()?;
        let (Some(grid), Some(evidence)) = (p.distance.latest(), p.evidence.latest()) else {
            return Ok(());
        };
        if grid.header.seq == self.last_grid {
            return Ok(());
        }
        let stamps = (grid.header.stamp_ns, grid.header.origin_ns);
        let mut left_out = 0;
        let (odom, set) = (p.odom.latest(), &mut p.route_set);
        p.graph.write(Some(stamps), |g| {
            left_out = self.step(grid, evidence, g).unwrap_or(0);
            self.route_set(g, grid, odom, set);
        })?;
        p.routes.write(Some(stamps), |r| {
            r.count = set.count;
            r.routes = set.routes;
        })?;
        match left_out {
            0 => Ok(()),
            n => Err(StepError::Refused(format!(
                "graph/voronoi: {n} places beyond the message's {MAX_GRAPH_NODES} left out"
            ))),
        }
    }
}

/// The ports of [`RouteGraphState`] as a process.
pub struct RouteGraphPorts<B: Bus> {
    distance: B::Reader<DistanceGrid>,
    evidence: B::Reader<EvidenceGrid>,
    odom: B::Reader<Odometry>,
    graph: B::Writer<VoronoiGraph>,
    routes: B::Writer<RouteSet>,
    /// The route set built beside the graph, copied out after it.
    route_set: Box<RouteSet>,
}
