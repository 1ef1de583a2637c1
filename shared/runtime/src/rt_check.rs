//! `rolland check-rt`: what this machine offers a deployment's real-time settings, and what to
//! change where it falls short. [`MachineFacts::read`] reads the machine (`/proc`, `/sys`,
//! `uname`, the process's limits); [`evaluate`] judges them against the deployment without
//! I/O, so the judgement is tested on machines this one is not.

use crate::deployment::{Deployment, Policy, RtSettings};
use std::collections::BTreeSet;

/// What the machine offers, as read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MachineFacts {
    /// `uname -r`, `uname -v` (the build string names PREEMPT, PREEMPT_RT, PREEMPT_DYNAMIC).
    pub kernel_release: String,
    pub kernel_version: String,
    /// `/sys/kernel/realtime` is 1 (a PREEMPT_RT kernel).
    pub realtime: bool,
    /// `/sys/kernel/debug/sched/preempt` (readable by root only), e.g. "none voluntary (full)".
    pub preempt_mode: Option<String>,
    pub cmdline: String,
    /// `sched_rt_runtime_us`, `sched_rt_period_us` (runtime −1: throttling off).
    pub rt_runtime_us: Option<i64>,
    pub rt_period_us: Option<i64>,
    /// RLIMIT_MEMLOCK in bytes (None: unlimited); RLIMIT_RTPRIO.
    pub memlock_bytes: Option<u64>,
    pub rtprio_limit: u64,
    /// Running as root (CAP_SYS_NICE and CAP_IPC_LOCK: the limits do not apply).
    pub privileged: bool,
    /// Each CPU's frequency governor (empty: no cpufreq, as in most VMs).
    pub governors: Vec<(usize, String)>,
    pub online_cpus: Vec<usize>,
    pub isolated_cpus: Vec<usize>,
}

/// What the deployment asks of the machine.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Needs {
    /// The highest SCHED_FIFO priority asked for (None: no FIFO process).
    pub max_fifo_priority: Option<u8>,
    pub lock_memory: bool,
    /// Every CPU a process is pinned to, and those of the critical FIFO processes.
    pub pinned: BTreeSet<usize>,
    pub critical_cpus: BTreeSet<usize>,
    pub strict: bool,
}

impl Needs {
    pub fn of(d: &Deployment) -> Self {
        let mut needs = Needs {
            strict: d.deployment.strict,
            ..Needs::default()
        };
        needs.add(&d.supervisor.rt(), true);
        for p in d.processes.values() {
            needs.add(&p.rt(), p.critical);
        }
        needs
    }

    fn add(&mut self, rt: &RtSettings, critical: bool) {
        if rt.policy == Policy::Fifo {
            self.max_fifo_priority = self.max_fifo_priority.max(Some(rt.priority));
            if critical {
                self.critical_cpus.extend(&rt.cpus);
            }
        }
        self.lock_memory |= rt.lock_memory;
        self.pinned.extend(&rt.cpus);
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// As the deployment needs it.
    Ok,
    /// It runs, but worse than it could (latency, jitter, a runaway thread's reach).
    Improve,
    /// The machine refuses a setting the deployment asks for (strict: the set does not start).
    Refused,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Ok => "ok",
            Verdict::Improve => "improve",
            Verdict::Refused => "refused",
        }
    }
}

/// One line of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckRow {
    pub item: &'static str,
    pub found: String,
    pub verdict: Verdict,
    /// What to change (empty when ok).
    pub change: String,
}

fn row(item: &'static str, found: String, verdict: Verdict, change: &str) -> CheckRow {
    let change = if verdict == Verdict::Ok { "" } else { change };
    CheckRow {
        item,
        found,
        verdict,
        change: change.to_string(),
    }
}

