//! The life of a process shell: read the environment the supervisor set, load the deployment
//! and chair, open the ports, apply the real-time settings, run the cycle until SIGTERM/SIGINT.
//!
//! Environment (set by the supervisor; defaults let a process be started by hand):
//! `ROLLAND_DEPLOYMENT` (default `rt_config/sim.toml`), `ROLLAND_PROCESS` (the section, default
//! the process's own name), `ROLLAND_IPC_PREFIX`/`ROLLAND_IPC_ROOT` (the run), `ROLLAND_SCENARIO`
//! (scenario file, for `sim` and `hmi`), `ROLLAND_EPOCH_NS` (the run's t = 0).

use crate::clock::{monotonic_ns, sleep_until_ns};
use crate::cycle::{fill_starting_heartbeat, next_release, CycleInfo, CycleStats};
use crate::deployment::{Deployment, ProcessSection};
use crate::ipc::{Ipc, IpcError, Pub, RunIdentity};
use crate::rt;
use crate::signals;
use iceoryx2::prelude::*;
use rolland_chair::{load_chair_file, ChairConfig, ConfigError};
use rolland_messages::{topics, Heartbeat, Name};
use std::cell::RefCell;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use crate::shell_env::{
    DEPLOYMENT as ENV_DEPLOYMENT, EPOCH as ENV_EPOCH, PROCESS as ENV_PROCESS,
    SCENARIO as ENV_SCENARIO,
};

#[derive(Debug, thiserror::Error)]
pub enum ShellError {
    /// The deployment or the chair file was refused.
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error("real-time settings refused in a strict deployment: {0}")]
    Strict(String),
    #[error(transparent)]
    Port(#[from] rolland_messages::PortError),
    #[error("{0}")]
    Setup(String),
}

/// Everything a process shell needs to set itself up.
pub struct ProcessContext {
    pub name: String,
    pub deployment: Deployment,
    pub section: ProcessSection,
    pub chair: ChairConfig,
    pub ipc: Ipc,
    pub scenario_path: Option<PathBuf>,
    /// The run's t = 0 (CLOCK_MONOTONIC ns).
    pub epoch_ns: u64,
    /// `<process>/heartbeat`: opened before the set-up, so a long set-up can say "starting".
    heartbeat: RefCell<Pub<Heartbeat>>,
}

/// How often a process that is still setting up says so.
const STARTING_BEAT: Duration = Duration::from_millis(100);

impl ProcessContext {
    /// Runs `work` — a long set-up such as building the safety layer's table — on a helper
    /// thread while this thread tells the supervisor every 100 ms that the process is
    /// starting: slow but alive is told apart from hung, however busy the machine is.
    pub fn while_starting<R: Send>(
        &self,
        work: impl FnOnce() -> R + Send,
    ) -> Result<R, ShellError> {
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        std::thread::scope(|scope| {
            let worker = scope.spawn(move || {
                let _ = done_tx.send(work());
            });
            loop {
                self.beat_starting()?;
                match done_rx.recv_timeout(STARTING_BEAT) {
                    Ok(result) => return Ok(result),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => continue,
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        let _ = worker.join();
                        return Err(ShellError::Setup("the set-up panicked".into()));
                    }
                }
            }
        })
    }

    fn beat_starting(&self) -> Result<(), ShellError> {
        let now = monotonic_ns();
        let name = Name::new(&self.name);
        let (period, deadline) = (self.section.period_ns(), self.section.deadline_ns());
        self.heartbeat
            .borrow_mut()
            .publish_with(now, now, |hb| {
                fill_starting_heartbeat(hb, &name, std::process::id(), period, deadline)
            })
            .map_err(ShellError::Ipc)
    }
}

fn context(default_name: &str) -> Result<ProcessContext, ShellError> {
    let name = std::env::var(ENV_PROCESS).unwrap_or_else(|_| default_name.to_string());
    let path = std::env::var(ENV_DEPLOYMENT).unwrap_or_else(|_| "rt_config/sim.toml".to_string());
    let deployment = Deployment::load(std::path::Path::new(&path))?;
    let section = deployment.process(&name)?.clone();
    let chair = load_chair_file(&deployment.chair_path)?;
    let mut ipc = Ipc::open(&RunIdentity::from_env(), &name)?;
    if deployment.deployment.fault_injection {
        ipc.enable_fault_injection(&name)?;
    }
    let epoch_ns = std::env::var(ENV_EPOCH)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(monotonic_ns);
    let scenario_path = std::env::var(ENV_SCENARIO).ok().map(PathBuf::from);
    let heartbeat = RefCell::new(ipc.publisher_named(&topics::heartbeat_service_name(&name))?);
    Ok(ProcessContext {
        name,
        deployment,
        section,
        chair,
        ipc,
        scenario_path,
        epoch_ns,
        heartbeat,
    })
}

