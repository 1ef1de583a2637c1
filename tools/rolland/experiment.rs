//! `rolland experiment door`: the four configurations of thesis Table 4.1 (a chair in a
//! corridor entering a narrow door on its right), run with each planner in the simulator and
//! tabulated like the thesis's comparison: reached, collisions, final position and heading
//! error, minimum clearance, path length, time, direction reversals.

use crate::{prepare, realtime, write_file, write_svg, RunArgs};
use rolland_run::lockstep;
use rolland_runtime::Deployment;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Clone)]
pub struct DoorArgs {
    /// Planner: cbcpp (the thesis's alone), dwa, nd, all three side by side, or combined
    /// (the default planner).
    #[arg(long, default_value = "cbcpp")]
    pub planner: String,
    /// Table file (JSON); the text table and one SVG per run are written beside it.
    #[arg(long, default_value = "target/door-experiment.json")]
    pub report: PathBuf,
    /// Deployment whose `planning` process is configured per run.
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    /// Run the real-time process set instead of the lockstep runner.
    #[arg(long)]
    pub realtime: bool,
}

/// Thesis Table 4.1: goal (x, y in m, θ in deg), door env2 and corridor env3 widths (m),
/// CBCPP l1max = l2max (m) and δ (m). env1 = 2 m (start to the near door jamb).
const TABLE_4_1: [([f64; 3], f64, f64, f64, f64); 4] = [
    ([2.50, -1.0, -90.0], 1.0, 1.5, 4.5, 0.05),
    ([2.75, -1.0, -90.0], 1.5, 1.5, 4.5, 0.075),
    ([2.50, -1.0, -90.0], 1.0, 2.3, 4.5, 0.05),
    ([2.50, -1.0, -90.0], 1.5, 2.3, 4.5, 0.075),
];
const WORLDS: [&str; 4] = [
    "narrow_door",
    "narrow_door_2",
    "narrow_door_3",
    "narrow_door_4",
];
const START: [f64; 3] = [0.0, 0.75, 0.0];
pub const GOAL_AT_S: f64 = 0.5;
const DURATION_S: f64 = 45.0;
/// Reached: planning reported arrival, and the final odometry pose is within these.
pub const REACHED_POSITION_M: f64 = 0.10;
pub const REACHED_HEADING_DEG: f64 = 5.0;

#[derive(Debug, Clone, Serialize)]
pub struct DoorRow {
    pub run: usize,
    pub planner: String,
    pub door_m: f64,
    pub corridor_m: f64,
    pub goal: [f64; 3],
    pub reached: bool,
    pub collisions: u32,
    /// Final odometry pose against the goal (odometry frame), m and degrees.
    pub position_error_m: f64,
    pub heading_error_deg: f64,
    /// Final true pose against the goal (the simulator's ground truth: odometry drift too).
    pub truth_position_error_m: f64,
    pub truth_heading_error_deg: f64,
    pub min_clearance_m: f64,
    pub path_length_m: f64,
    /// From the goal to planning's arrival (or the end of the run), s.
    pub time_s: f64,
    pub reversals: u32,
    pub safety_interventions_ms: f64,
    pub svg: String,
}

