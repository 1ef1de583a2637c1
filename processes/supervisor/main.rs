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
use rolland_runtime::{monotonic_ns, rt, shell_env, signals, Deployment, Ipc, Latest, Pub};
use rolland_supervision::{Action, Supervision};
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

/// The supervisor's ports, children and judgement.
struct Supervisor {
    deployment: Deployment,
    names: Vec<String>,
    epoch: u64,
    ipc: Ipc,
    supervision: Supervision,
    state_pub: Pub<SupervisorState>,
    stop_pub: Pub<SupervisorStop>,
    clear_sub: Latest<ClearRequest>,
    heartbeats: Vec<Latest<Heartbeat>>,
    /// The environment every child is started with (its own section name added).
    env: Vec<(String, String)>,
    bin_dir: PathBuf,
    kids: Vec<Option<ChildProcess>>,
}

fn run() -> Result<(), String> {
    let mut sup = Supervisor::open()?;
    let period = (sup.deployment.supervisor.period_ms * 1e6) as u64;
    let mut release = monotonic_ns();
    while !signals::termination_requested() {
        let now = monotonic_ns();
        sup.reap(now); // a death is known before the heartbeats are judged
        sup.listen(now);
        for action in sup.supervision.tick(now) {
            sup.act(action, now);
        }
        sup.publish();
        release = rolland_runtime::cycle::next_release(release, period, monotonic_ns());
        sleep_until_ns(release);
    }
    sup.shut_down();
    Ok(())
}

impl Supervisor {
    /// Loads the deployment (argument or environment), opens the ports, applies the
    /// supervisor's real-time settings.
    fn open() -> Result<Self, String> {
        let path = std::env::args()
            .nth(1)
            .or_else(|| std::env::var(shell_env::DEPLOYMENT).ok())
            .unwrap_or_else(|| "rt_config/sim.toml".into());
        let path = std::fs::canonicalize(&path).map_err(|e| format!("{path}: {e}"))?;
        let deployment = Deployment::load(&path).map_err(|e| e.to_string())?;
        rolland_chair::load_chair_file(&deployment.chair_path).map_err(|e| e.to_string())?;
        let epoch: u64 = std::env::var(shell_env::EPOCH)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(monotonic_ns);
        let run = RunIdentity::from_env();
        let e = |e: rolland_runtime::IpcError| e.to_string();
        let ipc = Ipc::open(&run, "supervisor").map_err(e)?;
        let names: Vec<String> = deployment.processes.keys().cloned().collect();
        let heartbeats = names
            .iter()
            .map(|n| ipc.subscriber_named::<Heartbeat>(&topics::heartbeat_service_name(n)))
            .collect::<Result<Vec<_>, _>>()
            .map_err(e)?;
        let report = rt::apply_thread_settings(&deployment.supervisor.rt());
        for m in &report.messages {
            eprintln!("rolland-supervisor: real-time setting refused: {m}");
        }
        if deployment.deployment.strict && report.refused != 0 {
            return Err(format!("strict deployment: {}", report.messages.join("; ")));
        }
        Ok(Self {
            supervision: rolland_supervision::supervision_for(&deployment, monotonic_ns()),
            state_pub: ipc.publisher(topics::SUPERVISOR_STATE).map_err(e)?,
            stop_pub: ipc.publisher(topics::SUPERVISOR_STOP).map_err(e)?,
            clear_sub: ipc.subscriber(topics::SUPERVISOR_CLEAR).map_err(e)?,
            env: child_env(&path, epoch, &run),
            kids: names.iter().map(|_| None).collect(),
            bin_dir: children::binary_dir(),
            heartbeats,
            names,
            ipc,
            epoch,
            deployment,
        })
    }

    /// Collects the children that ended.
    fn reap(&mut self, now: u64) {
        for (i, slot) in self.kids.iter_mut().enumerate() {
            let Some(exit) = slot.as_mut().and_then(|c| c.try_reap()) else {
                continue;
            };
            let what = format!(
                "{} (pid {}) ended: {}",
                self.names[i], exit.pid, exit.description
            );
            log(self.epoch, &what);
            *slot = None;
            self.supervision.on_exit(i, now);
        }
    }

