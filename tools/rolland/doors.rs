//! `rolland experiment doors`: the door benchmark — a corridor with a door off it, swept over
//! door width, corridor width, the wall the door is in and the start distance, driven by each
//! planner in lockstep, and tabulated as a matrix of reached / stuck / no path / collision
//! with the time per cell; every cell first asks whether the chair fits at all
//! ([`rolland_world::fits`]). `rolland experiment clutter` drives seeded cluttered rooms.

use crate::experiment::{params_of, stem, GOAL_AT_S, REACHED_HEADING_DEG, REACHED_POSITION_M};
use crate::{prepare, write_file, write_svg, RunArgs};
use rolland_navigation::planning::PlanningParams;
use rolland_run::lockstep;
use rolland_world::{DoorSide, DoorWorld, Footprint};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

#[derive(clap::Args, Clone)]
pub struct DoorsArgs {
    /// Planner: combined (the default planner), cbcpp, dwa, nd, or all four.
    #[arg(long, default_value = "all")]
    pub planner: String,
    /// Matrix file (JSON); the text matrix and one SVG per failed run are written beside it.
    #[arg(long, default_value = "target/doors-experiment.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    /// The short sweep (CI): doors 0.8/0.9/1.0 m, corridors 1.1/1.3/2.3 m, right wall,
    /// starts 0/2/4 m.
    #[arg(long)]
    pub quick: bool,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

#[derive(clap::Args, Clone)]
pub struct ClutterArgs {
    #[arg(long, default_value = "combined")]
    pub planner: String,
    /// Seeded episodes.
    #[arg(long, default_value_t = 200)]
    pub episodes: u64,
    #[arg(long, default_value = "target/clutter-experiment.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long)]
    pub jobs: Option<usize>,
}

const DOORS_M: [f64; 5] = [0.80, 0.85, 0.90, 1.00, 1.20];
const CORRIDORS_M: [f64; 5] = [1.1, 1.3, 1.5, 1.8, 2.3];
const STARTS_M: [f64; 5] = [0.0, 1.0, 2.0, 3.0, 4.0];
const QUICK_DOORS_M: [f64; 3] = [0.80, 0.90, 1.00];
const QUICK_CORRIDORS_M: [f64; 3] = [1.1, 1.3, 2.3];
const QUICK_STARTS_M: [f64; 3] = [0.0, 2.0, 4.0];
const DOOR_X_M: f64 = 2.0;
/// The goal: 1 m into the room, on the door's centre line, facing into the room.
const GOAL_DEPTH_M: f64 = 1.0;
/// A run ends this long after planning reports the goal reached (the chair at rest on it).
const END_AFTER_REACHED_S: f64 = 2.0;
/// The margin the fit test keeps: the safety layer's.
const FIT_MARGIN_M: f64 = 0.01;

/// One cell of the matrix for one planner.
#[derive(Debug, Clone, Serialize)]
pub struct DoorCell {
    pub planner: String,
    pub door_m: f64,
    pub corridor_m: f64,
    pub side: String,
    /// From the chair's front to the door's near jamb along the corridor, m.
    pub start_m: f64,
    /// Whether the chair fits from the start to the goal at all (the fit test).
    pub fits: bool,
    /// Whether it fits keeping the default planner's clearance (3.34 cm) instead of the
    /// safety layer's 1 cm: where not, the default planner cannot be expected through.
    pub fits_with_clearance: bool,
    /// `reached`, `stuck` (not reached by the end, no collision), `no path` (planning's last
    /// word), `collision`.
    pub outcome: String,
    /// To planning's arrival, or the whole run, s.
    pub time_s: f64,
    pub collisions: u32,
    pub reversals: u32,
    pub back_offs: u32,
    pub manoeuvre_cycles: u64,
    pub autonomous_braking_ms: f64,
    pub min_clearance_m: f64,
    pub svg: Option<String>,
}

struct Case {
    planner: String,
    world: DoorWorld,
    start_m: f64,
    /// How far the footprint reaches ahead of base_link, m.
    front_m: f64,
}

impl Case {
    /// The chair's front `start_m` before the door's near jamb, on the corridor's centre line
    /// (so the jambs are in the front scanner's view from the start: beside the chair they
    /// would be in neither scanner's, and a chair switched on there would not know them).
    fn start(&self) -> [f64; 3] {
        let x = DOOR_X_M - self.start_m - self.front_m;
        [x, self.world.corridor_m / 2.0, 0.0]
    }
    fn goal(&self) -> [f64; 3] {
        let (face, into) = self.world.wall();
        let [x, _] = self.world.door_centre();
        let heading = into * std::f64::consts::FRAC_PI_2;
        [x, face + into * GOAL_DEPTH_M, heading]
    }
    /// Time enough for a door that takes manoeuvres (the runs end once the goal is reached).
    fn duration_s(&self) -> f64 {
        90.0 + 10.0 * self.start_m
    }
    fn name(&self) -> String {
        format!(
            "{}-d{:.0}-c{:.0}-{}-s{:.0}",
            self.planner,
            self.world.door_m * 100.0,
            self.world.corridor_m * 100.0,
            side_name(self.world.side),
            self.start_m
        )
    }
}

fn side_name(s: DoorSide) -> &'static str {
    match s {
        DoorSide::Right => "right",
        DoorSide::Left => "left",
    }
}