/// Runs a process: `setup` opens the ports and builds the step state (it runs once, before the
/// real-time settings take effect); the closure it returns runs once per cycle. A step error
/// is counted and reported (rate-limited), never fatal: bad input must not kill the loop.
pub fn process_main<F, C, E>(default_name: &str, setup: F) -> ExitCode
where
    F: FnOnce(&mut ProcessContext) -> Result<C, ShellError>,
    C: FnMut(&CycleInfo) -> Result<(), E>,
    E: core::fmt::Display,
{
    signals::install_termination_handlers();
    let prog = format!("rolland-{default_name}");
    let mut ctx = match context(default_name) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{prog}: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&mut ctx, setup) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{prog} ({}): {e}", ctx.name);
            ExitCode::from(1)
        }
    }
}

fn run<F, C, E>(ctx: &mut ProcessContext, setup: F) -> Result<(), ShellError>
where
    F: FnOnce(&mut ProcessContext) -> Result<C, ShellError>,
    C: FnMut(&CycleInfo) -> Result<(), E>,
    E: core::fmt::Display,
{
    let mut step = setup(ctx)?;
    let ctx = &*ctx;
    let mut heartbeat = ctx.heartbeat.borrow_mut();
    let listeners = ctx
        .section
        .triggers
        .iter()
        .map(|t| ctx.ipc.listener(t))
        .collect::<Result<Vec<_>, _>>()?;

    // Real-time settings after the ports exist (mlockall would otherwise break later mappings).
    let settings = ctx.section.rt();
    let mut report = rt::apply_thread_settings(&settings);
    if settings.lock_memory {
        rt::lock_memory(&mut report);
    }
    for m in &report.messages {
        eprintln!("rolland-{}: real-time setting refused: {m}", ctx.name);
    }
    if ctx.deployment.deployment.strict && report.refused != 0 {
        return Err(ShellError::Strict(report.messages.join("; ")));
    }

    let name = Name::new(&ctx.name);
    let pid = std::process::id();
    let period = ctx.section.period_ns();
    let mut stats = CycleStats::new(period, ctx.section.deadline_ns());
    let waitset = if listeners.is_empty() {
        None
    } else {
        Some(
            WaitSetBuilder::new()
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<ipc::Service>()
                .map_err(|e| ShellError::Setup(format!("waitset: {e:?}")))?,
        )
    };
    let guards = match &waitset {
        Some(ws) => listeners
            .iter()
            .map(|l| ws.attach_notification(l))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| ShellError::Setup(format!("waitset attach: {e:?}")))?,
        None => Vec::new(),
    };

    let mut release = monotonic_ns();
    let mut last_error_report = 0u64;
    let mut suppressed = 0u32;
    while !signals::termination_requested() {
        // Delayed messages of an injected fault are sent when due, between cycles.
        let wake = match ctx.ipc.fault_tick(monotonic_ns())? {
            Some(due) => due.min(release),
            None => release,
        };
        let triggered = match &waitset {
            Some(ws) => {
                let timeout = wake.saturating_sub(monotonic_ns());
                let mut fired = false;
                let _ = ws.wait_and_process_once_with_timeout(
                    |id| {
                        for (g, l) in guards.iter().zip(&listeners) {
                            if id.has_event_from(g) {
                                // Drain so the next wait blocks until the next publication.
                                let _ = l.try_wait(|_| {});
                                fired = true;
                            }
                        }
                        CallbackProgression::Continue
                    },
                    Duration::from_nanos(timeout.max(1)),
                );
                fired
            }
            None => {
                sleep_until_ns(wake);
                false
            }
        };
        if signals::termination_requested() {
            break;
        }
        let woke = monotonic_ns();
        if !triggered && woke < release {
            continue; // woken early by a signal or for a delayed message
        }
        let planned = if triggered { woke } else { release };
        let info = CycleInfo {
            now_ns: woke,
            cycle: stats.cycles + 1,
            triggered,
        };
        if let Err(e) = step(&info) {
            stats.step_errors = stats.step_errors.saturating_add(1);
            // At most one line a second, so a flood of bad input cannot flood the log.
            if woke.saturating_sub(last_error_report) > 1_000_000_000 {
                let more = if suppressed > 0 {
                    format!(" ({suppressed} more since last report)")
                } else {
                    String::new()
                };
                eprintln!("rolland-{}: step error: {e}{more}", ctx.name);
                last_error_report = woke;
                suppressed = 0;
            } else {
                suppressed += 1;
            }
        }
        let done = monotonic_ns();
        stats.record(planned, woke, done);
        let refused = report.refused;
        heartbeat.publish_with(done, done, |hb| {
            stats.fill_heartbeat(hb, &name, pid, refused, done)
        })?;
        release = if triggered {
            woke + period
        } else {
            next_release(release, period, done)
        };
    }
    drop(guards);
    Ok(())
}
