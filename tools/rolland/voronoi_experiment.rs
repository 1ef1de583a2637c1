//! `rolland experiment voronoi`: how stable the local Voronoi graph is, standing and driving
//! along the office corridor (scenarios/office_corridor_graph.toml), against the places the
//! corridor has — a junction at each of its seven doors, a dead end at each of its ends.

use crate::doors::Output;
use crate::{prepare, write_file, RunArgs};
use rolland_routegraph::{NameStability, Stability, StabilityParams};
use rolland_run::graph_stability::{
    office_corridor_places, office_corridor_stability, route_name_stability,
};
use rolland_run::lockstep;
use serde::Serialize;
use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct VoronoiArgs {
    /// Report (JSON); the text table is written beside it.
    #[arg(long, default_value = "target/voronoi-experiment.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("scenarios/office_corridor_graph.toml"))]
    pub scenario: PathBuf,
}

/// Standing: from when the grid has filled (the scanners' first seconds) until the user drives.
const STILL_S: (f64, f64) = (3.0, 10.0);
const DRIVING_S: (f64, f64) = (10.5, 41.0);

#[derive(Serialize)]
struct Row {
    phase: &'static str,
    #[serde(flatten)]
    stability: Stability,
    /// The route sets' names (hmi/routes) over the same span.
    names: NameStability,
}

pub fn voronoi(args: &VoronoiArgs) -> Result<(), String> {
    let out = Output::new(&args.report, "voronoi-experiment")?;
    let run_args = RunArgs::lockstep_run(
        args.deployment.clone(),
        args.scenario.clone(),
        out.dir.join("run.json"),
    );
    let prepared = prepare(&run_args)?;
    let (report, trace) = lockstep::run_lockstep(
        &prepared.deployment,
        &prepared.chair,
        &prepared.scenario,
        &prepared.world,
    )?;
    if trace.voronoi.is_empty() {
        return Err("no graph/voronoi in the run: is routegraph in the deployment?".into());
    }
    let params = StabilityParams::default();
    let row = |phase, span| Row {
        phase,
        stability: office_corridor_stability(&trace, span, &params),
        names: route_name_stability(&trace, span),
    };
    let rows = [row("standing", STILL_S), row("driving", DRIVING_S)];
    let text = text(&rows, report.distance_m);
    print!("{text}");
    let json = serde_json::json!({
        "scenario": prepared.scenario.name,
        "distance_m": report.distance_m,
        "collisions": report.collisions,
        "match_m": params.match_m,
        "view_m": params.view_m,
        "phases": rows,
        "known": office_corridor_places().iter().map(|k| k.at).collect::<Vec<_>>(),
        "route_sets": trace.route_sets.iter().map(|f| {
            let n = f.named();
            serde_json::json!({"t_s": n.t_s, "chair": n.chair, "routes": n.routes})
        }).collect::<Vec<_>>(),
        "frames": trace.voronoi.iter().map(|f| {
            let o = f.observed();
            serde_json::json!({"t_s": f.t_s, "chair": o.chair, "places": o.places})
        }).collect::<Vec<_>>(),
    });
    let pretty = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
    write_file(&args.report, &pretty)?;
    write_file(&args.report.with_extension("txt"), &text)?;
    Ok(())
}

fn text(rows: &[Row], distance_m: f64) -> String {
    let mut t = format!(
        "Voronoi graph along the office corridor ({distance_m:.1} m driven)\n\
         phase     frames places jitter_p50_cm p99_cm max_cm new gone spurious_frames longest_spurious found vanished longest_vanished\n"
    );
    for r in rows {
        let s = &r.stability;
        t += &format!(
            "{:<9} {:>6} {:>6.1} {:>13.1} {:>6.1} {:>6.1} {:>3} {:>4} {:>15} {:>16} {:>2}/{:<2} {:>4}/{:<4} {:>15}\n",
            r.phase,
            s.frames,
            s.places_per_frame,
            s.jitter_p50_m * 100.0,
            s.jitter_p99_m * 100.0,
            s.jitter_max_m * 100.0,
            s.new_places,
            s.gone_places,
            s.spurious_frames,
            s.longest_spurious_frames,
            s.known_found,
            s.known_viewed,
            s.known_vanished,
            s.known_in_view,
            s.longest_vanished_frames,
        );
    }
    t += "\nRoute names (hmi/routes) on the same spans\n\
          phase     sets routes_per_set routes_followed name_changes per_minute\n";
    for r in rows {
        let n = &r.names;
        t += &format!(
            "{:<9} {:>4} {:>14.1} {:>15} {:>12} {:>10.2}\n",
            r.phase, n.frames, n.routes_per_frame, n.tracks, n.name_changes, n.changes_per_minute
        );
    }
    t
}