pub fn planners(arg: &str, all: &[&'static str]) -> Result<Vec<String>, String> {
    match arg {
        "all" => Ok(all.iter().map(|s| s.to_string()).collect()),
        p if all.contains(&p) => Ok(vec![p.to_string()]),
        other => Err(format!(
            "--planner {other}: expected {} or all",
            all.join(", ")
        )),
    }
}

pub fn doors(args: &DoorsArgs) -> Result<(), String> {
    let planners = planners(&args.planner, &["combined", "cbcpp", "dwa", "nd"])?;
    let (doors, corridors, sides, starts): (&[f64], &[f64], &[DoorSide], &[f64]) = if args.quick {
        (
            &QUICK_DOORS_M,
            &QUICK_CORRIDORS_M,
            &[DoorSide::Right],
            &QUICK_STARTS_M,
        )
    } else {
        (
            &DOORS_M,
            &CORRIDORS_M,
            &[DoorSide::Right, DoorSide::Left],
            &STARTS_M,
        )
    };
    let chair = Deployment::chair_of(&args.deployment)?;
    let front_m = chair.footprint_bounds()[1];
    let mut cases = Vec::new();
    for planner in &planners {
        for &door_m in doors {
            for &corridor_m in corridors {
                for &side in sides {
                    for &start_m in starts {
                        cases.push(Case {
                            planner: planner.clone(),
                            world: DoorWorld {
                                door_m,
                                corridor_m,
                                side,
                                door_x_m: DOOR_X_M,
                                dead_end_x_m: None,
                            },
                            start_m,
                            front_m,
                        });
                    }
                }
            }
        }
    }
    let out = Output::new(&args.report, "doors-experiment")?;
    let fp = Footprint::new(&chair.geometry.footprint, 0.025);
    // The geometry decides the fit, not the planner: once per geometry.
    let geometries = cases.len() / planners.len().max(1);
    let clearance = PlanningParams::default().clearance_m();
    let fit_of = run_parallel(args.jobs, &cases[..geometries], |_, c| {
        let map = c.world.map();
        let fits = |margin| rolland_world::fits(&map, &fp, c.start(), c.goal(), margin);
        let physically = fits(FIT_MARGIN_M);
        Ok((physically, physically && fits(clearance)))
    })?;
    let fits: Vec<(bool, bool)> = (0..cases.len()).map(|i| fit_of[i % geometries]).collect();
    let total = cases.len();
    let done = AtomicUsize::new(0);
    let cells = run_parallel(args.jobs, &cases, |i, c| {
        let cell = run_case(args, &out, c, fits[i]);
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Ok(cell) = &cell {
            eprintln!(
                "[{n}/{total}] {}: {} ({:.1} s){}",
                c.name(),
                cell.outcome,
                cell.time_s,
                if cell.fits { "" } else { ", does not fit" }
            );
        }
        cell
    })?;
    let text = matrix_text(&cells);
    print!("{text}");
    write_file(&args.report.with_extension("txt"), &text)?;
    let json = serde_json::to_string_pretty(&cells).map_err(|e| e.to_string())?;
    write_file(&args.report, &(json + "\n"))?;
    println!("matrix: {}", args.report.display());
    Ok(())
}

/// Where the runs' files go: beside the report, in `<stem>-runs/`.
pub struct Output {
    pub dir: PathBuf,
    pub stem: String,
}

impl Output {
    pub fn new(report: &Path, default: &str) -> Result<Self, String> {
        let stem = stem(report, default);
        let parent = report.parent().map(Path::to_path_buf).unwrap_or_default();
        let dir = parent.join(format!("{stem}-runs"));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Self { dir, stem })
    }
}

