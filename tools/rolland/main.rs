//! `rolland`: run a deployment (real processes or lockstep), clear a latched stop.
//!
//! ```text
//! rolland run [DEPLOYMENT] [--scenario FILE] [--report FILE] [--duration S] [--lockstep]
//! rolland clear [--run-id ID]
//! rolland latency [DEPLOYMENT] [--run-id ID] [--duration S] [--json FILE] [--watch]
//! rolland record FILE.mcap [DEPLOYMENT] [--scenario FILE] [--run-id ID] [--duration S]
//! rolland replay FILE.mcap [DEPLOYMENT] [--report FILE]
//! rolland fault ACTION [--run-id ID] [--process P] [--topic T] [--fraction F] [--delay-ms D] [--duration S]
//! rolland experiment door [--planner cbcpp|dwa|nd|all] [--report FILE] [--realtime]
//! rolland experiment head-joystick [--participants N] [--participant untrained|trained] [--safety brake|assist] [--report FILE]
//! rolland experiment routes [--participants N] [--participant untrained|trained] [--report FILE]
//! rolland experiment bci [--snr DB] [--snrs A,B,…] [--looks N] [--drives N] [--quick] [--report FILE]
//! ```

mod attach;
mod bci_experiment;
mod descriptions_experiment;
mod doors;
mod drive;
mod exact_replay;
mod experiment;
mod fault;
mod foxglove_bridge;
mod goto;
mod head_experiment;
mod latency;
mod long_run;
mod realtime;
mod record;
mod route_graph;
mod routes_experiment;
mod swing_experiment;
mod taps;
mod view;
mod voronoi_experiment;

use clap::{Parser, Subcommand};
use rolland_process::params::parse_params;
use rolland_process::{check_section, Process, Setting};
use rolland_run::report::Report;
use rolland_run::{lockstep, svg};
use rolland_runtime::Deployment;
use rolland_safety::{SafetyParams, SafetyState};
use rolland_world::scenario::{FaultAction, Scenario};
use rolland_world::{Footprint, OccupancyMap};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The project's file `rel` (`rt_config/sim.toml`, `scenarios/office_demo.toml`) for a
/// default argument, wherever `rolland` is started from: under `$ROLLAND_HOME`, else in the
/// current folder, else in the checkout the executable was built in (`target/release/rolland`
/// sits two folders below it). Not found: `rel` as it is, and [`not_found_hint`] says why.
pub fn project_file(rel: &str) -> PathBuf {
    let home = std::env::var_os("ROLLAND_HOME").map(PathBuf::from);
    let exe = std::env::current_exe()
        .ok()
        .and_then(|e| e.canonicalize().ok());
    let beside_exe = exe
        .iter()
        .flat_map(|e| e.ancestors().skip(1).take(4).map(Path::to_path_buf))
        .collect::<Vec<_>>();
    home.into_iter()
        .chain(std::iter::once(PathBuf::from(".")))
        .chain(beside_exe)
        .map(|dir| dir.join(rel))
        .find(|p| p.is_file())
        .unwrap_or_else(|| PathBuf::from(rel))
}

/// For a file that does not exist: where a default was looked for, and how to give it.
pub fn not_found_hint(path: &Path) -> Option<String> {
    (!path.exists()).then(|| {
        format!(
            "{}: not found (looked under $ROLLAND_HOME, in the current folder and in the checkout \
             beside the rolland executable); give the file's path, or set ROLLAND_HOME to the \
             project's folder",
            path.display()
        )
    })
}

