//! `rolland experiment swing` and `rolland experiment reckless`: end to end, in lockstep, the
//! chair started near walls — the census of one hard turning command held from 5–40 cm off a
//! wall (forward and reversing), and reckless users driving 40 s episodes from near walls and
//! corridor ends — per safety mode, with the check switched off as the negative control.

use crate::doors::run_parallel;
use crate::write_file;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_chair::ChairConfig;
use rolland_process::params::parse_params;
use rolland_run::lockstep::run_lockstep_with;
use rolland_runtime::Deployment;
use rolland_safety::SafetyParams;
use rolland_safety_layer::VirtualSensorTable;
use rolland_world::scenario::Scenario;
use rolland_world::{builtin_world, Footprint, OccupancyMap};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(clap::Args, Clone)]
pub struct SwingArgs {
    /// Random starts (each run in every mode and once without the check).
    #[arg(long, default_value_t = 2000)]
    pub starts: usize,
    /// Report (JSON); the text table is written beside it.
    #[arg(long, default_value = "target/swing-experiment.json")]
    pub report: PathBuf,
    #[command(flatten)]
    pub census: CensusArgs,
}

#[derive(clap::Args, Clone)]
pub struct RecklessArgs {
    /// Episodes (each in every mode and once without the check).
    #[arg(long, default_value_t = 1000)]
    pub episodes: usize,
    /// Length of an episode, s.
    #[arg(long, default_value_t = 40.0)]
    pub duration: f64,
    /// Report (JSON); the text table is written beside it.
    #[arg(long, default_value = "target/reckless-experiment.json")]
    pub report: PathBuf,
    #[command(flatten)]
    pub census: CensusArgs,
}

/// What both censuses share.
#[derive(clap::Args, Clone)]
pub struct CensusArgs {
    /// Safety modes: brake, assist, steer or all.
    #[arg(long, default_value = "all")]
    pub safety: String,
    /// Seed of the first start.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (default: the cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The negative control (the check off) runs the first this many starts (default: all).
    #[arg(long)]
    pub control: Option<usize>,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
}

/// The worlds of both: offices, clutter, door corridors, the s-shaped course.
const WORLDS: [&str; 5] = [
    "office",
    "clutter",
    "narrow_door",
    "narrow_door_3",
    "lab_course",
];