/// The deployment with `planner` set, written into the output folder (once per planner; safe
/// to call from the runs' threads at once).
pub fn deployment_for(deployment: &Path, out: &Output, planner: &str) -> Result<PathBuf, String> {
    let path = out
        .dir
        .join(format!("{}-{planner}.deployment.toml", out.stem));
    if path.exists() {
        return Ok(path);
    }
    let mut table = crate::experiment::deployment_table(deployment)?;
    let name = planning_process(deployment)?;
    if let Some(params) = params_of(&mut table, &name) {
        params.insert("planner".into(), planner.to_string().into());
        crate::experiment::planner_speeds(params);
    }
    let text = toml::to_string(&table).map_err(|e| e.to_string())?;
    // Written beside it and renamed into place: runs on other threads that find it see it
    // whole (they read a half-written one before).
    static WRITER: AtomicUsize = AtomicUsize::new(0);
    let n = WRITER.fetch_add(1, Ordering::Relaxed);
    let partial = path.with_extension(format!("toml.{n}.part"));
    write_file(&partial, &text)?;
    std::fs::rename(&partial, &path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

fn planning_process(deployment: &Path) -> Result<String, String> {
    let d = rolland_runtime::Deployment::load(deployment).map_err(|e| e.to_string())?;
    d.processes
        .iter()
        .find(|(_, p)| p.binary == "rolland-planning")
        .map(|(n, _)| n.clone())
        .ok_or_else(|| {
            format!(
                "{}: no process runs `rolland-planning`",
                deployment.display()
            )
        })
}

struct Deployment;

impl Deployment {
    fn chair_of(path: &Path) -> Result<rolland_chair::ChairConfig, String> {
        let d = rolland_runtime::Deployment::load(path).map_err(|e| e.to_string())?;
        rolland_chair::load_chair_file(&d.chair_path).map_err(|e| e.to_string())
    }
}

/// Runs `f` over `items` on `jobs` threads (default: the cores), results in order.
pub fn run_parallel<T: Sync, R: Send>(
    jobs: Option<usize>,
    items: &[T],
    f: impl Fn(usize, &T) -> Result<R, String> + Sync,
) -> Result<Vec<R>, String> {
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 64);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<R, String>>>> =
        Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = f(i, item);
                if let Ok(mut all) = results.lock() {
                    all[i] = Some(r);
                }
            });
        }
    });
    let all = results
        .into_inner()
        .map_err(|_| "a run panicked".to_string())?;
    all.into_iter()
        .map(|r| r.unwrap_or_else(|| Err("a run did not finish".into())))
        .collect()
}

/// `fits`: physically, and keeping the default planner's clearance.
fn run_case(
    args: &DoorsArgs,
    out: &Output,
    c: &Case,
    fits: (bool, bool),
) -> Result<DoorCell, String> {
    let deployment = deployment_for(&args.deployment, out, &c.planner)?;
    let (start, goal) = (c.start(), c.goal());
    let w = &c.world;
    let scenario = format!(
        "name = \"{}\"\nduration_s = {}\nseed = 1\n[world.door]\ndoor_m = {}\ncorridor_m = {}\n\
         side = \"{}\"\ndoor_x_m = {DOOR_X_M}\n[start]\npose = [{}, {}, {}]\n\
         [[goal]]\nt = {GOAL_AT_S}\npose = [{}, {}, {}]\n",
        c.name(),
        c.duration_s(),
        w.door_m,
        w.corridor_m,
        side_name(w.side),
        start[0],
        start[1],
        start[2],
        goal[0],
        goal[1],
        goal[2]
    );
    let run = drive(&deployment, out, &c.name(), &scenario, start, goal)?;
    Ok(DoorCell {
        planner: c.planner.clone(),
        door_m: w.door_m,
        corridor_m: w.corridor_m,
        side: side_name(w.side).into(),
        start_m: c.start_m,
        fits: fits.0,
        fits_with_clearance: fits.1,
        outcome: run.outcome,
        time_s: run.time_s,
        collisions: run.report.collisions,
        reversals: run.report.navigation.reversals,
        back_offs: run.report.navigation.back_offs,
        manoeuvre_cycles: run.report.navigation.manoeuvre_cycles,
        autonomous_braking_ms: run.report.navigation.autonomous_braking_ms,
        min_clearance_m: run.report.min_clearance_m,
        svg: run.svg,
    })
}

