//! `rolland experiment descriptions`: the route-description benchmark (issue 15 item 6;
//! thesis §3.1.2, A.3, A.4 §5). Every description of the file is parsed and interpreted by
//! Algorithm 2 on the floor plan's global route graph from its start; right when the target
//! lies in the room or region meant (or near the place meant), or when a description meant
//! to give no target gives none. Per description: the target, its score, the search tree's
//! size and the time; then the accuracy and the time per description (median, p99, max).

use crate::write_file;
use rolland_routegraph::description::{benchmark, InterpretParams, Interpreter};
use rolland_routegraph::{Annotations, RouteGraph, VoronoiParams};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Clone)]
pub struct DescriptionsArgs {
    /// The benchmark (TOML: start, text, expected target per description).
    #[arg(long, default_value_os_t = crate::project_file("scenarios/descriptions/building.toml"))]
    pub descriptions: PathBuf,
    /// The floor plan's annotation file the descriptions are about.
    #[arg(long, default_value_os_t = crate::project_file("scenarios/maps/building.annotations.yaml"))]
    pub annotations: PathBuf,
    /// c₂: relata within this distance of ego, m (thesis: 15).
    #[arg(long, default_value_t = 15.0)]
    pub radius: f64,
    /// Interpret each description this many times for its time (the median is reported).
    #[arg(long, default_value_t = 20)]
    pub repeat: u32,
    /// Table file (JSON); the text table is written beside it.
    #[arg(long, default_value = "target/descriptions-experiment.json")]
    pub report: PathBuf,
}

#[derive(Serialize)]
struct Row {
    text: String,
    expect: String,
    right: bool,
    /// The target (x, y m, heading deg), or why there is none.
    target: Option<[f64; 3]>,
    error: Option<String>,
    score: f64,
    nodes: usize,
    time_ms: f64,
}

#[derive(Serialize)]
struct Table {
    descriptions: usize,
    right: usize,
    accuracy: f64,
    meant_targets: usize,
    meant_none: usize,
    time_median_ms: f64,
    time_p99_ms: f64,
    time_max_ms: f64,
    rows: Vec<Row>,
}

pub fn descriptions(args: &DescriptionsArgs) -> Result<(), String> {
    if !(args.radius.is_finite() && args.radius > 0.0 && (1..=1000).contains(&args.repeat)) {
        return Err("--radius must be > 0 m and --repeat within 1..=1000".into());
    }
    let (annotations, map) = Annotations::load(&args.annotations).map_err(|e| e.to_string())?;
    let graph = RouteGraph::build(&map, annotations, &VoronoiParams::default())
        .map_err(|e| format!("{}: {e}", args.annotations.display()))?;
    let cases = benchmark::load(&args.descriptions, &graph).map_err(|e| e.to_string())?;
    let params = InterpretParams {
        radius_m: args.radius,
        ..Default::default()
    };
    let interpreter = Interpreter::new(&graph, &map, params);
    let rows: Vec<Row> = cases
        .iter()
        .map(|c| row(&graph, &interpreter, c, args.repeat))
        .collect();
    let table = summarise(rows);
    let text = text_table(&table, args);
    print!("{text}");
    write_file(&args.report.with_extension("txt"), &text)?;
    let json = serde_json::to_string_pretty(&table).map_err(|e| e.to_string())?;
    write_file(&args.report, &json)?;
    println!("wrote {} and its .txt", args.report.display());
    Ok(())
}

fn row(graph: &RouteGraph, it: &Interpreter, c: &benchmark::Case, repeat: u32) -> Row {
    let mut times = Vec::with_capacity(repeat as usize);
    let mut outcome = benchmark::run(it, c);
    for _ in 0..repeat {
        let t = Instant::now();
        outcome = benchmark::run(it, c);
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let right = benchmark::correct(graph, c, &outcome);
    let (target, error, score, nodes) = match &outcome {
        Ok(i) => (
            Some([i.target[0], i.target[1], i.target[2].to_degrees()]),
            None,
            i.score,
            i.nodes,
        ),
        Err(e) => (None, Some(e.to_string()), 0.0, 0),
    };
    Row {
        text: c.text.clone(),
        expect: c.expect.clone(),
        right,
        target,
        error,
        score,
        nodes,
        time_ms: times[times.len() / 2],
    }
}

fn summarise(rows: Vec<Row>) -> Table {
    let mut times: Vec<f64> = rows.iter().map(|r| r.time_ms).collect();
    times.sort_by(f64::total_cmp);
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    let right = rows.iter().filter(|r| r.right).count();
    let meant_none = rows.iter().filter(|r| r.expect == benchmark::NONE).count();
    Table {
        descriptions: rows.len(),
        right,
        accuracy: right as f64 / rows.len().max(1) as f64,
        meant_targets: rows.len() - meant_none,
        meant_none,
        time_median_ms: at(0.5),
        time_p99_ms: at(0.99),
        time_max_ms: at(1.0),
        rows,
    }
}

fn text_table(t: &Table, args: &DescriptionsArgs) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Route descriptions ({}, c1 = 0.25, c2 = {} m): right expected  target (x, y, heading) \
         score nodes ms  description",
        args.descriptions.display(),
        args.radius
    );
    for r in &t.rows {
        let target = match (&r.target, &r.error) {
            (Some(p), _) => format!("({:5.1}, {:5.1}, {:4.0}°)", p[0], p[1], p[2]),
            (None, Some(e)) => format!("– {e}"),
            _ => "–".into(),
        };
        let mark = if r.right { "yes" } else { "NO " };
        let _ = writeln!(
            s,
            "  {mark}  {:14} {target:24} {:.3} {:4} {:6.2}  {}",
            r.expect, r.score, r.nodes, r.time_ms, r.text
        );
    }
    let _ = writeln!(
        s,
        "{} of {} right ({:.1} %; {} meant a target, {} none); time per description: median \
         {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        t.right,
        t.descriptions,
        100.0 * t.accuracy,
        t.meant_targets,
        t.meant_none,
        t.time_median_ms,
        t.time_p99_ms,
        t.time_max_ms
    );
    s
}