/// One run: the world, start and what the user asks.
#[derive(Debug, Clone, Serialize)]
struct Start {
    /// Seeds the start and the scenario: `--seed N --episodes 1` (or `--starts 1`) runs it again.
    seed: u64,
    world: &'static str,
    pose: [f64; 3],
    clearance_m: f64,
    /// `[[user]]` commands: (t, v, ω).
    user: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct ModeRow {
    pub mode: String,
    pub runs: usize,
    /// Runs with a collision.
    pub collided: usize,
    pub collided_reversing: usize,
    /// Runs in which the chair moved less than 5 cm (held where it stood).
    pub held: usize,
    pub distance_m: f64,
    /// The runs that collided (seed, world, pose, first command); each one's scenario is
    /// written beside the report, in `<report>-collisions/`.
    pub examples: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
struct SwingReport {
    experiment: &'static str,
    runs_per_mode: usize,
    seed: u64,
    rows: Vec<ModeRow>,
}

pub fn swing(args: &SwingArgs) -> Result<(), String> {
    let seed = args.census.seed;
    let starts: Vec<Start> = (0..args.starts as u64)
        .map(|i| census_start(seed + i))
        .collect::<Result<_, _>>()?;
    let rows = census(&args.census, &starts, 6.0, &args.report)?;
    report("swing", seed, &rows, starts.len(), &args.report)
}

pub fn reckless(args: &RecklessArgs) -> Result<(), String> {
    let seed = args.census.seed;
    let starts: Vec<Start> = (0..args.episodes as u64)
        .map(|i| reckless_start(seed + i, args.duration))
        .collect::<Result<_, _>>()?;
    let rows = census(&args.census, &starts, args.duration, &args.report)?;
    report("reckless", seed, &rows, starts.len(), &args.report)
}

/// A pose in `world` whose footprint is `lo`–`hi` m from the nearest obstacle, any heading.
fn near_wall(
    rng: &mut ChaCha8Rng,
    map: &OccupancyMap,
    fp: &Footprint,
    lo: f64,
    hi: f64,
) -> Option<([f64; 3], f64)> {
    let (w, h) = (
        map.width as f64 * map.resolution,
        map.height as f64 * map.resolution,
    );
    for _ in 0..20_000 {
        let pose = [
            map.origin_x + rng.gen_range(0.5..w - 0.5),
            map.origin_y + rng.gen_range(0.5..h - 0.5),
            rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
        ];
        let c = map.standing_clearance(fp, pose[0], pose[1], pose[2]);
        if (lo..=hi).contains(&c) {
            return Some((pose, c));
        }
    }
    None
}

fn footprint() -> Footprint {
    Footprint::new(&ChairConfig::rolland3().geometry.footprint, 0.0125)
}

/// A census start: 5–40 cm off a wall, one hard turning command (|ω| 0.5–1.2 rad/s) held
/// from t = 2 s, half of them reversing.
fn census_start(seed: u64) -> Result<Start, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let world = WORLDS[(seed % WORLDS.len() as u64) as usize];
    let map = builtin_world(world).ok_or_else(|| format!("no built-in world {world}"))?;
    let (pose, clearance_m) = near_wall(&mut rng, &map, &footprint(), 0.05, 0.40)
        .ok_or_else(|| format!("{world}: no pose 5–40 cm from a wall"))?;
    let v = if rng.gen_bool(0.5) {
        rng.gen_range(-0.5..-0.2)
    } else {
        rng.gen_range(0.2..1.0)
    };
    let w = rng.gen_range(0.5..1.2) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    Ok(Start {
        seed,
        world,
        pose,
        clearance_m,
        user: vec![[2.0, v, w]],
    })
}

/// A reckless episode: started 5–40 cm off a wall (a third at the end of a door corridor),
/// a new full-speed command in a random direction every 0.8–2 s.
fn reckless_start(seed: u64, duration: f64) -> Result<Start, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let world = WORLDS[(seed % WORLDS.len() as u64) as usize];
    let map = builtin_world(world).ok_or_else(|| format!("no built-in world {world}"))?;
    let corridor_end = world.starts_with("narrow_door") && rng.gen_bool(0.6);
    let (pose, clearance_m) = if corridor_end {
        // The corridor's west end (x −1.9), its walls at y = 0 and y = 1.5 (2.3).
        let pose = [
            rng.gen_range(-1.5..-0.6),
            rng.gen_range(0.5..1.0),
            rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
        ];
        let c = map.standing_clearance(&footprint(), pose[0], pose[1], pose[2]);
        if c > 0.03 {
            (pose, c)
        } else {
            near_wall(&mut rng, &map, &footprint(), 0.05, 0.40)
                .ok_or_else(|| format!("{world}: no start"))?
        }
    } else {
        near_wall(&mut rng, &map, &footprint(), 0.05, 0.40)
            .ok_or_else(|| format!("{world}: no pose 5–40 cm from a wall"))?
    };
    let mut user = Vec::new();
    let mut t = 2.0;
    while t < duration {
        let v = [1.5, 1.5, 1.2, 0.8, -0.5, -0.3][rng.gen_range(0..6)];
        user.push([t, v, rng.gen_range(-1.2..1.2)]);
        t += rng.gen_range(0.8..2.0);
    }
    Ok(Start {
        seed,
        world,
        pose,
        clearance_m,
        user,
    })
}

/// The scenario of a start, as a file `rolland run --scenario` reads.
fn scenario_text(s: &Start, duration: f64) -> String {
    let mut text = format!(
        "name = \"swing\"\nduration_s = {duration}\nseed = {}\n[world]\nbuiltin = \"{}\"\n\
         [start]\npose = [{}, {}, {}]\n",
        s.seed, s.world, s.pose[0], s.pose[1], s.pose[2]
    );
    for [t, v, w] in &s.user {
        text += &format!("[[user]]\nt = {t:.3}\nv = {v:.4}\nomega = {w:.4}\n");
    }
    text
}

fn scenario(s: &Start, duration: f64) -> Result<Scenario, String> {
    Scenario::parse(&scenario_text(s, duration), Path::new("swing.toml")).map_err(|e| e.to_string())
}

/// The deployment with the safety process in `mode` ("off": the check switched off).
fn with_mode(base: &Deployment, mode: &str) -> Result<Deployment, String> {
    let mut d = base.clone();
    let (_, safety) = d
        .processes
        .iter_mut()
        .find(|(_, p)| p.binary == "rolland-safety")
        .ok_or_else(|| format!("{}: no safety process", base.path.display()))?;
    let p = &mut safety.params;
    match mode {
        "off" => {
            p.insert("obstacle_check".into(), toml::Value::Boolean(false));
        }
        m => {
            p.insert("mode".into(), toml::Value::String(m.into()));
        }
    }
    Ok(d)
}

