//! The lockstep runner: the whole process set in one process on simulated time, running the
//! very declarations (`rolland_process`) the real-time processes run, on an in-memory
//! bus. Deterministic (same seed, same report) and much faster than real time, for
//! experiments and randomized tests.
//!
//! Time advances in 1 ms ticks. Each process runs at its period, and a process with trigger
//! topics also runs in the tick in which one of them was written; within a tick processes run
//! in the data-flow order of [`crate::declarations`] (sim, mapping, hmi, planning,
//! control, safety), so a scan reaches `cmd/safe` in the tick it was taken. Faults act on the
//! simulated processes: `kill` drops a process's state and ports (the supervision restarts it
//! from scratch), `stop`/`cont` suspend and resume it. There is no real timing here: execution
//! times are reported as 0 and latencies are those of the simulated chain.

use crate::memory_bus::MemoryBus;
use crate::recorder::{Recorder, RunTrace};
use crate::report::Report;
use rolland_chair::ChairConfig;
use rolland_messages::*;
use rolland_process::params::parse_params;
use rolland_process::{check_section, Declared, Process, Running, Setting};
use rolland_runtime::Deployment;
use rolland_safety::{SafetyParams, SafetyState};
use rolland_safety_layer::VirtualSensorTable;
use rolland_supervision::{Action, Supervision};
use rolland_world::scenario::{FaultAction, Scenario};
use rolland_world::OccupancyMap;
use std::any::Any;
use std::sync::Arc;

const TICK_NS: u64 = 1_000_000;
/// Simulated time from spawn to a process's first cycle.
const STARTUP_NS: u64 = 20_000_000;
/// Simulated clock at the run's t = 0 (any value; not zero so stamps look like real ones).
pub const EPOCH_NS: u64 = 1_000_000_000;

/// One process of the deployment, as the runner holds it.
struct Proc {
    name: String,
    /// Index into the declarations, which is also its place in the data-flow order.
    declared: usize,
    params: toml::Table,
    /// Prepared once; every restart gets the same.
    resource: Box<dyn Any + Send>,
    period_ns: u64,
    triggers: Vec<String>,
    seen: Vec<u64>,
    running: Option<Box<dyn Running>>,
    first_cycle_ns: u64,
    next_release_ns: u64,
    suspended: bool,
    cycles: u64,
    pid: u32,
}

/// What every set-up of the run shares.
struct World<'a> {
    chair: &'a ChairConfig,
    facts: rolland_process::DeploymentFacts,
    scenario: &'a Scenario,
    world: &'a OccupancyMap,
    declarations: Vec<Box<dyn Declared<MemoryBus>>>,
}

impl<'a> World<'a> {
    fn setting(&self, name: &'a str, now_ns: u64) -> Setting<'a> {
        Setting {
            name,
            chair: self.chair,
            epoch_ns: EPOCH_NS,
            now_ns,
            scenario: Some(self.scenario),
            world: Some(self.world),
            live: false,
            run_dir: None,
            deployment: self.facts,
        }
    }
}

/// Runs `scenario` on `deployment` in lockstep; returns the report and the trace for the SVG.
pub fn run_lockstep(
    deployment: &Deployment,
    chair: &ChairConfig,
    scenario: &Scenario,
    world: &OccupancyMap,
) -> Result<(Report, RunTrace), String> {
    run_lockstep_with(deployment, chair, scenario, world, None)
}

/// As [`run_lockstep`], with a virtual-sensor table built before (many runs, one table); it
/// must have been built from the deployment's safety parameters.
pub fn run_lockstep_with(
    deployment: &Deployment,
    chair: &ChairConfig,
    scenario: &Scenario,
    world: &OccupancyMap,
    table: Option<Arc<VirtualSensorTable>>,
) -> Result<(Report, RunTrace), String> {
    let declarations = crate::declarations();
    run_lockstep_declared(deployment, chair, scenario, world, table, declarations)
}

/// As [`run_lockstep`], ending `after_s` after planning reports the scenario's last goal
/// reached (or at its duration): many runs of a benchmark, none longer than it needs. The
/// report's duration is the time run.
pub fn run_lockstep_until_reached(
    deployment: &Deployment,
    chair: &ChairConfig,
    scenario: &Scenario,
    world: &OccupancyMap,
    after_s: f64,
) -> Result<(Report, RunTrace), String> {
    let finish = Finish::AfterReached(after_s);
    run_lockstep_until(deployment, chair, scenario, world, finish)
}

/// How a lockstep run may end before its scenario's duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Finish {
    /// This long after planning reports the scenario's last goal reached, s.
    AfterReached(f64),
    /// Once this many journeys to named places have ended (arrived, or refused).
    AfterJourneys(usize),
}

