//! What a person looks at in Foxglove: the set's messages in Foxglove's own schemas (the SDK's
//! `foxglove::messages`), for a recording's view channels and the live view alike.
//!
//! Frames: `map` (the floor plan), `odom` (odometry's, where the grids, the Voronoi graph and
//! the trajectory are), `base_link` (the chair). `map → odom` is the localiser's correction,
//! `odom → base_link` odometry's pose. Stamps are turned to wall-clock time (a recording is a
//! log; Foxglove shows its time). Pure: the tool logs them on channels.

use foxglove::messages::{
    line_primitive, packed_element_field::NumericType, Color, FrameTransform, Grid,
    LaserScan as FgScan, LinePrimitive, PackedElementField, Point3, Pose, PoseInFrame, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector2, Vector3,
};
use rolland_messages::*;
use rolland_routegraph::RouteGraph;
use rolland_world::OccupancyMap;

/// Monotonic stamps → wall-clock time: `wall = mono + offset_ns`.
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    pub offset_ns: i128,
}

impl WallClock {
    pub fn at(&self, mono_ns: u64) -> Timestamp {
        let ns = (mono_ns as i128 + self.offset_ns).clamp(0, u32::MAX as i128 * 1_000_000_000);
        Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
    }
}

fn pose(x: f64, y: f64, theta: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z: 0.0 }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: (theta / 2.0).sin(),
            w: (theta / 2.0).cos(),
        }),
    }
}

fn point(x: f64, y: f64) -> Point3 {
    Point3 { x, y, z: 0.0 }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn transform(parent: &str, child: &str, p: Pose2, t: Timestamp) -> FrameTransform {
    let q = pose(p.x, p.y, p.theta);
    FrameTransform {
        timestamp: Some(t),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: q.position,
        rotation: q.orientation,
    }
}

/// A scan where its scanner sits on the chair (`base_link`, by its mounting pose).
pub fn scan(s: &LaserScan, mount: [f64; 3], clock: WallClock) -> FgScan {
    let n = (s.beam_count as usize).min(MAX_BEAMS);
    FgScan {
        timestamp: Some(clock.at(s.header.stamp_ns)),
        frame_id: "base_link".into(),
        pose: Some(pose(mount[0], mount[1], mount[2])),
        start_angle: s.angle_min as f64,
        end_angle: (s.angle_min + s.angle_increment * (n.max(1) - 1) as f32) as f64,
        ranges: s.ranges[..n].iter().map(|&r| r as f64).collect(),
        intensities: Vec::new(),
    }
}

/// `odom → base_link`: where odometry has the chair.
pub fn odom_transform(o: &Odometry, clock: WallClock) -> FrameTransform {
    transform("odom", "base_link", o.pose, clock.at(o.header.stamp_ns))
}

/// `map → odom`: where the localiser lays the odometry frame on the floor plan.
pub fn map_transform(c: &MapCorrection, clock: WallClock) -> FrameTransform {
    transform("map", "odom", c.correction, clock.at(c.header.stamp_ns))
}

fn grid(
    t: Timestamp,
    frame: &str,
    origin: [f64; 2],
    resolution: f64,
    columns: usize,
    field: (&str, NumericType),
    data: Vec<u8>,
) -> Grid {
    let cell = if field.1 == NumericType::Uint16 { 2 } else { 1 };
    Grid {
        timestamp: Some(t),
        frame_id: frame.into(),
        pose: Some(pose(origin[0], origin[1], 0.0)),
        column_count: columns as u32,
        cell_size: Some(Vector2 {
            x: resolution,
            y: resolution,
        }),
        row_stride: (columns * cell) as u32,
        cell_stride: cell as u32,
        fields: vec![PackedElementField {
            name: field.0.into(),
            offset: 0,
            r#type: field.1 as i32,
        }],
        data: data.into(),
    }
}

/// The evidence grid (0 free … 255 occupied) in `odom`.
pub fn evidence_grid(g: &EvidenceGrid, clock: WallClock) -> Grid {
    let side = (g.side as usize).min(GRID_SIDE);
    grid(
        clock.at(g.header.stamp_ns),
        "odom",
        [g.origin_x, g.origin_y],
        g.resolution as f64,
        side,
        ("evidence", NumericType::Uint8),
        g.cells[..side * side].to_vec(),
    )
}

/// The distance grid in millimetres in `odom`.
pub fn distance_grid(g: &DistanceGrid, clock: WallClock) -> Grid {
    let side = (g.side as usize).min(GRID_SIDE);
    let data = g.cells_mm[..side * side]
        .iter()
        .flat_map(|mm| mm.to_le_bytes())
        .collect();
    grid(
        clock.at(g.header.stamp_ns),
        "odom",
        [g.origin_x, g.origin_y],
        g.resolution as f64,
        side,
        ("distance_mm", NumericType::Uint16),
        data,
    )
}

/// The floor plan (100 occupied, 0 free) in `map`.
pub fn floor_plan(map: &OccupancyMap, t: Timestamp) -> Grid {
    let mut data = Vec::with_capacity(map.width * map.height);
    for row in 0..map.height as i64 {
        for col in 0..map.width as i64 {
            data.push(if map.is_occupied_cell(col, row) {
                100
            } else {
                0
            });
        }
    }
    grid(
        t,
        "map",
        [map.origin_x, map.origin_y],
        map.resolution,
        map.width,
        ("occupied", NumericType::Uint8),
        data,
    )
}

fn entity(id: &str, frame: &str, t: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(t),
        frame_id: frame.into(),
        id: id.into(),
        ..Default::default()
    }
}