/// The machine judged against the deployment, one row per item.
pub fn evaluate(m: &MachineFacts, n: &Needs) -> Vec<CheckRow> {
    vec![
        preemption(m),
        throttling(m),
        memlock(m, n),
        fifo_priorities(m, n),
        governor(m),
        cpus(m, n),
    ]
}

fn preemption(m: &MachineFacts) -> CheckRow {
    let v = &m.kernel_version;
    let dynamic_full = m
        .preempt_mode
        .as_deref()
        .is_some_and(|p| p.contains("(full)"))
        || m.cmdline.split_whitespace().any(|a| a == "preempt=full");
    let (found, verdict) = if m.realtime || v.contains("PREEMPT_RT") {
        ("PREEMPT_RT".to_string(), Verdict::Ok)
    } else if v.contains("PREEMPT_DYNAMIC") && dynamic_full {
        ("full (PREEMPT_DYNAMIC)".to_string(), Verdict::Improve)
    } else if v.contains("PREEMPT_DYNAMIC") {
        let mode = m
            .preempt_mode
            .as_deref()
            .unwrap_or("voluntary unless preempt=full");
        (format!("PREEMPT_DYNAMIC: {mode}"), Verdict::Improve)
    } else if v.contains("PREEMPT") {
        ("full (PREEMPT)".to_string(), Verdict::Improve)
    } else {
        ("voluntary or none".to_string(), Verdict::Improve)
    };
    let found = format!("{found}; {}", m.kernel_release);
    row(
        "kernel preemption",
        found,
        verdict,
        "a PREEMPT_RT kernel (Debian: apt install linux-image-rt-amd64, then boot it); \
         at least preempt=full on the kernel command line",
    )
}

fn throttling(m: &MachineFacts) -> CheckRow {
    const RUNAWAY: &str = "a runaway FIFO thread can starve the machine, the supervisor's \
                           watchdog too: sysctl kernel.sched_rt_runtime_us=950000";
    let (found, verdict, change) = match (m.rt_runtime_us, m.rt_period_us) {
        (Some(-1), _) => (
            "off (sched_rt_runtime_us = -1)".into(),
            Verdict::Improve,
            RUNAWAY,
        ),
        (Some(r), Some(p)) if r >= p => {
            let found = format!("off ({r} µs of every {p} µs for FIFO threads)");
            (found, Verdict::Improve, RUNAWAY)
        }
        (Some(r), Some(p)) => {
            let found = format!("{r} µs of every {p} µs for FIFO threads");
            let short = "the set's FIFO threads may be throttled: sysctl \
                         kernel.sched_rt_runtime_us=950000";
            let verdict = if r * 10 >= p * 9 {
                Verdict::Ok
            } else {
                Verdict::Improve
            };
            (found, verdict, short)
        }
        _ => {
            let found = "unknown (no /proc/sys/kernel/sched_rt_runtime_us)".to_string();
            (
                found,
                Verdict::Improve,
                "/proc mounted, a kernel with RT scheduling",
            )
        }
    };
    row("RT throttling", found, verdict, change)
}

fn memlock(m: &MachineFacts, n: &Needs) -> CheckRow {
    let found = match m.memlock_bytes {
        None => "unlimited".to_string(),
        Some(b) => format!("{} KiB", b / 1024),
    };
    let found = if m.privileged {
        format!("{found} (root: not limited)")
    } else {
        found
    };
    let enough = m.memlock_bytes.is_none() || m.privileged;
    let verdict = match (n.lock_memory, enough) {
        (false, _) | (true, true) => Verdict::Ok,
        (true, false) => Verdict::Refused,
    };
    row(
        "memlock limit",
        found,
        verdict,
        "lock_memory locks every page of a process: LimitMEMLOCK=infinity in its unit \
         (deploy/rolland.service), or `rolland - memlock unlimited` in \
         /etc/security/limits.d/rolland.conf",
    )
}

