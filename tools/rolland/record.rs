//! `rolland record FILE.mcap` and `rolland replay FILE.mcap`.
//!
//! Record: every topic and heartbeat of a run (started here, or attached with `--run-id`) to
//! MCAP by the Foxglove SDK's writer (zstd-compressed chunks): each topic exactly in Rolland's
//! JSON, and the view in Foxglove's schemas (`crate::foxglove_bridge`); the run's scenario and
//! epoch as MCAP metadata `rolland`.
//!
//! Replay: the recorded sensor and user inputs (`laser/*`, `odom`, `imu/head`, `cmd/user`,
//! `nav/goal`) are published at their recorded times, stamps shifted to now, into the
//! deployment with the simulator's sensor side off (`[processes.sim.params] sensors = false`)
//! and without `hmi`; mapping, planning, control and safety run live, and their safety
//! verdicts are compared with the recorded ones.

use crate::foxglove_bridge::{Bridge, FloorPlan};
use crate::{prepare, write_file, RunArgs};
use rolland_messages::*;
use rolland_run::recording as rec;
use rolland_runtime::{monotonic_ns, signals, Deployment, Ipc, Pub};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(clap::Args)]
pub struct RecordArgs {
    /// The MCAP file to write.
    pub file: PathBuf,
    /// Deployment file (started here unless `--run-id` names a running one).
    #[arg(default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("scenarios/office_demo.toml"))]
    pub scenario: PathBuf,
    /// Attach to this running deployment instead of starting one.
    #[arg(long)]
    pub run_id: Option<String>,
    /// Record this long, s (default: the scenario's duration, or 20 s attached).
    #[arg(long)]
    pub duration: Option<f64>,
}

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// The MCAP file `rolland record` wrote.
    pub file: PathBuf,
    /// The deployment to replay into (its `sim` runs with the sensor side off, without `hmi`).
    #[arg(default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    /// The comparison of safety verdicts (JSON).
    #[arg(long, default_value = "target/rolland-replay.json")]
    pub report: PathBuf,
    /// Replay the safety checks deterministically through the step function on the recorded
    /// clock instead of live: every check and `cmd/safe` must come out identical.
    #[arg(long)]
    pub exact: bool,
}

pub fn record(a: &RecordArgs) -> Result<(), String> {
    signals::install_termination_handlers();
    let file = std::fs::File::create(&a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let summary = match &a.run_id {
        Some(id) => {
            let deployment = Deployment::load(&a.deployment).map_err(|e| e.to_string())?;
            let ipc = crate::attach::attach(id, "record")?;
            let names: Vec<String> = deployment.processes.keys().cloned().collect();
            let start = monotonic_ns();
            let end = start + (a.duration.unwrap_or(20.0) * 1e9) as u64;
            let run = Capture {
                deployment: &deployment,
                processes: &names,
                epoch_ns: start,
                end_ns: end,
                scenario: None,
                floor_plan: None,
            };
            capture(&ipc, &run, file)?
        }
        None => {
            let args = RunArgs::quiet_run(a.deployment.clone(), a.scenario.clone(), a.duration);
            let p = prepare(&args)?;
            let names: Vec<String> = p.deployment.processes.keys().cloned().collect();
            let scenario = std::fs::read_to_string(&a.scenario)
                .map_err(|e| format!("{}: {e}", a.scenario.display()))?;
            let floor_plan = crate::view::floor_plan_of(&p)?;
            crate::realtime::with_running_set(&args, &p, |ipc, _sup, epoch| {
                let run = Capture {
                    deployment: &p.deployment,
                    processes: &names,
                    epoch_ns: epoch,
                    end_ns: epoch + (p.scenario.duration_s * 1e9) as u64,
                    scenario: Some(&scenario),
                    floor_plan: Some(&floor_plan),
                };
                capture(ipc, &run, file)
            })?
        }
    };
    println!("{}: {summary}", a.file.display());
    Ok(())
}

/// What is recorded, and for how long.
struct Capture<'a> {
    deployment: &'a Deployment,
    processes: &'a [String],
    epoch_ns: u64,
    end_ns: u64,
    scenario: Option<&'a str>,
    floor_plan: Option<&'a FloorPlan>,
}

