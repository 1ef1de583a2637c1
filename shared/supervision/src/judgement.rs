//! The supervisor's judgement, free of processes and clocks: what it knows of each process,
//! when a process counts as dead, stalled or overrunning, when to restart it, and the latched
//! safe stop. The supervisor process (and the lockstep runner) feed it events and act on the
//! [`Action`]s it returns.

use rolland_messages::*;

#[derive(Debug, Clone, PartialEq)]
pub struct ProcessSpec {
    pub name: String,
    pub critical: bool,
    pub period_ns: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SupervisionConfig {
    pub stall_periods: u32,
    /// Lower bound of the stall time (see the deployment's `stall_min_ms`).
    pub stall_min_ns: u64,
    pub overrun_limit: u32,
    pub stall_kill_ns: u64,
    pub backoff_ns: u64,
    pub backoff_max_ns: u64,
    pub restart_limit: u32,
    pub startup_timeout_ns: u64,
    /// Clear a latched stop once every critical process has been up this long.
    pub auto_clear_ns: Option<u64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Start (or restart) process `i`.
    Spawn(usize),
    /// Kill process `i` (SIGKILL): stalled too long or never started.
    Kill(usize),
}

#[derive(Debug, Clone)]
struct Proc {
    spec: ProcessSpec,
    state: u32,
    pid: u32,
    restarts: u32,
    started_ns: u64,
    last_hb_ns: u64,
    stalled_since_ns: u64,
    restart_at_ns: Option<u64>,
    backoff_ns: u64,
    cycles: u64,
    exec_ns: u64,
    exec_max_ns: u64,
    overruns: u64,
    kill_sent: bool,
    /// This instance has said it is starting (logged once).
    said_starting: bool,
}

/// A transition worth logging.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub t_ns: u64,
    pub process: String,
    pub what: String,
}

pub struct Supervision {
    cfg: SupervisionConfig,
    procs: Vec<Proc>,
    stop: SupervisorStop,
    healthy_since_ns: Option<u64>,
    events: Vec<Event>,
}

impl Supervision {
    /// All processes start down; the stop is latched ("not started") until the critical ones
    /// are up and the stop is cleared: the chair starts at rest.
    pub fn new(cfg: SupervisionConfig, specs: Vec<ProcessSpec>, now_ns: u64) -> Self {
        let procs = specs
            .into_iter()
            .map(|spec| Proc {
                spec,
                state: PROC_DOWN,
                pid: 0,
                restarts: 0,
                started_ns: 0,
                last_hb_ns: 0,
                stalled_since_ns: 0,
                restart_at_ns: Some(now_ns),
                backoff_ns: cfg.backoff_ns,
                cycles: 0,
                exec_ns: 0,
                exec_max_ns: 0,
                overruns: 0,
                kill_sent: false,
                said_starting: false,
            })
            .collect();
        let stop = SupervisorStop {
            stop: 1,
            cause: CAUSE_NOT_STARTED,
            since_ns: now_ns,
            ..Default::default()
        };
        Self {
            cfg,
            procs,
            stop,
            healthy_since_ns: None,
            events: Vec::new(),
        }
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.procs.iter().position(|p| p.spec.name == name)
    }

    pub fn name(&self, i: usize) -> &str {
        &self.procs[i].spec.name
    }

    pub fn pid(&self, i: usize) -> u32 {
        self.procs[i].pid
    }

    pub fn len(&self) -> usize {
        self.procs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.procs.is_empty()
    }

    pub fn stop(&self) -> &SupervisorStop {
        &self.stop
    }

    pub fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    fn log(&mut self, t_ns: u64, i: usize, what: String) {
        self.events.push(Event {
            t_ns,
            process: self.procs[i].spec.name.clone(),
            what,
        });
    }

    fn latch(&mut self, now_ns: u64, i: usize, cause: u32) {
        if !self.procs[i].spec.critical {
            return;
        }
        self.healthy_since_ns = None;
        if self.stop.stop != 0
            && self.stop.cause != CAUSE_NOT_STARTED
            && self.stop.cause != CAUSE_NONE
        {
            return; // keep the first cause
        }
        self.stop.stop = 1;
        self.stop.cause = cause;
        self.stop.process = Name::new(&self.procs[i].spec.name);
        self.stop.since_ns = now_ns;
        self.log(now_ns, i, format!("safe stop: {}", cause_name(cause)));
    }

