//! Cycle accounting: execution time, start jitter, deadline overruns — published in every
//! heartbeat. Kept free of I/O so its cost is measured by a bench.

use rolland_messages::{Header, Heartbeat, Name, PHASE_CYCLING, PHASE_STARTING};

/// What a step is told about the cycle it runs in.
#[derive(Debug, Clone, Copy)]
pub struct CycleInfo {
    /// Wake-up time, CLOCK_MONOTONIC ns: the step's notion of "now".
    pub now_ns: u64,
    /// Cycle counter from 1.
    pub cycle: u64,
    /// Woken by a trigger topic rather than by the period.
    pub triggered: bool,
}

#[derive(Debug, Clone, Default)]
pub struct CycleStats {
    pub period_ns: u64,
    pub deadline_ns: u64,
    pub cycles: u64,
    pub exec_ns: u64,
    pub exec_max_ns: u64,
    pub jitter_ns: u64,
    pub jitter_max_ns: u64,
    pub overruns: u64,
    pub consecutive_overruns: u32,
    pub step_errors: u32,
    seq: u64,
}

impl CycleStats {
    pub fn new(period_ns: u64, deadline_ns: u64) -> Self {
        Self {
            period_ns,
            deadline_ns,
            ..Default::default()
        }
    }

    /// One cycle released at `planned_ns`, started at `woke_ns`, finished at `done_ns`.
    /// An overrun is a response time (`done − planned`) beyond the deadline.
    pub fn record(&mut self, planned_ns: u64, woke_ns: u64, done_ns: u64) {
        self.cycles += 1;
        self.exec_ns = done_ns.saturating_sub(woke_ns);
        self.exec_max_ns = self.exec_max_ns.max(self.exec_ns);
        self.jitter_ns = woke_ns.saturating_sub(planned_ns);
        self.jitter_max_ns = self.jitter_max_ns.max(self.jitter_ns);
        if done_ns.saturating_sub(planned_ns) > self.deadline_ns {
            self.overruns += 1;
            self.consecutive_overruns = self.consecutive_overruns.saturating_add(1);
        } else {
            self.consecutive_overruns = 0;
        }
    }

    /// Fills a heartbeat in place.
    pub fn fill_heartbeat(
        &mut self,
        hb: &mut Heartbeat,
        process: &Name,
        pid: u32,
        rt_refused: u32,
        now_ns: u64,
    ) {
        self.seq += 1;
        hb.header = Header {
            seq: self.seq,
            stamp_ns: now_ns,
            origin_ns: now_ns,
        };
        hb.process = *process;
        hb.pid = pid;
        hb.rt_refused = rt_refused;
        hb.cycles = self.cycles;
        hb.period_ns = self.period_ns;
        hb.deadline_ns = self.deadline_ns;
        hb.exec_ns = self.exec_ns;
        hb.exec_max_ns = self.exec_max_ns;
        hb.jitter_ns = self.jitter_ns;
        hb.jitter_max_ns = self.jitter_max_ns;
        hb.overruns = self.overruns;
        hb.consecutive_overruns = self.consecutive_overruns;
        hb.step_errors = self.step_errors;
        hb.phase = PHASE_CYCLING;
    }
}

/// A heartbeat of a process that is alive but still setting up (`PHASE_STARTING`, no cycles).
pub fn fill_starting_heartbeat(
    hb: &mut Heartbeat,
    process: &Name,
    pid: u32,
    period_ns: u64,
    deadline_ns: u64,
) {
    // The publisher stamps the header after this.
    *hb = Heartbeat {
        process: *process,
        pid,
        period_ns,
        deadline_ns,
        phase: PHASE_STARTING,
        ..Default::default()
    };
}

/// Next periodic release after a cycle that finished at `done_ns`: missed releases are
/// skipped rather than run back to back, so an overrun does not snowball.
pub fn next_release(previous_ns: u64, period_ns: u64, done_ns: u64) -> u64 {
    let next = previous_ns + period_ns;
    if next > done_ns {
        next
    } else {
        let missed = (done_ns - previous_ns) / period_ns;
        previous_ns + (missed + 1) * period_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slow_step_counts_as_an_overrun_and_a_fast_one_resets_the_run() {
        let mut s = CycleStats::new(10_000_000, 5_000_000);
        s.record(0, 100_000, 1_000_000);
        assert_eq!((s.overruns, s.consecutive_overruns), (0, 0));
        s.record(10_000_000, 10_050_000, 17_000_000);
        s.record(20_000_000, 20_050_000, 27_000_000);
        assert_eq!((s.overruns, s.consecutive_overruns), (2, 2));
        assert_eq!(s.exec_ns, 6_950_000);
        assert_eq!(s.jitter_ns, 50_000);
        s.record(30_000_000, 30_010_000, 31_000_000);
        assert_eq!((s.overruns, s.consecutive_overruns), (2, 0));
        assert_eq!(s.exec_max_ns, 6_950_000);
    }

    #[test]
    fn missed_releases_are_skipped() {
        assert_eq!(next_release(0, 10, 5), 10);
        assert_eq!(next_release(0, 10, 10), 20);
        assert_eq!(next_release(0, 10, 35), 40);
    }
}
