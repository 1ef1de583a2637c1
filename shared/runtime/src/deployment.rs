//! Deployment files: which processes run, with which period, deadline and real-time settings.
//!
//! ```toml
//! [deployment]
//! name = "sim"
//! chair = "chair.toml"        # relative to this file
//! strict = false              # true: a refused real-time setting is fatal
//! auto_clear_s = 1.0          # optional: clear a latched stop once all is healthy this long
//! fault_injection = false      # true: processes carry out `rolland fault` topic orders
//!
//! [supervisor]
//! period_ms = 10
//!
//! [processes.safety]
//! binary = "rolland-safety"
//! critical = true
//! period_ms = 20
//! deadline_ms = 10
//! triggers = ["grid/evidence", "cmd/desired"]
//! policy = "fifo"
//! priority = 80
//! cpus = [1]
//! lock_memory = true
//! ```

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a deployment file was refused (the one configuration error).
pub type DeploymentError = rolland_chair::ConfigError;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Policy {
    #[default]
    Other,
    Fifo,
}

/// Real-time settings of one process.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RtSettings {
    pub policy: Policy,
    /// 1..=99 for `fifo`; ignored for `other`.
    pub priority: u8,
    /// CPUs to pin to; empty = any.
    pub cpus: Vec<usize>,
    pub lock_memory: bool,
    pub timer_slack_us: Option<u64>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeploymentSection {
    pub name: String,
    /// Chair file, relative to the deployment file.
    pub chair: String,
    #[serde(default)]
    pub strict: bool,
    #[serde(default)]
    pub auto_clear_s: Option<f64>,
    /// Processes listen to `rolland fault`'s topic orders (drop, delay, corrupt, …). For
    /// simulation and tests; the chair's deployment leaves it off.
    #[serde(default)]
    pub fault_injection: bool,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSection {
    pub period_ms: f64,
    /// A process is stalled after this many of its periods without a heartbeat.
    #[serde(default = "default_stall_periods")]
    pub stall_periods: u32,
    /// Lower bound of the stall time, ms: on a machine without real-time guarantees (a VM
    /// whose vCPUs are descheduled for tens of ms) a short-period process would otherwise be
    /// declared stalled by the machine's hiccups. 0 on the chair's real-time PC.
    #[serde(default)]
    pub stall_min_ms: f64,
    /// Consecutive deadline overruns that count as a failure.
    #[serde(default = "default_overrun_limit")]
    pub overrun_limit: u32,
    /// A stalled process is killed and restarted after this long.
    #[serde(default = "default_stall_kill_s")]
    pub stall_kill_s: f64,
    /// First restart delay; doubled after each restart up to `restart_backoff_max_ms`.
    #[serde(default = "default_backoff_ms")]
    pub restart_backoff_ms: f64,
    #[serde(default = "default_backoff_max_ms")]
    pub restart_backoff_max_ms: f64,
    /// Restarts of a non-critical process before it is left down.
    #[serde(default = "default_restart_limit")]
    pub restart_limit: u32,
    /// A starting process silent this long (since its start or its last "starting"
    /// heartbeat) is hung and killed; one that says it is starting is left to finish.
    #[serde(default = "default_startup_s")]
    pub startup_timeout_s: f64,
    #[serde(default)]
    pub policy: Policy,
    #[serde(default)]
    pub priority: u8,
    #[serde(default)]
    pub cpus: Vec<usize>,
    #[serde(default)]
    pub lock_memory: bool,
}

fn default_stall_periods() -> u32 {
    3
}
fn default_overrun_limit() -> u32 {
    5
}
fn default_stall_kill_s() -> f64 {
    2.0
}
fn default_backoff_ms() -> f64 {
    100.0
}
fn default_backoff_max_ms() -> f64 {
    2000.0
}
fn default_restart_limit() -> u32 {
    5
}
fn default_startup_s() -> f64 {
    5.0
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProcessSection {
    /// Executable name, looked up beside the supervisor's own executable.
    pub binary: String,
    #[serde(default)]
    pub args: Vec<String>,
    /// Its failure stops the chair (drivers/sim, mapping, safety, control).
    pub critical: bool,
    pub period_ms: f64,
    pub deadline_ms: f64,
    /// Topics whose publication wakes this process at once (iceoryx2 events); the period then
    /// only bounds the time between cycles.
    #[serde(default)]
    pub triggers: Vec<String>,
    #[serde(default)]
    pub policy: Policy,
    #[serde(default)]
    pub priority: u8,
    #[serde(default)]
    pub cpus: Vec<usize>,
    #[serde(default)]
    pub lock_memory: bool,
    #[serde(default)]
    pub timer_slack_us: Option<u64>,
    /// Process-specific parameters, validated by the process's own library.
    #[serde(default)]
    pub params: toml::Table,
}

impl ProcessSection {
    pub fn rt(&self) -> RtSettings {
        RtSettings {
            policy: self.policy,
            priority: self.priority,
            cpus: self.cpus.clone(),
            lock_memory: self.lock_memory,
            timer_slack_us: self.timer_slack_us,
        }
    }
    pub fn period_ns(&self) -> u64 {
        (self.period_ms * 1e6) as u64
    }
    pub fn deadline_ns(&self) -> u64 {
        (self.deadline_ms * 1e6) as u64
    }
}

impl SupervisorSection {
    pub fn rt(&self) -> RtSettings {
        RtSettings {
            policy: self.policy,
            priority: self.priority,
            cpus: self.cpus.clone(),
            lock_memory: self.lock_memory,
            timer_slack_us: None,
        }
    }
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct DeploymentFile {
    deployment: DeploymentSection,
    supervisor: SupervisorSection,
    processes: BTreeMap<String, ProcessSection>,
}

/// A loaded, validated deployment.
#[derive(Debug, Clone, PartialEq)]
pub struct Deployment {
    pub path: PathBuf,
    pub deployment: DeploymentSection,
    pub supervisor: SupervisorSection,
    pub processes: BTreeMap<String, ProcessSection>,
    /// The chair file, resolved relative to the deployment file.
    pub chair_path: PathBuf,
}

impl Deployment {
    pub fn load(path: &Path) -> Result<Self, DeploymentError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| DeploymentError::Read {
            path: p.clone(),
            source,
        })?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Self, DeploymentError> {
        let p = path.display().to_string();
        let file: DeploymentFile = toml::from_str(text).map_err(|e| DeploymentError::Parse {
            path: p.clone(),
            message: e.to_string(),
        })?;
        let invalid = |field: String, message: &str| DeploymentError::Invalid {
            path: p.clone(),
            field,
            message: message.to_string(),
        };
        let s = &file.supervisor;
        check_supervisor(s).map_err(|(f, m)| invalid(f, &m))?;
        check_rt(&s.rt(), "supervisor").map_err(|(f, m)| invalid(f, &m))?;
        if let Some(a) = file.deployment.auto_clear_s {
            within("deployment.auto_clear_s", a, 0.0, 86_400.0, "s")
                .map_err(|(f, m)| invalid(f, &m))?;
        }
        if file.processes.is_empty() {
            return Err(invalid("processes".into(), "names no process"));
        }
        if file.processes.len() > rolland_messages::MAX_PROCESSES {
            return Err(invalid(
                "processes".into(),
                &format!("at most {} processes", rolland_messages::MAX_PROCESSES),
            ));
        }
        for (name, proc_) in &file.processes {
            let f = |x: &str| format!("processes.{name}.{x}");
            if name.is_empty()
                || name.len() > rolland_messages::NAME_LEN
                || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                return Err(invalid(
                    format!("processes.{name}"),
                    "process names are 1–24 characters of [A-Za-z0-9_]",
                ));
            }
            if proc_.binary.is_empty() || proc_.binary.contains('/') {
                return Err(invalid(f("binary"), "must be a bare executable name"));
            }
            check_timing(proc_, &f).map_err(|(f, m)| invalid(f, &m))?;
            for t in &proc_.triggers {
                // Whether the process reads it is checked against its declaration.
                if !rolland_messages::topics::NAMES.contains(&t.as_str()) {
                    return Err(invalid(f("triggers"), &format!("unknown topic `{t}`")));
                }
            }
            check_rt(&proc_.rt(), &format!("processes.{name}")).map_err(|(f, m)| invalid(f, &m))?;
        }
        let chair = path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&file.deployment.chair);
        Ok(Self {
            path: path.to_path_buf(),
            deployment: file.deployment,
            supervisor: file.supervisor,
            processes: file.processes,
            chair_path: chair,
        })
    }

    /// Whether a process drives a device (its parameters name one): the chair itself, or
    /// its drivers on emulated devices.
    pub fn drives_devices(&self) -> bool {
        self.processes
            .values()
            .any(|p| p.params.contains_key("device"))
    }

    /// Negative-control switches may be set: a build with the fault hooks, a deployment
    /// that asks for them (`fault_injection = true`) and drives no device.
    pub fn allows_test_switches(&self) -> bool {
        cfg!(feature = "fault-injection")
            && self.deployment.fault_injection
            && !self.drives_devices()
    }

    /// From a scan to the wheels at the slowest, ms: the slower scanner's period, the
    /// safety process's period and the base's (`base`, else `sim`).
    pub fn chain_ms(&self, chair: &rolland_chair::ChairConfig) -> f64 {
        let s = &chair.scanners;
        let scan_ms = 1000.0 / s.front.rate_hz.min(s.rear.rate_hz);
        let period = |binary: &str| self.running(binary).map(|p| p.period_ms);
        let safety = period("rolland-safety").unwrap_or(0.0);
        let base = period("rolland-base")
            .or(period("rolland-sim"))
            .unwrap_or(0.0);
        scan_ms + safety + base
    }

    /// How long the drives may run the last target after its command was checked, once the
    /// PC falls silent, ms: the safety period, two base periods and the drives' wait for the
    /// PC's heartbeat (the base driver's `pc_heartbeat_timeout_ms`); 0 without a base driver.
    pub fn drive_hold_ms(&self) -> f64 {
        let Some(base) = self.running("rolland-base") else {
            return 0.0;
        };
        let wait_ms = base
            .params
            .get("pc_heartbeat_timeout_ms")
            .and_then(toml::Value::as_integer)
            .map_or(f64::from(rolland_chair::DRIVES_PC_TIMEOUT_MS), |ms| {
                ms as f64
            });
        let safety_ms = self.running("rolland-safety").map_or(0.0, |p| p.period_ms);
        safety_ms + 2.0 * base.period_ms + wait_ms
    }

    /// The section that runs `binary`, if any.
    fn running(&self, binary: &str) -> Option<&ProcessSection> {
        self.processes.values().find(|p| p.binary == binary)
    }

    pub fn process(&self, name: &str) -> Result<&ProcessSection, DeploymentError> {
        self.processes
            .get(name)
            .ok_or_else(|| DeploymentError::Invalid {
                path: self.path.display().to_string(),
                field: format!("processes.{name}"),
                message: "no such section".into(),
            })
    }
}

