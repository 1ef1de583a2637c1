//! `rolland latency`: subscribes to every topic and heartbeat of a run, wakes on each
//! publication (the topics' event services) and profiles rates, execution times and the
//! sensor-to-wheels chain (`rolland_run::latency`). Runs the deployment itself, or attaches to
//! a running one with `--run-id`.

use crate::fault::Injector;
use crate::taps::Taps;
use crate::{prepare, write_file, RunArgs};
use iceoryx2::prelude::*;
use rolland_messages::*;
use rolland_run::latency::LatencyProbe;
use rolland_runtime::{monotonic_ns, signals, Deployment, Ipc};
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub struct LatencyArgs {
    /// Deployment file (started here unless `--run-id` names a running one).
    #[arg(default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    /// Scenario when the deployment is started here.
    #[arg(long, default_value_os_t = crate::project_file("scenarios/office_demo.toml"))]
    pub scenario: PathBuf,
    /// Attach to this running deployment instead of starting one.
    #[arg(long)]
    pub run_id: Option<String>,
    /// Measure this long, s (default: the scenario's duration, or 20 s attached).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write the profile as JSON here, and its SVG plot beside it.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Refresh the table every second.
    #[arg(long)]
    pub watch: bool,
    /// Only the processes' execution times, from heartbeats polled every 50 ms (no wake-up per
    /// publication): the baseline to show what attaching the full probe costs the set.
    #[arg(long)]
    pub exec_only: bool,
}

pub fn command(a: &LatencyArgs) -> Result<(), String> {
    signals::install_termination_handlers();
    let profile = match &a.run_id {
        Some(id) => {
            let deployment = Deployment::load(&a.deployment).map_err(|e| e.to_string())?;
            let ipc = crate::attach::attach(id, "latency")?;
            let names: Vec<String> = deployment.processes.keys().cloned().collect();
            let end = monotonic_ns() + (a.duration.unwrap_or(20.0) * 1e9) as u64;
            if a.exec_only {
                exec_only(&ipc, &names, end)?
            } else {
                probe(&ipc, &names, end, a.watch, |_| Ok(()))?
            }
        }
        None => {
            let args = RunArgs::quiet_run(a.deployment.clone(), a.scenario.clone(), a.duration);
            let p = prepare(&args)?;
            let names: Vec<String> = p.deployment.processes.keys().cloned().collect();
            crate::realtime::with_running_set(&args, &p, |ipc, supervisor, epoch| {
                let end = epoch + (p.scenario.duration_s * 1e9) as u64;
                // The scenario's faults too: a known injected delay must read as such.
                let mut injector = Injector::for_run(ipc, &p, supervisor.child.id(), epoch)?;
                let mut state = ipc
                    .subscriber(topics::SUPERVISOR_STATE)
                    .map_err(|e| e.to_string())?;
                probe(ipc, &names, end, a.watch, |now| {
                    let _ = state.update();
                    injector.inject_due(state.get(), now, end).map(|_| ())
                })
            })?
        }
    };
    let table = profile.table();
    if a.watch {
        print!("\x1b[2J\x1b[H");
    }
    println!("{table}");
    if let Some(path) = &a.json {
        let json = serde_json::to_string_pretty(&profile).map_err(|e| e.to_string())?;
        write_file(path, &(json + "\n"))?;
        let svg = path.with_extension("svg");
        write_file(&svg, &profile.svg())?;
        println!("profile: {} and {}", path.display(), svg.display());
    }
    Ok(())
}

