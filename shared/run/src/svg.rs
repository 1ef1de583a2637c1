//! An SVG picture of a run: the world, the footprint trail, collisions and stops.

use crate::recorder::RunTrace;
use rolland_world::OccupancyMap;
use std::fmt::Write;

const PX_PER_M: f64 = 40.0;

pub fn render(
    world: &OccupancyMap,
    footprint: &[[f64; 2]],
    trace: &RunTrace,
    title: &str,
) -> String {
    let w_m = world.width as f64 * world.resolution;
    let h_m = world.height as f64 * world.resolution;
    let (x0, y0) = (world.origin_x, world.origin_y);
    let sx = |x: f64| (x - x0) * PX_PER_M;
    let sy = |y: f64| (y0 + h_m - y) * PX_PER_M;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.1} {:.1}">"#,
        w_m * PX_PER_M,
        h_m * PX_PER_M + 24.0,
        w_m * PX_PER_M,
        h_m * PX_PER_M + 24.0
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    obstacles(&mut s, world);
    // Footprint every second, then the trail of base_link.
    let mut last_t = f64::NEG_INFINITY;
    for p in &trace.trail {
        if p.t_s - last_t < 1.0 {
            continue;
        }
        last_t = p.t_s;
        let (sn, cs) = p.theta.sin_cos();
        let pts: Vec<String> = footprint
            .iter()
            .map(|[fx, fy]| {
                format!(
                    "{:.1},{:.1}",
                    sx(p.x + cs * fx - sn * fy),
                    sy(p.y + sn * fx + cs * fy)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            r##"<polygon points="{}" fill="none" stroke="#3a7bd5" stroke-width="1" opacity="0.6"/>"##,
            pts.join(" ")
        );
    }
    let pts: Vec<String> = trace
        .trail
        .iter()
        .map(|p| format!("{:.1},{:.1}", sx(p.x), sy(p.y)))
        .collect();
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#1b4f9c" stroke-width="2"/>"##,
        pts.join(" ")
    );
    if let Some(p) = trace.trail.first() {
        let _ = writeln!(
            s,
            r##"<circle cx="{:.1}" cy="{:.1}" r="5" fill="#2e9e44"><title>start</title></circle>"##,
            sx(p.x),
            sy(p.y)
        );
    }
    // People walking: their paths, dotted.
    for path in &trace.walkers {
        let pts: Vec<String> = path
            .iter()
            .map(|p| format!("{:.1},{:.1}", sx(p[0]), sy(p[1])))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#d9822b" stroke-width="3" stroke-dasharray="2 4" opacity="0.8"><title>a person walking</title></polyline>"##,
            pts.join(" ")
        );
    }
    // Goals: the footprint at the goal pose, dashed, and an arrow along its heading.
    for &[gx, gy, gth] in &trace.goals {
        let (sn, cs) = gth.sin_cos();
        let pts: Vec<String> = footprint
            .iter()
            .map(|[fx, fy]| {
                format!(
                    "{:.1},{:.1}",
                    sx(gx + cs * fx - sn * fy),
                    sy(gy + sn * fx + cs * fy)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            r##"<polygon points="{}" fill="none" stroke="#2e9e44" stroke-width="1.5" stroke-dasharray="4 3"><title>goal</title></polygon>"##,
            pts.join(" ")
        );
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#2e9e44" stroke-width="2"/>"##,
            sx(gx),
            sy(gy),
            sx(gx + 0.4 * cs),
            sy(gy + 0.4 * sn)
        );
    }
    for [x, y] in &trace.collisions {
        let (cx, cy) = (sx(*x), sy(*y));
        let _ = writeln!(
            s,
            r##"<path d="M{:.1} {:.1}l12 12m0 -12l-12 12" stroke="#e67e00" stroke-width="3"><title>collision</title></path>"##,
            cx - 6.0,
            cy - 6.0
        );
    }
    for (cause, [x, y, _]) in &trace.stops {
        let _ = writeln!(
            s,
            r##"<circle cx="{:.1}" cy="{:.1}" r="7" fill="none" stroke="#d62728" stroke-width="3"><title>stop: {}</title></circle>"##,
            sx(*x),
            sy(*y),
            xml_escape(cause)
        );
    }
    let _ = writeln!(
        s,
        r##"<text x="6" y="{:.1}" font-family="sans-serif" font-size="14" fill="#000">{}</text>"##,
        h_m * PX_PER_M + 18.0,
        xml_escape(title)
    );
    s.push_str("</svg>\n");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The world's obstacles as one path of row runs.
fn obstacles(s: &mut String, world: &OccupancyMap) {
    let mut d = String::new();
    let cell = world.resolution * PX_PER_M;
    for row in 0..world.height {
        let mut col = 0;
        while col < world.width {
            if world.is_occupied_cell(col as i64, row as i64) {
                let start = col;
                while col < world.width && world.is_occupied_cell(col as i64, row as i64) {
                    col += 1;
                }
                let x = start as f64 * cell;
                let y = (world.height - 1 - row) as f64 * cell;
                let _ = write!(
                    d,
                    "M{x:.1} {y:.1}h{:.1}v{cell:.1}h-{:.1}z",
                    (col - start) as f64 * cell,
                    (col - start) as f64 * cell
                );
            } else {
                col += 1;
            }
        }
    }
    let _ = writeln!(s, r##"<path d="{d}" fill="#333333"/>"##);
}

/// A group of runs' paths: its name, its colour, one polyline (x, y in m) per run.
pub type PathGroup<'a> = (&'a str, &'a str, Vec<Vec<[f64; 2]>>);

/// Many runs' paths over one world (an experiment's participants), one colour per group.
pub fn render_paths(world: &OccupancyMap, groups: &[PathGroup], title: &str) -> String {
    let w_m = world.width as f64 * world.resolution;
    let h_m = world.height as f64 * world.resolution;
    let (x0, y0) = (world.origin_x, world.origin_y);
    let sx = |x: f64| (x - x0) * PX_PER_M;
    let sy = |y: f64| (y0 + h_m - y) * PX_PER_M;
    let legend = 18.0 * groups.len() as f64 + 24.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.1} {:.1}">"#,
        w_m * PX_PER_M,
        h_m * PX_PER_M + legend,
        w_m * PX_PER_M,
        h_m * PX_PER_M + legend
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    obstacles(&mut s, world);
    for (_, colour, paths) in groups {
        for path in paths {
            let mut d = String::new();
            for (i, p) in path.iter().enumerate() {
                let _ = write!(
                    d,
                    "{}{:.1} {:.1}",
                    if i == 0 { "M" } else { "L" },
                    sx(p[0]),
                    sy(p[1])
                );
            }
            let _ = writeln!(
                s,
                r#"<path d="{d}" fill="none" stroke="{colour}" stroke-width="1.2" stroke-opacity="0.7"/>"#
            );
        }
    }
    let mut y = h_m * PX_PER_M + 16.0;
    let _ = writeln!(
        s,
        r##"<text x="6" y="{y:.0}" font-size="14" font-family="sans-serif">{title}</text>"##
    );
    for (name, colour, paths) in groups {
        y += 18.0;
        let _ = writeln!(
            s,
            r#"<text x="6" y="{y:.0}" font-size="13" font-family="sans-serif" fill="{colour}">{name} ({} runs)</text>"#,
            paths.len()
        );
    }
    s.push_str("</svg>\n");
    s
}
