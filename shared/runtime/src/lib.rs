//! The real-time runtime every Rolland process runs on.
//!
//! - [`deployment`]: the deployment file (`rt_config/*.toml`) and each process's section;
//! - [`rt`]: scheduling policy, priority, CPU affinity, memory locking and timer slack;
//!   [`rt_check`]: what this machine offers them (`rolland check-rt`);
//! - [`ipc`]: iceoryx2 ports under the run's own prefix and root, so two runs never meet;
//! - [`cycle`]: the cycle accounting (execution time, start jitter, overruns) and the loop that
//!   wakes on the period or on a trigger topic and publishes the heartbeat;
//! - [`process_main`]: the whole life of a process shell — configuration, ports, settings,
//!   cycle, clean shutdown on SIGTERM/SIGINT.

pub mod cache;
pub mod children;
pub mod clock;
pub mod cycle;
pub mod deployment;
#[cfg(feature = "fault-injection")]
pub mod fault;
pub mod ipc;
pub mod rt;
pub mod rt_check;
mod shell;
pub mod signals;

/// The environment through which the supervisor hands a run to its processes.
pub mod shell_env {
    pub const DEPLOYMENT: &str = "ROLLAND_DEPLOYMENT";
    pub const PROCESS: &str = "ROLLAND_PROCESS";
    pub const SCENARIO: &str = "ROLLAND_SCENARIO";
    pub const EPOCH: &str = "ROLLAND_EPOCH_NS";
}

pub use clock::monotonic_ns;
pub use cycle::{CycleInfo, CycleStats};
pub use deployment::{Deployment, DeploymentError, Policy, ProcessSection, RtSettings};
pub use ipc::{Ipc, IpcError, IpcFailure, Latest, Pub, RunIdentity};
pub use shell::{process_main, ProcessContext, ShellError};