fn lines(
    kind: line_primitive::Type,
    points: Vec<Point3>,
    width: f64,
    c: Option<Color>,
) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose(0.0, 0.0, 0.0)),
        thickness: width,
        scale_invariant: false,
        points,
        color: c,
        ..Default::default()
    }
}

fn sphere(x: f64, y: f64, size: f64, c: Option<Color>) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose(x, y, 0.0)),
        size: Some(Vector3 {
            x: size,
            y: size,
            z: size,
        }),
        color: c,
    }
}

fn text(x: f64, y: f64, s: String, c: Option<Color>) -> TextPrimitive {
    TextPrimitive {
        pose: Some(pose(x, y, 0.3)),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: c,
        text: s,
    }
}

/// The local Voronoi graph in `odom`: its edges, junctions (3 or more segments) large,
/// line ends small, frontier places (where the way goes on beyond the grid) blue.
pub fn voronoi(g: &VoronoiGraph, clock: WallClock) -> SceneUpdate {
    let mut e = entity("voronoi", "odom", clock.at(g.header.stamp_ns));
    let nodes = &g.nodes[..(g.node_count as usize).min(MAX_GRAPH_NODES)];
    let at = |i: u16| nodes.get(i as usize).map(|n| point(n.x as f64, n.y as f64));
    let pts = g.edges[..(g.edge_count as usize).min(MAX_GRAPH_EDGES)]
        .iter()
        .filter_map(|ed| Some([at(ed.from)?, at(ed.to)?]))
        .flatten()
        .collect();
    e.lines.push(lines(
        line_primitive::Type::LineList,
        pts,
        0.04,
        color(0.9, 0.5, 0.1, 1.0),
    ));
    for n in nodes {
        let (size, c) = match (n.frontier, n.degree) {
            (1, _) => (0.15, color(0.2, 0.5, 1.0, 1.0)),
            (_, d) if d >= 3 => (0.2, color(0.9, 0.2, 0.1, 1.0)),
            _ => (0.12, color(0.9, 0.5, 0.1, 1.0)),
        };
        e.spheres.push(sphere(n.x as f64, n.y as f64, size, c));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The planned trajectory in `odom`, green while followed, red when planning has no path.
pub fn trajectory(tr: &Trajectory, clock: WallClock) -> SceneUpdate {
    let mut e = entity("trajectory", "odom", clock.at(tr.header.stamp_ns));
    let pts = tr.points[..(tr.count as usize).min(MAX_TRAJECTORY_POINTS)]
        .iter()
        .map(|p| point(p.x, p.y))
        .collect();
    let c = match tr.status {
        TRAJ_FOLLOW | TRAJ_REACHED => color(0.1, 0.8, 0.2, 1.0),
        _ => color(0.9, 0.1, 0.1, 1.0),
    };
    e.lines
        .push(lines(line_primitive::Type::LineStrip, pts, 0.05, c));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The navigation target in `odom`.
pub fn goal(g: &NavGoal, clock: WallClock) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(clock.at(g.header.stamp_ns)),
        frame_id: "odom".into(),
        pose: Some(pose(g.pose.x, g.pose.y, g.pose.theta)),
    }
}

/// Where the simulator has the chair, on the floor plan (`map`).
pub fn truth(t: &SimTruth, clock: WallClock) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(clock.at(t.header.stamp_ns)),
        frame_id: "map".into(),
        pose: Some(pose(t.pose.x, t.pose.y, t.pose.theta)),
    }
}

