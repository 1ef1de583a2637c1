//! `rolland experiment long-run`: the thesis's long run (§4.2.4, Fig. 4.3: 1110 m in 38 min,
//! 0.49 m/s) in the built-in building — a tour of its named places (scenarios/building_tour.toml)
//! `--laps` times round, lockstep (or `--realtime`: the process set over iceoryx2). Reports distance, time, mean speed, localisation error,
//! safety interventions, replans, collisions, every journey, and the SVG of the tour.

use crate::doors::Output;
use crate::{prepare, write_file, write_svg, RunArgs};
use rolland_run::lockstep;
use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct LongRunArgs {
    /// Report (JSON); the text table and the SVG are written beside it.
    #[arg(long, default_value = "target/long-run.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("scenarios/building_tour.toml"))]
    pub scenario: PathBuf,
    /// Times round the tour (4: about 1 km).
    #[arg(long, default_value_t = 4)]
    pub laps: u32,
    /// The short form CI runs: the tour's first three journeys.
    #[arg(long)]
    pub quick: bool,
    /// The real process set over iceoryx2 in real time (the tour takes as long as it drives:
    /// a lap about 13 min) instead of lockstep.
    #[arg(long)]
    pub realtime: bool,
}

/// Time allowed per lap, s (a lap of the building's tour is about 255 m).
const LAP_S: f64 = 900.0;
const QUICK_JOURNEYS: usize = 3;

pub fn long_run(args: &LongRunArgs) -> Result<(), String> {
    let out = Output::new(&args.report, "long-run")?;
    let run_args = RunArgs::lockstep_run(
        args.deployment.clone(),
        args.scenario.clone(),
        out.dir.join("run.json"),
    );
    let mut prepared = prepare(&run_args)?;
    let s = &mut prepared.scenario;
    let Some(tour) = s.tour.as_mut() else {
        return Err(format!(
            "{}: the scenario has no [tour]",
            args.scenario.display()
        ));
    };
    if args.quick {
        tour.places.truncate(QUICK_JOURNEYS);
        tour.laps = 1;
        s.duration_s = 300.0;
    } else {
        tour.laps = args.laps.max(1);
        s.duration_s = LAP_S * tour.laps as f64;
    }
    let total = tour.places.len() * tour.laps as usize;
    let (report, trace) = if args.realtime {
        let (run_args, prepared) = realtime_tour(args, &out, &prepared)?;
        crate::realtime::run_until(&run_args, &prepared, Some(total))?
    } else {
        let finish = lockstep::Finish::AfterJourneys(total);
        lockstep::run_lockstep_until(
            &prepared.deployment,
            &prepared.chair,
            &prepared.scenario,
            &prepared.world,
            finish,
        )?
    };
    let reached = report
        .journeys
        .iter()
        .filter(|j| j.state == "arrived")
        .count();
    let driving_s = report
        .journeys
        .last()
        .and_then(|j| j.arrived_t_s)
        .unwrap_or(report.duration_s)
        - report.journeys.first().map_or(0.0, |j| j.asked_t_s);
    let mean_speed = report.distance_m / driving_s.max(1e-9);
    let replans: u32 = report.journeys.iter().map(|j| j.replans).sum();
    let doors = rolland_run::lockstep::annotated_doors(&prepared.scenario, &prepared.world);
    let first_t = report.journeys.first().map_or(0.0, |j| j.asked_t_s);
    let time = where_time_goes(&trace.trail, &doors, first_t, first_t + driving_s);
    let l = &report.localisation;
    let mut text = format!(
        "long run: {} ({} journeys asked)\n\
         distance {:.1} m, time {:.1} s ({:.1} min), mean speed {:.2} m/s (thesis: 1110 m, 38 min, 0.49 m/s)\n\
         places reached {reached} of {total}, replans {replans}, collisions {}\n\
         localisation: mean error {:.1} cm, largest {:.1} cm, heading {:.2}°, lost {:.1} s\n\
         safety: interventions {:.1} s, braking {:.1} s\n\
         doors found in the scans: {} of {} passed, missed {:?}, not annotated (false) {}\n\
         {time}\n\
         journey                   state          t_asked_s  t_arrived_s  distance_m  replans\n",
        report.scenario,
        report.journeys.len(),
        report.distance_m,
        driving_s,
        driving_s / 60.0,
        mean_speed,
        report.collisions,
        l.mean_error_m * 100.0,
        l.max_error_m * 100.0,
        l.mean_heading_error_deg,
        l.lost_s,
        report.safety.interventions_ms / 1000.0,
        report.safety.braking_ms / 1000.0,
        report.doors.found.len(),
        report.doors.found.len() + report.doors.missed.len(),
        report.doors.missed,
        report.doors.not_annotated.len(),
    );
    for j in &report.journeys {
        text += &format!(
            "{:<25} {:<14} {:>9.1} {:>12} {:>11.1} {:>8}\n",
            j.place,
            j.state,
            j.asked_t_s,
            j.arrived_t_s.map_or("-".into(), |t| format!("{t:.1}")),
            j.distance_m,
            j.replans
        );
    }
    print!("{text}");
    let svg = args.report.with_extension("svg");
    let title = format!(
        "long run — {:.0} m in {:.1} min, {reached}/{total} places, {} collision(s)",
        report.distance_m,
        driving_s / 60.0,
        report.collisions
    );
    write_svg(&svg, &prepared, &trace, &title)?;
    let json = serde_json::json!({
        "distance_m": report.distance_m,
        "time_s": driving_s,
        "mean_speed_mps": mean_speed,
        "places_reached": reached,
        "journeys_asked": total,
        "replans": replans,
        "collisions": report.collisions,
        "report": report,
    });
    let pretty = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
    write_file(&args.report, &pretty)?;
    write_file(&args.report.with_extension("txt"), &text)?;
    Ok(())
}