/// As [`run_lockstep`], ending early by `finish` (a tour, a benchmark's many runs).
pub fn run_lockstep_until(
    deployment: &Deployment,
    chair: &ChairConfig,
    scenario: &Scenario,
    world: &OccupancyMap,
    finish: Finish,
) -> Result<(Report, RunTrace), String> {
    let declarations = crate::declarations();
    run(
        deployment,
        chair,
        scenario,
        world,
        None,
        declarations,
        Some(finish),
    )
}

/// As [`run_lockstep_with`], with the processes it can run given: `declarations`, in
/// data-flow order (a process of one's own beside those of [`crate::declarations`]).
pub fn run_lockstep_declared(
    deployment: &Deployment,
    chair: &ChairConfig,
    scenario: &Scenario,
    world: &OccupancyMap,
    table: Option<Arc<VirtualSensorTable>>,
    declarations: Vec<Box<dyn Declared<MemoryBus>>>,
) -> Result<(Report, RunTrace), String> {
    run(
        deployment,
        chair,
        scenario,
        world,
        table,
        declarations,
        None,
    )
}

fn run(
    deployment: &Deployment,
    chair: &ChairConfig,
    scenario: &Scenario,
    world: &OccupancyMap,
    table: Option<Arc<VirtualSensorTable>>,
    declarations: Vec<Box<dyn Declared<MemoryBus>>>,
    finish: Option<Finish>,
) -> Result<(Report, RunTrace), String> {
    let w = World {
        chair,
        facts: rolland_shell::facts(deployment, chair),
        scenario,
        world,
        declarations,
    };
    let mut procs = declared_processes(deployment, &w, table)?;
    // Same order as `procs`: both follow the deployment's sorted process names.
    let mut supervision = rolland_supervision::supervision_for(deployment, EPOCH_NS);
    let names: Vec<(String, bool)> = procs
        .iter()
        .map(|p| (p.name.clone(), deployment.processes[&p.name].critical))
        .collect();
    let mut recorder = Recorder::new(EPOCH_NS, &names)
        .with_decel_max(chair.limits.decel_max)
        .with_walkers(scenario)
        .with_doors(annotated_doors(scenario, world));
    // Data-flow order within a tick; the supervision's indices stay those of `procs`.
    let mut order: Vec<usize> = (0..procs.len()).collect();
    order.sort_by_key(|&i| (procs[i].declared, procs[i].name.clone()));

    let mut bus = MemoryBus::default();
    let mut stop_writer = bus
        .writer(topics::SUPERVISOR_STOP)
        .map_err(|e| e.to_string())?;
    let sup_period = ((deployment.supervisor.period_ms * 1e6) as u64).max(TICK_NS);
    let mut next_sup = EPOCH_NS;
    let mut faults = scenario.faults.iter().peekable();
    let mut next_pid = 1000u32;
    let end = EPOCH_NS + (scenario.duration_s * 1e9) as u64;
    // The last goal's reached counts once a trajectory for it can have come (a second on).
    let last_goal_s = scenario.goals.last().map_or(0.0, |g| g.t) + 1.0;
    let mut now = EPOCH_NS;
    while now <= end {
        let t_s = (now - EPOCH_NS) as f64 * 1e-9;
        let reached = recorder.reached_t_s().filter(|_| t_s >= last_goal_s);
        match (finish, reached) {
            (Some(Finish::AfterReached(after)), Some(at)) if t_s >= at + after => break,
            (Some(Finish::AfterJourneys(n)), _) if recorder.journeys_ended() >= n => break,
            _ => {}
        }
        while let Some(f) = faults.next_if(|f| EPOCH_NS + (f.t * 1e9) as u64 <= now) {
            inject(f, now, &mut procs, &mut supervision, &mut recorder);
        }
        for &i in &order {
            run_if_due(&mut procs[i], i, now, &bus, &mut supervision, &mut recorder);
        }
        if now >= next_sup {
            next_sup += sup_period;
            for action in supervision.tick(now) {
                act(
                    action,
                    now,
                    &w,
                    &mut procs,
                    &mut bus,
                    &mut supervision,
                    &mut next_pid,
                )?;
            }
            supervision.take_events();
            publish_stop(&supervision, now, &mut stop_writer, &bus, &mut recorder)?;
        }
        now += TICK_NS;
    }
    let (mut report, trace) = recorder.finish(
        &scenario.name,
        &deployment.deployment.name,
        "lockstep",
        scenario.seed,
        ((now.min(end) - EPOCH_NS) as f64 * 1e-9).min(scenario.duration_s),
    );
    report.safety.mode = safety_mode(deployment).into();
    Ok((report, trace))
}

