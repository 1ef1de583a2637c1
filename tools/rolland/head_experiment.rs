//! `rolland experiment head-joystick`: thesis A.6 §6 / Table 1. Simulated participants drive
//! the ≈ 25 m s-shaped course (`lab_course`: coffee area, 13 m of corridor, a narrow
//! entrance) with a hand joystick, the basic head joystick (linear, static dead zones) and
//! the refined one (quadratic ω, dynamic roll dead zone), safety layer on; the table gives
//! time, length, speed and safety-layer interventions (mean and spread) beside the thesis's,
//! plus the path's oscillation on the straight corridor, and one SVG of all paths per
//! interface (the thesis's Fig. 3).

use crate::{write_file, RunArgs};
use rolland_run::recorder::TrailPoint;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Clone)]
pub struct HeadArgs {
    /// Simulated participants per interface (the thesis had 15).
    #[arg(long, default_value_t = 15)]
    pub participants: u64,
    /// `untrained` (the thesis's participants) or `trained`.
    #[arg(long, default_value = "untrained")]
    pub participant: String,
    /// Safety mode of the runs: `brake` (the thesis's safety layer), `assist` (slows along
    /// the curvature), `steer` (the steering Drive Assistant), or `all`: every interface with
    /// `brake`, then the head joysticks with `assist` and `steer` as further rows.
    #[arg(long, default_value = "brake")]
    pub safety: String,
    /// Table file (JSON); the text table and the SVGs are written beside it.
    #[arg(long, default_value = "target/head-joystick-experiment.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
}

pub(crate) const START: [f64; 3] = [1.5, 1.5, 0.0];
pub(crate) const COURSE: [[f64; 2]; 8] = [
    [1.5, 1.5],
    [4.0, 1.8],
    [5.8, 3.6],
    [7.5, 4.5],
    [8.5, 4.5],
    [19.8, 4.5],
    [21.5, 3.6],
    [21.5, 0.9],
];
/// The straight corridor section (x range) and its centre line (y).
const STRAIGHT: (f64, f64, f64) = (9.5, 19.0, 4.5);
/// Arrived: the chair's reference point this close to the course's end, m (a gaze user
/// stops choosing spots within 0.6 m of it).
const ARRIVED_M: f64 = 0.5;
const GAZE_ARRIVED_M: f64 = 0.8;
/// Thesis A.5 §6: 32 "go" commands for a 127 m route.
const THESIS_GO_PER_10M: f64 = 32.0 / 12.7;
pub(crate) const DURATION_S: f64 = 150.0;

/// One interface: its name, the person's device, the hmi's head parameters.
pub(crate) struct Interface {
    pub(crate) name: &'static str,
    pub(crate) model: &'static str,
    /// `[processes.hmi.params.head]` of the interface.
    pub(crate) head: &'static str,
    pub(crate) colour: &'static str,
    /// Thesis A.6 Table 1: time (s), length (m), speed (m/s), interventions (ms).
    pub(crate) thesis: [f64; 4],
}

const GAZE: Interface = Interface {
    name: "qualitative head joystick (gaze)",
    model: "gaze",
    head: "",
    colour: "#9467bd",
    thesis: [f64::NAN; 4],
};

const INTERFACES: [Interface; 3] = [
    Interface {
        name: "hand joystick",
        model: "hand",
        head: "",
        colour: "#1f77b4",
        thesis: [30.73, 22.45, 0.76, 111.04],
    },
    Interface {
        name: "basic head joystick",
        model: "head",
        head: "transfer_omega = \"linear\"\ndynamic_roll = 0.0",
        colour: "#d62728",
        thesis: [55.03, 25.03, 0.50, 445.76],
    },
    Interface {
        name: "refined head joystick",
        model: "head",
        head: "transfer_omega = \"quadratic\"\ndynamic_roll = 0.5",
        colour: "#2ca02c",
        thesis: [61.78, 26.88, 0.49, 93.87],
    },
];

#[derive(Debug, Clone, Serialize)]
pub struct HeadRun {
    pub participant: u64,
    pub arrived: bool,
    pub collisions: u32,
    /// From the first motion to arrival, s; path length over that time, m; their ratio.
    pub time_s: f64,
    pub length_m: f64,
    pub speed_mps: f64,
    pub safety_interventions_ms: f64,
    /// On the straight corridor: RMS distance from its centre line (cm) and RMS heading
    /// off its direction (degrees).
    pub straight_lateral_rms_cm: f64,
    pub straight_heading_rms_deg: f64,
    pub calibration_s: f64,
    /// Goals the interface sent (the gaze's "go" commands).
    pub goals_sent: u32,
    /// Where the chair was at the end of the run (world frame).
    pub final_pose: [f64; 3],
}