fn modes(safety: &str) -> Result<Vec<&str>, String> {
    match safety {
        "all" => Ok(vec!["assist", "brake", "steer"]),
        m @ ("assist" | "brake" | "steer") => Ok(vec![m]),
        m => Err(format!("--safety {m}: one of brake, assist, steer, all")),
    }
}

/// Every start in every mode and once without the check.
fn census(
    args: &CensusArgs,
    starts: &[Start],
    duration: f64,
    report: &Path,
) -> Result<Vec<ModeRow>, String> {
    let (deployment, jobs) = (&args.deployment, args.jobs);
    let base = Deployment::load(deployment).map_err(|e| e.to_string())?;
    let chair = rolland_chair::load_chair_file(&base.chair_path).map_err(|e| e.to_string())?;
    let (name, section) = base
        .processes
        .iter()
        .find(|(_, p)| p.binary == "rolland-safety")
        .ok_or_else(|| format!("{}: no safety process", deployment.display()))?;
    let params: SafetyParams = parse_params(&section.params, name)?;
    let table = params
        .build_table(&chair)?
        .ok_or("the deployment's check is off: nothing to measure")?;
    let mut all = modes(&args.safety)?;
    all.push("off");
    let worlds: Vec<(&str, OccupancyMap)> = WORLDS
        .iter()
        .map(|w| {
            builtin_world(w)
                .map(|m| (*w, m))
                .ok_or(format!("no built-in world {w}"))
        })
        .collect::<Result<_, String>>()?;
    let mut rows = Vec::new();
    for mode in all {
        let d = with_mode(&base, mode)?;
        let t: Option<Arc<VirtualSensorTable>> = (mode != "off").then(|| table.clone());
        let starts = match (mode, args.control) {
            ("off", Some(n)) => &starts[..n.min(starts.len())],
            _ => starts,
        };
        let runs = run_parallel(jobs, starts, |_, s| {
            let sc = scenario(s, duration)?;
            let world = &worlds.iter().find(|(w, _)| *w == s.world).ok_or("world")?.1;
            let (r, _) = run_lockstep_with(&d, &chair, &sc, world, t.clone())?;
            Ok((r.collisions, r.distance_m))
        })?;
        let mut row = ModeRow {
            mode: mode.into(),
            runs: runs.len(),
            ..ModeRow::default()
        };
        for (s, (collisions, distance)) in starts.iter().zip(runs) {
            row.distance_m += distance;
            row.held += (distance < 0.05) as usize;
            if collisions > 0 {
                row.collided += 1;
                row.collided_reversing += (s.user[0][1] < 0.0) as usize;
                if row.examples.len() < 20 {
                    row.examples.push(format!(
                        "seed {}: {} at {:?} ({:.2} m off), first command v {:.2} ω {:.2}",
                        s.seed, s.world, s.pose, s.clearance_m, s.user[0][1], s.user[0][2]
                    ));
                    if mode != "off" {
                        let dir = report.with_extension("collisions");
                        let file = dir.join(format!("{mode}-seed-{}.toml", s.seed));
                        write_file(&file, &scenario_text(s, duration))?;
                    }
                }
            }
        }
        eprintln!(
            "{mode}: {} runs, {} with a collision ({} reversing), {} held, {:.0} m driven",
            row.runs, row.collided, row.collided_reversing, row.held, row.distance_m
        );
        rows.push(row);
    }
    Ok(rows)
}

fn report(
    experiment: &'static str,
    seed: u64,
    rows: &[ModeRow],
    runs: usize,
    path: &Path,
) -> Result<(), String> {
    let r = SwingReport {
        experiment,
        runs_per_mode: runs,
        seed,
        rows: rows.to_vec(),
    };
    let json = serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?;
    write_file(path, &json)?;
    let mut text = format!(
        "{experiment}: {runs} runs per mode (seed {seed})\n\n| mode | runs | with a collision | of them reversing | held (< 5 cm) | distance |\n| --- | --- | --- | --- | --- | --- |\n"
    );
    for row in rows {
        text += &format!(
            "| {} | {} | {} | {} | {} | {:.0} m |\n",
            row.mode, row.runs, row.collided, row.collided_reversing, row.held, row.distance_m
        );
    }
    write_file(&path.with_extension("txt"), &text)?;
    print!("{text}");
    let checked: usize = rows
        .iter()
        .filter(|r| r.mode != "off")
        .map(|r| r.collided)
        .sum();
    if checked > 0 {
        return Err(format!("{checked} runs with the check collided"));
    }
    Ok(())
}