/// A field and what is wrong with it.
type FieldError = (String, String);

/// `v` is a finite number within `lo..=hi` (in `unit`), or the field is named.
fn within(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), FieldError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err((
            field.into(),
            format!("must be within {lo}..={hi} {unit} (is {v})"),
        ))
    }
}

fn within_count(field: &str, v: u32, lo: u32, hi: u32) -> Result<(), FieldError> {
    within(field, v as f64, lo as f64, hi as f64, "")
}

/// Every number of `[supervisor]` within what a real supervisor can work with: a period of
/// 1e-7 ms would pass "positive" and divide by zero later.
fn check_supervisor(s: &SupervisorSection) -> Result<(), FieldError> {
    within("supervisor.period_ms", s.period_ms, 1.0, 1000.0, "ms")?;
    within("supervisor.stall_kill_s", s.stall_kill_s, 0.01, 600.0, "s")?;
    within(
        "supervisor.stall_min_ms",
        s.stall_min_ms,
        0.0,
        60_000.0,
        "ms",
    )?;
    within(
        "supervisor.startup_timeout_s",
        s.startup_timeout_s,
        0.1,
        3600.0,
        "s",
    )?;
    let backoff = s.restart_backoff_ms;
    within(
        "supervisor.restart_backoff_ms",
        backoff,
        1.0,
        600_000.0,
        "ms",
    )?;
    within(
        "supervisor.restart_backoff_max_ms",
        s.restart_backoff_max_ms,
        backoff,
        3_600_000.0,
        "ms (at least restart_backoff_ms)",
    )?;
    within_count("supervisor.stall_periods", s.stall_periods, 1, 1000)?;
    within_count("supervisor.overrun_limit", s.overrun_limit, 1, 1_000_000)?;
    within_count("supervisor.restart_limit", s.restart_limit, 0, 10_000)
}

