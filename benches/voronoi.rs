//! The local Voronoi graph (`cargo bench --bench voronoi`): one graph from a distance grid
//! that mapping built from a second of scans in the office world — at a door off the
//! corridor, and in a room with furniture — the routegraph process's whole step (the
//! evidence grid moved onto the distance grid's window, the graph, the message); target
//! ≤ 1 ms per grid. Prints p50 and p99 of single builds too. Then the global route graphs of
//! the annotated office and building (built once at start) and one route query on each (A*,
//! by name). And the route set the chair offers from each local graph (Alg. 1 with its names).

#[path = "common/office.rs"]
mod office;

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_messages::*;
use rolland_routegraph::{
    Annotations, RouteGraph, RouteGraphParams, RouteGraphState, VoronoiParams,
};
use std::path::Path;

/// The evidence and distance grids after a second of scans at `pose` in the office.
fn office_grids(pose: [f64; 3]) -> (Box<EvidenceGrid>, Box<DistanceGrid>) {
    let mut mapping = office::office_mapping(pose);
    mapping.update_distance();
    let mut evidence = EvidenceGrid::boxed();
    let mut distance = DistanceGrid::boxed();
    mapping.write_grid(&mut evidence);
    mapping.write_distance(&mut distance);
    evidence.header.seq = 1;
    distance.header.seq = 1;
    (evidence, distance)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("voronoi graph");
    for (name, pose) in [
        ("corridor at a door", [8.5, 6.0, 0.0]),
        ("room with furniture", [3.0, 9.5, 0.5]),
    ] {
        let (evidence, mut distance) = office_grids(pose);
        // As the process sets it up: goals fitted to the chair's outline.
        let chair = rolland_chair::ChairConfig::rolland3();
        let mut state = RouteGraphState::new(RouteGraphParams::default())
            .with_footprint(&chair.geometry.footprint);
        let mut out = VoronoiGraph::boxed();
        let mut seq = 1;
        let mut step = |out: &mut VoronoiGraph| {
            seq += 1;
            distance.header.seq = seq; // a new grid each time
            state.step(&distance, &evidence, out)
        };
        step(&mut out);
        println!(
            "{name}: {} places, {} route segments",
            out.node_count, out.edge_count
        );
        let mut t: Vec<f64> = (0..500)
            .map(|_| {
                let s = std::time::Instant::now();
                step(&mut out);
                s.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        t.sort_by(f64::total_cmp);
        println!(
            "{name}: p50 {:.3} ms, p99 {:.3} ms over 500 grids",
            t[250],
            t[(0.99 * 500.0) as usize - 1]
        );
        g.bench_function(name, |b| b.iter(|| step(&mut out)));
        route_set(&mut g, name, &mut state, &out, &mut distance);
    }
    g.finish();
    global(c);
}

/// The route set of that graph from the chair (Alg. 1 and the names), per grid after it.
fn route_set(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    state: &mut RouteGraphState,
    graph: &VoronoiGraph,
    grid: &mut DistanceGrid,
) {
    // The grids are in the odometry frame of a chair standing at its origin.
    let mut odom = Odometry::default();
    let mut set = RouteSet::boxed();
    let mut stamp = grid.header.stamp_ns;
    let mut build = |set: &mut RouteSet| {
        stamp += 100_000_000;
        (grid.header.stamp_ns, odom.header.stamp_ns) = (stamp, stamp);
        state.route_set(graph, grid, Some(&odom), set);
    };
    build(&mut set);
    println!("{name}: {} routes offered", set.count);
    g.bench_function(format!("route set, {name}"), |b| b.iter(|| build(&mut set)));
}

fn global(c: &mut Criterion) {
    for (file, title, from, to) in [
        ("office", "office 24 × 12 m", [1.5, 6.0], "kitchen"),
        (
            "building",
            "building 44 × 32 m",
            [22.0, 1.2],
            "reading desk",
        ),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("scenarios/maps/{file}.annotations.yaml"));
        let (annotations, map) = Annotations::load(&path).expect("the annotations load");
        let params = VoronoiParams::default();
        let graph =
            RouteGraph::build(&map, annotations.clone(), &params).expect("the graph builds");
        let mut g = c.benchmark_group(format!("route graph, {title}"));
        g.sample_size(10);
        g.bench_function("build (Voronoi layer, lines, regions, places)", |b| {
            b.iter(|| {
                RouteGraph::build(&map, annotations.clone(), &params)
                    .map(|g| g.voronoi.places.len())
            })
        });
        g.bench_function(
            format!("route to `{to}` (A*, both ends' candidates)"),
            |b| b.iter(|| graph.route(&map, from, to).map(|r| r.waypoints.len())),
        );
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