    /// Takes the heartbeats and a clear request.
    fn listen(&mut self, now: u64) {
        for (i, hb) in self.heartbeats.iter_mut().enumerate() {
            let _ = hb.drain(|h| self.supervision.on_heartbeat(i, h, now));
        }
        if self.clear_sub.update().unwrap_or(false) {
            match self.supervision.clear(now) {
                Ok(()) => log(self.epoch, "clear requested: stop cleared"),
                Err(why) => log(self.epoch, &format!("clear refused: {why}")),
            }
        }
    }

    /// Carries out one decision of the judgement: start a process, or kill it.
    fn act(&mut self, action: Action, now: u64) {
        match action {
            Action::Spawn(i) => self.spawn(i, now),
            Action::Kill(i) => {
                if let Some(c) = &self.kids[i] {
                    c.signal(libc::SIGKILL);
                }
            }
        }
    }

    fn spawn(&mut self, i: usize, now: u64) {
        // Dead nodes of the previous instance are cleaned through the API before its
        // successor opens the same services.
        let (cleaned, failed) = self.ipc.cleanup_dead_nodes();
        if cleaned + failed > 0 {
            log(
                self.epoch,
                &format!("cleaned {cleaned} dead node(s), {failed} failed"),
            );
        }
        let p = &self.deployment.processes[&self.names[i]];
        let mut env = self.env.clone();
        env.push((shell_env::PROCESS.into(), self.names[i].clone()));
        let binary = self.bin_dir.join(&p.binary);
        match children::spawn(&binary, &p.args, &env, &p.rt()) {
            Ok(c) => {
                self.supervision.on_spawned(i, c.pid(), now);
                self.kids[i] = Some(c);
            }
            Err(e) => {
                let why = format!("{}: {e}", binary.display());
                self.supervision.on_spawn_failed(i, now, &why);
            }
        }
    }

    /// Logs the judgement's events and publishes the stop order and the state.
    fn publish(&mut self) {
        for ev in self.supervision.take_events() {
            match ev.process.is_empty() {
                true => log(self.epoch, &ev.what),
                false => log(self.epoch, &format!("{}: {}", ev.process, ev.what)),
            }
        }
        let stop = *self.supervision.stop();
        let stamp = monotonic_ns();
        let _ = self.stop_pub.publish_with(stamp, stamp, |m| *m = stop);
        let supervision = &self.supervision;
        let _ = self
            .state_pub
            .publish_with(stamp, stamp, |m| supervision.fill_state(m));
    }

    /// Orders a stop first, so the base brakes while the set goes down; then ends the set.
    fn shut_down(mut self) {
        let stamp = monotonic_ns();
        let _ = self.stop_pub.publish_with(stamp, stamp, |m| {
            m.stop = 1;
            m.cause = CAUSE_OPERATOR;
            m.since_ns = stamp;
        });
        children::terminate_all(&mut self.kids, std::time::Duration::from_secs(3));
        self.ipc.cleanup_dead_nodes();
        log(self.epoch, "all processes ended");
    }
}

/// The run's environment for the children; the deployment and scenario paths made absolute.
fn child_env(path: &std::path::Path, epoch: u64, run: &RunIdentity) -> Vec<(String, String)> {
    let mut env: Vec<(String, String)> = vec![
        (shell_env::DEPLOYMENT.into(), path.display().to_string()),
        (shell_env::EPOCH.into(), epoch.to_string()),
        (rolland_runtime::ipc::ENV_PREFIX.into(), run.prefix.clone()),
        (
            rolland_runtime::ipc::ENV_ROOT.into(),
            run.root.display().to_string(),
        ),
    ];
    if let Ok(sc) = std::env::var(shell_env::SCENARIO) {
        let abs = std::fs::canonicalize(&sc).unwrap_or_else(|_| PathBuf::from(&sc));
        env.push((shell_env::SCENARIO.into(), abs.display().to_string()));
    }
    env
}