pub fn door(args: &DoorArgs) -> Result<(), String> {
    // `all`: the thesis's comparison (its CBCPP and the two baselines); `combined` on its own.
    let planners = match args.planner.as_str() {
        "combined" => vec!["combined".to_string()],
        p => crate::doors::planners(p, &["cbcpp", "dwa", "nd"])?,
    };
    let base = Deployment::load(&args.deployment).map_err(|e| e.to_string())?;
    let base_table = deployment_table(&args.deployment)?;
    let planning = base
        .processes
        .iter()
        .find(|(_, p)| p.binary == "rolland-planning")
        .map(|(n, _)| n.clone())
        .ok_or_else(|| {
            format!(
                "{}: no process runs `rolland-planning`",
                args.deployment.display()
            )
        })?;
    let dir = args
        .report
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let stem = stem(&args.report, "door-experiment");
    let mut rows = Vec::new();
    let total = planners.len() * TABLE_4_1.len();
    for planner in &planners {
        for (i, &(goal, door_w, corridor, l_max, delta)) in TABLE_4_1.iter().enumerate() {
            let run = i + 1;
            eprintln!(
                "[{}/{total}] {planner}, run {run}: door {door_w:.2} m, corridor {corridor:.2} m …",
                rows.len() + 1
            );
            // The deployment with this run's search space, written beside the table (the
            // real-time set reads its deployment from a file).
            let mut table = base_table.clone();
            set_params(
                &mut table,
                &planning,
                &[("l1_max", l_max), ("l2_max", l_max), ("delta", delta)],
            );
            if let Some(params) = params_of(&mut table, &planning) {
                params.insert("planner".into(), planner.to_string().into());
                planner_speeds(params);
            }
            let deployment_path = dir.join(format!("{stem}-{planner}-{run}.deployment.toml"));
            write_file(
                &deployment_path,
                &toml::to_string(&table).map_err(|e| e.to_string())?,
            )?;
            let goal_rad = [goal[0], goal[1], goal[2].to_radians()];
            let scenario_text = format!(
                "name = \"door {run} ({planner})\"\nduration_s = {DURATION_S}\nseed = {run}\n\
                 [world]\nbuiltin = \"{}\"\n[start]\npose = [{}, {}, {}]\n\
                 [[goal]]\nt = {GOAL_AT_S}\npose = [{}, {}, {}]\n",
                WORLDS[i], START[0], START[1], START[2], goal_rad[0], goal_rad[1], goal_rad[2]
            );
            let scenario_path = dir.join(format!("{stem}-{planner}-{run}.scenario.toml"));
            write_file(&scenario_path, &scenario_text)?;
            let run_args = RunArgs {
                deployment: deployment_path,
                scenario: scenario_path.clone(),
                report: dir.join(format!("{stem}-{planner}-{run}.json")),
                duration: None,
                lockstep: !args.realtime,
                run_id: Some(format!("door-{planner}-{run}-{}", std::process::id())),
                quiet: true,
            };
            let prepared = prepare(&run_args)?;
            let (report, mut trace) = if args.realtime {
                realtime::run(&run_args, &prepared)?
            } else {
                lockstep::run_lockstep(
                    &prepared.deployment,
                    &prepared.chair,
                    &prepared.scenario,
                    &prepared.world,
                )?
            };
            // Errors as the thesis measures them (Fig. 4.2 plots odometry): the final odometry
            // pose against the goal in the odometry frame; and against the ground truth.
            let error = |pose: [f64; 3], goal: [f64; 3]| {
                (
                    ((pose[0] - goal[0]).powi(2) + (pose[1] - goal[1]).powi(2)).sqrt(),
                    rolland_chair::normalize_angle(pose[2] - goal[2])
                        .to_degrees()
                        .abs(),
                )
            };
            let goal_odom = rolland_hmi::world_to_odom(START, goal_rad);
            let (position_error_m, heading_error_deg) = report
                .navigation
                .final_odom_pose
                .map_or((f64::NAN, f64::NAN), |p| error(p, goal_odom));
            let (truth_position_error_m, truth_heading_error_deg) =
                error(report.final_pose, goal_rad);
            let arrived = report.navigation.reached_t_s;
            let reached = arrived.is_some()
                && position_error_m <= REACHED_POSITION_M
                && heading_error_deg <= REACHED_HEADING_DEG;
            trace.goals = vec![goal_rad];
            let svg_path = dir.join(format!("{stem}-{planner}-{run}.svg"));
            let title = format!(
                "run {run} {planner}: door {door_w} m, corridor {corridor} m, {}",
                if reached { "reached" } else { "NOT reached" }
            );
            write_svg(&svg_path, &prepared, &trace, &title)?;
            let row = DoorRow {
                run,
                planner: planner.to_string(),
                door_m: door_w,
                corridor_m: corridor,
                goal,
                reached,
                collisions: report.collisions,
                position_error_m,
                heading_error_deg,
                truth_position_error_m,
                truth_heading_error_deg,
                min_clearance_m: report.min_clearance_m,
                path_length_m: report.distance_m,
                time_s: arrived.unwrap_or(report.duration_s) - GOAL_AT_S,
                reversals: report.navigation.reversals,
                safety_interventions_ms: report.safety.interventions_ms,
                svg: svg_path.display().to_string(),
            };
            eprintln!(
                "    {}: {:.3} m, {:.1}°, {:.1} s",
                if row.reached {
                    "reached"
                } else {
                    "NOT reached"
                },
                row.position_error_m,
                row.heading_error_deg,
                row.time_s
            );
            rows.push(row);
        }
    }
    let table = text_table(&rows);
    print!("{table}");
    write_file(&args.report.with_extension("txt"), &table)?;
    let json = serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())?;
    write_file(&args.report, &(json + "\n"))?;
    println!("table: {}", args.report.display());
    Ok(())
}