#[derive(Parser)]
#[command(
    name = "rolland",
    about = "Rolland wheelchair navigation: run the process set, clear stops"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Start the supervisor with a deployment and a scenario; write the report and an SVG.
    Run(RunArgs),
    /// Be the head tracker from the keyboard, against the running simulation.
    Drive(drive::DriveArgs),
    /// Ask a running set's hmi to calibrate the head joystick again.
    Calibrate {
        #[arg(long)]
        run_id: String,
    },
    /// Drive a running set to a named place of its floor plan (or `--cancel` the journey).
    Goto {
        /// A place, room or region of the world's annotations.
        #[arg(required_unless_present = "cancel")]
        place: Option<String>,
        #[arg(long)]
        run_id: String,
        #[arg(long)]
        cancel: bool,
    },
    /// Drive a running set where a route description leads ("leave the room, turn left, take
    /// the first door on the left"), interpreted on its floor plan from where the chair is.
    Describe {
        /// The description (docs/DRIVING.md, "Describing the route").
        text: String,
        #[arg(long)]
        run_id: String,
    },
    /// Name the place where the chair of a running set stands (thesis A.1 §8): the name goes
    /// into the floor plan's annotation file and works at once in goto, descriptions and the
    /// route choice.
    Annotate {
        /// The name (unique on the floor plan, up to 24 bytes).
        name: String,
        #[arg(long)]
        run_id: String,
    },
    /// Reproducible experiments from the thesis.
    #[command(subcommand)]
    Experiment(Experiment),
    /// Build the route graph of an annotated floor plan (JSON + SVG); find a route by name.
    RouteGraph(route_graph::RouteGraphArgs),
    /// Profile rates, execution times and the sensor-to-wheels latency of a run.
    Latency(latency::LatencyArgs),
    /// Record every topic of a run to MCAP (exact, and in Foxglove's schemas to look at).
    Record(record::RecordArgs),
    /// Serve a running set live to Foxglove (its WebSocket protocol).
    View(view::ViewArgs),
    /// Replay a recording's sensor and user inputs into a deployment; compare safety verdicts.
    Replay(record::ReplayArgs),
    /// Inject a fault into a running deployment (docs/ON_THE_CHAIR.md's fault table).
    Fault(fault::FaultArgs),
    /// Clear a latched safe stop (refused while a critical process is not up).
    Clear {
        /// The run to clear (printed by `rolland run`; default: the deployment name `sim`).
        #[arg(long, default_value = "sim")]
        run_id: String,
    },
    /// What this machine offers a deployment's real-time settings (kernel preemption, RT
    /// throttling, memlock, FIFO priorities, CPU governor, isolated CPUs) and what to change.
    /// Fails if the machine would refuse a setting the deployment asks for.
    CheckRt {
        /// The deployment (default: the chair's, rt_config/rolland3.toml).
        deployment: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum Experiment {
    /// Thesis Table 4.1: entering a narrow door from a corridor, four configurations.
    Door(experiment::DoorArgs),
    /// The door benchmark: door width × corridor width × wall × start distance, per planner.
    Doors(doors::DoorsArgs),
    /// Seeded cluttered rooms (boxes and table legs) between start and goal.
    Clutter(doors::ClutterArgs),
    /// The local Voronoi graph's stability, standing and driving along the office corridor.
    Voronoi(voronoi_experiment::VoronoiArgs),
    /// The long run (thesis §4.2.4): a tour of the built-in building's named places.
    LongRun(long_run::LongRunArgs),
    /// Thesis A.6 Table 1: simulated participants on the s-shaped course with a hand
    /// joystick, the basic and the refined head joystick.
    HeadJoystick(head_experiment::HeadArgs),
    /// Thesis A.8 / §3.3: the SSVEP BCI's accuracy, false commands and ITR against SNR, and
    /// drives through the building's hallways by its four directional commands.
    Bci(bci_experiment::BciArgs),
    /// Thesis A.7's route-selection trial: simulated participants choose routes by head
    /// gestures along the lab course.
    Routes(routes_experiment::RoutesArgs),
    /// Thesis §3.1.2 / A.4 §5: coarse route descriptions interpreted by Algorithm 2 on the
    /// building's route graph; accuracy and time per description.
    Descriptions(descriptions_experiment::DescriptionsArgs),
    /// The swing census: random starts 5–40 cm from a wall, one hard turning command held
    /// (forward and reversing), per safety mode and without the check.
    Swing(swing_experiment::SwingArgs),
    /// Reckless users: 40 s episodes from near walls and corridor ends, a new full-speed
    /// command every 0.8–2 s, per safety mode and without the check.
    Reckless(swing_experiment::RecklessArgs),
}

#[derive(clap::Args, Clone)]
pub struct RunArgs {
    /// Deployment file.
    #[arg(default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    /// Scenario file (world, start pose, scripted user, goals, faults).
    #[arg(long, default_value_os_t = crate::project_file("scenarios/office_demo.toml"))]
    pub scenario: PathBuf,
    /// Report file (JSON); the SVG is written beside it.
    #[arg(long, default_value = "target/rolland-report.json")]
    pub report: PathBuf,
    /// Run this long instead of the scenario's duration, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Run the whole set in this process on simulated time (deterministic).
    #[arg(long)]
    pub lockstep: bool,
    /// The run's iceoryx2 identity (prefix and root); default: the deployment's name.
    #[arg(long)]
    pub run_id: Option<String>,
    /// No live status line.
    #[arg(long)]
    pub quiet: bool,
}

impl RunArgs {
    /// A quiet lockstep run an experiment makes, its report at `report`.
    pub fn lockstep_run(deployment: PathBuf, scenario: PathBuf, report: PathBuf) -> Self {
        Self {
            deployment,
            scenario,
            report,
            duration: None,
            lockstep: true,
            run_id: None,
            quiet: true,
        }
    }

    /// A quiet run started by another tool (latency, record, replay) under its own run id.
    pub fn quiet_run(deployment: PathBuf, scenario: PathBuf, duration: Option<f64>) -> Self {
        Self {
            deployment,
            scenario,
            report: PathBuf::from("target/rolland-report.json"),
            duration,
            lockstep: false,
            run_id: None,
            quiet: true,
        }
    }
}

/// `rolland check-rt`: the table, and an error if the deployment would be refused here.
fn check_rt(deployment: Option<PathBuf>) -> Result<(), String> {
    use rolland_runtime::rt_check::{evaluate, table, MachineFacts, Needs, Verdict};
    let path = deployment.unwrap_or_else(|| project_file("rt_config/rolland3.toml"));
    let d = Deployment::load(&path).map_err(|e| e.to_string())?;
    let needs = Needs::of(&d);
    let rows = evaluate(&MachineFacts::read(), &needs);
    println!("{}: what this machine offers it\n", path.display());
    print!("{}", table(&rows));
    let refused: Vec<&str> = rows
        .iter()
        .filter(|r| r.verdict == Verdict::Refused)
        .map(|r| r.item)
        .collect();
    match (refused.is_empty(), needs.strict) {
        (true, _) => Ok(()),
        (false, strict) => Err(format!(
            "this machine refuses the deployment's {}{}",
            refused.join(", "),
            if strict {
                " (strict: the set would not start)"
            } else {
                " (the set would run without them)"
            }
        )),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Drive(args) => drive::command(&args),
        Command::Calibrate { run_id } => drive::calibrate(&run_id),
        Command::Goto {
            place,
            run_id,
            cancel,
        } => goto::goto(place.as_deref().filter(|_| !cancel), &run_id),
        Command::Describe { text, run_id } => goto::describe(&text, &run_id),
        Command::Annotate { name, run_id } => goto::annotate(&name, &run_id),
        Command::Clear { run_id } => realtime::clear(&run_id),
        Command::CheckRt { deployment } => check_rt(deployment),
        Command::Fault(args) => fault::command(&args),
        Command::Latency(args) => latency::command(&args),
        Command::RouteGraph(args) => route_graph::command(&args),
        Command::Record(args) => record::record(&args),
        Command::View(args) => view::view(&args),
        Command::Replay(args) if args.exact => exact_replay::replay(&args),
        Command::Replay(args) => record::replay(&args),
        Command::Experiment(Experiment::Door(args)) => experiment::door(&args),
        Command::Experiment(Experiment::Doors(args)) => doors::doors(&args),
        Command::Experiment(Experiment::Clutter(args)) => doors::clutter(&args),
        Command::Experiment(Experiment::Voronoi(args)) => voronoi_experiment::voronoi(&args),
        Command::Experiment(Experiment::Bci(args)) => bci_experiment::bci(&args),
        Command::Experiment(Experiment::Routes(args)) => routes_experiment::routes(&args),
        Command::Experiment(Experiment::Descriptions(args)) => {
            descriptions_experiment::descriptions(&args)
        }
        Command::Experiment(Experiment::LongRun(args)) => long_run::long_run(&args),
        Command::Experiment(Experiment::Swing(args)) => swing_experiment::swing(&args),
        Command::Experiment(Experiment::Reckless(args)) => swing_experiment::reckless(&args),
        Command::Experiment(Experiment::HeadJoystick(args)) => {
            head_experiment::head_joystick(&args)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rolland: {e}");
            ExitCode::from(2)
        }
    }
}

/// Everything a run needs, loaded and checked before anything starts.
pub struct Prepared {
    pub deployment: Deployment,
    pub chair: rolland_chair::ChairConfig,
    pub scenario: Scenario,
    pub world: OccupancyMap,
    /// `brake`, `assist` or `off`, from the safety process's parameters.
    pub safety_mode: String,
}

/// A quiet lockstep run of `args` (deployment, scenario): its report and trace.
pub fn lockstep_of(args: &RunArgs) -> Result<(Report, rolland_run::recorder::RunTrace), String> {
    let p = prepare(args)?;
    lockstep::run_lockstep(&p.deployment, &p.chair, &p.scenario, &p.world)
}

pub fn prepare(args: &RunArgs) -> Result<Prepared, String> {
    for file in [&args.deployment, &args.scenario] {
        if let Some(hint) = not_found_hint(file) {
            return Err(hint);
        }
    }
    let deployment = Deployment::load(&args.deployment).map_err(|e| e.to_string())?;
    let chair =
        rolland_chair::load_chair_file(&deployment.chair_path).map_err(|e| e.to_string())?;
    let mut scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let names: Vec<&str> = deployment.processes.keys().map(String::as_str).collect();
    scenario
        .check_processes(&names)
        .map_err(|e| e.to_string())?;
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!(
                "--duration {d}: must be a positive number of seconds"
            ));
        }
        scenario.duration_s = d;
    }
    // Every declared process's section is checked here too (parameters, triggers), so a typo
    // stops the run before it starts rather than leaving a process that cannot start.
    let declarations = rolland_run::declarations::<rolland_messages::Census>();
    for (name, p) in &deployment.processes {
        let Some(d) = declarations.iter().find(|d| d.binary() == p.binary) else {
            continue; // not a declared process (a test fixture): it checks itself
        };
        let setting = Setting {
            name,
            chair: &chair,
            epoch_ns: 0,
            now_ns: 0,
            scenario: Some(&scenario),
            world: None,
            live: false,
            run_dir: None,
            deployment: rolland_shell::facts(&deployment, &chair),
        };
        check_section(d.as_ref(), &p.params, &p.triggers, &setting)
            .map_err(|e| format!("{}: {e}", deployment.path.display()))?;
    }
    let footprint = Footprint::new(&chair.geometry.footprint, 0.0125);
    let world = scenario.load_world(&footprint).map_err(|e| e.to_string())?;
    let safety_mode = deployment
        .processes
        .iter()
        .find(|(_, p)| p.binary == SafetyState::BINARY)
        .and_then(|(n, p)| parse_params::<SafetyParams>(&p.params, n).ok())
        .map(|s| {
            if s.obstacle_check() {
                s.mode.name().to_string()
            } else {
                "off".to_string()
            }
        })
        .unwrap_or_else(|| "none".into());
    Ok(Prepared {
        deployment,
        chair,
        scenario,
        world,
        safety_mode,
    })
}