#[derive(Debug, Clone, Serialize, Default)]
pub struct Spread {
    pub mean: f64,
    pub sd: f64,
}

impl Spread {
    fn of(v: &[f64]) -> Self {
        if v.is_empty() {
            return Self {
                mean: f64::NAN,
                sd: f64::NAN,
            };
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        Self {
            mean,
            sd: var.sqrt(),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct HeadRow {
    pub interface: String,
    /// The safety layer's mode: brake, assist, steer.
    pub safety: String,
    pub runs: usize,
    pub arrived: usize,
    pub collisions: u32,
    pub time_s: Spread,
    pub length_m: Spread,
    pub speed_mps: Spread,
    pub safety_interventions_ms: Spread,
    pub straight_lateral_rms_cm: Spread,
    pub straight_heading_rms_deg: Spread,
    /// Thesis A.6 Table 1, same order: time, length, speed, interventions.
    pub thesis: [f64; 4],
    pub svg: String,
    pub each: Vec<HeadRun>,
}

pub fn head_joystick(args: &HeadArgs) -> Result<(), String> {
    if !(1..=100).contains(&args.participants) {
        return Err("--participants: must be within 1..=100".into());
    }
    if !["untrained", "trained"].contains(&args.participant.as_str()) {
        return Err("--participant: expected untrained or trained".into());
    }
    let modes: Vec<&str> = match args.safety.as_str() {
        "all" => vec!["brake", "assist", "steer"],
        m @ ("brake" | "assist" | "steer") => vec![m],
        other => {
            return Err(format!(
                "--safety {other}: expected brake, assist, steer or all"
            ))
        }
    };
    let base = crate::experiment::deployment_table(&args.deployment)?;
    let dir = args
        .report
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let stem = crate::experiment::stem(&args.report, "head-joystick-experiment");
    // The first mode drives every interface; further modes only the head joysticks.
    let runs = INTERFACES.len() + 1 + 2 * (modes.len() - 1);
    let total = runs as u64 * args.participants;
    let mut done = 0;
    let mut rows = Vec::new();
    for (m, mode) in modes.iter().enumerate() {
        for (k, i) in INTERFACES.iter().enumerate() {
            if m > 0 && i.model != "head" {
                continue;
            }
            let which = (k + 4 * m, i, *mode);
            rows.push(drive_all(
                args,
                &base,
                &dir,
                &stem,
                which,
                (&mut done, total),
            )?);
        }
    }
    let which = (3, &GAZE, modes[0]);
    let gaze = drive_all(args, &base, &dir, &stem, which, (&mut done, total))?;
    let text = text_table(&rows, args) + &gaze_table(&gaze);
    print!("{text}");
    write_file(&args.report.with_extension("txt"), &text)?;
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "quantitative": rows,
        "qualitative": gaze,
        "thesis_go_commands_per_10m": THESIS_GO_PER_10M,
    }))
    .map_err(|e| e.to_string())?;
    write_file(&args.report, &(json + "\n"))?;
    println!("table: {}", args.report.display());
    Ok(())
}

/// Every participant's run with interface `i` (number `k`) in safety `mode`, summarised.
fn drive_all(
    args: &HeadArgs,
    base: &toml::Table,
    dir: &Path,
    stem: &str,
    (k, i, mode): (usize, &Interface, &str),
    (done, total): (&mut u64, u64),
) -> Result<HeadRow, String> {
    let mut table = base.clone();
    let tag = i.model.to_string() + &k.to_string();
    if let Some(p) = crate::experiment::params_of(&mut table, "safety") {
        p.insert("mode".into(), mode.into());
    }
    if let Some(p) = crate::experiment::params_of(&mut table, "hmi") {
        // The interface's head parameters over the deployment's.
        let over: toml::Table = toml::from_str(i.head).map_err(|e| e.to_string())?;
        let head = p
            .entry("head")
            .or_insert_with(|| toml::Value::Table(Default::default()));
        if let Some(head) = head.as_table_mut() {
            head.extend(over);
        }
    }
    let deployment = dir.join(format!("{stem}-{tag}.deployment.toml"));
    write_file(
        &deployment,
        &toml::to_string(&table).map_err(|e| e.to_string())?,
    )?;
    let mut each = Vec::new();
    let mut paths = Vec::new();
    for participant in 1..=args.participants {
        *done += 1;
        eprint!(
            "[{done}/{total}] {} ({mode}), participant {participant} … ",
            i.name
        );
        let scenario = dir.join(format!("{stem}-{tag}-{participant}.scenario.toml"));
        write_file(&scenario, &scenario_text(i, &args.participant, participant))?;
        let report = dir.join(format!("{stem}-{tag}-{participant}.json"));
        let run_args = RunArgs::lockstep_run(deployment.clone(), scenario, report);
        let (report, trace) = crate::lockstep_of(&run_args)?;
        let arrived_m = if i.model == "gaze" {
            GAZE_ARRIVED_M
        } else {
            ARRIVED_M
        };
        let run = measure(participant, &trace.trail, &report, arrived_m);
        eprintln!(
            "{} in {:.1} s, {:.1} m, {:.0} ms interventions, at ({:.1}, {:.1})",
            if run.arrived {
                "arrived"
            } else {
                "did NOT arrive"
            },
            run.time_s,
            run.length_m,
            run.safety_interventions_ms,
            run.final_pose[0],
            run.final_pose[1]
        );
        paths.push(trace.trail.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>());
        each.push(run);
    }
    let svg = dir.join(format!("{stem}-{tag}.svg"));
    let world = rolland_world::builtin_world("lab_course").ok_or("no lab_course world")?;
    let title = format!(
        "{} (safety {mode}): {} {} participants",
        i.name, args.participants, args.participant
    );
    write_file(
        &svg,
        &rolland_run::svg::render_paths(&world, &[(i.name, i.colour, paths)], &title),
    )?;
    Ok(summarise(i, mode, each, &svg))
}

pub(crate) fn scenario_text(i: &Interface, participant: &str, seed: u64) -> String {
    let course: Vec<String> = COURSE
        .iter()
        .map(|p| format!("[{}, {}]", p[0], p[1]))
        .collect();
    format!(
        "name = \"{} participant {seed}\"\nduration_s = {DURATION_S}\nseed = {seed}\n\
         [world]\nbuiltin = \"lab_course\"\n[start]\npose = [{}, {}, {}]\n\
         [user]\nmodel = \"{}\"\nparticipant = \"{participant}\"\ncourse = [{}]\n",
        i.name,
        START[0],
        START[1],
        START[2],
        i.model,
        course.join(", ")
    )
}

/// The run's figures from its trail: from the first motion to arrival at the course's end.
/// The trail from the first motion to the first point within `arrived_m` of `end` (or to its
/// last point), and whether it got there.
pub(crate) fn span_to(
    trail: &[TrailPoint],
    end: [f64; 2],
    arrived_m: f64,
) -> (bool, &[TrailPoint]) {
    let first = trail.iter().position(|p| p.v.abs() > 0.05);
    let arrival = first.and_then(|f| {
        trail[f..]
            .iter()
            .position(|p| (p.x - end[0]).hypot(p.y - end[1]) < arrived_m)
            .map(|k| f + k)
    });
    let (from, to) = (
        first.unwrap_or(0),
        arrival.unwrap_or(trail.len().saturating_sub(1)),
    );
    (arrival.is_some(), trail.get(from..=to).unwrap_or(&[]))
}

pub(crate) fn span_length(span: &[TrailPoint]) -> f64 {
    span.windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum()
}

pub(crate) fn span_time(span: &[TrailPoint]) -> f64 {
    match (span.first(), span.last()) {
        (Some(a), Some(b)) => b.t_s - a.t_s,
        _ => 0.0,
    }
}

pub(crate) fn measure(
    participant: u64,
    trail: &[TrailPoint],
    report: &rolland_run::report::Report,
    arrived_m: f64,
) -> HeadRun {
    let end = COURSE[COURSE.len() - 1];
    let (arrived, span) = span_to(trail, end, arrived_m);
    let (length_m, time_s) = (span_length(span), span_time(span));
    let straight: Vec<&TrailPoint> = span
        .iter()
        .filter(|p| (STRAIGHT.0..=STRAIGHT.1).contains(&p.x) && (p.y - STRAIGHT.2).abs() < 1.0)
        .collect();
    let rms = |f: &dyn Fn(&TrailPoint) -> f64| {
        if straight.is_empty() {
            return f64::NAN;
        }
        (straight.iter().map(|p| f(p).powi(2)).sum::<f64>() / straight.len() as f64).sqrt()
    };
    HeadRun {
        participant,
        arrived,
        collisions: report.collisions,
        time_s,
        length_m,
        speed_mps: if time_s > 0.0 { length_m / time_s } else { 0.0 },
        safety_interventions_ms: report.safety.interventions_ms,
        straight_lateral_rms_cm: 100.0 * rms(&|p| p.y - STRAIGHT.2),
        straight_heading_rms_deg: rms(&|p| rolland_chair::normalize_angle(p.theta)).to_degrees(),
        calibration_s: report.hmi.calibrating_s,
        goals_sent: report.hmi.goals_sent,
        final_pose: report.final_pose,
    }
}

fn summarise(i: &Interface, mode: &str, each: Vec<HeadRun>, svg: &Path) -> HeadRow {
    let arrived: Vec<&HeadRun> = each.iter().filter(|r| r.arrived).collect();
    let of = |f: fn(&HeadRun) -> f64| Spread::of(&arrived.iter().map(|r| f(r)).collect::<Vec<_>>());
    HeadRow {
        interface: i.name.into(),
        safety: mode.into(),
        runs: each.len(),
        arrived: arrived.len(),
        collisions: each.iter().map(|r| r.collisions).sum(),
        time_s: of(|r| r.time_s),
        length_m: of(|r| r.length_m),
        speed_mps: of(|r| r.speed_mps),
        safety_interventions_ms: of(|r| r.safety_interventions_ms),
        straight_lateral_rms_cm: of(|r| r.straight_lateral_rms_cm),
        straight_heading_rms_deg: of(|r| r.straight_heading_rms_deg),
        thesis: i.thesis,
        svg: svg.display().to_string(),
        each,
    }
}

fn gaze_table(r: &HeadRow) -> String {
    let goals = Spread::of(
        &r.each
            .iter()
            .filter(|e| e.arrived)
            .map(|e| e.goals_sent as f64)
            .collect::<Vec<_>>(),
    );
    let per_10m = Spread::of(
        &r.each
            .iter()
            .filter(|e| e.arrived && e.length_m > 0.0)
            .map(|e| 10.0 * e.goals_sent as f64 / e.length_m)
            .collect::<Vec<_>>(),
    );
    format!(
        "\n{}: arrived {}/{}, {:.1} ± {:.1} goals (\"go\" commands), {:.2} ± {:.2} per 10 m \
         [thesis: 32 for 127 m, {THESIS_GO_PER_10M:.2} per 10 m], time {:.1} ± {:.1} s, \
         length {:.1} ± {:.1} m\n",
        r.interface,
        r.arrived,
        r.runs,
        goals.mean,
        goals.sd,
        per_10m.mean,
        per_10m.sd,
        r.time_s.mean,
        r.time_s.sd,
        r.length_m.mean,
        r.length_m.sd
    )
}

fn text_table(rows: &[HeadRow], args: &HeadArgs) -> String {
    let mut s = format!(
        "head-joystick experiment: {} {} participants per interface, safety {} (thesis A.6 Table 1 in brackets)\n",
        args.participants, args.participant, args.safety
    );
    s += "interface              safety arrived  time s               length m            speed m/s          interventions ms        straight: lateral cm  heading deg\n";
    for r in rows {
        let c = |x: &Spread, t: f64, p: usize| {
            format!("{:.p$} ± {:.p$} [{t:.p$}]", x.mean, x.sd, p = p)
        };
        s += &format!(
            "{:<22} {:<6} {:>3}/{:<3} {:<20} {:<19} {:<18} {:<23} {:>8.1} ± {:<6.1} {:>5.1} ± {:.1}\n",
            r.interface,
            r.safety,
            r.arrived,
            r.runs,
            c(&r.time_s, r.thesis[0], 1),
            c(&r.length_m, r.thesis[1], 1),
            c(&r.speed_mps, r.thesis[2], 2),
            c(&r.safety_interventions_ms, r.thesis[3], 0),
            r.straight_lateral_rms_cm.mean,
            r.straight_lateral_rms_cm.sd,
            r.straight_heading_rms_deg.mean,
            r.straight_heading_rms_deg.sd,
        );
    }
    s
}