fn probe(
    ipc: &Ipc,
    processes: &[String],
    end_ns: u64,
    watch: bool,
    mut on_tick: impl FnMut(u64) -> Result<(), String>,
) -> Result<rolland_run::latency::LatencyProfile, String> {
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut ports = Taps::open(ipc, processes).map_err(e)?;
    // Woken by each publication, so a receipt time is within microseconds of the send.
    let mut wake_on: Vec<String> = [
        topics::LASER_FRONT.name,
        topics::LASER_REAR.name,
        topics::ODOM.name,
        topics::GRID_EVIDENCE.name,
        topics::CMD_USER.name,
        topics::CMD_SAFE.name,
        topics::SAFETY_CHECK.name,
        topics::NAV_GOAL.name,
        topics::NAV_TRAJECTORY.name,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    wake_on.extend(processes.iter().map(|n| topics::heartbeat_service_name(n)));
    let listeners = wake_on
        .iter()
        .map(|n| ipc.listener(n))
        .collect::<Result<Vec<_>, _>>()
        .map_err(e)?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| format!("waitset: {e:?}"))?;
    let _guards = listeners
        .iter()
        .map(|l| waitset.attach_notification(l))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("waitset attach: {e:?}"))?;
    let mut p = LatencyProbe::new();
    let mut next_print = monotonic_ns() + 1_000_000_000;
    while monotonic_ns() < end_ns && !signals::termination_requested() {
        let _ = waitset.wait_and_process_once_with_timeout(
            |_| CallbackProgression::Continue,
            Duration::from_millis(20),
        );
        for l in &listeners {
            let _ = l.try_wait(|_| {});
        }
        drain(&mut ports, &mut p, monotonic_ns()).map_err(e)?;
        on_tick(monotonic_ns())?;
        if watch && monotonic_ns() >= next_print {
            next_print += 1_000_000_000;
            print!("\x1b[2J\x1b[H{}", p.profile().table());
        }
    }
    Ok(p.profile())
}

/// Heartbeats only, polled: all but free for the processes it watches.
fn exec_only(
    ipc: &Ipc,
    processes: &[String],
    end_ns: u64,
) -> Result<rolland_run::latency::LatencyProfile, String> {
    let mut heartbeats = processes
        .iter()
        .map(|n| {
            ipc.subscriber_named::<Heartbeat>(&topics::heartbeat_service_name(n))
                .map(|s| (n.clone(), s))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let mut p = LatencyProbe::new();
    while monotonic_ns() < end_ns && !signals::termination_requested() {
        // 16 queued heartbeats = 160 ms of the fastest (10 ms) process.
        std::thread::sleep(Duration::from_millis(50));
        for (n, hb) in heartbeats.iter_mut() {
            hb.drain(|h| p.on_heartbeat(n, h))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(p.profile())
}

fn drain(
    ports: &mut Taps,
    p: &mut LatencyProbe,
    now: u64,
) -> Result<(), rolland_runtime::IpcError> {
    for (i, l) in ports.lasers.iter_mut().enumerate() {
        let name = if i == 0 { "laser/front" } else { "laser/rear" };
        l.drain(|s| {
            p.on_message(name, now);
            p.on_scan(&s.header);
        })?;
    }
    ports.evidence.drain(|g| {
        p.on_message("grid/evidence", now);
        p.on_grid(now, &g.header);
    })?;
    ports.check.drain(|c| {
        p.on_message("safety/check", now);
        p.on_safety_check(now, &c.header);
    })?;
    ports.cmd_user.drain(|c| {
        p.on_message("cmd/user", now);
        p.on_cmd_user(now, &c.header);
    })?;
    ports.cmd_safe.drain(|c| {
        p.on_message("cmd/safe", now);
        p.on_cmd_safe(now, &c.header);
    })?;
    ports.odom.drain(|o| {
        p.on_message("odom", now);
        p.on_odometry(o);
    })?;
    ports.goal.drain(|g| {
        p.on_message("nav/goal", now);
        p.on_goal(now, g);
    })?;
    ports.trajectory.drain(|t| {
        p.on_message("nav/trajectory", now);
        p.on_trajectory(now, t);
    })?;
    ports.imu.drain(|h| {
        p.on_message("imu/head", now);
        p.on_head(&h.header);
    })?;
    ports
        .distance
        .drain(|_| p.on_message("grid/distance", now))?;
    ports
        .cmd_desired
        .drain(|_| p.on_message("cmd/desired", now))?;
    ports.truth.drain(|_| p.on_message("sim/truth", now))?;
    ports
        .state
        .drain(|_| p.on_message("supervisor/state", now))?;
    ports.stop.drain(|_| p.on_message("supervisor/stop", now))?;
    for (n, hb) in ports.heartbeats.iter_mut() {
        hb.drain(|h| p.on_heartbeat(n, h))?;
    }
    Ok(())
}