pub fn params_of<'t>(table: &'t mut toml::Table, process: &str) -> Option<&'t mut toml::Table> {
    let mut t = table;
    for key in ["processes", process, "params"] {
        t = t
            .entry(key)
            .or_insert_with(|| toml::Value::Table(Default::default()))
            .as_table_mut()?;
    }
    Some(t)
}

/// The planner's own speed limits (`PlanningParams::default()`: 0.8 m/s, 1.5 m/s per metre of
/// clearance) for the reproductions of the thesis's planner experiments; the deployment's
/// autonomous speeds are the journeys'.
pub fn planner_speeds(params: &mut toml::Table) {
    let d = rolland_navigation::planning::PlanningParams::default();
    for (k, v) in [
        ("v_max", d.v_max),
        ("omega_max", d.omega_max),
        ("accel_max", d.accel_max),
        ("decel_max", d.decel_max),
        ("clearance_gain", d.clearance_gain),
    ] {
        params.insert(k.into(), v.into());
    }
}

fn set_params(table: &mut toml::Table, process: &str, values: &[(&str, f64)]) {
    if let Some(params) = params_of(table, process) {
        for (k, v) in values {
            params.insert(k.to_string(), (*v).into());
        }
    }
}

fn text_table(rows: &[DoorRow]) -> String {
    let mut s = String::from(
        "run planner door corridor reached collisions pos_err_m head_err_deg true_pos_m true_head_deg min_clear_m length_m time_s reversals\n",
    );
    for r in rows {
        s += &format!(
            "{:>3} {:<7} {:>4.2} {:>8.2} {:>7} {:>10} {:>9.3} {:>12.1} {:>10.3} {:>13.1} {:>11.3} {:>8.2} {:>6.1} {:>9}\n",
            r.run,
            r.planner,
            r.door_m,
            r.corridor_m,
            if r.reached { "yes" } else { "no" },
            r.collisions,
            r.position_error_m,
            r.heading_error_deg,
            r.truth_position_error_m,
            r.truth_heading_error_deg,
            r.min_clearance_m,
            r.path_length_m,
            r.time_s,
            r.reversals
        );
    }
    s
}

/// The deployment file as a table, its chair file named by its full path (the table is
/// written elsewhere, and the deployment names the chair relative to itself).
pub fn deployment_table(path: &Path) -> Result<toml::Table, String> {
    let base = Deployment::load(path).map_err(|e| e.to_string())?;
    let mut table: toml::Table = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .parse()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let chair = std::fs::canonicalize(&base.chair_path)
        .map_err(|e| format!("{}: {e}", base.chair_path.display()))?;
    if let Some(toml::Value::Table(d)) = table.get_mut("deployment") {
        d.insert("chair".into(), chair.display().to_string().into());
    }
    Ok(table)
}

/// The report file's stem, or `default`.
pub fn stem(report: &Path, default: &str) -> String {
    report
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| default.into())
}