fn run(args: &RunArgs) -> Result<(), String> {
    let prepared = prepare(args)?;
    let skipped = prepared
        .scenario
        .faults
        .iter()
        .filter(|f| f.action.topic_kind().is_some() || f.action == FaultAction::Hog)
        .count();
    if args.lockstep && skipped > 0 {
        eprintln!(
            "rolland: warning: the lockstep runner carries out only kill, stop, cont and clear: {skipped} topic or hog fault(s) of the scenario are skipped"
        );
    }
    let (mut report, mut trace) = if args.lockstep {
        lockstep::run_lockstep(
            &prepared.deployment,
            &prepared.chair,
            &prepared.scenario,
            &prepared.world,
        )?
    } else {
        realtime::run(args, &prepared)?
    };
    trace.goals = prepared.scenario.goals.iter().map(|g| g.pose).collect();
    let svg_path = args.report.with_extension("svg");
    let title = format!(
        "{} — {} ({}), {:.1} s, {:.2} m, {} collision(s), {} stop(s)",
        report.scenario,
        report.deployment,
        report.mode,
        report.duration_s,
        report.distance_m,
        report.collisions,
        report.stops.len()
    );
    write_svg(&svg_path, &prepared, &trace, &title)?;
    report.svg = Some(svg_path.display().to_string());
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write_file(&args.report, &(json + "\n"))?;
    print_summary(&report, &args.report);
    Ok(())
}

