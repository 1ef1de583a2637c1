//! Fault injection into a running deployment: signals (kill, stop, cont) to a process, a CPU
//! hog on its core, topic faults ordered over `fault/inject` (carried out by the publishing
//! process's runtime), and clearing a stop. Used by `rolland fault` (attached to a run) and by
//! `rolland run` for a scenario's `[[fault]]` schedule.

use rolland_messages::*;
use rolland_runtime::{monotonic_ns, Deployment, Ipc, Pub};
use rolland_world::scenario::{FaultAction, FaultSpec};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Default length of a hog from the command line, s.
const HOG_DEFAULT_S: f64 = 2.0;

pub struct Injector {
    orders: Pub<FaultOrder>,
    clear: Pub<ClearRequest>,
    hogs: Vec<(Arc<AtomicBool>, std::thread::JoinHandle<()>)>,
    supervisor_pid: Option<u32>,
    deployment: Deployment,
    seed: u64,
    /// A scenario's faults, in time order, and the next one due.
    schedule: Vec<FaultSpec>,
    next: usize,
    epoch_ns: u64,
}

/// What an injection did.
#[derive(Debug, Clone, Default)]
pub struct Injected {
    /// The pid signalled or hogged.
    pub pid: Option<u32>,
    pub detail: String,
}

impl Injector {
    pub fn new(
        ipc: &Ipc,
        deployment: &Deployment,
        supervisor_pid: Option<u32>,
        seed: u64,
    ) -> Result<Self, String> {
        Ok(Self {
            orders: ipc
                .publisher(topics::FAULT_INJECT)
                .map_err(|e| e.to_string())?,
            clear: ipc
                .publisher(topics::SUPERVISOR_CLEAR)
                .map_err(|e| e.to_string())?,
            hogs: Vec::new(),
            supervisor_pid,
            deployment: deployment.clone(),
            seed,
            schedule: Vec::new(),
            next: 0,
            epoch_ns: 0,
        })
    }

    /// The injector of a run started here: its scenario's faults scheduled from `epoch_ns`.
    pub fn for_run(
        ipc: &Ipc,
        p: &crate::Prepared,
        supervisor_pid: u32,
        epoch_ns: u64,
    ) -> Result<Self, String> {
        Ok(
            Self::new(ipc, &p.deployment, Some(supervisor_pid), p.scenario.seed)?
                .with_schedule(&p.scenario.faults, epoch_ns),
        )
    }

    /// Faults to inject at their times (seconds after `epoch_ns`) by [`Injector::inject_due`].
    pub fn with_schedule(mut self, faults: &[FaultSpec], epoch_ns: u64) -> Self {
        self.schedule = faults.to_vec();
        self.epoch_ns = epoch_ns;
        self
    }

    /// Injects every scheduled fault that is due at `now`.
    pub fn inject_due(
        &mut self,
        state: Option<&SupervisorState>,
        now: u64,
        end_ns: u64,
    ) -> Result<Vec<(FaultSpec, Injected)>, String> {
        let mut done = Vec::new();
        while let Some(f) = self.schedule.get(self.next).cloned() {
            if self.epoch_ns + (f.t * 1e9) as u64 > now {
                break;
            }
            self.next += 1;
            let r = self.inject(&f, state, now, end_ns)?;
            done.push((f, r));
        }
        Ok(done)
    }