    pub fn on_spawned(&mut self, i: usize, pid: u32, now_ns: u64) {
        let p = &mut self.procs[i];
        p.state = PROC_STARTING;
        p.pid = pid;
        p.started_ns = now_ns;
        p.restart_at_ns = None;
        p.kill_sent = false;
        p.said_starting = false;
        self.log(now_ns, i, format!("started (pid {pid})"));
    }

    /// A spawn that failed outright (missing binary): treated as an immediate death.
    pub fn on_spawn_failed(&mut self, i: usize, now_ns: u64, why: &str) {
        self.log(now_ns, i, format!("could not start: {why}"));
        self.procs[i].pid = 0;
        self.on_exit(i, now_ns);
    }

    /// Heartbeats of an earlier instance (kept as history by iceoryx2) are ignored by pid.
    pub fn on_heartbeat(&mut self, i: usize, hb: &Heartbeat, now_ns: u64) {
        let p = &mut self.procs[i];
        if hb.pid != p.pid
            || p.state == PROC_DOWN
            || p.state == PROC_FAILED
            || hb.cycles <= p.cycles && p.state != PROC_STARTING
        {
            return;
        }
        p.last_hb_ns = now_ns;
        if hb.phase == PHASE_STARTING {
            // Alive but still setting up: a sign of life, not yet up. Only a starting process
            // can say so (a process that cycled once cannot go back to starting).
            if p.state == PROC_STARTING && !p.said_starting {
                p.said_starting = true;
                self.log(now_ns, i, "starting (setting up)".into());
            }
            return;
        }
        p.cycles = hb.cycles;
        p.exec_ns = hb.exec_ns;
        p.exec_max_ns = hb.exec_max_ns;
        p.overruns = hb.overruns;
        let was = p.state;
        p.state = PROC_UP;
        let overrunning = hb.consecutive_overruns >= self.cfg.overrun_limit;
        if was == PROC_STALLED {
            self.log(now_ns, i, "heartbeat resumed".into());
        } else if was == PROC_STARTING {
            self.log(now_ns, i, "up".into());
            self.procs[i].backoff_ns = self.cfg.backoff_ns.max(self.procs[i].backoff_ns / 2);
        }
        if overrunning {
            self.latch(now_ns, i, CAUSE_OVERRUN);
        }
    }

    /// The process exited (reaped) or was found dead.
    pub fn on_exit(&mut self, i: usize, now_ns: u64) {
        let cfg_limit = self.cfg.restart_limit;
        let backoff_max = self.cfg.backoff_max_ns;
        let critical = self.procs[i].spec.critical;
        let was = self.procs[i].state;
        {
            let p = &mut self.procs[i];
            p.state = PROC_DOWN;
            p.pid = 0;
        }
        if was != PROC_DOWN || self.procs[i].restart_at_ns.is_none() {
            self.log(now_ns, i, "died".into());
        }
        self.latch(now_ns, i, CAUSE_DIED);
        let p = &mut self.procs[i];
        if !critical && p.restarts >= cfg_limit {
            p.state = PROC_FAILED;
            p.restart_at_ns = None;
            self.log(
                now_ns,
                i,
                format!("restart limit ({cfg_limit}) reached: left down"),
            );
            return;
        }
        p.restart_at_ns = Some(now_ns + p.backoff_ns);
        p.backoff_ns = (p.backoff_ns * 2).min(backoff_max);
    }

    /// An operator clears the stop; refused while a critical process is not up.
    pub fn clear(&mut self, now_ns: u64) -> Result<(), String> {
        if let Some(p) = self
            .procs
            .iter()
            .find(|p| p.spec.critical && p.state != PROC_UP)
        {
            return Err(format!("`{}` is not up", p.spec.name));
        }
        if self.stop.stop != 0 {
            self.stop = SupervisorStop {
                since_ns: now_ns,
                ..Default::default()
            };
            self.events.push(Event {
                t_ns: now_ns,
                process: String::new(),
                what: "stop cleared".into(),
            });
        }
        Ok(())
    }