/// The SVG of a run in its world.
pub fn write_svg(
    path: &Path,
    prepared: &Prepared,
    trace: &rolland_run::recorder::RunTrace,
    title: &str,
) -> Result<(), String> {
    let footprint = &prepared.chair.geometry.footprint;
    write_file(path, &svg::render(&prepared.world, footprint, trace, title))
}

pub fn write_file(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn print_summary(r: &Report, path: &Path) {
    println!(
        "{} ({}): {:.1} s, {:.2} m driven, {} collision(s), min clearance {:.2} m, final pose [{:.2}, {:.2}, {:.2}]",
        r.scenario, r.mode, r.duration_s, r.distance_m, r.collisions, r.min_clearance_m, r.final_pose[0], r.final_pose[1], r.final_pose[2]
    );
    for s in &r.stops {
        let after = s
            .stopped_after_ms
            .map(|v| format!("{v:.0} ms"))
            .unwrap_or_else(|| "never".into());
        println!(
            "  stop at {:.2} s: {} — at rest after {after}",
            s.t_s, s.cause
        );
    }
    let l = &r.latency_ms.scan_to_cmd_safe;
    println!(
        "  scan → cmd/safe: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms ({} scans)",
        l.p50, l.p99, l.max, l.samples
    );
    let soak = &r.soak;
    let growth = soak
        .memory
        .iter()
        .max_by_key(|(_, m)| m.growth_kb)
        .map(|(n, m)| format!("largest growth {} kB ({n})", m.growth_kb))
        .unwrap_or_default();
    println!(
        "  deadline misses: {}; memory: {} {growth}",
        soak.deadline_misses,
        match soak.memory_flat {
            Some(true) => "flat",
            Some(false) => "GROWING",
            None => "not sampled",
        }
    );
    println!("  report: {}", path.display());
}