/// Shares of the driving time by speed, and near doors.
struct TimeShares {
    /// Below 0.05 m/s (standing, turning on the spot), below 0.3, below 0.6, faster.
    bands: [f64; 4],
    /// Within 1 m of an annotated door, and the mean speed there.
    near_doors: f64,
    door_speed: f64,
}

impl std::fmt::Display for TimeShares {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [a, b, c, d] = self.bands.map(|x| x * 100.0);
        write!(
            f,
            "time by speed: < 0.05 m/s {a:.0} %, < 0.3 {b:.0} %, < 0.6 {c:.0} %, faster {d:.0} %; \
             within 1 m of a door {:.0} % at {:.2} m/s",
            self.near_doors * 100.0,
            self.door_speed
        )
    }
}

/// Where the time between `from_s` and `to_s` went, from the trail (sampled evenly).
fn where_time_goes(
    trail: &[rolland_run::recorder::TrailPoint],
    doors: &[rolland_routegraph::Door],
    from_s: f64,
    to_s: f64,
) -> TimeShares {
    let pts: Vec<_> = trail
        .iter()
        .filter(|p| (from_s..=to_s).contains(&p.t_s))
        .collect();
    let n = pts.len().max(1) as f64;
    let mut bands = [0.0; 4];
    let (mut near, mut near_v) = (0.0, 0.0);
    for p in &pts {
        let v = p.v.abs();
        let band = [0.05, 0.3, 0.6].iter().filter(|&&b| v >= b).count();
        bands[band] += 1.0 / n;
        if doors
            .iter()
            .any(|d| (d.at[0] - p.x).hypot(d.at[1] - p.y) <= 1.0)
        {
            near += 1.0;
            near_v += v;
        }
    }
    TimeShares {
        bands,
        near_doors: near / n,
        door_speed: near_v / near.max(1.0),
    }
}

/// The process set reads its scenario from a file: the tour as this run drives it (its
/// places, laps and duration) is written into the output folder, its map paths made absolute.
fn realtime_tour(
    args: &LongRunArgs,
    out: &Output,
    prepared: &crate::Prepared,
) -> Result<(RunArgs, crate::Prepared), String> {
    let path = &args.scenario;
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut doc: toml::Table = text
        .parse()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let s = &prepared.scenario;
    let tour = s.tour.as_ref().ok_or("the scenario has no [tour]")?;
    doc.insert("duration_s".into(), toml::Value::Float(s.duration_s));
    if let Some(t) = doc.get_mut("tour").and_then(|t| t.as_table_mut()) {
        let places = tour.places.iter().map(|p| toml::Value::String(p.clone()));
        t.insert("places".into(), toml::Value::Array(places.collect()));
        t.insert("laps".into(), toml::Value::Integer(tour.laps.into()));
    }
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    if let Some(w) = doc.get_mut("world").and_then(|w| w.as_table_mut()) {
        for key in ["map", "annotations"] {
            if let Some(toml::Value::String(f)) = w.get_mut(key) {
                *f = dir.join(&*f).display().to_string();
            }
        }
    }
    let written = out.dir.join(format!("{}.scenario.toml", out.stem));
    write_file(&written, &doc.to_string())?;
    let run_args = RunArgs {
        lockstep: false,
        run_id: Some(format!("longrun{}", std::process::id())),
        ..RunArgs::lockstep_run(args.deployment.clone(), written, out.dir.join("run.json"))
    };
    let prepared = prepare(&run_args)?;
    Ok((run_args, prepared))
}