/// Every process of the deployment with its declaration, checked parameters and resource.
fn declared_processes(
    deployment: &Deployment,
    w: &World,
    table: Option<Arc<VirtualSensorTable>>,
) -> Result<Vec<Proc>, String> {
    let mut procs = Vec::new();
    for (name, p) in &deployment.processes {
        let at = |e: &dyn std::fmt::Display| format!("{}: {e}", deployment.path.display());
        let declared = w
            .declarations
            .iter()
            .position(|d| d.binary() == p.binary)
            .ok_or_else(|| {
                let why = format!(
                    "processes.{name}: lockstep cannot run binary `{}`",
                    p.binary
                );
                at(&why)
            })?;
        let setting = w.setting(name, EPOCH_NS);
        let d = &w.declarations[declared];
        check_section(d.as_ref(), &p.params, &p.triggers, &setting).map_err(|e| at(&e))?;
        let resource = match (&table, p.binary == SafetyState::BINARY) {
            (Some(t), true) if obstacle_check(&p.params, name) => Box::new(Some(t.clone())),
            _ => prepare(d.as_ref(), &p.params, &setting).map_err(|e| at(&e))?,
        };
        procs.push(Proc {
            name: name.clone(),
            declared,
            params: p.params.clone(),
            resource,
            period_ns: p.period_ns(),
            triggers: p.triggers.clone(),
            seen: vec![0; p.triggers.len()],
            running: None,
            first_cycle_ns: 0,
            next_release_ns: 0,
            suspended: false,
            cycles: 0,
            pid: 0,
        });
    }
    Ok(procs)
}

fn obstacle_check(params: &toml::Table, name: &str) -> bool {
    parse_params::<SafetyParams>(params, name).is_ok_and(|s| s.obstacle_check())
}

/// A declaration's resource, through the cache directory when it names a file.
fn prepare(
    d: &dyn Declared<MemoryBus>,
    params: &toml::Table,
    setting: &Setting,
) -> Result<Box<dyn Any + Send>, rolland_process::SetupError> {
    let file = d.resource_file(params, setting)?;
    let dir = file.as_ref().and(rolland_runtime::cache::default_dir());
    let name = file.unwrap_or_default();
    let made = rolland_runtime::cache::cached(dir.as_deref(), &name, |kept| {
        d.prepare(params, setting, kept)
    })?;
    Ok(made.0)
}