fn fifo_priorities(m: &MachineFacts, n: &Needs) -> CheckRow {
    let allowed = if m.privileged {
        99
    } else {
        m.rtprio_limit.min(99)
    };
    let found = match allowed {
        0 => "none (RLIMIT_RTPRIO 0)".to_string(),
        a => format!("1..={a}{}", if m.privileged { " (root)" } else { "" }),
    };
    let needed = n.max_fifo_priority.map_or(0, u64::from);
    let verdict = if needed <= allowed {
        Verdict::Ok
    } else {
        Verdict::Refused
    };
    let change = format!(
        "the deployment asks for SCHED_FIFO up to {needed}: LimitRTPRIO=95 in its unit \
         (deploy/rolland.service), or `rolland - rtprio 95` in \
         /etc/security/limits.d/rolland.conf"
    );
    row("FIFO priorities allowed", found, verdict, &change)
}

fn governor(m: &MachineFacts) -> CheckRow {
    if m.governors.is_empty() {
        let found = "no cpufreq (a VM, or a fixed clock)".to_string();
        return row("CPU governor", found, Verdict::Ok, "");
    }
    let slow: Vec<String> = m
        .governors
        .iter()
        .filter(|(_, g)| g != "performance")
        .map(|(c, g)| format!("cpu{c} {g}"))
        .collect();
    let found = match slow.is_empty() {
        true => "performance on every CPU".to_string(),
        false => slow.join(", "),
    };
    let verdict = if slow.is_empty() {
        Verdict::Ok
    } else {
        Verdict::Improve
    };
    row(
        "CPU governor",
        found,
        verdict,
        "a clock that ramps up late adds latency to each cycle: cpupower frequency-set -g \
         performance (Debian: linux-cpupower), or echo performance > \
         /sys/devices/system/cpu/cpu*/cpufreq/scaling_governor",
    )
}

fn cpus(m: &MachineFacts, n: &Needs) -> CheckRow {
    let missing = outside(&n.pinned, &m.online_cpus);
    let shared = outside(&n.critical_cpus, &m.isolated_cpus);
    let found = format!(
        "online {}; isolated {}",
        cpu_list(&m.online_cpus),
        match m.isolated_cpus.is_empty() {
            true => "none".to_string(),
            false => cpu_list(&m.isolated_cpus),
        }
    );
    if !missing.is_empty() {
        let change = format!(
            "the deployment pins processes to CPU {}, which this machine has not: \
             change `cpus` in the deployment",
            cpu_list(&missing)
        );
        return row("isolated CPUs", found, Verdict::Refused, &change);
    }
    // CPU 0 takes the interrupts and the housekeeping; only the others are worth isolating.
    let worth: Vec<usize> = shared.into_iter().filter(|&c| c != 0).collect();
    let verdict = if worth.is_empty() {
        Verdict::Ok
    } else {
        Verdict::Improve
    };
    let list = cpu_list(&worth);
    let change = format!(
        "the critical processes share CPU {list} with everything else: add isolcpus={list} \
         nohz_full={list} rcu_nocbs={list} to the kernel command line"
    );
    row("isolated CPUs", found, verdict, &change)
}

/// The CPUs of `wanted` that `have` lacks.
fn outside(wanted: &BTreeSet<usize>, have: &[usize]) -> Vec<usize> {
    wanted
        .iter()
        .copied()
        .filter(|c| !have.contains(c))
        .collect()
}

/// `0-2,5` as the kernel writes CPU lists.
pub fn parse_cpu_list(text: &str) -> Vec<usize> {
    let mut cpus = Vec::new();
    for part in text.trim().split(',').filter(|p| !p.is_empty()) {
        let mut ends = part.splitn(2, '-').map(|e| e.trim().parse::<usize>());
        match (ends.next(), ends.next()) {
            (Some(Ok(a)), None) => cpus.push(a),
            (Some(Ok(a)), Some(Ok(b))) if a <= b && b < 4096 => cpus.extend(a..=b),
            _ => {}
        }
    }
    cpus
}