/// One lockstep run of a generated scenario and its outcome; the SVG only of a failure.
pub struct Driven {
    pub report: rolland_run::report::Report,
    pub outcome: String,
    pub time_s: f64,
    pub svg: Option<String>,
}

pub fn drive(
    deployment: &Path,
    out: &Output,
    name: &str,
    scenario_text: &str,
    start: [f64; 3],
    goal: [f64; 3],
) -> Result<Driven, String> {
    let scenario = out.dir.join(format!("{name}.scenario.toml"));
    write_file(&scenario, scenario_text)?;
    let report = out.dir.join(format!("{name}.json"));
    let run_args = RunArgs::lockstep_run(deployment.to_path_buf(), scenario, report);
    let prepared = prepare(&run_args)?;
    let (report, mut trace) = lockstep::run_lockstep_until_reached(
        &prepared.deployment,
        &prepared.chair,
        &prepared.scenario,
        &prepared.world,
        END_AFTER_REACHED_S,
    )?;
    let goal_odom = rolland_hmi::world_to_odom(start, goal);
    let reached = report.navigation.reached_t_s.is_some()
        && report.navigation.final_odom_pose.is_some_and(|p| {
            let d = (p[0] - goal_odom[0]).hypot(p[1] - goal_odom[1]);
            let h = rolland_chair::normalize_angle(p[2] - goal_odom[2]).to_degrees();
            d <= REACHED_POSITION_M && h.abs() <= REACHED_HEADING_DEG
        });
    let outcome = if report.collisions > 0 {
        "collision"
    } else if reached {
        "reached"
    } else if report.navigation.final_status == "no path" {
        "no path"
    } else {
        "stuck"
    };
    let time_s = report
        .navigation
        .reached_t_s
        .filter(|_| reached)
        .unwrap_or(report.duration_s)
        - GOAL_AT_S;
    let svg = if outcome == "reached" {
        None
    } else {
        trace.goals = vec![goal];
        let path = out.dir.join(format!("{name}.svg"));
        write_svg(&path, &prepared, &trace, &format!("{name}: {outcome}"))?;
        Some(path.display().to_string())
    };
    Ok(Driven {
        report,
        outcome: outcome.into(),
        time_s,
        svg,
    })
}

/// The matrix as text: per planner, side and start distance a table of door × corridor,
/// each cell the outcome's letter and the time; then the narrowest door reached per corridor.
fn matrix_text(cells: &[DoorCell]) -> String {
    let mut s = String::from(
        "R reached, S stuck, N no path, C collision; x: the chair does not fit, ~: it fits, but \
         not keeping the default planner's clearance; time s\n",
    );
    // One table per planner, side and start, in the order the cells came (first seen).
    let mut keys: Vec<(String, String, f64)> = Vec::new();
    for c in cells {
        let key = (c.planner.clone(), c.side.clone(), c.start_m);
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let mut doors: Vec<f64> = cells.iter().map(|c| c.door_m).collect();
    doors.sort_by(f64::total_cmp);
    doors.dedup();
    let mut corridors: Vec<f64> = cells.iter().map(|c| c.corridor_m).collect();
    corridors.sort_by(f64::total_cmp);
    corridors.dedup();
    for (planner, side, start) in &keys {
        s += &format!("\n{planner}, door on the {side}, start {start:.0} m before it\ncorridor");
        for d in &doors {
            s += &format!(" {:>8}", format!("{:.0}cm", d * 100.0));
        }
        s += "\n";
        for c in &corridors {
            s += &format!("{:>8}", format!("{c:.1}m"));
            for d in &doors {
                let cell = cells.iter().find(|x| {
                    &x.planner == planner
                        && &x.side == side
                        && x.start_m == *start
                        && x.door_m == *d
                        && x.corridor_m == *c
                });
                s += &match cell {
                    Some(x) => format!(
                        " {:>8}",
                        format!(
                            "{}{} {:.0}",
                            letter(&x.outcome),
                            match (x.fits, x.fits_with_clearance) {
                                (false, _) => "x",
                                (true, false) => "~",
                                (true, true) => "",
                            },
                            x.time_s
                        )
                    ),
                    None => format!(" {:>8}", "-"),
                };
            }
            s += "\n";
        }
    }
    s += &summary(cells);
    s
}

fn letter(outcome: &str) -> &'static str {
    match outcome {
        "reached" => "R",
        "stuck" => "S",
        "no path" => "N",
        "collision" => "C",
        _ => "?",
    }
}