/// The mode the report names: that of the safety process, `off` without obstacle checks.
fn safety_mode(deployment: &Deployment) -> &'static str {
    let safety = deployment
        .processes
        .iter()
        .find(|(_, p)| p.binary == SafetyState::BINARY)
        .and_then(|(n, p)| parse_params::<SafetyParams>(&p.params, n).ok())
        .unwrap_or_default();
    match safety.obstacle_check() {
        true => safety.mode.name(),
        false => "off",
    }
}

/// Carries out one scripted fault on the simulated processes.
fn inject(
    f: &rolland_world::scenario::FaultSpec,
    now: u64,
    procs: &mut [Proc],
    supervision: &mut Supervision,
    recorder: &mut Recorder,
) {
    let idx = f.process.as_deref().and_then(|n| supervision.index_of(n));
    let pid = idx.map(|i| procs[i].pid).filter(|&p| p != 0);
    let (process, topic) = (f.process.as_deref(), f.topic.as_deref());
    recorder.on_fault(now, f.action.name(), process, topic, pid, f.duration_s);
    match (f.action, idx) {
        (FaultAction::Kill, Some(i)) => {
            procs[i].running = None;
            procs[i].suspended = false;
            supervision.on_exit(i, now);
        }
        (FaultAction::Stop, Some(i)) => procs[i].suspended = true,
        (FaultAction::Cont, Some(i)) => procs[i].suspended = false,
        (FaultAction::Clear, _) => {
            let _ = supervision.clear(now);
        }
        _ => {}
    }
}

/// Runs process `i` if its period is up or a trigger topic was written, then beats its heart
/// and feeds what it wrote to the recorder. A step error is not fatal, as in a real process.
fn run_if_due(
    p: &mut Proc,
    i: usize,
    now: u64,
    bus: &MemoryBus,
    supervision: &mut Supervision,
    recorder: &mut Recorder,
) {
    let Some(running) = p.running.as_mut() else {
        return;
    };
    if p.suspended || now < p.first_cycle_ns {
        return;
    }
    let mut triggered = false;
    for (seen, t) in p.seen.iter_mut().zip(&p.triggers) {
        let written = bus.written(t);
        triggered |= written != *seen;
        *seen = written;
    }
    if !(triggered || now >= p.next_release_ns) {
        return;
    }
    p.next_release_ns = match triggered {
        true => now + p.period_ns,
        false => p.next_release_ns.max(now) + p.period_ns,
    };
    p.cycles += 1;
    let _ = running.cycle(now);
    bus.drain_written(|topic| record(topic, bus, recorder));
    let hb = Heartbeat {
        pid: p.pid,
        cycles: p.cycles,
        period_ns: p.period_ns,
        ..Default::default()
    };
    recorder.on_heartbeat(&p.name, &hb);
    supervision.on_heartbeat(i, &hb, now);
}

/// Feeds the newest message of a topic just written to the recorder.
fn record(topic: &str, bus: &MemoryBus, recorder: &mut Recorder) {
    match topic {
        t if t == topics::LASER_FRONT.name || t == topics::LASER_REAR.name => {
            let scan = match t == topics::LASER_FRONT.name {
                true => bus.latest(topics::LASER_FRONT),
                false => bus.latest(topics::LASER_REAR),
            };
            if let Some(s) = scan {
                recorder.on_scan(s.header.stamp_ns);
            }
        }
        t if t == topics::ODOM.name => on(bus, topics::ODOM, |o| recorder.on_odometry(o)),
        t if t == topics::SIM_TRUTH.name => on(bus, topics::SIM_TRUTH, |s| recorder.on_truth(s)),
        t if t == topics::NAV_TRAJECTORY.name => {
            on(bus, topics::NAV_TRAJECTORY, |t| recorder.on_trajectory(t))
        }
        t if t == topics::CMD_DESIRED.name => {
            on(bus, topics::CMD_DESIRED, |c| recorder.on_cmd_desired(c))
        }
        t if t == topics::CMD_SAFE.name => on(bus, topics::CMD_SAFE, |c| recorder.on_cmd_safe(c)),
        t if t == topics::SAFETY_CHECK.name => {
            on(bus, topics::SAFETY_CHECK, |c| recorder.on_safety_check(c))
        }
        t if t == topics::SUPERVISOR_STOP.name => {
            on(bus, topics::SUPERVISOR_STOP, |s| recorder.on_stop(s))
        }
        t if t == topics::HMI_STATUS.name => {
            on(bus, topics::HMI_STATUS, |s| recorder.on_hmi_status(s))
        }
        t if t == topics::GRAPH_VORONOI.name => {
            on(bus, topics::GRAPH_VORONOI, |g| recorder.on_voronoi(g))
        }
        t if t == topics::NAV_ROUTE.name => on(bus, topics::NAV_ROUTE, |r| recorder.on_route(r)),
        t if t == topics::HMI_ROUTES.name => {
            on(bus, topics::HMI_ROUTES, |r| recorder.on_route_set(r))
        }
        t if t == topics::MAP_CORRECTION.name => {
            on(bus, topics::MAP_CORRECTION, |c| recorder.on_correction(c))
        }
        t if t == topics::MAP_DOORS.name => on(bus, topics::MAP_DOORS, |d| recorder.on_doors(d)),
        t if t == topics::HMI_BCI.name => on(bus, topics::HMI_BCI, |b| recorder.on_bci(b)),
        _ => {}
    }
}