fn cpu_list(cpus: &[usize]) -> String {
    let parts: Vec<String> = cpus.iter().map(usize::to_string).collect();
    parts.join(",")
}

/// The rows as a table for a terminal: item, found, verdict, what to change.
pub fn table(rows: &[CheckRow]) -> String {
    let w_item = rows
        .iter()
        .map(|r| r.item.chars().count())
        .max()
        .unwrap_or(0);
    let w_found = rows
        .iter()
        .map(|r| r.found.chars().count())
        .max()
        .unwrap_or(0);
    let pad = |s: &str, w: usize| {
        let fill = w.saturating_sub(s.chars().count());
        format!("{s}{}", " ".repeat(fill))
    };
    let line = |item: &str, found: &str, verdict: &str, change: &str| {
        let (item, found) = (pad(item, w_item), pad(found, w_found));
        let l = format!("{item}  {found}  {verdict:<7}  {change}");
        format!("{}\n", l.trim_end())
    };
    let mut out = line("", "this machine", "", "what to change");
    for r in rows {
        out.push_str(&line(r.item, &r.found, r.verdict.name(), &r.change));
    }
    out
}

impl MachineFacts {
    /// This machine, as far as it lets an unprivileged process see.
    pub fn read() -> Self {
        let file = |p: &str| {
            std::fs::read_to_string(p)
                .ok()
                .map(|s| s.trim().to_string())
        };
        let number = |p: &str| file(p).and_then(|s| s.parse::<i64>().ok());
        let (kernel_release, kernel_version) = uname();
        let online_cpus = file("/sys/devices/system/cpu/online")
            .map(|s| parse_cpu_list(&s))
            .unwrap_or_default();
        let governors = online_cpus
            .iter()
            .filter_map(|c| {
                file(&format!(
                    "/sys/devices/system/cpu/cpu{c}/cpufreq/scaling_governor"
                ))
                .map(|g| (*c, g))
            })
            .collect();
        Self {
            kernel_release,
            kernel_version,
            realtime: file("/sys/kernel/realtime").as_deref() == Some("1"),
            preempt_mode: file("/sys/kernel/debug/sched/preempt"),
            cmdline: file("/proc/cmdline").unwrap_or_default(),
            rt_runtime_us: number("/proc/sys/kernel/sched_rt_runtime_us"),
            rt_period_us: number("/proc/sys/kernel/sched_rt_period_us"),
            memlock_bytes: rlimit(libc::RLIMIT_MEMLOCK),
            rtprio_limit: rlimit(libc::RLIMIT_RTPRIO).unwrap_or(99),
            // SAFETY: plain syscall without arguments.
            privileged: unsafe { libc::geteuid() } == 0,
            governors,
            isolated_cpus: file("/sys/devices/system/cpu/isolated")
                .map(|s| parse_cpu_list(&s))
                .unwrap_or_default(),
            online_cpus,
        }
    }
}

/// The soft limit (what the process may use); None: unlimited.
fn rlimit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut l = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the struct it is given.
    if unsafe { libc::getrlimit(resource, &mut l) } != 0 {
        return Some(0);
    }
    (l.rlim_cur != libc::RLIM_INFINITY).then_some(l.rlim_cur)
}

fn uname() -> (String, String) {
    // SAFETY: utsname is plain data that uname fills with NUL-terminated strings.
    let mut u: libc::utsname = unsafe { std::mem::zeroed() };
    if unsafe { libc::uname(&mut u) } != 0 {
        return (String::new(), String::new());
    }
    let text = |f: &[libc::c_char]| {
        let bytes: Vec<u8> = f
            .iter()
            .take_while(|&&c| c != 0)
            .map(|&c| c as u8)
            .collect();
        String::from_utf8_lossy(&bytes).into_owned()
    };
    (text(&u.release), text(&u.version))
}

#[cfg(test)]
mod tests;
