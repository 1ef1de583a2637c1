//! `rolland experiment long-run`: the thesis's long run (§4.2.4, Fig. 4.3: 1110 m in 38 min,
//! 0.49 m/s) in the built-in building — a tour of its named places (scenarios/building_tour.toml)
//! `--laps` times round, lockstep. Reports distance, time, mean speed, localisation error,
//! safety interventions, replans, collisions, every journey, and the SVG of the tour.

use crate::doors::Output;
use crate::{prepare, write_file, write_svg, RunArgs};
use rolland_run::lockstep;
use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct LongRunArgs {
    /// Report (JSON); the text table and the SVG are written beside it.
    #[arg(long, default_value = "long-run.json")]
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
    let finish = lockstep::Finish::AfterJourneys(total);
    let (report, trace) = lockstep::run_lockstep_until(
        &prepared.deployment,
        &prepared.chair,
        &prepared.scenario,
        &prepared.world,
        finish,
    )?;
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
    let l = &report.localisation;
    let mut text = format!(
        "long run: {} ({} journeys asked)\n\
         distance {:.1} m, time {:.1} s ({:.1} min), mean speed {:.2} m/s (thesis: 1110 m, 38 min, 0.49 m/s)\n\
         places reached {reached} of {total}, replans {replans}, collisions {}\n\
         localisation: mean error {:.1} cm, largest {:.1} cm, heading {:.2}°, lost {:.1} s\n\
         safety: interventions {:.1} s, braking {:.1} s\n\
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