/// The doors of the scenario's floor plan, if it is annotated (a broken annotation file is
/// the localiser's error to report: the run does not score doors then).
pub fn annotated_doors(
    scenario: &Scenario,
    world: &rolland_world::OccupancyMap,
) -> Vec<rolland_routegraph::Door> {
    rolland_routegraph::Annotations::of_scenario(scenario, world)
        .ok()
        .flatten()
        .map(|a| a.doors)
        .unwrap_or_default()
}

fn on<M: Message>(bus: &MemoryBus, topic: Topic<M>, f: impl FnOnce(&M)) {
    if let Some(m) = bus.latest(topic) {
        f(&m);
    }
}

/// Carries out one decision of the supervision: (re)starts or kills a simulated process.
fn act(
    action: Action,
    now: u64,
    w: &World,
    procs: &mut [Proc],
    bus: &mut MemoryBus,
    supervision: &mut Supervision,
    next_pid: &mut u32,
) -> Result<(), String> {
    match action {
        Action::Spawn(i) => {
            *next_pid += 1;
            let p = &mut procs[i];
            let setting = w.setting(&p.name, now);
            let d = &w.declarations[p.declared];
            let running = d.launch(&p.params, &setting, &*p.resource, bus);
            p.running = Some(running.map_err(|e| format!("processes.{}: {e}", p.name))?);
            p.pid = *next_pid;
            p.cycles = 0;
            p.suspended = false;
            p.first_cycle_ns = now + STARTUP_NS;
            p.next_release_ns = p.first_cycle_ns;
            p.seen = p.triggers.iter().map(|t| bus.written(t)).collect();
            supervision.on_spawned(i, p.pid, now);
        }
        Action::Kill(i) => {
            procs[i].running = None;
            procs[i].suspended = false;
            supervision.on_exit(i, now);
        }
    }
    Ok(())
}

/// Writes the supervisor's stop order and state, as the supervisor process does.
fn publish_stop(
    supervision: &Supervision,
    now: u64,
    writer: &mut <MemoryBus as Bus>::Writer<SupervisorStop>,
    bus: &MemoryBus,
    recorder: &mut Recorder,
) -> Result<(), String> {
    let mut stop = *supervision.stop();
    (stop.header.stamp_ns, stop.header.origin_ns) = (now, now);
    writer.write_copy(&stop).map_err(|e| e.to_string())?;
    bus.drain_written(|topic| record(topic, bus, recorder));
    let mut state = SupervisorState::boxed();
    supervision.fill_state(&mut state);
    state.header = bus
        .latest(topics::SUPERVISOR_STOP)
        .map(|s| s.header)
        .unwrap_or_default();
    recorder.on_supervisor_state(&state);
    Ok(())
}