/// Per planner: reached of those that fit, collisions, dead locks, and the narrowest door
/// reached from every start per corridor width.
fn summary(cells: &[DoorCell]) -> String {
    let mut planners: Vec<&str> = cells.iter().map(|c| c.planner.as_str()).collect();
    planners.dedup();
    let mut s = String::from(
        "\nplanner   fits reached collisions stuck no_path  fits_3.3cm reached  \
         narrowest door reached from every start, per corridor\n",
    );
    for p in planners {
        let of: Vec<&DoorCell> = cells.iter().filter(|c| c.planner == p).collect();
        let fit: Vec<&&DoorCell> = of.iter().filter(|c| c.fits).collect();
        let count = |o: &str| fit.iter().filter(|c| c.outcome == o).count();
        let roomy: Vec<&&DoorCell> = of.iter().filter(|c| c.fits_with_clearance).collect();
        let roomy_reached = roomy.iter().filter(|c| c.outcome == "reached").count();
        let collisions = of.iter().filter(|c| c.outcome == "collision").count();
        let mut corridors: Vec<f64> = of.iter().map(|c| c.corridor_m).collect();
        corridors.sort_by(f64::total_cmp);
        corridors.dedup();
        let narrowest: Vec<String> = corridors
            .iter()
            .map(|&cw| {
                let mut doors: Vec<f64> = of
                    .iter()
                    .filter(|c| c.corridor_m == cw)
                    .map(|c| c.door_m)
                    .collect();
                doors.sort_by(f64::total_cmp);
                doors.dedup();
                let ok = doors.into_iter().find(|&d| {
                    of.iter()
                        .filter(|c| c.corridor_m == cw && c.door_m == d)
                        .all(|c| c.outcome == "reached")
                });
                format!(
                    "{cw:.1} m: {}",
                    ok.map_or("none".into(), |d| format!("{:.0} cm", d * 100.0))
                )
            })
            .collect();
        s += &format!(
            "{p:<8} {:>5} {:>7} {:>10} {:>5} {:>7}  {:>10} {:>7}  {}\n",
            fit.len(),
            count("reached"),
            collisions,
            count("stuck"),
            count("no path"),
            roomy.len(),
            roomy_reached,
            narrowest.join(", ")
        );
    }
    s
}

/// The clutter room's start and goal: each in a free end, 0.5 m or more of floor between
/// the chair and the wall before and behind it (the task is the clutter, not parking).
const CLUTTER_START: [f64; 3] = [1.0, 2.5, 0.0];
const CLUTTER_GOAL: [f64; 3] = [8.5, 2.5, 0.0];