    /// Periodic judgement; returns what the caller must do now.
    pub fn tick(&mut self, now_ns: u64) -> Vec<Action> {
        let mut actions = Vec::new();
        for i in 0..self.procs.len() {
            let p = &self.procs[i];
            match p.state {
                PROC_DOWN => {
                    if let Some(t) = p.restart_at_ns {
                        if now_ns >= t {
                            if p.cycles > 0 || p.started_ns > 0 {
                                self.procs[i].restarts += 1;
                            }
                            self.procs[i].restart_at_ns = None;
                            actions.push(Action::Spawn(i));
                        }
                    }
                }
                PROC_STARTING => {
                    // Silent since its start or its last "starting" heartbeat: hung. A process
                    // that keeps saying it is starting is slow, not hung, and is left to finish
                    // (the chair stays stopped meanwhile: it is critical or not needed).
                    let alive_ns = p.started_ns.max(p.last_hb_ns);
                    if now_ns.saturating_sub(alive_ns) > self.cfg.startup_timeout_ns && !p.kill_sent
                    {
                        self.procs[i].kill_sent = true;
                        self.log(now_ns, i, "silent after start: killing".into());
                        self.latch(now_ns, i, CAUSE_NOT_STARTED);
                        actions.push(Action::Kill(i));
                    }
                }
                PROC_UP => {
                    let limit = (p.spec.period_ns * self.cfg.stall_periods as u64)
                        .max(self.cfg.stall_min_ns);
                    if now_ns.saturating_sub(p.last_hb_ns) > limit {
                        self.procs[i].state = PROC_STALLED;
                        self.procs[i].stalled_since_ns = now_ns;
                        self.log(now_ns, i, "stalled".into());
                        self.latch(now_ns, i, CAUSE_STALLED);
                    }
                }
                PROC_STALLED
                    if now_ns.saturating_sub(p.stalled_since_ns) > self.cfg.stall_kill_ns
                        && !p.kill_sent =>
                {
                    self.procs[i].kill_sent = true;
                    self.log(now_ns, i, "stalled too long: killing".into());
                    actions.push(Action::Kill(i));
                }
                _ => {}
            }
        }
        let all_critical_up = self
            .procs
            .iter()
            .all(|p| !p.spec.critical || p.state == PROC_UP);
        if all_critical_up {
            let since = *self.healthy_since_ns.get_or_insert(now_ns);
            if let Some(a) = self.cfg.auto_clear_ns {
                if self.stop.stop != 0 && now_ns.saturating_sub(since) >= a {
                    let _ = self.clear(now_ns);
                }
            }
        } else {
            self.healthy_since_ns = None;
        }
        actions
    }

    /// Fills `supervisor/state` in place.
    pub fn fill_state(&self, out: &mut SupervisorState) {
        out.stop = self.stop;
        out.count = self.procs.len().min(MAX_PROCESSES) as u32;
        for (slot, p) in out.processes.iter_mut().zip(&self.procs) {
            *slot = ProcessHealth {
                name: Name::new(&p.spec.name),
                state: p.state,
                critical: p.spec.critical as u32,
                pid: p.pid,
                restarts: p.restarts,
                cycles: p.cycles,
                last_exec_ns: p.exec_ns,
                exec_max_ns: p.exec_max_ns,
                overruns: p.overruns,
                last_heartbeat_ns: p.last_hb_ns,
            };
        }
    }

    pub fn state_of(&self, i: usize) -> u32 {
        self.procs[i].state
    }