    /// Carries out `f` now; `end_ns`: when an open-ended topic fault stops (end of the run).
    pub fn inject(
        &mut self,
        f: &FaultSpec,
        state: Option<&SupervisorState>,
        now: u64,
        end_ns: u64,
    ) -> Result<Injected, String> {
        let name = f.process.as_deref().unwrap_or_default();
        let until = |default_s: Option<f64>| {
            f.duration_s
                .or(default_s)
                .map(|d| now + (d * 1e9) as u64)
                .unwrap_or(end_ns)
        };
        if let Some(kind) = f.action.topic_kind() {
            if !self.deployment.deployment.fault_injection {
                return Err(format!(
                    "{}: `deployment.fault_injection` is off: its processes do not take topic faults",
                    self.deployment.path.display()
                ));
            }
            let topic = f.topic.as_deref().unwrap_or_default();
            self.seed = self.seed.wrapping_add(1);
            let seed = self.seed;
            self.orders
                .publish_with(now, now, |o| {
                    o.kind = kind;
                    o.process = Name::new(name);
                    o.topic = Name::new(topic);
                    o.fraction = f.fraction;
                    o.delay_ns = (f.delay_ms * 1e6) as u64;
                    o.magnitude = f.magnitude_m;
                    o.until_ns = until(None);
                    o.seed = seed;
                })
                .map_err(|e| e.to_string())?;
            return Ok(Injected {
                pid: None,
                detail: format!(
                    "{} {topic} in {name} ({:.0} %)",
                    f.action.name(),
                    f.fraction * 100.0
                ),
            });
        }
        if f.action == FaultAction::Clear {
            self.clear
                .publish_with(now, now, |c| c.requester_pid = std::process::id())
                .map_err(|e| e.to_string())?;
            return Ok(Injected {
                pid: None,
                detail: "clear".into(),
            });
        }
        let pid = if name == "supervisor" {
            self.supervisor_pid
        } else {
            state
                .and_then(|s| {
                    s.processes
                        .iter()
                        .take(s.count as usize)
                        .find(|h| h.name.as_str() == name)
                })
                .map(|h| h.pid)
        }
        .filter(|&p| p != 0);
        let Some(pid) = pid else {
            return Ok(Injected {
                pid: None,
                detail: format!(
                    "`{name}` has no running process: {} skipped",
                    f.action.name()
                ),
            });
        };
        if f.action == FaultAction::Hog {
            let cpu = self
                .deployment
                .processes
                .get(name)
                .and_then(|p| p.cpus.first().copied())
                .or_else(|| last_cpu(pid));
            let stop = Arc::new(AtomicBool::new(false));
            let deadline = until(duration_s(f));
            let flag = stop.clone();
            let handle = std::thread::spawn(move || hog(cpu, deadline, &flag));
            self.hogs.push((stop, handle));
            return Ok(Injected {
                pid: Some(pid),
                detail: format!(
                    "hog on cpu {} until +{:.1} s",
                    cpu.map(|c| c.to_string()).unwrap_or_else(|| "?".into()),
                    deadline.saturating_sub(now) as f64 * 1e-9
                ),
            });
        }
        let sig = match f.action {
            FaultAction::Kill => libc::SIGKILL,
            FaultAction::Stop => libc::SIGSTOP,
            _ => libc::SIGCONT,
        };
        // SAFETY: kill(2) with a pid of this run (from the supervisor's state or our child).
        unsafe { libc::kill(pid as libc::pid_t, sig) };
        Ok(Injected {
            pid: Some(pid),
            detail: format!("{} {name} (pid {pid})", f.action.name()),
        })
    }

    /// Waits for every hog to run its course.
    pub fn wait_hogs(&mut self) {
        for (_, handle) in self.hogs.drain(..) {
            let _ = handle.join();
        }
    }

    /// Ends every hog still running.
    pub fn finish(&mut self) {
        for (stop, handle) in self.hogs.drain(..) {
            stop.store(true, Ordering::Relaxed);
            let _ = handle.join();
        }
    }
}

impl Drop for Injector {
    fn drop(&mut self) {
        self.finish();
    }
}

/// How long a fault lasts, s (`None`: instantaneous, or to the end of the run).
pub fn duration_s(f: &FaultSpec) -> Option<f64> {
    f.duration_s
        .or((f.action == FaultAction::Hog).then_some(HOG_DEFAULT_S))
}

/// The CPU a process last ran on (field 39 of `/proc/<pid>/stat`).
fn last_cpu(pid: u32) -> Option<usize> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces; fields after its ')' are plain.
    let rest = &stat[stat.rfind(')')? + 2..];
    rest.split_whitespace().nth(36)?.parse().ok()
}