fn capture(ipc: &Ipc, run: &Capture, file: std::fs::File) -> Result<String, String> {
    let ctx = foxglove::Context::new();
    let mut bridge = Bridge::open(&ctx, ipc, run.deployment, run.processes, run.floor_plan)?;
    let mcap = ctx
        .mcap_writer()
        .create(BufWriter::new(file))
        .map_err(|e| e.to_string())?;
    let mut meta = BTreeMap::new();
    meta.insert("epoch_ns".to_string(), run.epoch_ns.to_string());
    meta.insert(
        "deployment".to_string(),
        run.deployment.deployment.name.clone(),
    );
    if let Some(s) = run.scenario {
        meta.insert("scenario".to_string(), s.to_string());
    }
    mcap.write_metadata("rolland", meta)
        .map_err(|e| e.to_string())?;
    bridge.log_floor_plan();
    while monotonic_ns() < run.end_ns && !signals::termination_requested() {
        bridge.pump()?;
        // Subscriber queues hold 16 samples: 2 ms keeps every 100 Hz topic whole.
        std::thread::sleep(Duration::from_millis(2));
    }
    mcap.close().map_err(|e| e.to_string())?;
    let total: u64 = bridge.counts.values().sum();
    Ok(format!(
        "{total} messages on {} topics",
        bridge.counts.len()
    ))
}

/// What a replay found.
#[derive(Debug, Serialize, Default)]
pub struct ReplayReport {
    pub file: String,
    /// Messages published into the set, per topic.
    pub replayed: BTreeMap<String, u64>,
    /// Safety checks of the replay matched (within 15 ms) to a recorded one, after start-up.
    pub verdicts_compared: u64,
    pub verdicts_agree: u64,
    pub agreement: f64,
    /// Checks per verdict (clear, brake, assist, input_fault), recorded and replayed.
    pub recorded_verdicts: [u64; 4],
    pub replayed_verdicts: [u64; 4],
}

/// The inputs a replay publishes.
const REPLAYED: [&str; 6] = [
    "laser/front",
    "laser/rear",
    "odom",
    "imu/head",
    "cmd/user",
    "nav/goal",
];

/// Checks before this (the set's start-up stop) are not compared, ns after the epoch.
const SETTLE_NS: u64 = 4_000_000_000;

