//! Applying real-time settings. A setting the machine refuses is reported once and the process
//! runs on (simulation and CI have no privileges), unless the deployment is `strict`.

use crate::deployment::{Policy, RtSettings};
use rolland_messages::{RT_AFFINITY, RT_MEMLOCK, RT_POLICY, RT_TIMER_SLACK};

/// What was refused: `RT_*` bits and one line per refusal.
#[derive(Debug, Default, Clone)]
pub struct RtReport {
    pub refused: u32,
    pub messages: Vec<String>,
}

impl RtReport {
    fn refuse(&mut self, bit: u32, msg: String) {
        self.refused |= bit;
        self.messages.push(msg);
    }
}

fn errno_text() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Scheduling policy/priority, CPU affinity and timer slack of the calling thread.
pub fn apply_thread_settings(rt: &RtSettings) -> RtReport {
    let mut report = RtReport::default();
    if rt.policy == Policy::Fifo {
        use thread_priority::*;
        let result = ThreadPriority::try_from(rt.priority)
            .map_err(|e| format!("{e:?}"))
            .and_then(|prio| {
                set_thread_priority_and_policy(
                    thread_native_id(),
                    prio,
                    ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
                )
                .map_err(|e| format!("{e:?}"))
            });
        if let Err(e) = result {
            report.refuse(
                RT_POLICY,
                format!(
                    "SCHED_FIFO priority {} refused ({e}); running on with SCHED_OTHER",
                    rt.priority
                ),
            );
        }
    }
    if !rt.cpus.is_empty() {
        if let Err(e) = set_affinity(0, &rt.cpus) {
            report.refuse(
                RT_AFFINITY,
                format!(
                    "CPU affinity {:?} refused ({e}); running on any CPU",
                    rt.cpus
                ),
            );
        }
    }
    if let Some(us) = rt.timer_slack_us {
        // SAFETY: plain prctl with integer arguments.
        let r = unsafe {
            libc::prctl(
                libc::PR_SET_TIMERSLACK,
                (us * 1000) as libc::c_ulong,
                0,
                0,
                0,
            )
        };
        if r != 0 {
            report.refuse(
                RT_TIMER_SLACK,
                format!("timer slack {us} µs refused ({})", errno_text()),
            );
        }
    }
    report
}

/// Pins `pid` (0 = caller) to `cpus`.
pub fn set_affinity(pid: libc::pid_t, cpus: &[usize]) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; CPU_SET bounds-checked by the 1024 limit in validation.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            if c >= 1024 {
                return Err(format!("CPU {c} out of range"));
            }
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(pid, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(errno_text());
        }
    }
    Ok(())
}

/// `mlockall(MCL_CURRENT | MCL_FUTURE)`: call after the ports exist (DESIGN.md §7).
pub fn lock_memory(report: &mut RtReport) {
    // SAFETY: plain syscall.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        report.refuse(
            RT_MEMLOCK,
            format!("mlockall refused ({}); memory may be paged", errno_text()),
        );
    }
}

/// Applied in a freshly forked child before `exec` by the supervisor: policy and affinity are
/// inherited across `exec`, so the process starts on its CPU at its priority. Only raw
/// syscalls (async-signal-safe); failures are left for the child to report.
pub fn apply_in_child_before_exec(rt: &RtSettings) {
    // SAFETY: raw syscalls with plain data only.
    unsafe {
        if !rt.cpus.is_empty() {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            for &c in rt.cpus.iter().filter(|&&c| c < 1024) {
                libc::CPU_SET(c, &mut set);
            }
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
        if rt.policy == Policy::Fifo {
            let param = libc::sched_param {
                sched_priority: rt.priority as libc::c_int,
            };
            libc::sched_setscheduler(0, libc::SCHED_FIFO, &param);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_cpu_is_reported_not_fatal() {
        let r = apply_thread_settings(&RtSettings {
            cpus: vec![1023],
            ..Default::default()
        });
        assert_eq!(r.refused & RT_AFFINITY, RT_AFFINITY);
        assert!(r.messages[0].contains("affinity"));
    }

    #[test]
    fn default_settings_ask_for_nothing() {
        let r = apply_thread_settings(&RtSettings::default());
        assert_eq!(r.refused, 0);
    }
}