/// The verdict's name and colour: green clear, amber slowed, red braking or an input fault.
pub fn verdict_look(verdict: u32) -> (&'static str, Option<Color>) {
    match verdict {
        VERDICT_CLEAR => ("clear", color(0.1, 0.8, 0.2, 1.0)),
        VERDICT_ASSIST => ("assist", color(1.0, 0.7, 0.0, 1.0)),
        VERDICT_BRAKE => ("brake", color(0.9, 0.1, 0.1, 1.0)),
        _ => ("input fault", color(0.9, 0.1, 0.9, 1.0)),
    }
}

/// The safety check on the chair (`base_link`): its footprint in the verdict's colour and the
/// requested and permitted speeds.
pub fn safety(c: &SafetyCheck, footprint: &[[f64; 2]], clock: WallClock) -> SceneUpdate {
    let mut e = entity("safety", "base_link", clock.at(c.header.stamp_ns));
    let (name, col) = verdict_look(c.verdict);
    let pts = footprint.iter().map(|p| point(p[0], p[1])).collect();
    e.lines
        .push(lines(line_primitive::Type::LineLoop, pts, 0.04, col));
    e.texts.push(text(
        0.0,
        0.0,
        format!(
            "{name}: asked {:.2} m/s {:.2} rad/s, let {:.2} m/s {:.2} rad/s",
            c.requested_v, c.requested_omega, c.permitted_v, c.permitted_omega
        ),
        col,
    ));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The doors found in the scans, on the map: green where the floor plan has them, orange
/// where it does not.
pub fn doors(d: &DoorList, clock: WallClock) -> SceneUpdate {
    let mut e = entity("doors_found", "map", clock.at(d.header.stamp_ns));
    for f in &d.doors[..(d.count as usize).min(MAX_DOORS)] {
        let c = match f.annotated {
            0 => color(1.0, 0.5, 0.0, 0.9),
            _ => color(0.1, 0.8, 0.2, 0.9),
        };
        e.spheres.push(sphere(f.x, f.y, f.width_m, c));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The global route graph on the floor plan (`map`): its route segments along the diagram,
/// junctions, the regions' outlines, the doors and the named places.
pub fn route_graph(g: &RouteGraph, t: Timestamp) -> SceneUpdate {
    let mut e = entity("route_graph", "map", t);
    let v = &g.voronoi;
    let mut seg = Vec::new();
    for (i, s) in v.segments.iter().enumerate() {
        let line: Vec<[f64; 2]> = match v.paths.get(i).filter(|p| p.len() >= 2) {
            Some(p) => p.clone(),
            None => [s.from, s.to]
                .iter()
                .filter_map(|&k| v.places.get(k).map(|p| [p.x, p.y]))
                .collect(),
        };
        for w in line.windows(2) {
            seg.extend([point(w[0][0], w[0][1]), point(w[1][0], w[1][1])]);
        }
    }
    e.lines.push(lines(
        line_primitive::Type::LineList,
        seg,
        0.06,
        color(0.2, 0.4, 0.9, 1.0),
    ));
    for p in v.places.iter().filter(|p| p.degree >= 3) {
        e.spheres
            .push(sphere(p.x, p.y, 0.25, color(0.2, 0.4, 0.9, 1.0)));
    }
    let a = &g.annotations;
    for r in &a.regions {
        let pts = r.polygon.iter().map(|p| point(p[0], p[1])).collect();
        e.lines.push(lines(
            line_primitive::Type::LineLoop,
            pts,
            0.03,
            color(0.5, 0.5, 0.5, 0.8),
        ));
    }
    for d in &a.doors {
        e.spheres
            .push(sphere(d.at[0], d.at[1], 0.3, color(0.6, 0.3, 0.1, 1.0)));
    }
    for p in &a.places {
        e.spheres
            .push(sphere(p.at[0], p.at[1], 0.3, color(0.1, 0.7, 0.3, 1.0)));
        e.texts.push(text(
            p.at[0],
            p.at[1],
            p.name.clone(),
            color(0.1, 0.5, 0.2, 1.0),
        ));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::Encode;

    const CLOCK: WallClock = WallClock {
        offset_ns: 1_000_000_000_000_000_000,
    };

    #[test]
    fn stamps_are_wall_clock_time() {
        let t = CLOCK.at(2_500_000_000);
        assert_eq!((t.sec(), t.nsec()), (1_000_000_002, 500_000_000));
    }

    #[test]
    fn a_scan_keeps_its_beams_and_sits_on_the_chair() {
        let mut s = LaserScan::boxed();
        s.beam_count = 3;
        s.angle_min = -0.5;
        s.angle_increment = 0.5;
        s.ranges[..3].copy_from_slice(&[1.0, f32::NAN, 3.0]);
        let f = scan(&s, [0.4, 0.0, 0.0], CLOCK);
        assert_eq!(f.ranges.len(), 3);
        assert_eq!((f.start_angle, f.end_angle), (-0.5, 0.5));
        assert!(f.ranges[1].is_nan());
        assert_eq!(f.frame_id, "base_link");
        let mut buf = Vec::new();
        f.encode(&mut buf).unwrap();
        assert!(!buf.is_empty());
    }

    #[test]
    fn grids_keep_their_cells_row_by_row_from_their_corner() {
        let mut g = EvidenceGrid::boxed();
        g.side = GRID_SIDE as u32;
        g.origin_x = -7.5;
        g.resolution = 0.05;
        g.cells[GRID_SIDE + 2] = 255; // row 1, column 2
        let f = evidence_grid(&g, CLOCK);
        assert_eq!((f.column_count, f.row_stride, f.cell_stride), (300, 300, 1));
        assert_eq!(f.data.len(), GRID_CELLS);
        assert_eq!(f.data[f.row_stride as usize + 2], 255);
        assert_eq!(f.pose.unwrap().position.unwrap().x, -7.5);
    }

    #[test]
    fn a_voronoi_edge_is_drawn_between_its_nodes() {
        let mut g = VoronoiGraph::boxed();
        g.node_count = 3;
        g.edge_count = 2;
        g.nodes[1].x = 2.0;
        g.nodes[1].degree = 3;
        g.nodes[2].y = 1.0;
        g.edges[0].to = 1;
        g.edges[1] = GraphEdge {
            from: 1,
            to: 7, // no such node: left out
            ..Default::default()
        };
        let u = voronoi(&g, CLOCK);
        let e = &u.entities[0];
        assert_eq!(e.lines[0].points.len(), 2);
        assert_eq!(e.lines[0].points[1].x, 2.0);
        assert_eq!(e.spheres.len(), 3);
        assert!(e.spheres[1].size.unwrap().x > e.spheres[0].size.unwrap().x);
    }
}
