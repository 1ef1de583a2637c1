//! The lockstep runner: the whole process set in one process on simulated time, running the
//! very step functions the real-time processes run. Deterministic (same seed, same report)
//! and much faster than real time, for experiments and randomized tests.
//!
//! Time advances in 1 ms ticks. Each process runs at its period, and a process with trigger
//! topics also runs in the tick in which one of them was published; within a tick processes
//! run in data-flow order (sim, hmi, mapping, planning, control, safety), so a scan reaches
//! `cmd/safe` in the tick it was taken. Faults act on the simulated processes: `kill` drops a process's
//! state (the supervision restarts it from scratch), `stop`/`cont` suspend and resume it.
//! There is no real timing here: execution times are reported as 0 and latencies are those
//! of the simulated chain.

use crate::recorder::{Recorder, RunTrace};
use crate::report::Report;
use rolland_chair::ChairConfig;
use rolland_messages::*;
use rolland_runtime::Deployment;
use rolland_steps::control::{ControlInputs, ControlParams, ControlState};
use rolland_steps::hmi::HmiState;
use rolland_steps::mapping::{MappingParams, MappingState};
use rolland_steps::params::parse_params;
use rolland_steps::planning::{PlanningInputs, PlanningParams, PlanningState};
use rolland_steps::safety::{SafetyInputs, SafetyParams, SafetyState};
use rolland_steps::scenario::{FaultAction, Scenario};
use rolland_steps::sim::SimState;
use rolland_supervision::Action;
use rolland_world::OccupancyMap;

const TICK_NS: u64 = 1_000_000;
/// Simulated time from spawn to a process's first cycle.
const STARTUP_NS: u64 = 20_000_000;
/// Simulated clock at the run's t = 0 (any value; not zero so stamps look like real ones).
pub const EPOCH_NS: u64 = 1_000_000_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Sim,
    Hmi,
    Mapping,
    Planning,
    Control,
    Safety,
}

impl Kind {
    fn of_binary(b: &str) -> Option<Kind> {
        Some(match b {
            "rolland-sim" => Kind::Sim,
            "rolland-hmi" => Kind::Hmi,
            "rolland-control" => Kind::Control,
            "rolland-mapping" => Kind::Mapping,
            "rolland-planning" => Kind::Planning,
            "rolland-safety" => Kind::Safety,
            _ => return None,
        })
    }
}

enum StepState {
    Sim(Box<SimState>),
    Hmi(HmiState),
    Control(ControlState),
    Mapping(Box<MappingState>),
    Planning(Box<PlanningState>),
    Safety(SafetyState),
}

struct Proc {
    name: String,
    kind: Kind,
    period_ns: u64,
    triggers: Vec<String>,
    seen: Vec<u64>,
    state: Option<StepState>,
    first_cycle_ns: u64,
    next_release_ns: u64,
    suspended: bool,
    cycles: u64,
    pid: u32,
}

/// The newest message of each topic, with publication counters for triggers.
#[derive(Default)]
struct Bus {
    cmd_safe: Option<VelocityCommand>,
    stop: Option<SupervisorStop>,
    odom: Option<Odometry>,
    scans: [Option<Box<LaserScan>>; 2],
    grid: Option<Box<EvidenceGrid>>,
    /// Computed only when a planning process reads it.
    distance: Option<Box<DistanceGrid>>,
    wants_distance: bool,
    goal: Option<NavGoal>,
    trajectory: Option<Box<Trajectory>>,
    cmd_user: Option<VelocityCommand>,
    cmd_desired: Option<VelocityCommand>,
    published: std::collections::BTreeMap<&'static str, u64>,
}

impl Bus {
    fn count(&mut self, topic: &'static str) -> u64 {
        let c = self.published.entry(topic).or_insert(0);
        *c += 1;
        *c
    }
    fn published(&self, topic: &str) -> u64 {
        self.published.get(topic).copied().unwrap_or(0)
    }
}