    pub fn restarts_of(&self, i: usize) -> u32 {
        self.procs[i].restarts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn cfg(auto: Option<u64>) -> SupervisionConfig {
        SupervisionConfig {
            stall_periods: 3,
            stall_min_ns: 0,
            overrun_limit: 5,
            stall_kill_ns: 2000 * MS,
            backoff_ns: 100 * MS,
            backoff_max_ns: 1000 * MS,
            restart_limit: 2,
            startup_timeout_ns: 5000 * MS,
            auto_clear_ns: auto,
        }
    }

    fn specs() -> Vec<ProcessSpec> {
        vec![
            ProcessSpec {
                name: "safety".into(),
                critical: true,
                period_ns: 20 * MS,
            },
            ProcessSpec {
                name: "hmi".into(),
                critical: false,
                period_ns: 20 * MS,
            },
        ]
    }

    fn hb(pid: u32, cycles: u64, consecutive: u32) -> Heartbeat {
        Heartbeat {
            pid,
            cycles,
            consecutive_overruns: consecutive,
            ..Default::default()
        }
    }

    /// Starts both processes and brings them up; returns the time.
    fn up(s: &mut Supervision) -> u64 {
        assert_eq!(s.tick(0), vec![Action::Spawn(0), Action::Spawn(1)]);
        s.on_spawned(0, 100, 0);
        s.on_spawned(1, 101, 0);
        s.on_heartbeat(0, &hb(100, 1, 0), 10 * MS);
        s.on_heartbeat(1, &hb(101, 1, 0), 10 * MS);
        s.tick(10 * MS);
        10 * MS
    }

    #[test]
    fn starts_stopped_and_auto_clears_when_all_is_up() {
        let mut s = Supervision::new(cfg(Some(500 * MS)), specs(), 0);
        assert_eq!(s.stop().stop, 1);
        let t = up(&mut s);
        s.on_heartbeat(0, &hb(100, 2, 0), t + 500 * MS);
        s.on_heartbeat(1, &hb(101, 2, 0), t + 500 * MS);
        s.tick(t + 500 * MS);
        assert_eq!(s.stop().stop, 0);
    }

    #[test]
    fn a_dead_critical_process_latches_a_stop_until_back_and_cleared() {
        let mut s = Supervision::new(cfg(None), specs(), 0);
        let t = up(&mut s);
        s.clear(t).unwrap();
        s.on_exit(0, t + MS);
        assert_eq!((s.stop().stop, s.stop().cause), (1, CAUSE_DIED));
        assert_eq!(s.stop().process.as_str(), "safety");
        assert!(
            s.clear(t + 2 * MS).is_err(),
            "cannot clear while safety is down"
        );
        assert_eq!(s.tick(t + 50 * MS), vec![]);
        assert_eq!(s.tick(t + 102 * MS), vec![Action::Spawn(0)]);
        s.on_spawned(0, 200, t + 102 * MS);
        s.on_heartbeat(0, &hb(100, 50, 0), t + 110 * MS); // old instance's history: ignored
        assert_eq!(s.state_of(0), PROC_STARTING);
        s.on_heartbeat(0, &hb(200, 1, 0), t + 120 * MS);
        s.tick(t + 121 * MS);
        assert_eq!(s.stop().stop, 1, "latched: stays stopped once back");
        s.clear(t + 130 * MS).unwrap();
        assert_eq!(s.stop().stop, 0);
        assert_eq!(s.restarts_of(0), 1);
    }

    #[test]
    fn silence_for_three_periods_is_a_stall_and_a_long_stall_is_killed() {
        let mut s = Supervision::new(cfg(None), specs(), 0);
        let t = up(&mut s);
        s.clear(t).unwrap();
        s.on_heartbeat(0, &hb(100, 2, 0), t + 20 * MS);
        s.on_heartbeat(1, &hb(101, 2, 0), t + 20 * MS);
        s.tick(t + 79 * MS);
        assert_eq!(s.state_of(0), PROC_UP, "3 periods not yet over");
        s.tick(t + 81 * MS);
        assert_eq!(s.state_of(0), PROC_STALLED);
        assert_eq!(s.stop().cause, CAUSE_STALLED);
        // Heartbeats resume (SIGCONT): up again, stop stays latched.
        s.on_heartbeat(0, &hb(100, 3, 0), t + 500 * MS);
        assert_eq!(s.state_of(0), PROC_UP);
        assert_eq!(s.stop().stop, 1);
        // A stall that lasts is killed.
        s.tick(t + 600 * MS);
        assert_eq!(
            s.tick(t + 2700 * MS),
            vec![Action::Kill(0), Action::Kill(1)]
        );
    }

    fn starting(pid: u32) -> Heartbeat {
        Heartbeat {
            pid,
            phase: PHASE_STARTING,
            ..Default::default()
        }
    }

    #[test]
    fn a_process_that_says_it_is_starting_is_not_killed_but_a_silent_one_is() {
        for says_starting in [true, false] {
            let mut s = Supervision::new(cfg(Some(500 * MS)), specs(), 0);
            assert_eq!(s.tick(0), vec![Action::Spawn(0), Action::Spawn(1)]);
            s.on_spawned(0, 100, 0);
            s.on_spawned(1, 101, 0);
            let mut killed = Vec::new();
            // Twelve seconds of setting up (the timeout is 5 s), a heartbeat every 100 ms.
            for k in 1..=120u64 {
                let now = k * 100 * MS;
                s.on_heartbeat(1, &hb(101, k, 0), now);
                if says_starting {
                    s.on_heartbeat(0, &starting(100), now);
                }
                killed.extend(s.tick(now));
                assert_eq!(s.stop().stop, 1, "stopped while safety is not up");
            }
            if says_starting {
                assert_eq!(killed, vec![], "slow but alive");
                assert_eq!(s.state_of(0), PROC_STARTING);
                // Set up at last: up, and the stop clears.
                s.on_heartbeat(0, &hb(100, 1, 0), 12_100 * MS);
                assert_eq!(s.state_of(0), PROC_UP);
            } else {
                // Negative control: silent → killed after the timeout, and once only.
                assert_eq!(killed, vec![Action::Kill(0)]);
            }
        }
    }

    #[test]
    fn starting_heartbeats_that_stop_are_a_hang() {
        let mut s = Supervision::new(cfg(None), specs(), 0);
        s.tick(0);
        s.on_spawned(0, 100, 0);
        s.on_heartbeat(0, &starting(100), 3000 * MS);
        assert_eq!(
            s.tick(7900 * MS),
            vec![],
            "5 s from the last sign of life not over"
        );
        assert_eq!(s.tick(8100 * MS), vec![Action::Kill(0)]);
        // A process that cycled cannot fall back to starting: a starting beat is no cycle.
        let mut s = Supervision::new(cfg(None), specs(), 0);
        let t = up(&mut s);
        s.on_heartbeat(0, &starting(100), t + 20 * MS);
        assert_eq!(s.state_of(0), PROC_UP);
    }

    #[test]
    fn consecutive_overruns_of_a_critical_process_stop_the_chair() {
        let mut s = Supervision::new(cfg(None), specs(), 0);
        let t = up(&mut s);
        s.clear(t).unwrap();
        s.on_heartbeat(0, &hb(100, 2, 4), t + 20 * MS);
        assert_eq!(s.stop().stop, 0, "4 < limit 5");
        s.on_heartbeat(0, &hb(100, 3, 5), t + 40 * MS);
        assert_eq!((s.stop().stop, s.stop().cause), (1, CAUSE_OVERRUN));
    }

    #[test]
    fn a_non_critical_death_restarts_with_backoff_up_to_the_limit_without_stopping() {
        let mut s = Supervision::new(cfg(None), specs(), 0);
        let t = up(&mut s);
        s.clear(t).unwrap();
        let mut now = t;
        let mut cycles = 1;
        let mut safety_alive = |s: &mut Supervision, at: u64| {
            cycles += 1;
            s.on_heartbeat(0, &hb(100, cycles, 0), at);
        };
        for k in 0..2 {
            now += MS;
            s.on_exit(1, now);
            assert_eq!(s.stop().stop, 0, "non-critical: no stop");
            let wait = (100 * MS) << k;
            safety_alive(&mut s, now + wait - MS);
            assert_eq!(s.tick(now + wait - MS), vec![]);
            now += wait;
            safety_alive(&mut s, now);
            assert_eq!(s.tick(now), vec![Action::Spawn(1)]);
            s.on_spawned(1, 300 + k as u32, now);
            assert_eq!(s.stop().stop, 0);
        }
        s.on_exit(1, now + MS);
        assert_eq!(s.state_of(1), PROC_FAILED);
        assert_eq!(s.restarts_of(1), 2);
    }
}