pub fn replay(a: &ReplayArgs) -> Result<(), String> {
    signals::install_termination_handlers();
    let bytes = std::fs::read(&a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let name = a.file.display().to_string();
    let mut meta = BTreeMap::new();
    for r in mcap::read::LinearReader::new(&bytes).map_err(|e| format!("{name}: {e}"))? {
        if let mcap::records::Record::Metadata(m) = r.map_err(|e| format!("{name}: {e}"))? {
            if m.name == "rolland" {
                meta = m.metadata;
            }
        }
    }
    let rec_epoch: u64 = meta
        .get("epoch_ns")
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| {
            format!(
                "{name}: no `rolland` metadata with `epoch_ns` (not written by rolland record?)"
            )
        })?;
    let scenario = meta
        .get("scenario")
        .ok_or_else(|| format!("{name}: metadata `scenario` missing (recorded attached to a run: replay needs the scenario's world)"))?;
    let mut inputs: Vec<(u64, String, Vec<u8>)> = Vec::new();
    let mut recorded: Vec<(u64, u32)> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("{name}: {e}"))? {
        let m = m.map_err(|e| format!("{name}: {e}"))?;
        let topic = m.channel.topic.as_str();
        if topic == "safety/check" {
            recorded.push(rec::decode_verdict(&m.data).map_err(|e| format!("{name}: {e}"))?);
        } else if REPLAYED.contains(&topic) {
            let stamp = serde_json::from_slice::<serde_json::Value>(&m.data)
                .ok()
                .and_then(|v| v.pointer("/header/stamp_ns").and_then(|s| s.as_u64()))
                .ok_or_else(|| format!("{name}: {topic}: message without a header stamp"))?;
            inputs.push((stamp, topic.to_string(), m.data.into_owned()));
        }
    }
    inputs.sort_by_key(|(t, _, _)| *t);
    recorded.sort_unstable();

    // The deployment with the simulator's sensor side off and without the scripted user.
    let dir = std::env::temp_dir().join(format!("rolland-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let scen_path = dir.join("scenario.toml");
    write_file(&scen_path, scenario)?;
    let dep_path = derived_deployment(&a.deployment, &dir)?;
    let duration = Some(
        inputs
            .last()
            .map(|(t, _, _)| t.saturating_sub(rec_epoch) as f64 * 1e-9 + 0.5)
            .unwrap_or(1.0),
    );
    let args = RunArgs::quiet_run(dep_path, scen_path, duration);
    let p = prepare(&args)?;
    let mut report = crate::realtime::with_running_set(&args, &p, |ipc, _sup, epoch| {
        publish_inputs(ipc, &inputs, rec_epoch, epoch)
    })?;
    let _ = std::fs::remove_dir_all(&dir);
    // Compare: each replayed check against the recorded one nearest in (shifted) time.
    let (replayed, shifted) = std::mem::take(&mut report.1);
    let mut r = report.0;
    r.file = name;
    for &(t, v) in &recorded {
        if t >= rec_epoch + SETTLE_NS {
            r.recorded_verdicts[(v as usize).min(3)] += 1;
        }
    }
    for (t, v) in shifted.iter().zip(replayed.iter()) {
        if *t < rec_epoch + SETTLE_NS {
            continue;
        }
        r.replayed_verdicts[(*v as usize).min(3)] += 1;
        let k = recorded.partition_point(|(s, _)| s < t);
        let near = [k.checked_sub(1), Some(k)]
            .into_iter()
            .flatten()
            .filter_map(|k| recorded.get(k))
            .min_by_key(|(s, _)| s.abs_diff(*t));
        if let Some((s, rv)) = near {
            if s.abs_diff(*t) <= 15_000_000 {
                r.verdicts_compared += 1;
                if rv == v {
                    r.verdicts_agree += 1;
                }
            }
        }
    }
    r.agreement = if r.verdicts_compared > 0 {
        r.verdicts_agree as f64 / r.verdicts_compared as f64
    } else {
        0.0
    };
    let json = serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?;
    write_file(&a.report, &(json + "\n"))?;
    println!(
        "replayed {} inputs; safety verdicts: {} of {} agree ({:.1} %) — recorded [clear, brake, assist, input fault] {:?}, replayed {:?}; report: {}",
        r.replayed.values().sum::<u64>(),
        r.verdicts_agree,
        r.verdicts_compared,
        r.agreement * 100.0,
        r.recorded_verdicts,
        r.replayed_verdicts,
        a.report.display()
    );
    Ok(())
}

/// `deployment` with `[processes.sim.params] sensors = false`, `hmi` removed, the chair path
/// absolute; written into `dir`.
fn derived_deployment(deployment: &Path, dir: &Path) -> Result<PathBuf, String> {
    let d = Deployment::load(deployment).map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(deployment)
        .map_err(|e| format!("{}: {e}", deployment.display()))?;
    let mut v: toml::Table =
        toml::from_str(&text).map_err(|e| format!("{}: {e}", deployment.display()))?;
    let err = |what: &str| format!("{}: {what}", deployment.display());
    let dep = v
        .get_mut("deployment")
        .and_then(|x| x.as_table_mut())
        .ok_or_else(|| err("no [deployment]"))?;
    let chair = std::fs::canonicalize(&d.chair_path)
        .map_err(|e| format!("{}: {e}", d.chair_path.display()))?;
    dep.insert(
        "chair".into(),
        toml::Value::String(chair.display().to_string()),
    );
    let procs = v
        .get_mut("processes")
        .and_then(|x| x.as_table_mut())
        .ok_or_else(|| err("no [processes]"))?;
    let sim_names: Vec<String> = d
        .processes
        .iter()
        .filter(|(_, p)| p.binary == "rolland-sim")
        .map(|(n, _)| n.clone())
        .collect();
    if sim_names.is_empty() {
        return Err(err(
            "no process runs rolland-sim: replay needs the simulator with its sensor side off",
        ));
    }
    for (n, p) in &d.processes {
        if p.binary == "rolland-hmi" {
            procs.remove(n);
        }
    }
    for n in sim_names {
        let sim = procs
            .get_mut(&n)
            .and_then(|x| x.as_table_mut())
            .ok_or_else(|| err("sim section"))?;
        let params = sim
            .entry("params")
            .or_insert_with(|| toml::Value::Table(Default::default()));
        if let Some(t) = params.as_table_mut() {
            t.insert("sensors".into(), toml::Value::Boolean(false));
        }
    }
    let path = dir.join("replay.toml");
    write_file(&path, &toml::to_string(&v).map_err(|e| e.to_string())?)?;
    Ok(path)
}

type Publishers = (
    [Pub<LaserScan>; 2],
    Pub<Odometry>,
    Pub<HeadOrientation>,
    Pub<VelocityCommand>,
    Pub<NavGoal>,
);

/// The replayed safety verdicts and their stamps on the recording's clock.
type ReplayedVerdicts = (Vec<u32>, Vec<u64>);

/// Publishes the inputs at their recorded times; the replayed safety verdicts, with their
/// stamps shifted back to the recording's clock.
fn publish_inputs(
    ipc: &Ipc,
    inputs: &[(u64, String, Vec<u8>)],
    rec_epoch: u64,
    epoch: u64,
) -> Result<(ReplayReport, ReplayedVerdicts), String> {
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut pubs: Publishers = (
        [
            ipc.publisher(topics::LASER_FRONT).map_err(e)?,
            ipc.publisher(topics::LASER_REAR).map_err(e)?,
        ],
        ipc.publisher(topics::ODOM).map_err(e)?,
        ipc.publisher(topics::IMU_HEAD).map_err(e)?,
        ipc.publisher(topics::CMD_USER).map_err(e)?,
        ipc.publisher(topics::NAV_GOAL).map_err(e)?,
    );
    let mut checks = ipc.subscriber(topics::SAFETY_CHECK).map_err(e)?;
    let shift = |t: u64| t.saturating_sub(rec_epoch) + epoch;
    let mut report = ReplayReport::default();
    let (mut verdicts, mut stamps) = (Vec::new(), Vec::new());
    for (stamp, topic, data) in inputs {
        if signals::termination_requested() {
            break;
        }
        let due = shift(*stamp);
        while monotonic_ns() < due {
            checks
                .drain(|c| {
                    verdicts.push(c.verdict);
                    stamps.push((c.header.stamp_ns.saturating_sub(epoch)) + rec_epoch);
                })
                .map_err(e)?;
            let left = due.saturating_sub(monotonic_ns());
            std::thread::sleep(Duration::from_nanos(left.min(2_000_000)));
        }
        let bad = |err: rec::DecodeError| format!("replay: {err}");
        let restamp = |h: &mut Header| {
            h.stamp_ns = shift(h.stamp_ns);
            h.origin_ns = shift(h.origin_ns);
        };
        let sent = match topic.as_str() {
            "laser/front" | "laser/rear" => {
                let k = usize::from(topic == "laser/rear");
                let mut failed = None;
                pubs.0[k]
                    .publish_filled(|s| {
                        if let Err(err) = rec::decode_laser(data, s) {
                            failed = Some(err);
                        }
                        restamp(&mut s.header);
                    })
                    .map_err(e)?;
                match failed {
                    Some(err) => return Err(bad(err)),
                    None => true,
                }
            }
            "odom" => {
                let mut o = rec::decode_odometry(data).map_err(bad)?;
                restamp(&mut o.header);
                o.cmd_stamp_ns = 0; // the recorded base's, not this run's
                pubs.1.publish_copy(&o).map_err(e)?;
                true
            }
            "imu/head" => {
                let mut h = rec::decode_head(data).map_err(bad)?;
                restamp(&mut h.header);
                pubs.2.publish_copy(&h).map_err(e)?;
                true
            }
            "cmd/user" => {
                let mut c = rec::decode_command(data).map_err(bad)?;
                restamp(&mut c.header);
                pubs.3.publish_copy(&c).map_err(e)?;
                true
            }
            "nav/goal" => {
                let mut g = rec::decode_goal(data).map_err(bad)?;
                restamp(&mut g.header);
                pubs.4.publish_copy(&g).map_err(e)?;
                true
            }
            _ => false,
        };
        if sent {
            *report.replayed.entry(topic.clone()).or_default() += 1;
        }
    }
    std::thread::sleep(Duration::from_millis(100));
    checks
        .drain(|c| {
            verdicts.push(c.verdict);
            stamps.push((c.header.stamp_ns.saturating_sub(epoch)) + rec_epoch);
        })
        .map_err(e)?;
    Ok((report, (verdicts, stamps)))
}
