//! `supervisor`: starts the processes of a deployment, watches their heartbeats and deadlines,
//! publishes `supervisor/state` and the safe stop `supervisor/stop`, restarts what died.
//! The judgement lives in `rolland_supervision`; this shell spawns, reaps and signals.
//!
//! Usage: `rolland-supervisor [DEPLOYMENT]` with the run's environment (see
//! `rolland_runtime::shell`). Usually started by `rolland run`.

use rolland_messages::*;
use rolland_runtime::children::{self, ChildProcess};
use rolland_runtime::clock::sleep_until_ns;
use rolland_runtime::ipc::RunIdentity;
use rolland_runtime::{monotonic_ns, rt, signals, Deployment, Ipc};
use rolland_supervision::Action;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    signals::install_termination_handlers();
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rolland-supervisor: {e}");
            ExitCode::from(2)
        }
    }
}

fn log(epoch: u64, what: &str) {
    let t = monotonic_ns().saturating_sub(epoch) as f64 * 1e-9;
    eprintln!("[{t:8.3}] supervisor: {what}");
}

fn run() -> Result<(), String> {
    let path = std::env::args()
        .nth(1)
        .or_else(|| std::env::var(rolland_runtime::shell_env::DEPLOYMENT).ok())
        .unwrap_or_else(|| "rt_config/sim.toml".into());
    let path = std::fs::canonicalize(&path).map_err(|e| format!("{path}: {e}"))?;
    let deployment = Deployment::load(&path).map_err(|e| e.to_string())?;
    rolland_chair::load_chair_file(&deployment.chair_path).map_err(|e| e.to_string())?;
    let epoch: u64 = std::env::var(rolland_runtime::shell_env::EPOCH)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(monotonic_ns);
    let run = RunIdentity::from_env();
    let ipc = Ipc::open(&run, "supervisor").map_err(|e| e.to_string())?;

    let names: Vec<String> = deployment.processes.keys().cloned().collect();
    let s = &deployment.supervisor;
    let ns = |ms: f64| (ms * 1e6) as u64;
    let mut supervision = rolland_supervision::supervision_for(&deployment, monotonic_ns());

    let mut state_pub = ipc
        .publisher(topics::SUPERVISOR_STATE)
        .map_err(|e| e.to_string())?;
    let mut stop_pub = ipc
        .publisher(topics::SUPERVISOR_STOP)
        .map_err(|e| e.to_string())?;
    let mut clear_sub = ipc
        .subscriber(topics::SUPERVISOR_CLEAR)
        .map_err(|e| e.to_string())?;
    let mut heartbeats = names
        .iter()
        .map(|n| ipc.subscriber_named::<Heartbeat>(&topics::heartbeat_service_name(n)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;

    let report = rt::apply_thread_settings(&s.rt());
    for m in &report.messages {
        eprintln!("rolland-supervisor: real-time setting refused: {m}");
    }
    if deployment.deployment.strict && report.refused != 0 {
        return Err(format!("strict deployment: {}", report.messages.join("; ")));
    }

    // Children inherit the run's environment; the deployment path is made absolute.
    let mut env: Vec<(String, String)> = vec![
        (
            rolland_runtime::shell_env::DEPLOYMENT.into(),
            path.display().to_string(),
        ),
        (rolland_runtime::shell_env::EPOCH.into(), epoch.to_string()),
        (rolland_runtime::ipc::ENV_PREFIX.into(), run.prefix.clone()),
        (
            rolland_runtime::ipc::ENV_ROOT.into(),
            run.root.display().to_string(),
        ),
    ];
    if let Ok(sc) = std::env::var(rolland_runtime::shell_env::SCENARIO) {
        let abs = std::fs::canonicalize(&sc).unwrap_or_else(|_| PathBuf::from(&sc));
        env.push((
            rolland_runtime::shell_env::SCENARIO.into(),
            abs.display().to_string(),
        ));
    }
    let bin_dir = children::binary_dir();
    let mut kids: Vec<Option<ChildProcess>> = names.iter().map(|_| None).collect();
    let period = ns(s.period_ms);
    let mut release = monotonic_ns();

    while !signals::termination_requested() {
        let now = monotonic_ns();
        // Reap first: a death is known before the heartbeats are judged.
        for (i, slot) in kids.iter_mut().enumerate() {
            if let Some(c) = slot {
                if let Some(exit) = c.try_reap() {
                    log(
                        epoch,
                        &format!(
                            "{} (pid {}) ended: {}",
                            names[i], exit.pid, exit.description
                        ),
                    );
                    *slot = None;
                    supervision.on_exit(i, now);
                }
            }
        }
        for (i, hb) in heartbeats.iter_mut().enumerate() {
            let _ = hb.drain(|h| supervision.on_heartbeat(i, h, now));
        }
        if clear_sub.update().unwrap_or(false) {
            match supervision.clear(now) {
                Ok(()) => log(epoch, "clear requested: stop cleared"),
                Err(why) => log(epoch, &format!("clear refused: {why}")),
            }
        }
        for action in supervision.tick(now) {
            match action {
                Action::Spawn(i) => {
                    // Dead nodes of the previous instance are cleaned through the API before
                    // its successor opens the same services.
                    let (cleaned, failed) = ipc.cleanup_dead_nodes();
                    if cleaned + failed > 0 {
                        log(
                            epoch,
                            &format!("cleaned {cleaned} dead node(s), {failed} failed"),
                        );
                    }
                    let p = &deployment.processes[&names[i]];
                    let mut env_i = env.clone();
                    env_i.push((rolland_runtime::shell_env::PROCESS.into(), names[i].clone()));
                    match children::spawn(&bin_dir.join(&p.binary), &p.args, &env_i, &p.rt()) {
                        Ok(c) => {
                            supervision.on_spawned(i, c.pid(), now);
                            kids[i] = Some(c);
                        }
                        Err(e) => supervision.on_spawn_failed(
                            i,
                            now,
                            &format!("{}: {e}", bin_dir.join(&p.binary).display()),
                        ),
                    }
                }
                Action::Kill(i) => {
                    if let Some(c) = &kids[i] {
                        c.signal(libc::SIGKILL);
                    }
                }
            }
        }
        for ev in supervision.take_events() {
            if ev.process.is_empty() {
                log(epoch, &ev.what);
            } else {
                log(epoch, &format!("{}: {}", ev.process, ev.what));
            }
        }
        let stop = *supervision.stop();
        let stamp = monotonic_ns();
        let _ = stop_pub.publish_with(stamp, stamp, |m| {
            *m = stop;
        });
        let _ = state_pub.publish_with(stamp, stamp, |m| supervision.fill_state(m));
        release = rolland_runtime::cycle::next_release(release, period, monotonic_ns());
        sleep_until_ns(release);
    }

    // Shutting down: order a stop first, so the base brakes while the set goes down.
    let stamp = monotonic_ns();
    let _ = stop_pub.publish_with(stamp, stamp, |m| {
        m.stop = 1;
        m.cause = CAUSE_OPERATOR;
        m.since_ns = stamp;
    });
    children::terminate_all(&mut kids, std::time::Duration::from_secs(3));
    ipc.cleanup_dead_nodes();
    log(epoch, "all processes ended");
    Ok(())
}
