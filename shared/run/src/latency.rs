//! The latency profile of a running set, from what it publishes: per topic rate and jitter,
//! per process execution time and start jitter (heartbeats), and per stage the time from a
//! sensor stamp to each link of the chain, matched by `origin_ns`:
//!
//! scan → `grid/evidence` → `safety/check` → `cmd/safe` → wheels (the base's odometry names the
//! `cmd/safe` it executes), `cmd/user` → `cmd/safe`, the head tracker → `cmd/user` →
//! `cmd/safe` (the head joystick's chain), and `nav/goal` → first trajectory.
//!
//! Receipt times are the observer's clock on waking for each publication; the probe itself is
//! pure (times in, figures out) so the matching is tested without processes.

use rolland_messages::*;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};

/// Matching windows are kept this long, ns: a scan older than this never reaches the wheels.
const KEEP_NS: u64 = 2_000_000_000;

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct Distribution {
    pub samples: usize,
    pub p50_ms: f64,
    pub p99_ms: f64,
    pub p999_ms: f64,
    pub max_ms: f64,
    /// Counts per 1 ms bin from 0 (the last bin holds everything above).
    pub histogram_1ms: Vec<u64>,
}

const HIST_BINS: usize = 50;

impl Distribution {
    pub fn of(ns: &[u64]) -> Self {
        if ns.is_empty() {
            return Self::default();
        }
        let mut v = ns.to_vec();
        v.sort_unstable();
        let rank = |q: f64| crate::report::nearest_rank(&v, q) as f64 * 1e-6;
        let mut histogram_1ms = vec![0; HIST_BINS];
        for &x in &v {
            histogram_1ms[((x / 1_000_000) as usize).min(HIST_BINS - 1)] += 1;
        }
        Self {
            samples: v.len(),
            p50_ms: rank(0.5),
            p99_ms: rank(0.99),
            p999_ms: rank(0.999),
            max_ms: v[v.len() - 1] as f64 * 1e-6,
            histogram_1ms,
        }
    }
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct TopicProfile {
    pub messages: u64,
    pub rate_hz: f64,
    /// Deviation of the intervals between messages from their median.
    pub jitter: Distribution,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct ProcessProfile {
    pub period_ms: f64,
    pub deadline_ms: f64,
    pub cycles: u64,
    pub overruns: u64,
    pub exec: Distribution,
    pub start_jitter: Distribution,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct LatencyProfile {
    pub duration_s: f64,
    pub topics: BTreeMap<String, TopicProfile>,
    pub processes: BTreeMap<String, ProcessProfile>,
    /// Stage name → distribution; stage names are `from → to`.
    pub stages: BTreeMap<String, Distribution>,
}

pub const STAGES: [&str; 9] = [
    "scan → grid/evidence",
    "grid/evidence → safety/check",
    "safety/check → cmd/safe",
    "cmd/safe → wheels",
    "scan → cmd/safe",
    "scan → wheels",
    "cmd/user → cmd/safe",
    "imu/head → cmd/user",
    "imu/head → cmd/safe",
];
pub const GOAL_STAGE: &str = "nav/goal → nav/trajectory";

#[derive(Debug, Default)]
struct TopicRecord {
    messages: u64,
    first_ns: Option<u64>,
    last_ns: Option<u64>,
    intervals: Vec<u64>,
}

#[derive(Debug, Default)]
struct ProcRecord {
    period_ns: u64,
    deadline_ns: u64,
    /// Per pid: (first overruns, newest cycles, newest overruns).
    instances: BTreeMap<u32, (u64, u64, u64)>,
    exec: Vec<u64>,
    jitter: Vec<u64>,
}

#[derive(Debug, Default)]
pub struct LatencyProbe {
    start_ns: Option<u64>,
    end_ns: u64,
    topics: BTreeMap<String, TopicRecord>,
    procs: BTreeMap<String, ProcRecord>,
    stages: BTreeMap<&'static str, Vec<u64>>,
    /// Scan stamps not yet seen in a grid / a `cmd/safe`.
    scans: VecDeque<u64>,
    /// Grid origin → receipt time, for the next links.
    grids: VecDeque<(u64, u64)>,
    checks: VecDeque<(u64, u64)>,
    /// `cmd/user` origins → receipt.
    users: VecDeque<(u64, u64)>,
    /// Head tracker stamps not yet seen in a `cmd/user`; those seen, not yet in a `cmd/safe`.
    heads_to_user: VecDeque<u64>,
    heads_to_safe: VecDeque<u64>,
    /// `cmd/safe` stamp → (origin, receipt, origin was a scan).
    commands: VecDeque<(u64, u64, u64, bool)>,
    /// Scans whose first `cmd/safe` has not reached the wheels yet: (scan stamp, receipt of
    /// that command). Any command published after it was computed with that scan's grid, so
    /// the first of them the wheels execute closes the scan's chain — the scan's own command
    /// may be superseded within the base's 10 ms step.
    scans_to_wheels: VecDeque<(u64, u64)>,
    last_wheels_cmd: u64,
    goal: Option<(u32, u64, bool)>,
}

fn trim(q: &mut VecDeque<(u64, u64)>, now: u64) {
    while q
        .front()
        .is_some_and(|(_, t)| now.saturating_sub(*t) > KEEP_NS)
    {
        q.pop_front();
    }
}

impl LatencyProbe {
    pub fn new() -> Self {
        Self::default()
    }

    fn stage(&mut self, name: &'static str, ns: u64) {
        self.stages.entry(name).or_default().push(ns);
    }

    /// Every message, for the topic's rate and jitter.
    pub fn on_message(&mut self, topic: &str, recv_ns: u64) {
        self.start_ns.get_or_insert(recv_ns);
        self.end_ns = self.end_ns.max(recv_ns);
        let t = self.topics.entry(topic.to_string()).or_default();
        t.messages += 1;
        t.first_ns.get_or_insert(recv_ns);
        if let Some(last) = t.last_ns {
            t.intervals.push(recv_ns.saturating_sub(last));
        }
        t.last_ns = Some(recv_ns);
    }

    pub fn on_scan(&mut self, h: &Header) {
        self.scans.push_back(h.stamp_ns);
        while self
            .scans
            .front()
            .is_some_and(|s| h.stamp_ns.saturating_sub(*s) > KEEP_NS)
        {
            self.scans.pop_front();
        }
    }

    fn is_scan(&self, origin: u64) -> bool {
        self.scans.contains(&origin)
    }

    pub fn on_grid(&mut self, recv_ns: u64, h: &Header) {
        if self.is_scan(h.origin_ns) {
            self.stage(STAGES[0], recv_ns.saturating_sub(h.origin_ns));
        }
        self.grids.push_back((h.origin_ns, recv_ns));
        trim(&mut self.grids, recv_ns);
    }

    pub fn on_safety_check(&mut self, recv_ns: u64, h: &Header) {
        if let Some(&(_, g)) = self.grids.iter().find(|(o, _)| *o == h.origin_ns) {
            self.stage(STAGES[1], recv_ns.saturating_sub(g));
            self.grids.retain(|(o, _)| *o != h.origin_ns);
        }
        self.checks.push_back((h.stamp_ns, recv_ns));
        trim(&mut self.checks, recv_ns);
    }

    /// A head tracker reading: the start of the head joystick's chain.
    pub fn on_head(&mut self, h: &Header) {
        self.heads_to_user.push_back(h.stamp_ns);
        for q in [&mut self.heads_to_user, &mut self.heads_to_safe] {
            while q
                .front()
                .is_some_and(|s| h.stamp_ns.saturating_sub(*s) > KEEP_NS)
            {
                q.pop_front();
            }
        }
    }

    /// The first message whose origin is a head reading closes that reading's link.
    fn head_link(q: &mut VecDeque<u64>, origin: u64) -> bool {
        let found = q.contains(&origin);
        if found {
            q.retain(|s| *s != origin);
        }
        found
    }

    pub fn on_cmd_user(&mut self, recv_ns: u64, h: &Header) {
        if Self::head_link(&mut self.heads_to_user, h.origin_ns) {
            self.stage(STAGES[7], recv_ns.saturating_sub(h.origin_ns));
            // Only a reading that became a request goes on to `cmd/safe` (a scan taken in the
            // same simulator tick carries the same stamp).
            self.heads_to_safe.push_back(h.origin_ns);
        }
        self.users.push_back((h.origin_ns, recv_ns));
        trim(&mut self.users, recv_ns);
    }

    pub fn on_cmd_safe(&mut self, recv_ns: u64, h: &Header) {
        // The check of the same cycle carries the same stamp.
        if let Some(&(_, c)) = self.checks.iter().find(|(s, _)| *s == h.stamp_ns) {
            self.stage(STAGES[2], recv_ns.saturating_sub(c));
        }
        let scan = self.is_scan(h.origin_ns);
        if scan {
            self.stage(STAGES[4], recv_ns.saturating_sub(h.origin_ns));
            // First command on that scan only.
            self.scans.retain(|s| *s != h.origin_ns);
        }
        if let Some(&(_, u)) = self.users.iter().find(|(o, _)| *o == h.origin_ns) {
            self.stage(STAGES[6], recv_ns.saturating_sub(u));
            self.users.retain(|(o, _)| *o != h.origin_ns);
        }
        if Self::head_link(&mut self.heads_to_safe, h.origin_ns) {
            self.stage(STAGES[8], recv_ns.saturating_sub(h.origin_ns));
        }
        if scan {
            self.scans_to_wheels.push_back((h.origin_ns, recv_ns));
        }
        trim(&mut self.scans_to_wheels, recv_ns);
        self.commands
            .push_back((h.stamp_ns, h.origin_ns, recv_ns, scan));
        while self
            .commands
            .front()
            .is_some_and(|c| recv_ns.saturating_sub(c.2) > KEEP_NS)
        {
            self.commands.pop_front();
        }
    }

    /// The base's odometry: the first one executing a command closes that command's chain.
    pub fn on_odometry(&mut self, o: &Odometry) {
        let c = o.cmd_stamp_ns;
        if c == 0 && o.flags != 0 {
            // The base brakes on its own (start-up stop, stale command): the scans waiting
            // for the wheels never reach them; counting them when it drives again would time
            // the stop, not the chain.
            self.scans_to_wheels.clear();
        }
        if c == 0 || c == self.last_wheels_cmd {
            return;
        }
        self.last_wheels_cmd = c;
        if let Some(&(_, _, recv, _)) = self.commands.iter().find(|x| x.0 == c) {
            let wheels = o.header.stamp_ns;
            self.stage(STAGES[3], wheels.saturating_sub(recv));
            while let Some((scan, _)) = self.scans_to_wheels.front().filter(|s| s.1 <= recv) {
                let at = wheels.saturating_sub(*scan);
                self.scans_to_wheels.pop_front();
                self.stage(STAGES[5], at);
            }
        }
    }

    pub fn on_goal(&mut self, recv_ns: u64, g: &NavGoal) {
        if self.goal.is_none_or(|(id, _, _)| id != g.goal_id) && g.goal_id != 0 {
            self.goal = Some((g.goal_id, recv_ns, false));
        }
    }

    pub fn on_trajectory(&mut self, recv_ns: u64, t: &Trajectory) {
        if let Some((id, at, false)) = self.goal {
            if t.goal_id == id && t.status != TRAJ_IDLE {
                self.stage(GOAL_STAGE, recv_ns.saturating_sub(at));
                self.goal = Some((id, at, true));
            }
        }
    }

    pub fn on_heartbeat(&mut self, process: &str, hb: &Heartbeat) {
        let p = self.procs.entry(process.to_string()).or_default();
        p.period_ns = hb.period_ns;
        p.deadline_ns = hb.deadline_ns;
        let e = p.instances.entry(hb.pid).or_insert((
            hb.overruns,
            hb.cycles.saturating_sub(1),
            hb.overruns,
        ));
        if hb.cycles > e.1 {
            e.1 = hb.cycles;
            e.2 = hb.overruns;
            p.exec.push(hb.exec_ns);
            p.jitter.push(hb.jitter_ns);
        }
    }

    pub fn profile(&self) -> LatencyProfile {
        let duration_s = self
            .start_ns
            .map(|s| self.end_ns.saturating_sub(s) as f64 * 1e-9)
            .unwrap_or(0.0);
        let topics = self
            .topics
            .iter()
            .map(|(name, t)| {
                let span = match (t.first_ns, t.last_ns) {
                    (Some(a), Some(b)) if b > a => (b - a) as f64 * 1e-9,
                    _ => 0.0,
                };
                let mut sorted = t.intervals.clone();
                sorted.sort_unstable();
                let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0);
                let dev: Vec<u64> = t.intervals.iter().map(|i| i.abs_diff(median)).collect();
                (
                    name.clone(),
                    TopicProfile {
                        messages: t.messages,
                        rate_hz: if span > 0.0 {
                            (t.messages - 1) as f64 / span
                        } else {
                            0.0
                        },
                        jitter: Distribution::of(&dev),
                    },
                )
            })
            .collect();
        let processes = self
            .procs
            .iter()
            .map(|(name, p)| {
                let (cycles, overruns) = p
                    .instances
                    .values()
                    .fold((0, 0), |a, e| (a.0 + e.1, a.1 + e.2.saturating_sub(e.0)));
                (
                    name.clone(),
                    ProcessProfile {
                        period_ms: p.period_ns as f64 * 1e-6,
                        deadline_ms: p.deadline_ns as f64 * 1e-6,
                        cycles,
                        overruns,
                        exec: Distribution::of(&p.exec),
                        start_jitter: Distribution::of(&p.jitter),
                    },
                )
            })
            .collect();
        let stages = self
            .stages
            .iter()
            .map(|(n, v)| (n.to_string(), Distribution::of(v)))
            .collect();
        LatencyProfile {
            duration_s,
            topics,
            processes,
            stages,
        }
    }
}

impl LatencyProfile {
    /// The text table `rolland latency` prints.
    pub fn table(&self) -> String {
        let mut s = format!("latency profile over {:.1} s\n\n", self.duration_s);
        s += "stage                              samples    p50 ms    p99 ms  p99.9 ms    max ms\n";
        let mut names: Vec<&str> = STAGES.to_vec();
        names.push(GOAL_STAGE);
        for n in names {
            if let Some(d) = self.stages.get(n) {
                s += &format!(
                    "{n:<34} {:>7} {:>9.2} {:>9.2} {:>9.2} {:>9.2}\n",
                    d.samples, d.p50_ms, d.p99_ms, d.p999_ms, d.max_ms
                );
            }
        }
        s += "\nprocess      period  deadline    cycles overruns  exec p50   p99  p99.9   max | start jitter p99  max (ms)\n";
        for (n, p) in &self.processes {
            s += &format!(
                "{n:<12} {:>6.0} {:>9.0} {:>9} {:>8} {:>9.3} {:>5.2} {:>6.2} {:>5.1} | {:>16.2} {:>4.1}\n",
                p.period_ms,
                p.deadline_ms,
                p.cycles,
                p.overruns,
                p.exec.p50_ms,
                p.exec.p99_ms,
                p.exec.p999_ms,
                p.exec.max_ms,
                p.start_jitter.p99_ms,
                p.start_jitter.max_ms
            );
        }
        s += "\ntopic                   messages   rate Hz  jitter p50 ms  p99 ms  max ms\n";
        for (n, t) in &self.topics {
            s += &format!(
                "{n:<23} {:>8} {:>9.1} {:>14.2} {:>7.2} {:>7.1}\n",
                t.messages, t.rate_hz, t.jitter.p50_ms, t.jitter.p99_ms, t.jitter.max_ms
            );
        }
        s
    }

    /// Histograms of the stages (1 ms bins, log-scaled counts), one row per stage.
    pub fn svg(&self) -> String {
        let (w, row_h, left) = (760.0, 90.0, 230.0);
        let rows: Vec<(&String, &Distribution)> = self.stages.iter().collect();
        let h = 40.0 + row_h * rows.len() as f64;
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
             <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
             <text x=\"10\" y=\"20\" font-size=\"14\">latency per stage, 1 ms bins 0–{HIST_BINS} ms (last bin: beyond), log counts</text>\n"
        );
        let bin_w = (w - left - 20.0) / HIST_BINS as f64;
        for (k, (name, d)) in rows.iter().enumerate() {
            let y0 = 40.0 + row_h * k as f64;
            s += &format!(
                "<text x=\"10\" y=\"{:.1}\">{name}</text>\n<text x=\"10\" y=\"{:.1}\" fill=\"#555\">p50 {:.2} · p99 {:.2} · max {:.1} ms</text>\n",
                y0 + 30.0,
                y0 + 46.0,
                d.p50_ms,
                d.p99_ms,
                d.max_ms
            );
            let top = d.histogram_1ms.iter().copied().max().unwrap_or(1).max(1) as f64;
            for (i, &c) in d.histogram_1ms.iter().enumerate() {
                if c == 0 {
                    continue;
                }
                let bh = (row_h - 20.0) * (1.0 + c as f64).ln() / (1.0 + top).ln();
                s += &format!(
                    "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"#4a7ab8\"/>\n",
                    left + bin_w * i as f64,
                    y0 + row_h - 10.0 - bh,
                    bin_w * 0.9
                );
            }
        }
        s + "</svg>\n"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn h(stamp: u64, origin: u64) -> Header {
        Header {
            seq: 1,
            stamp_ns: stamp,
            origin_ns: origin,
        }
    }

    /// A synthetic chain: scan at t, grid after `grid_ms`, check and cmd/safe 1 ms later,
    /// wheels 3 ms after that.
    fn chain(p: &mut LatencyProbe, n: u64, grid_ms: u64) {
        for k in 0..n {
            let t = 1_000 * MS + k * 20 * MS;
            p.on_scan(&h(t, t));
            let g = t + grid_ms * MS;
            p.on_grid(g, &h(t, t));
            let c = g + MS;
            p.on_safety_check(c, &h(c, t));
            p.on_cmd_safe(c, &h(c, t));
            let o = Odometry {
                header: h(c + 3 * MS, c + 3 * MS),
                cmd_stamp_ns: c,
                ..Default::default()
            };
            p.on_odometry(&o);
        }
    }

    #[test]
    fn a_delayed_stage_reads_that_much_more_and_only_there() {
        let (mut a, mut b) = (LatencyProbe::new(), LatencyProbe::new());
        chain(&mut a, 100, 2);
        chain(&mut b, 100, 22); // the grid delayed by 20 ms
        let (pa, pb) = (a.profile(), b.profile());
        let d = |p: &LatencyProfile, s: &str| p.stages[s].p50_ms;
        assert!((d(&pb, STAGES[0]) - d(&pa, STAGES[0]) - 20.0).abs() < 1e-9);
        assert!((d(&pb, STAGES[4]) - d(&pa, STAGES[4]) - 20.0).abs() < 1e-9);
        assert!((d(&pb, STAGES[5]) - d(&pa, STAGES[5]) - 20.0).abs() < 1e-9);
        assert_eq!(d(&pb, STAGES[1]), d(&pa, STAGES[1]));
        assert_eq!(d(&pa, STAGES[3]), 3.0);
        assert_eq!(pa.stages[STAGES[0]].samples, 100);
    }

    /// The scan's own command superseded before the base's step (another wake of safety in
    /// between): the scan still reaches the wheels, with the command that replaced it.
    #[test]
    fn a_scan_reaches_the_wheels_through_a_later_command() {
        let mut p = LatencyProbe::new();
        for k in 0..50 {
            let t = 1_000 * MS + k * 20 * MS;
            p.on_scan(&h(t, t));
            p.on_grid(t + 2 * MS, &h(t, t));
            p.on_cmd_safe(t + 3 * MS, &h(t + 3 * MS, t)); // on the scan
            let later = t + 5 * MS; // woken by cmd/desired, origin its own
            p.on_cmd_safe(later, &h(later, later - MS));
            let o = Odometry {
                header: h(t + 8 * MS, t + 8 * MS),
                cmd_stamp_ns: later,
                ..Default::default()
            };
            p.on_odometry(&o);
        }
        let s = &p.profile().stages[STAGES[5]];
        assert_eq!((s.samples, s.p50_ms), (50, 8.0));
    }

    #[test]
    fn rates_and_overruns() {
        let mut p = LatencyProbe::new();
        for k in 0..101 {
            p.on_message("odom", k * 10 * MS);
            let hb = Heartbeat {
                pid: 7,
                cycles: k + 1,
                overruns: k / 50,
                exec_ns: 2 * MS,
                period_ns: 10 * MS,
                ..Default::default()
            };
            p.on_heartbeat("sim", &hb);
        }
        let prof = p.profile();
        assert!((prof.topics["odom"].rate_hz - 100.0).abs() < 1e-6);
        assert_eq!(prof.topics["odom"].jitter.max_ms, 0.0);
        assert_eq!(prof.processes["sim"].overruns, 2);
        assert_eq!(prof.processes["sim"].exec.p50_ms, 2.0);
        assert!(prof.table().contains("scan") || prof.stages.is_empty());
    }

    #[test]
    fn the_head_chain_is_matched_by_origin() {
        let mut p = LatencyProbe::new();
        let h = |stamp: u64, origin: u64| Header {
            seq: 1,
            stamp_ns: stamp,
            origin_ns: origin,
        };
        p.on_head(&h(1_000_000, 1_000_000));
        p.on_cmd_user(4_000_000, &h(3_000_000, 1_000_000));
        p.on_cmd_user(24_000_000, &h(23_000_000, 1_000_000)); // the same reading again: once
        p.on_cmd_safe(9_000_000, &h(8_000_000, 1_000_000));
        // A command from another origin (a scripted user) is not the head's.
        p.on_cmd_user(30_000_000, &h(30_000_000, 30_000_000));
        // A reading that never became a request (a scan of the same instant reached
        // cmd/safe) is not the head's chain.
        p.on_head(&h(40_000_000, 40_000_000));
        p.on_cmd_safe(45_000_000, &h(45_000_000, 40_000_000));
        let d = |name: &str| p.stages.get(name).cloned().unwrap_or_default();
        assert_eq!(d(STAGES[7]), vec![3_000_000]);
        assert_eq!(d(STAGES[8]), vec![8_000_000]);
    }

    #[test]
    fn a_scan_held_by_the_bases_own_stop_is_not_timed_to_the_wheels() {
        let mut p = LatencyProbe::new();
        let h = |stamp: u64, origin: u64| Header {
            seq: 1,
            stamp_ns: stamp,
            origin_ns: origin,
        };
        let odom = |stamp: u64, cmd: u64, flags: u32| Odometry {
            header: h(stamp, stamp),
            cmd_stamp_ns: cmd,
            flags,
            ..Default::default()
        };
        p.on_scan(&h(1_000_000, 1_000_000));
        p.on_cmd_safe(2_000_000, &h(2_000_000, 1_000_000));
        // The base brakes on its own for a second, then executes a new command.
        p.on_odometry(&odom(3_000_000, 0, BASE_SUPERVISOR_STOP));
        p.on_cmd_safe(1_002_000_000, &h(1_002_000_000, 1_001_000_000));
        p.on_odometry(&odom(1_003_000_000, 1_002_000_000, 0));
        assert!(
            p.stages.get(STAGES[5]).is_none_or(|v| v.is_empty()),
            "{:?}",
            p.stages
        );
        // Negative control: without the stop, the scan is timed at the first executed command.
        let mut p = LatencyProbe::new();
        p.on_scan(&h(1_000_000, 1_000_000));
        p.on_cmd_safe(2_000_000, &h(2_000_000, 1_000_000));
        p.on_odometry(&odom(3_000_000, 2_000_000, 0));
        assert_eq!(p.stages[STAGES[5]], vec![2_000_000]);
    }
}
