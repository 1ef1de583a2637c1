//! The route graph drawn over its map (SVG), for a person to look at: walls, the annotated
//! regions with their names, the Voronoi layer (segments, junctions, ends), the named places,
//! and a route if one is given.

use crate::route_graph::{Route, RouteGraph};
use rolland_world::OccupancyMap;
use std::fmt::Write;

/// Pixels per metre.
const SCALE: f64 = 40.0;

/// The SVG of `graph` over `map`, with `route` drawn on top if given.
pub fn route_graph_svg(graph: &RouteGraph, map: &OccupancyMap, route: Option<&Route>) -> String {
    let (w, h) = (
        map.width as f64 * map.resolution,
        map.height as f64 * map.resolution,
    );
    let (x0, y0) = (map.origin_x, map.origin_y);
    // The map's y points up, the picture's down.
    let px = |p: [f64; 2]| ((p[0] - x0) * SCALE, (y0 + h - p[1]) * SCALE);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0}\" height=\"{:.0}\" font-family=\"sans-serif\" font-size=\"11\">",
        w * SCALE,
        h * SCALE
    );
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    walls(&mut s, map, &px);
    for r in &graph.annotations.regions {
        let pts = points(&px, &r.polygon);
        let _ = writeln!(
            s,
            "<polygon points=\"{}\" fill=\"none\" stroke=\"#88a\" stroke-dasharray=\"4 3\"/>",
            pts
        );
    }
    for t in &graph.topological {
        let (a, b) = px(t.centre);
        let _ = writeln!(
            s,
            "<text x=\"{a:.1}\" y=\"{b:.1}\" fill=\"#669\">{}</text>",
            escape(&t.name)
        );
    }
    let g = &graph.voronoi;
    for (k, seg) in g.segments.iter().enumerate() {
        // Along the diagram where its line is known, else straight.
        let ends = [
            [g.places[seg.from].x, g.places[seg.from].y],
            [g.places[seg.to].x, g.places[seg.to].y],
        ];
        let line = g
            .paths
            .get(k)
            .filter(|p| p.len() >= 2)
            .map_or(&ends[..], |p| &p[..]);
        let _ = writeln!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"#2a7\" stroke-width=\"1.5\"/>",
            points(&px, line)
        );
    }
    for p in &g.places {
        let (a, b) = px([p.x, p.y]);
        let colour = if p.degree >= 3 { "#2a7" } else { "#c80" };
        let _ = writeln!(
            s,
            "<circle cx=\"{a:.1}\" cy=\"{b:.1}\" r=\"3\" fill=\"{colour}\"/>"
        );
    }
    for p in &graph.annotations.places {
        let (a, b) = px(p.at);
        let _ = writeln!(s, "<circle cx=\"{a:.1}\" cy=\"{b:.1}\" r=\"5\" fill=\"#c22\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"#c22\">{}</text>", a + 7.0, b - 4.0, escape(&p.name));
    }
    if let Some(r) = route {
        let pts = points(&px, &r.waypoints);
        let _ = writeln!(s, "<polyline points=\"{}\" fill=\"none\" stroke=\"#c22\" stroke-width=\"3\" opacity=\"0.7\"/>", pts);
    }
    s.push_str("</svg>\n");
    s
}

/// `x,y x,y …` of `ps` in the picture.
fn points(px: &impl Fn([f64; 2]) -> (f64, f64), ps: &[[f64; 2]]) -> String {
    let pt = |&p: &[f64; 2]| {
        let (a, b) = px(p);
        format!("{a:.1},{b:.1}")
    };
    ps.iter().map(pt).collect::<Vec<_>>().join(" ")
}

/// Occupied cells as one rectangle per run along a row.
fn walls(s: &mut String, map: &OccupancyMap, px: &impl Fn([f64; 2]) -> (f64, f64)) {
    let res = map.resolution;
    for row in 0..map.height {
        let mut col = 0;
        while col < map.width {
            if !map.is_occupied_cell(col as i64, row as i64) {
                col += 1;
                continue;
            }
            let start = col;
            while col < map.width && map.is_occupied_cell(col as i64, row as i64) {
                col += 1;
            }
            let top_left = [
                map.origin_x + start as f64 * res,
                map.origin_y + (row + 1) as f64 * res,
            ];
            let (a, b) = px(top_left);
            let _ = writeln!(
                s,
                "<rect x=\"{a:.1}\" y=\"{b:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#444\"/>",
                (col - start) as f64 * res * SCALE,
                res * SCALE
            );
        }
    }
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