/// `rolland experiment clutter`: seeded rooms with boxes and table legs between the start
/// (one free end) and the goal (the other).
pub fn clutter(args: &ClutterArgs) -> Result<(), String> {
    let planners = planners(&args.planner, &["combined", "cbcpp", "dwa", "nd"])?;
    let out = Output::new(&args.report, "clutter-experiment")?;
    let cases: Vec<(String, u64)> = planners
        .iter()
        .flat_map(|p| (1..=args.episodes).map(move |e| (p.clone(), e)))
        .collect();
    let chair = Deployment::chair_of(&args.deployment)?;
    let fp = Footprint::new(&chair.geometry.footprint, 0.025);
    let total = cases.len();
    let done = AtomicUsize::new(0);
    let rows = run_parallel(args.jobs, &cases, |_, (planner, seed)| {
        let deployment = deployment_for(&args.deployment, &out, planner)?;
        let room = rolland_world::ClutterWorld {
            seed: *seed,
            boxes: 5,
            legs: 8,
            length_m: 10.0,
            width_m: 5.0,
        };
        let (start, goal) = (CLUTTER_START, CLUTTER_GOAL);
        let fits = rolland_world::fits(&room.map(), &fp, start, goal, FIT_MARGIN_M);
        let name = format!("{planner}-seed{seed}");
        let scenario = format!(
            "name = \"{name}\"\nduration_s = 60\nseed = {seed}\n[world.clutter]\nseed = {seed}\n\
             boxes = 5\nlegs = 8\nlength_m = 10.0\nwidth_m = 5.0\n[start]\npose = [{}, {}, {}]\n\
             [[goal]]\nt = {GOAL_AT_S}\npose = [{}, {}, {}]\n",
            start[0], start[1], start[2], goal[0], goal[1], goal[2]
        );
        let run = drive(&deployment, &out, &name, &scenario, start, goal)?;
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!(
            "[{n}/{total}] {name}: {} ({:.1} s){}",
            run.outcome,
            run.time_s,
            if fits { "" } else { ", does not fit" }
        );
        Ok(ClutterRow {
            planner: planner.clone(),
            seed: *seed,
            fits,
            outcome: run.outcome,
            time_s: run.time_s,
            collisions: run.report.collisions,
            autonomous_braking_ms: run.report.navigation.autonomous_braking_ms,
            svg: run.svg,
        })
    })?;
    let mut text =
        String::from("planner  episodes fits reached collisions stuck no_path mean_time_s\n");
    for p in &planners {
        let of: Vec<&ClutterRow> = rows.iter().filter(|r| &r.planner == p).collect();
        let fit: Vec<&&ClutterRow> = of.iter().filter(|r| r.fits).collect();
        let count = |o: &str| fit.iter().filter(|r| r.outcome == o).count();
        let reached: Vec<f64> = of
            .iter()
            .filter(|r| r.outcome == "reached")
            .map(|r| r.time_s)
            .collect();
        let mean = reached.iter().sum::<f64>() / reached.len().max(1) as f64;
        text += &format!(
            "{p:<8} {:>8} {:>4} {:>7} {:>10} {:>5} {:>7} {:>11.1}\n",
            of.len(),
            fit.len(),
            count("reached"),
            of.iter().filter(|r| r.outcome == "collision").count(),
            count("stuck"),
            count("no path"),
            mean
        );
    }
    print!("{text}");
    write_file(&args.report.with_extension("txt"), &text)?;
    let json = serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())?;
    write_file(&args.report, &(json + "\n"))?;
    println!("table: {}", args.report.display());
    Ok(())
}

#[derive(Debug, Clone, Serialize)]
pub struct ClutterRow {
    pub planner: String,
    pub seed: u64,
    pub fits: bool,
    pub outcome: String,
    pub time_s: f64,
    pub collisions: u32,
    pub autonomous_braking_ms: f64,
    pub svg: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(door_m: f64, start_m: f64, outcome: &str) -> DoorCell {
        DoorCell {
            planner: "combined".into(),
            door_m,
            corridor_m: 1.3,
            side: "right".into(),
            start_m,
            fits: true,
            fits_with_clearance: true,
            outcome: outcome.into(),
            time_s: 12.0,
            collisions: 0,
            reversals: 0,
            back_offs: 0,
            manoeuvre_cycles: 0,
            autonomous_braking_ms: 0.0,
            min_clearance_m: 0.1,
            svg: None,
        }
    }

    #[test]
    fn the_text_has_one_table_per_planner_side_and_start() {
        // Cells in the sweep's order: door outermost, start innermost.
        let cells = [
            cell(0.8, 0.0, "stuck"),
            cell(0.8, 2.0, "reached"),
            cell(0.9, 0.0, "reached"),
            cell(0.9, 2.0, "no path"),
        ];
        let text = matrix_text(&cells);
        assert_eq!(text.matches("door on the right").count(), 2, "{text}");
        assert!(text.contains("S 12") && text.contains("N 12"), "{text}");
    }
}