/// Busy until `deadline_ns` (or told to stop), pinned to `cpu` if known.
fn hog(cpu: Option<usize>, deadline_ns: u64, stop: &AtomicBool) {
    if let Some(cpu) = cpu {
        // SAFETY: a zeroed cpu_set_t is empty; CPU_SET and sched_setaffinity on this thread.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }
    let mut x = 0u64;
    while monotonic_ns() < deadline_ns && !stop.load(Ordering::Relaxed) {
        for _ in 0..10_000 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
    }
}

/// `rolland fault ACTION --run-id ID …`: one fault into a running deployment.
#[derive(clap::Args)]
pub struct FaultArgs {
    /// kill, stop, cont, clear, hog, drop, duplicate, delay, non_finite, frozen, odom_jump,
    /// stalled_clock; the emulated devices' corrupt_bytes, drop_frame, unplug, and the base's
    /// heartbeat_lost, bus_off (with --device); or cancel (ends the topic faults on --process
    /// [--topic]).
    pub action: String,
    /// The run (printed by `rolland run`; default: the deployment name `sim`).
    #[arg(long, default_value = "sim")]
    pub run_id: String,
    /// The deployment the run was started with (for `fault_injection` and CPU pinning).
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: std::path::PathBuf,
    #[arg(long)]
    pub process: Option<String>,
    #[arg(long)]
    pub topic: Option<String>,
    /// The emulated device of a device fault (laser-front, laser-rear, head-tracker, base);
    /// its process defaults
    /// to `sim`, which emulates it.
    #[arg(long)]
    pub device: Option<String>,
    #[arg(long, default_value_t = 1.0)]
    pub fraction: f64,
    #[arg(long, default_value_t = 0.0)]
    pub delay_ms: f64,
    #[arg(long, default_value_t = 0.5)]
    pub magnitude_m: f64,
    /// How long a topic fault or hog lasts, s (topic faults: until cancelled).
    #[arg(long)]
    pub duration: Option<f64>,
}

pub fn command(a: &FaultArgs) -> Result<(), String> {
    let deployment = Deployment::load(&a.deployment).map_err(|e| e.to_string())?;
    let ipc = crate::attach::attach(&a.run_id, "fault")?;
    let mut state = ipc
        .subscriber(topics::SUPERVISOR_STATE)
        .map_err(|e| e.to_string())?;
    let mut injector = Injector::new(&ipc, &deployment, None, monotonic_ns())?;
    if a.action == "cancel" {
        let process = a.process.as_deref().ok_or("cancel needs --process")?;
        let now = monotonic_ns();
        injector
            .orders
            .publish_with(now, now, |o| {
                o.kind = FAULT_NONE;
                o.process = Name::new(process);
                o.topic = Name::new(a.topic.as_deref().unwrap_or(""));
            })
            .map_err(|e| e.to_string())?;
        linger();
        println!("topic faults of {process} cancelled");
        return Ok(());
    }
    let action = FaultAction::from_name(&a.action).ok_or_else(|| {
        let names: Vec<&str> = FaultAction::ALL.iter().map(|f| f.name()).collect();
        format!(
            "unknown fault `{}`; faults: {}, cancel",
            a.action,
            names.join(", ")
        )
    })?;
    let process = a.process.as_deref().or(a.device.as_ref().map(|_| "sim"));
    let mut spec = FaultSpec::new(0.0, action, process);
    spec.topic = a.device.clone().or(a.topic.clone());
    spec.fraction = a.fraction;
    spec.delay_ms = a.delay_ms;
    spec.magnitude_m = a.magnitude_m;
    spec.duration_s = a.duration;
    // A device fault's device travels as the order's topic: an error names the flag given.
    let flag = |field: String| match (field.as_str(), &a.device) {
        ("topic", Some(_)) => "device".to_string(),
        _ => field.replace('_', "-"),
    };
    spec.check()
        .map_err(|(field, m)| format!("--{}: {m}", flag(field)))?;
    if let Some(p) = &spec.process {
        if p != "supervisor" && !deployment.processes.contains_key(p) {
            return Err(format!("no process `{p}` in {}", deployment.path.display()));
        }
        if p == "supervisor" {
            return Err("the supervisor's pid is known only to the `rolland run` that started it: use a scenario fault".into());
        }
    }
    // The newest state (kept as history) names the pids.
    let deadline = monotonic_ns() + 1_000_000_000;
    while state.get().is_none() && monotonic_ns() < deadline {
        let _ = state.update();
        std::thread::sleep(Duration::from_millis(10));
    }
    let now = monotonic_ns();
    let done = injector.inject(&spec, state.get(), now, u64::MAX)?;
    println!("{}", done.detail);
    if action == FaultAction::Hog {
        injector.wait_hogs(); // the hog runs in this process
    } else {
        linger();
    }
    Ok(())
}

/// Keeps the publisher alive a moment so every process (100 ms cycles at most) takes the order.
fn linger() {
    std::thread::sleep(Duration::from_millis(300));
}
