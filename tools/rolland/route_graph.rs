//! `rolland route-graph ANNOTATIONS`: builds the global route graph of an annotated floor plan,
//! writes it (JSON that loads back, and an SVG over the map), and with `--to` finds a route.

use crate::write_file;
use rolland_routegraph::{route_graph_svg, Annotations, RouteGraph, VoronoiParams};
use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct RouteGraphArgs {
    /// The annotation file (YAML: the map, regions, doors, named places; see docs/DRIVING.md).
    #[arg(default_value_os_t = crate::project_file("scenarios/maps/office.annotations.yaml"))]
    pub annotations: PathBuf,
    /// The graph (JSON); its SVG is written beside it.
    #[arg(long, default_value = "target/route-graph.json")]
    pub out: PathBuf,
    /// Find the route to this place or region.
    #[arg(long)]
    pub to: Option<String>,
    /// … from this position on the map, `x,y` in m.
    #[arg(long, value_parser = parse_xy, default_value = "1.5,6.0")]
    pub from: [f64; 2],
}

fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|e| format!("`{t}`: {e}")))
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x, y] if x.is_finite() && y.is_finite() => Ok([*x, *y]),
        _ => Err(format!("`{s}`: give x,y in metres")),
    }
}

pub fn command(args: &RouteGraphArgs) -> Result<(), String> {
    let (annotations, map) = Annotations::load(&args.annotations).map_err(|e| e.to_string())?;
    let started = std::time::Instant::now();
    let graph = RouteGraph::build(&map, annotations, &VoronoiParams::default())
        .map_err(|e| format!("{}: {e}", args.annotations.display()))?;
    let built_ms = started.elapsed().as_secs_f64() * 1e3;
    let junctions = graph
        .voronoi
        .places
        .iter()
        .filter(|p| p.degree >= 3)
        .count();
    println!(
        "{}: {:.1} × {:.1} m; Voronoi layer {} places ({junctions} junctions), {} route segments; \
         {} regions, {} transitions between them; {} named places; built in {built_ms:.0} ms",
        args.annotations.display(),
        map.width as f64 * map.resolution,
        map.height as f64 * map.resolution,
        graph.voronoi.places.len(),
        graph.voronoi.segments.len(),
        graph.topological.len(),
        graph.topological_segments.len(),
        graph.annotations.places.len(),
    );
    if graph.voronoi.truncated {
        eprintln!("warning: the Voronoi layer was cut at its limits: the map is too large");
    }
    let route = match &args.to {
        Some(name) => {
            let r = graph
                .route(&map, args.from, name)
                .map_err(|e| e.to_string())?;
            // The start, the Voronoi places passed and the goal (the line between them follows
            // the diagram: see the SVG).
            let g = &graph.voronoi;
            let via = r.places.iter().map(|&i| [g.places[i].x, g.places[i].y]);
            let (first, last) = (r.waypoints.first(), r.waypoints.last());
            let pts: Vec<String> = first
                .copied()
                .into_iter()
                .chain(via)
                .chain(last.copied())
                .map(|p| format!("({:.2}, {:.2})", p[0], p[1]))
                .collect();
            println!(
                "route to `{name}`: {:.1} m, {}",
                r.length_m,
                pts.join(" → ")
            );
            Some(r)
        }
        None => None,
    };
    write_file(&args.out, &graph.to_json())?;
    let svg = args.out.with_extension("svg");
    write_file(&svg, &route_graph_svg(&graph, &map, route.as_ref()))?;
    println!("written: {} and {}", args.out.display(), svg.display());
    Ok(())
}
