//! A real-time run: the supervisor and its processes as OS processes over iceoryx2, watched
//! by a recorder node; faults of the scenario injected by signal at their times.

use crate::fault::Injector;
use crate::{Prepared, RunArgs};
use rolland_messages::*;
use rolland_run::recorder::{Recorder, RunTrace};
use rolland_run::report::Report;
use rolland_runtime::children::{self, ChildProcess};
use rolland_runtime::ipc::{cleanup_run, leftover_shm_files, RunIdentity};
use rolland_runtime::{monotonic_ns, shell_env, signals, Ipc, RtSettings};
use std::io::{IsTerminal, Write};
use std::time::Duration;

pub fn run(args: &RunArgs, p: &Prepared) -> Result<(Report, RunTrace), String> {
    run_until(args, p, None)
}

/// As [`run`], ending once `journeys` journeys to named places have ended (a tour), or at
/// the scenario's duration.
pub fn run_until(
    args: &RunArgs,
    p: &Prepared,
    journeys: Option<usize>,
) -> Result<(Report, RunTrace), String> {
    with_running_set(args, p, |ipc, supervisor, epoch| {
        record(args, p, ipc, supervisor, epoch, journeys)
    })
}

/// Starts the supervisor with the deployment, runs `body` beside it (with this tool's own
/// node), then brings the set down and leaves nothing behind.
pub fn with_running_set<R>(
    args: &RunArgs,
    p: &Prepared,
    body: impl FnOnce(&Ipc, &mut ChildProcess, u64) -> Result<R, String>,
) -> Result<R, String> {
    let bin_dir = children::binary_dir();
    for (name, proc_) in &p.deployment.processes {
        let bin = bin_dir.join(&proc_.binary);
        if !bin.exists() {
            return Err(format!(
                "{}: field `processes.{name}.binary`: no executable `{}` in {} (build the process binaries: cargo build --bins)",
                p.deployment.path.display(),
                proc_.binary,
                bin_dir.display()
            ));
        }
    }
    let supervisor_bin = bin_dir.join("rolland-supervisor");
    let run_id = args
        .run_id
        .clone()
        .unwrap_or_else(|| p.deployment.deployment.name.clone());
    let run = RunIdentity::named(&run_id);
    let census = cleanup_run(&run).map_err(|e| e.to_string())?;
    if !census.alive.is_empty() {
        return Err(format!(
            "run `{run_id}` is already active ({}); choose another --run-id",
            census.alive.join(", ")
        ));
    }
    signals::install_termination_handlers();
    let epoch = monotonic_ns();
    let abs = |p: &std::path::Path| {
        std::fs::canonicalize(p)
            .map(|p| p.display().to_string())
            .map_err(|e| format!("{}: {e}", p.display()))
    };
    let env = vec![
        (
            rolland_runtime::ipc::ENV_PREFIX.to_string(),
            run.prefix.clone(),
        ),
        (
            rolland_runtime::ipc::ENV_ROOT.to_string(),
            run.root.display().to_string(),
        ),
        (shell_env::EPOCH.to_string(), epoch.to_string()),
        (shell_env::SCENARIO.to_string(), abs(&args.scenario)?),
        (shell_env::DEPLOYMENT.to_string(), abs(&args.deployment)?),
    ];
    let deployment_arg = abs(&args.deployment)?;
    let ipc = Ipc::open(&run, "recorder").map_err(|e| e.to_string())?;
    crate::attach::write_run_files(&run, &abs(&args.deployment)?, &abs(&args.scenario)?)?;
    let mut supervisor = children::spawn(
        &supervisor_bin,
        &[deployment_arg],
        &env,
        &RtSettings::default(),
    )
    .map_err(|e| format!("{}: {e}", supervisor_bin.display()))?;
    if !args.quiet {
        eprintln!(
            "rolland: run `{run_id}` started (clear a stop with: rolland clear --run-id {run_id})"
        );
    }
    let result = body(&ipc, &mut supervisor, epoch);
    // Whatever happened, bring the set down and leave nothing behind.
    supervisor.signal(libc::SIGTERM);
    let deadline = std::time::Instant::now() + Duration::from_secs(6);
    while supervisor.try_reap().is_none() {
        if std::time::Instant::now() > deadline {
            supervisor.signal(libc::SIGKILL);
            let _ = supervisor.child.wait();
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    drop(ipc);
    let _ = cleanup_run(&run);
    let left = leftover_shm_files(&run);
    if !left.is_empty() {
        eprintln!(
            "rolland: warning: shared memory left behind: {}",
            left.join(", ")
        );
    }
    result
}

fn record(
    args: &RunArgs,
    p: &Prepared,
    ipc: &Ipc,
    supervisor: &mut ChildProcess,
    epoch: u64,
    journeys: Option<usize>,
) -> Result<(Report, RunTrace), String> {
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let names: Vec<(String, bool)> = p
        .deployment
        .processes
        .iter()
        .map(|(n, s)| (n.clone(), s.critical))
        .collect();
    let mut recorder = Recorder::new(epoch, &names)
        .with_decel_max(p.chair.limits.decel_max)
        .with_walkers(&p.scenario)
        .with_doors(rolland_run::lockstep::annotated_doors(
            &p.scenario,
            &p.world,
        ));
    let mut truth = ipc.subscriber(topics::SIM_TRUTH).map_err(e)?;
    let mut cmd_safe = ipc.subscriber(topics::CMD_SAFE).map_err(e)?;
    let mut cmd_desired = ipc.subscriber(topics::CMD_DESIRED).map_err(e)?;
    let mut checks = ipc.subscriber(topics::SAFETY_CHECK).map_err(e)?;
    let mut hmi_status = ipc.subscriber(topics::HMI_STATUS).map_err(e)?;
    let mut trajectory = ipc.subscriber(topics::NAV_TRAJECTORY).map_err(e)?;
    let mut odom = ipc.subscriber(topics::ODOM).map_err(e)?;
    let mut correction = ipc.subscriber(topics::MAP_CORRECTION).map_err(e)?;
    let mut route = ipc.subscriber(topics::NAV_ROUTE).map_err(e)?;
    let mut doors = ipc.subscriber(topics::MAP_DOORS).map_err(e)?;
    let mut bci = ipc.subscriber(topics::HMI_BCI).map_err(e)?;
    let device = |t: Topic<DeviceStatus>| ipc.subscriber(t).map(|s| (t.name, s)).map_err(e);
    let mut devices = [
        device(topics::LASER_FRONT_DEVICE)?,
        device(topics::LASER_REAR_DEVICE)?,
        device(topics::IMU_HEAD_DEVICE)?,
        device(topics::BASE_DEVICE)?,
    ];
    let mut lasers = [
        ipc.subscriber(topics::LASER_FRONT).map_err(e)?,
        ipc.subscriber(topics::LASER_REAR).map_err(e)?,
    ];
    let mut state = ipc.subscriber(topics::SUPERVISOR_STATE).map_err(e)?;
    let mut stop = ipc.subscriber(topics::SUPERVISOR_STOP).map_err(e)?;
    let mut injector = Injector::for_run(ipc, p, supervisor.child.id(), epoch)?;
    let mut heartbeats = names
        .iter()
        .map(|(n, _)| {
            ipc.subscriber_named::<Heartbeat>(&topics::heartbeat_service_name(n))
                .map(|s| (n.clone(), s))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(e)?;
    let end = epoch + (p.scenario.duration_s * 1e9) as u64;
    let tty = std::io::stderr().is_terminal();
    let mut next_status = epoch;
    // Memory after a warm-up (the safety table, the first pages of every sample pool).
    let mut next_memory = epoch + MEMORY_WARMUP_NS;
    let toured = |r: &Recorder| journeys.is_some_and(|n| r.journeys_ended() >= n);
    while monotonic_ns() < end && !signals::termination_requested() && !toured(&recorder) {
        if let Some(exit) = supervisor.try_reap() {
            return Err(format!("the supervisor ended early ({})", exit.description));
        }
        // The stop first: a base flag that follows it must find it known.
        stop.drain(|s| recorder.on_stop(s)).map_err(e)?;
        for l in lasers.iter_mut() {
            l.drain(|s| recorder.on_scan(s.header.stamp_ns))
                .map_err(e)?;
        }
        truth.drain(|t| recorder.on_truth(t)).map_err(e)?;
        trajectory.drain(|t| recorder.on_trajectory(t)).map_err(e)?;
        odom.drain(|o| recorder.on_odometry(o)).map_err(e)?;
        correction.drain(|c| recorder.on_correction(c)).map_err(e)?;
        route.drain(|r| recorder.on_route(r)).map_err(e)?;
        doors.drain(|d| recorder.on_doors(d)).map_err(e)?;
        bci.drain(|b| recorder.on_bci(b)).map_err(e)?;
        for (name, d) in devices.iter_mut() {
            d.drain(|s| recorder.on_device(name, s)).map_err(e)?;
        }
        cmd_desired
            .drain(|c| recorder.on_cmd_desired(c))
            .map_err(e)?;
        cmd_safe.drain(|c| recorder.on_cmd_safe(c)).map_err(e)?;
        checks.drain(|c| recorder.on_safety_check(c)).map_err(e)?;
        hmi_status.drain(|s| recorder.on_hmi_status(s)).map_err(e)?;
        state
            .drain(|s| recorder.on_supervisor_state(s))
            .map_err(e)?;
        for (n, hb) in heartbeats.iter_mut() {
            hb.drain(|h| recorder.on_heartbeat(n, h)).map_err(e)?;
        }
        let now = monotonic_ns();
        for (f, done) in injector.inject_due(state.get(), now, end)? {
            if !args.quiet {
                eprintln!("rolland: fault injection: {}", done.detail);
            }
            recorder.on_fault(
                now,
                f.action.name(),
                f.process.as_deref(),
                f.topic.as_deref(),
                done.pid,
                crate::fault::duration_s(&f),
            );
        }
        if now >= next_memory {
            next_memory += MEMORY_EVERY_NS;
            if let Some(st) = state.get() {
                for h in st.processes.iter().take(st.count as usize) {
                    if let Some(kb) = rss_kb(h.pid) {
                        recorder.on_memory(h.name.as_str(), h.pid, kb);
                    }
                }
            }
            if let Some(kb) = rss_kb(supervisor.child.id()) {
                recorder.on_memory("supervisor", supervisor.child.id(), kb);
            }
        }
        if !args.quiet && now >= next_status {
            next_status = now + if tty { 200_000_000 } else { 5_000_000_000 };
            let line = status_line(now.saturating_sub(epoch), recorder.truth(), state.get());
            if tty {
                eprint!("\r{line}\x1b[K");
            } else {
                eprintln!("{line}");
            }
            let _ = std::io::stderr().flush();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    if tty && !args.quiet {
        eprintln!();
    }
    // A tour that ended early ran for the time it took.
    let ran_s = (monotonic_ns().saturating_sub(epoch) as f64 * 1e-9).min(p.scenario.duration_s);
    let (mut report, trace) = recorder.finish(
        &p.scenario.name,
        &p.deployment.deployment.name,
        "realtime",
        p.scenario.seed,
        ran_s,
    );
    report.safety.mode = p.safety_mode.clone();
    Ok((report, trace))
}

const MEMORY_WARMUP_NS: u64 = 10_000_000_000;
const MEMORY_EVERY_NS: u64 = 5_000_000_000;

/// Private resident memory of a process (`RssAnon` of `/proc/<pid>/status`: heap and
/// stacks), kB. Not `VmRSS`: that also counts the shared-memory sample pools, whose pages
/// become resident one by one as a publisher first cycles through its slots.
fn rss_kb(pid: u32) -> Option<u64> {
    if pid == 0 {
        return None;
    }
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("RssAnon:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
}

fn status_line(t_ns: u64, truth: Option<&SimTruth>, state: Option<&SupervisorState>) -> String {
    let mut s = format!("t {:6.1} s", t_ns as f64 * 1e-9);
    if let Some(t) = truth {
        s += &format!(
            " | pose [{:6.2} {:6.2} {:5.2}] | v {:5.2} m/s ω {:5.2} rad/s | collisions {}",
            t.pose.x, t.pose.y, t.pose.theta, t.v, t.omega, t.collisions
        );
    }
    if let Some(st) = state {
        let procs: Vec<String> = st
            .processes
            .iter()
            .take(st.count as usize)
            .map(|h| {
                let mark = match h.state {
                    PROC_UP => "up",
                    PROC_STARTING => "starting",
                    PROC_STALLED => "STALLED",
                    PROC_FAILED => "FAILED",
                    _ => "DOWN",
                };
                format!("{} {mark}", h.name.as_str())
            })
            .collect();
        s += &format!(" | {}", procs.join(", "));
        if st.stop.stop != 0 {
            s += &format!(
                " | STOP: {} {}",
                st.stop.process.as_str(),
                cause_name(st.stop.cause)
            );
        }
    }
    s
}

/// `rolland clear`: asks the supervisor of run `run_id` to clear its stop, and reports.
pub fn clear(run_id: &str) -> Result<(), String> {
    let ipc = crate::attach::attach(run_id, "clear")?;
    let mut state = ipc
        .subscriber(topics::SUPERVISOR_STATE)
        .map_err(|e| e.to_string())?;
    let mut publisher = ipc
        .publisher(topics::SUPERVISOR_CLEAR)
        .map_err(|e| e.to_string())?;
    let now = monotonic_ns();
    publisher
        .publish_with(now, now, |c| c.requester_pid = std::process::id())
        .map_err(|e| e.to_string())?;
    let deadline = now + 1_000_000_000;
    while monotonic_ns() < deadline {
        std::thread::sleep(Duration::from_millis(20));
        let _ = state.update();
        if let Some(s) = state.get() {
            if s.header.stamp_ns > now + 20_000_000 {
                if s.stop.stop == 0 {
                    println!("stop cleared");
                    return Ok(());
                }
                return Err(format!(
                    "clear refused: stop remains ({}: {})",
                    s.stop.process.as_str(),
                    cause_name(s.stop.cause)
                ));
            }
        }
    }
    Err(format!("run `{run_id}`: no answer from its supervisor"))
}
