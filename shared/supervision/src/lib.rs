//! The supervisor's judgement as a pure state machine on a clock passed in ([`judgement`]),
//! and its configuration from a deployment ([`supervision_for`]). The supervisor process and
//! the lockstep runner both use it; it depends on the runtime only for the deployment's type.

pub mod judgement;

pub use judgement::*;
use rolland_runtime::Deployment;

/// The supervisor's judgement for `deployment`, as both the supervisor process and the
/// lockstep runner use it. Process indices follow the deployment's (sorted) process names.
pub fn supervision_for(deployment: &Deployment, now_ns: u64) -> Supervision {
    let s = &deployment.supervisor;
    let ns = |ms: f64| (ms * 1e6) as u64;
    let cfg = SupervisionConfig {
        stall_periods: s.stall_periods,
        stall_min_ns: ns(s.stall_min_ms),
        overrun_limit: s.overrun_limit,
        stall_kill_ns: ns(s.stall_kill_s * 1e3),
        backoff_ns: ns(s.restart_backoff_ms),
        backoff_max_ns: ns(s.restart_backoff_max_ms),
        restart_limit: s.restart_limit,
        startup_timeout_ns: ns(s.startup_timeout_s * 1e3),
        auto_clear_ns: deployment.deployment.auto_clear_s.map(|a| ns(a * 1e3)),
    };
    let specs = deployment
        .processes
        .iter()
        .map(|(name, p)| ProcessSpec {
            name: name.clone(),
            critical: p.critical,
            period_ns: p.period_ns(),
        })
        .collect();
    Supervision::new(cfg, specs, now_ns)
}