/// A process's period and deadline: the lockstep runner's tick is 1 ms, the base's cycle
/// 0.5 ms at the fastest; a deadline is at most the period.
fn check_timing(p: &ProcessSection, f: &dyn Fn(&str) -> String) -> Result<(), FieldError> {
    within(&f("period_ms"), p.period_ms, 0.5, 60_000.0, "ms")?;
    within(
        &f("deadline_ms"),
        p.deadline_ms,
        0.01,
        p.period_ms,
        "ms (at most period_ms)",
    )?;
    if let Some(slack) = p.timer_slack_us {
        within(&f("timer_slack_us"), slack as f64, 0.0, 1e6, "µs")?;
    }
    Ok(())
}

fn check_rt(rt: &RtSettings, prefix: &str) -> Result<(), FieldError> {
    if rt.policy == Policy::Fifo && !(1..=99).contains(&rt.priority) {
        return Err((
            format!("{prefix}.priority"),
            "fifo needs a priority in 1..=99".into(),
        ));
    }
    if rt.cpus.iter().any(|&c| c >= 1024) {
        return Err((
            format!("{prefix}.cpus"),
            "CPU numbers must be below 1024".into(),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[deployment]
name = "t"
chair = "chair.toml"
[supervisor]
period_ms = 10
[processes.safety]
binary = "rolland-safety"
critical = true
period_ms = 20
deadline_ms = 10
triggers = ["grid/evidence"]
policy = "fifo"
priority = 80
"#;

    #[test]
    fn parses_a_deployment_and_resolves_the_chair_beside_it() {
        let d = Deployment::parse(GOOD, Path::new("/x/rt_config/t.toml")).unwrap();
        assert_eq!(d.chair_path, Path::new("/x/rt_config/chair.toml"));
        let s = d.process("safety").unwrap();
        assert_eq!(s.rt().policy, Policy::Fifo);
        assert_eq!(s.period_ns(), 20_000_000);
        assert_eq!(d.supervisor.stall_periods, 3);
    }

    #[test]
    fn errors_name_file_and_field() {
        let e = Deployment::parse(
            &GOOD.replace("priority = 80", "priority = 0"),
            Path::new("d.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("d.toml") && e.contains("processes.safety.priority"),
            "{e}"
        );
        let e = Deployment::parse(
            &GOOD.replace("period_ms = 20", "period_ms = -2"),
            Path::new("d.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("processes.safety.period_ms"), "{e}");
        let e = Deployment::parse(&GOOD.replace("critical", "critcal"), Path::new("d.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("d.toml") && e.contains("critcal") && e.contains("line"),
            "{e}"
        );
        let e = Deployment::parse(
            &GOOD.replace("grid/evidence", "grid/evidense"),
            Path::new("d.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("triggers") && e.contains("grid/evidense"), "{e}");
        let e = Deployment::parse(GOOD, Path::new("d.toml"))
            .unwrap()
            .process("nope")
            .unwrap_err()
            .to_string();
        assert!(e.contains("processes.nope"), "{e}");
    }

    /// The drives' hold counts the safety period, two base periods and the base's wait for
    /// the PC's heartbeat, as set or by default; a deployment without a base driver has none.
    #[test]
    fn the_drives_hold_is_read_from_the_base_drivers_section() {
        let d = Deployment::parse(GOOD, Path::new("d.toml")).unwrap();
        assert_eq!(d.drive_hold_ms(), 0.0);
        let base = "\n[processes.base]\nbinary = \"rolland-base\"\ncritical = true\n\
                    period_ms = 10\ndeadline_ms = 8\n";
        let d = Deployment::parse(&format!("{GOOD}{base}"), Path::new("d.toml")).unwrap();
        let wait = f64::from(rolland_chair::DRIVES_PC_TIMEOUT_MS);
        assert_eq!(d.drive_hold_ms(), 20.0 + 20.0 + wait);
        let set = format!("{GOOD}{base}[processes.base.params]\npc_heartbeat_timeout_ms = 150\n");
        let d = Deployment::parse(&set, Path::new("d.toml")).unwrap();
        assert_eq!(d.drive_hold_ms(), 190.0);
    }
}