struct Setup<'a> {
    chair: &'a ChairConfig,
    scenario: &'a Scenario,
    world: &'a OccupancyMap,
    control: ControlParams,
    safety: SafetyParams,
    /// Built once: a restarted safety process gets the same table.
    safety_table: Option<std::sync::Arc<rolland_safety_layer::VirtualSensorTable>>,
    mapping: MappingParams,
    planning: PlanningParams,
    planner: Option<rolland_planning::PlannerConfig>,
}

impl Setup<'_> {
    fn build(&self, kind: Kind, now_ns: u64) -> StepState {
        match kind {
            Kind::Sim => StepState::Sim(Box::new(SimState::new(
                self.world.clone(),
                self.chair,
                self.scenario,
                EPOCH_NS,
            ))),
            Kind::Hmi => {
                let mut h = HmiState::new(self.scenario, EPOCH_NS);
                h.resume_at(now_ns);
                StepState::Hmi(h)
            }
            Kind::Control => StepState::Control(ControlState::new(&self.control)),
            Kind::Mapping => {
                StepState::Mapping(Box::new(MappingState::new(self.chair, &self.mapping)))
            }
            Kind::Planning => StepState::Planning(Box::new(PlanningState::new(
                self.chair,
                &self.planning,
                self.planner.clone().unwrap_or_default(),
            ))),
            Kind::Safety => StepState::Safety(SafetyState::with_table(
                self.chair,
                &self.safety,
                self.safety_table.clone(),
            )),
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
    table: Option<std::sync::Arc<rolland_safety_layer::VirtualSensorTable>>,
) -> Result<(Report, RunTrace), String> {
    let section_of = |kind: Kind| {
        deployment
            .processes
            .iter()
            .find(|(_, p)| Kind::of_binary(&p.binary) == Some(kind))
    };
    let control = match section_of(Kind::Control) {
        Some((n, p)) => parse_params(&p.params, n)?,
        None => ControlParams::default(),
    };
    let safety = match section_of(Kind::Safety) {
        Some((n, p)) => parse_params(&p.params, n)?,
        None => SafetyParams::default(),
    };
    let mapping = match section_of(Kind::Mapping) {
        Some((n, p)) => parse_params(&p.params, n)?,
        None => MappingParams::default(),
    };
    let (planning, planner) = match section_of(Kind::Planning) {
        Some((n, p)) => {
            let params: PlanningParams = parse_params(&p.params, n)?;
            let config = params.config(chair, n)?;
            (params, Some(config))
        }
        None => (PlanningParams::default(), None),
    };
    let safety_table = match table {
        Some(t) if safety.obstacle_check => Some(t),
        _ => {
            let dir = safety
                .table_cache
                .then(rolland_runtime::cache::default_dir)
                .flatten();
            rolland_runtime::cache::cached(dir.as_deref(), &safety.table_file(chair), |b| {
                safety.make_table(chair, b.as_deref())
            })?
            .0
        }
    };
    let safety_mode = if safety.obstacle_check {
        safety.mode.name()
    } else {
        "off"
    };
    let setup = Setup {
        chair,
        scenario,
        world,
        control,
        safety,
        safety_table,
        mapping,
        planning,
        planner,
    };

    let mut procs = Vec::new();
    for (name, p) in &deployment.processes {
        let kind = Kind::of_binary(&p.binary).ok_or_else(|| {
            format!(
                "{}: processes.{name}: lockstep cannot run binary `{}`",
                deployment.path.display(),
                p.binary
            )
        })?;
        procs.push(Proc {
            name: name.clone(),
            kind,
            period_ns: p.period_ns(),
            triggers: p.triggers.clone(),
            seen: vec![0; p.triggers.len()],
            state: None,
            first_cycle_ns: 0,
            next_release_ns: 0,
            suspended: false,
            cycles: 0,
            pid: 0,
        });
    }
    let s = &deployment.supervisor;
    let ms = |v: f64| (v * 1e6) as u64;
    // Same order as `procs`: both follow the deployment's sorted process names.
    let mut supervision = rolland_supervision::supervision_for(deployment, EPOCH_NS);
    let names: Vec<(String, bool)> = procs
        .iter()
        .map(|p| (p.name.clone(), deployment.processes[&p.name].critical))
        .collect();
    let mut recorder = Recorder::new(EPOCH_NS, &names).with_decel_max(chair.limits.decel_max);
    // Data-flow order within a tick; the supervision's indices stay those of `procs`.
    let mut order: Vec<usize> = (0..procs.len()).collect();
    order.sort_by_key(|&i| (procs[i].kind, procs[i].name.clone()));

    let sup_period = ms(s.period_ms).max(TICK_NS);
    let mut next_sup = EPOCH_NS;
    let mut faults = scenario.faults.iter().peekable();
    let mut bus = Bus {
        wants_distance: setup.planner.is_some(),
        ..Bus::default()
    };
    let mut next_pid = 1000u32;
    let end = EPOCH_NS + (scenario.duration_s * 1e9) as u64;
    let mut now = EPOCH_NS;

    while now <= end {
        while let Some(f) = faults.peek() {
            if EPOCH_NS + (f.t * 1e9) as u64 > now {
                break;
            }
            let idx = f.process.as_deref().and_then(|n| supervision.index_of(n));
            let pid = idx.map(|i| procs[i].pid).filter(|&p| p != 0);
            recorder.on_fault(
                now,
                f.action.name(),
                f.process.as_deref(),
                f.topic.as_deref(),
                pid,
                f.duration_s,
            );
            match (f.action, idx) {
                (FaultAction::Kill, Some(i)) => {
                    procs[i].state = None;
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
            faults.next();
        }

        for &i in &order {
            let p = &mut procs[i];
            if p.state.is_none() || p.suspended || now < p.first_cycle_ns {
                continue;
            }
            let mut triggered = false;
            for (k, t) in p.triggers.iter().enumerate() {
                let c = bus.published(t);
                if c != p.seen[k] {
                    p.seen[k] = c;
                    triggered = true;
                }
            }
            if !(triggered || now >= p.next_release_ns) {
                continue;
            }
            p.next_release_ns = if triggered {
                now + p.period_ns
            } else {
                p.next_release_ns.max(now) + p.period_ns
            };
            p.cycles += 1;
            if let Some(state) = p.state.as_mut() {
                run_step(state, now, &mut bus, &mut recorder)?;
            }
            let hb = Heartbeat {
                pid: p.pid,
                cycles: p.cycles,
                period_ns: p.period_ns,
                ..Default::default()
            };
            recorder.on_heartbeat(&p.name, &hb);
            supervision.on_heartbeat(i, &hb, now);
        }

        if now >= next_sup {
            next_sup += sup_period;
            for action in supervision.tick(now) {
                match action {
                    Action::Spawn(i) => {
                        next_pid += 1;
                        let p = &mut procs[i];
                        p.state = Some(setup.build(p.kind, now));
                        p.pid = next_pid;
                        p.cycles = 0;
                        p.suspended = false;
                        p.first_cycle_ns = now + STARTUP_NS;
                        p.next_release_ns = p.first_cycle_ns;
                        p.seen = p.triggers.iter().map(|t| bus.published(t)).collect();
                        supervision.on_spawned(i, p.pid, now);
                    }
                    Action::Kill(i) => {
                        procs[i].state = None;
                        procs[i].suspended = false;
                        supervision.on_exit(i, now);
                    }
                }
            }
            supervision.take_events();
            let mut stop = *supervision.stop();
            stop.header = Header {
                seq: bus.count("supervisor/stop"),
                stamp_ns: now,
                origin_ns: now,
            };
            bus.stop = Some(stop);
            let mut state = SupervisorState::boxed();
            supervision.fill_state(&mut state);
            state.header = stop.header;
            recorder.on_stop(&stop);
            recorder.on_supervisor_state(&state);
        }
        now += TICK_NS;
    }
    let (mut report, trace) = recorder.finish(
        &scenario.name,
        &deployment.deployment.name,
        "lockstep",
        scenario.seed,
        scenario.duration_s,
    );
    report.safety.mode = safety_mode.into();
    Ok((report, trace))
}

fn run_step(
    state: &mut StepState,
    now: u64,
    bus: &mut Bus,
    recorder: &mut Recorder,
) -> Result<(), String> {
    match state {
        StepState::Sim(sim) => {
            let tick = sim.step(now, bus.cmd_safe.as_ref(), bus.stop.as_ref());
            for (i, topic) in ["laser/front", "laser/rear"].into_iter().enumerate() {
                if tick.scans_due[i] {
                    let mut scan = LaserScan::boxed();
                    sim.render_scan(i, now, &mut scan);
                    scan.header.seq = bus.count(topic);
                    recorder.on_scan(scan.header.stamp_ns);
                    bus.scans[i] = Some(scan);
                }
            }
            let mut odom = tick.odom;
            odom.header.seq = bus.count("odom");
            recorder.on_odometry(&odom);
            bus.odom = Some(odom);
            recorder.on_truth(&tick.truth);
        }
        StepState::Hmi(h) => {
            let mut out = h.step(now);
            out.cmd_user.header.seq = bus.count("cmd/user");
            bus.cmd_user = Some(out.cmd_user);
            if let Some(mut g) = out.goal {
                g.header.seq = bus.count("nav/goal");
                bus.goal = Some(g);
            }
        }
        StepState::Planning(p) => {
            let mut t = bus.trajectory.take().unwrap_or_else(Zeroable::boxed);
            let inputs = PlanningInputs {
                goal: bus.goal.as_ref(),
                odom: bus.odom.as_ref(),
                grid: bus.distance.as_deref(),
            };
            p.step(now, &inputs, &mut t);
            t.header.seq = bus.count("nav/trajectory");
            recorder.on_trajectory(&t);
            bus.trajectory = Some(t);
        }
        StepState::Control(c) => {
            let inputs = ControlInputs {
                user: bus.cmd_user.as_ref(),
                trajectory: bus.trajectory.as_deref(),
                odom: bus.odom.as_ref(),
            };
            let (mut d, _) = c.step(now, &inputs);
            d.header.seq = bus.count("cmd/desired");
            recorder.on_cmd_desired(&d);
            bus.cmd_desired = Some(d);
        }
        StepState::Mapping(m) => {
            let out = m.step(
                now,
                [bus.scans[0].as_deref(), bus.scans[1].as_deref()],
                bus.odom.as_ref(),
            );
            if let Some((s, o)) = out.publish {
                let mut grid = bus.grid.take().unwrap_or_else(Zeroable::boxed);
                m.write_grid(&mut grid);
                grid.header = Header {
                    seq: bus.count("grid/evidence"),
                    stamp_ns: s,
                    origin_ns: o,
                };
                bus.grid = Some(grid);
                if bus.wants_distance && out.distance {
                    m.update_distance();
                    let mut d = bus.distance.take().unwrap_or_else(Zeroable::boxed);
                    m.write_distance(&mut d);
                    d.header = Header {
                        seq: bus.count("grid/distance"),
                        stamp_ns: s,
                        origin_ns: o,
                    };
                    bus.distance = Some(d);
                }
            }
        }
        StepState::Safety(sf) => {
            let inputs = SafetyInputs {
                desired: bus.cmd_desired.as_ref(),
                odom: bus.odom.as_ref(),
                grid: bus.grid.as_deref(),
                stop: bus.stop.as_ref(),
            };
            let (mut cmd, check) = sf.step(now, &inputs);
            cmd.header.seq = bus.count("cmd/safe");
            recorder.on_cmd_safe(&cmd);
            recorder.on_safety_check(&check);
            bus.cmd_safe = Some(cmd);
        }
    }
    Ok(())
}
