//! `rolland experiment routes`: thesis A.7's route-selection trial. Simulated participants
//! (15 runs, as the thesis's five participants' three each) choose routes from the display
//! by head gestures (`[user] model = "routes"`) along the ≈ 25 m s-shaped `lab_course` of the
//! head-joystick experiment — coffee area, 13 m of corridor, a narrow entrance. Per run:
//! completed (at the course's end) or aborted, time, length, gestures counted, selection
//! errors (gestures the participant gave the wrong way, moving the highlight off the route they
//! want, `SimTruth::wrong_choices`), stops because
//! the route driven vanished from the set (the thesis's two Voronoi aborts), collisions.
//! Thesis: 3 of 15 runs aborted (one map-reading, two Voronoi instability).

use crate::head_experiment::{measure, scenario_text, Interface};
use crate::{write_file, RunArgs};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Clone)]
pub struct RoutesArgs {
    /// Runs (simulated participants; the thesis had 15 runs).
    #[arg(long, default_value_t = 15)]
    pub participants: u64,
    /// `untrained` (the thesis's participants: a nod the wrong way one time in ten) or
    /// `trained`.
    #[arg(long, default_value = "untrained")]
    pub participant: String,
    /// Table file (JSON); the text table and the SVG of all paths are written beside it.
    #[arg(long, default_value = "target/routes-experiment.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
}

const ROUTES: Interface = Interface {
    name: "route choice by head gestures",
    model: "routes",
    head: "",
    colour: "#ff7f0e",
    thesis: [f64::NAN; 4],
};
/// Completed: within 1 m of the course's end (where a route chooser stops), in the end room.
const ARRIVED_M: f64 = 1.0;

#[derive(Serialize)]
struct Run {
    participant: u64,
    completed: bool,
    time_s: f64,
    length_m: f64,
    speed_mps: f64,
    gestures: u32,
    selection_errors: u32,
    route_vanished: u32,
    collisions: u32,
    final_pose: [f64; 3],
}

pub fn routes(args: &RoutesArgs) -> Result<(), String> {
    if !(1..=100).contains(&args.participants) {
        return Err("--participants: must be within 1..=100".into());
    }
    if !["untrained", "trained"].contains(&args.participant.as_str()) {
        return Err("--participant: expected untrained or trained".into());
    }
    let dir = args
        .report
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let stem = crate::experiment::stem(&args.report, "routes-experiment");
    let runs_dir = dir.join(format!("{stem}-runs"));
    let mut runs = Vec::new();
    let mut paths = Vec::new();
    for participant in 1..=args.participants {
        eprint!("[{participant}/{}] route choice … ", args.participants);
        let scenario = runs_dir.join(format!("{stem}-{participant}.scenario.toml"));
        write_file(
            &scenario,
            &scenario_text(&ROUTES, &args.participant, participant),
        )?;
        let report = runs_dir.join(format!("{stem}-{participant}.json"));
        let run_args = RunArgs::lockstep_run(args.deployment.clone(), scenario, report);
        let (report, trace) = crate::lockstep_of(&run_args)?;
        let m = measure(participant, &trace.trail, &report, ARRIVED_M);
        let run = Run {
            participant,
            completed: m.arrived,
            time_s: m.time_s,
            length_m: m.length_m,
            speed_mps: m.speed_mps,
            gestures: report.hmi.choice_commands,
            selection_errors: report.hmi.wrong_choices,
            route_vanished: report.hmi.route_vanished,
            collisions: report.collisions,
            final_pose: report.final_pose,
        };
        eprintln!(
            "{} in {:.0} s, {} gestures",
            if run.completed {
                "completed"
            } else {
                "ABORTED"
            },
            run.time_s,
            run.gestures
        );
        paths.push(trace.trail.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>());
        runs.push(run);
    }
    let svg = dir.join(format!("{stem}.svg"));
    let world = rolland_world::builtin_world("lab_course").ok_or("no lab_course world")?;
    let title = format!(
        "{}: {} {} participants",
        ROUTES.name, args.participants, args.participant
    );
    write_file(
        &svg,
        &rolland_run::svg::render_paths(&world, &[(ROUTES.name, ROUTES.colour, paths)], &title),
    )?;
    let text = text(&runs);
    print!("{text}");
    write_file(&args.report.with_extension("txt"), &text)?;
    let json = serde_json::json!({ "participant": args.participant, "runs": runs });
    write_file(&args.report, &format!("{json:#}\n"))?;
    println!("table: {}, paths: {}", args.report.display(), svg.display());
    Ok(())
}

fn text(runs: &[Run]) -> String {
    let mut t = String::from(
        "run  completed  time s  length m  speed m/s  gestures  selection errors  route vanished  collisions\n",
    );
    for r in runs {
        let _ = writeln!(
            t,
            "{:>3}  {:>9}  {:>6.1}  {:>8.1}  {:>9.2}  {:>8}  {:>16}  {:>14}  {:>10}",
            r.participant,
            if r.completed { "yes" } else { "ABORTED" },
            r.time_s,
            r.length_m,
            r.speed_mps,
            r.gestures,
            r.selection_errors,
            r.route_vanished,
            r.collisions
        );
    }
    let done: Vec<&Run> = runs.iter().filter(|r| r.completed).collect();
    let mean =
        |f: &dyn Fn(&Run) -> f64| done.iter().map(|r| f(r)).sum::<f64>() / done.len().max(1) as f64;
    let _ = writeln!(
        t,
        "aborted {} of {} (thesis A.7: 3 of 15); completed runs: {:.1} s, {:.1} m, {:.2} m/s, {:.1} gestures, {:.1} selection errors",
        runs.len() - done.len(),
        runs.len(),
        mean(&|r| r.time_s),
        mean(&|r| r.length_m),
        mean(&|r| r.speed_mps),
        mean(&|r| r.gestures as f64),
        mean(&|r| r.selection_errors as f64)
    );
    t
}
