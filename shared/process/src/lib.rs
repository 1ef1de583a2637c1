//! One declaration per process: its parameters, what it prepares once, the topics it reads and
//! writes, and its cycle — written once, against any [`Bus`].
//!
//! The process's binary runs the declaration on iceoryx2 (`rolland-shell`), the lockstep runner
//! on an in-memory bus on simulated time, `rolland run` checks a deployment's parameters with
//! it, and a [`Census`] bus reads from the very code that opens the ports which topics the
//! process reads and writes. Adding a process is one step module, one `impl Process` and one
//! line in `rolland_run::declarations`.

pub mod params;

use params::parse_params;
use rolland_chair::ChairConfig;
use rolland_messages::{Bus, Census, PortError};
use rolland_world::scenario::Scenario;
use rolland_world::OccupancyMap;
use serde::de::DeserializeOwned;
use std::any::Any;
use std::marker::PhantomData;

/// What a process is set up with: the same values in the real-time shell and in lockstep.
#[derive(Clone, Copy)]
pub struct Setting<'a> {
    /// The process's section name in the deployment (`processes.<name>`).
    pub name: &'a str,
    pub chair: &'a ChairConfig,
    /// The run's t = 0 (CLOCK_MONOTONIC ns, or the lockstep clock's).
    pub epoch_ns: u64,
    /// The time of this set-up (a restarted process resumes from it).
    pub now_ns: u64,
    /// The run's scenario, given to processes that declare [`Needs::scenario`].
    pub scenario: Option<&'a Scenario>,
    /// The scenario's world, given to processes that declare [`Needs::world`].
    pub world: Option<&'a OccupancyMap>,
    /// A process of a live set, in an OS process of its own: false in the lockstep runner,
    /// a replay and a tool's check, where nothing may listen on ports or touch devices.
    pub live: bool,
    /// The live run's own folder (its emulated devices are in `devices/`); `None` elsewhere.
    pub run_dir: Option<&'a std::path::Path>,
    /// What the deployment around the process is: its parameters are judged against it.
    pub deployment: DeploymentFacts,
}

/// The facts of a deployment that a process's parameters are judged against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeploymentFacts {
    /// Negative-control switches (a safety check turned off or weakened) may be set: a
    /// build with the `fault-injection` feature, a deployment with `fault_injection = true`
    /// that drives no device. Never on the chair.
    pub test_switches: bool,
    /// From a scan to the wheels at the slowest, ms: a scanner's period, the safety
    /// process's and the base's (the simulator's or the driver's).
    pub chain_ms: f64,
    /// The base brakes on its own at most this long after the last `cmd/safe` was checked
    /// (the chair file's `base.cmd_timeout_ms`): the last command runs at most so long.
    pub cmd_timeout_ms: f64,
    /// The drives run the last target they were sent at most this long after its command was
    /// checked, once the PC falls silent (the safety period, two base periods and the drives'
    /// wait for the PC's heartbeat, the base's `pc_heartbeat_timeout_ms`); 0 with no drives.
    pub drive_hold_ms: f64,
}

impl Default for DeploymentFacts {
    /// The strict facts: no test switch, the default chain (25 Hz scans, safety every 20 ms,
    /// the base every 10 ms), the default base timeout and drives' wait.
    fn default() -> Self {
        Self {
            test_switches: false,
            chain_ms: 70.0,
            cmd_timeout_ms: 100.0,
            drive_hold_ms: 90.0,
        }
    }
}

impl<'a> Setting<'a> {
    pub fn scenario(&self) -> Result<&'a Scenario, SetupError> {
        self.scenario.ok_or(SetupError::NoScenario)
    }
    pub fn world(&self) -> Result<&'a OccupancyMap, SetupError> {
        self.world.ok_or(SetupError::NoWorld)
    }
}

/// The parameters of a process that has none: its params table must be empty.
#[derive(Debug, Clone, Copy, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}

/// What a process's set-up needs besides its parameters and the chair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Needs {
    pub scenario: bool,
    pub world: bool,
}

/// Why a process could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A parameter is malformed or out of range; the text names `processes.P.params.X`.
    #[error("{0}")]
    Params(String),
    #[error("no scenario (ROLLAND_SCENARIO)")]
    NoScenario,
    #[error("no world (the scenario's map)")]
    NoWorld,
    /// A port could not be opened.
    #[error(transparent)]
    Port(#[from] PortError),
    /// A trigger names a topic the process does not read.
    #[error(
        "processes.{process}.triggers: `{topic}` is not a topic {binary} reads (it reads {reads})"
    )]
    Trigger {
        process: String,
        binary: &'static str,
        topic: String,
        reads: String,
    },
    /// The one-off preparation (the safety layer's table) failed.
    #[error("{0}")]
    Prepare(String),
}

/// Why one cycle did not do all it should; never fatal: the loop goes on and counts it.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// Reading or writing a topic failed.
    #[error(transparent)]
    Port(#[from] PortError),
    /// An input was refused (named in the text); the rest of the cycle was done.
    #[error("{0}")]
    Refused(String),
}

/// What [`Process::prepare`] made: the value, the bytes to keep (when made anew) and why kept
/// bytes that were offered were not used.
pub type Prepared<T> = (T, Option<Vec<u8>>, Option<String>);

/// A process of the set, declared once.
pub trait Process: Sized + 'static {
    /// The executable that runs it, named as `binary` in deployment sections.
    const BINARY: &'static str;
    /// What its set-up needs besides its parameters.
    const NEEDS: Needs = Needs {
        scenario: false,
        world: false,
    };
    /// What the resource is, for the log ("virtual sensors").
    const RESOURCE: &'static str = "resource";
    /// `[processes.<name>.params]`; unknown fields are refused.
    type Params: DeserializeOwned + Default + Sync;
    /// Made once before the first cycle (may take long and be kept between runs), shared by
    /// every restart of the process.
    type Resource: Clone + Default + Send + 'static;
    /// Its open ports on bus `B`.
    type Ports<B: Bus>;

    /// Checks what parsing cannot (ranges, derived settings), naming `processes.P.params.X`.
    fn check(params: &Self::Params, setting: &Setting) -> Result<(), SetupError> {
        let _ = (params, setting);
        Ok(())
    }
    /// The name under which the resource may be kept between runs (`None`: not kept).
    fn resource_file(params: &Self::Params, setting: &Setting) -> Option<String> {
        let _ = (params, setting);
        None
    }
    /// Makes the resource, from `kept` bytes if they are sound.
    fn prepare(
        params: &Self::Params,
        setting: &Setting,
        kept: Option<Vec<u8>>,
    ) -> Result<Prepared<Self::Resource>, SetupError> {
        let _ = (params, setting, kept);
        Ok((Self::Resource::default(), None, None))
    }
    /// Opens the ports: the one place that says what the process reads and writes.
    fn open<B: Bus>(bus: &mut B) -> Result<Self::Ports<B>, PortError>;
    /// The state before the first cycle.
    fn set_up(
        params: &Self::Params,
        setting: &Setting,
        resource: Self::Resource,
    ) -> Result<Self, SetupError>;
    /// One cycle at `now_ns`: reads the inputs, steps, writes the outputs.
    fn cycle<B: Bus>(&mut self, now_ns: u64, ports: &mut Self::Ports<B>) -> Result<(), StepError>;

    /// The parameters of a section, parsed and checked.
    fn params(table: &toml::Table, setting: &Setting) -> Result<Self::Params, SetupError> {
        let params = parse_params(table, setting.name).map_err(SetupError::Params)?;
        Self::check(&params, setting)?;
        Ok(params)
    }
}

/// The topics a process reads and writes, from its own [`Process::open`].
pub fn census<P: Process>() -> Census {
    let mut census = Census::default();
    // The census bus cannot fail.
    let _ = P::open(&mut census);
    census
}

/// Checks a deployment's section of a declared process: its parameters, and that every
/// trigger is a topic the process reads (a trigger on anything else would never wake it for
/// a reason).
pub fn check_section<B: Bus>(
    declared: &dyn Declared<B>,
    params: &toml::Table,
    triggers: &[String],
    setting: &Setting,
) -> Result<(), SetupError> {
    declared.check(params, setting)?;
    let reads = declared.census().reads;
    match triggers.iter().find(|t| !reads.contains(&t.as_str())) {
        None => Ok(()),
        Some(topic) => Err(SetupError::Trigger {
            process: setting.name.to_string(),
            binary: declared.binary(),
            topic: topic.clone(),
            reads: reads.join(", "),
        }),
    }
}

/// A process and its open ports, as a runner holds it.
pub trait Running {
    fn cycle(&mut self, now_ns: u64) -> Result<(), StepError>;
}

struct Launched<P: Process, B: Bus> {
    state: P,
    ports: P::Ports<B>,
}

impl<P: Process, B: Bus> Running for Launched<P, B> {
    fn cycle(&mut self, now_ns: u64) -> Result<(), StepError> {
        self.state.cycle(now_ns, &mut self.ports)
    }
}

/// A declaration with its types erased, so that runners hold a list of them.
pub trait Declared<B: Bus> {
    fn binary(&self) -> &'static str;
    fn needs(&self) -> Needs;
    fn census(&self) -> Census;
    /// Parses and checks a section's parameters.
    fn check(&self, table: &toml::Table, setting: &Setting) -> Result<(), SetupError>;
    fn resource_file(
        &self,
        table: &toml::Table,
        setting: &Setting,
    ) -> Result<Option<String>, SetupError>;
    fn prepare(
        &self,
        table: &toml::Table,
        setting: &Setting,
        kept: Option<Vec<u8>>,
    ) -> Result<Prepared<Box<dyn Any + Send>>, SetupError>;
    /// Sets the process up with its prepared resource (from [`Declared::prepare`]) and opens
    /// its ports on `bus`.
    fn launch(
        &self,
        table: &toml::Table,
        setting: &Setting,
        resource: &(dyn Any + Send),
        bus: &mut B,
    ) -> Result<Box<dyn Running>, SetupError>;
}

/// The declaration of `P`, as a [`Declared`].
pub struct Declaration<P>(PhantomData<fn() -> P>);

impl<P> Declaration<P> {
    pub const fn new() -> Self {
        Self(PhantomData)
    }
}

impl<P> Default for Declaration<P> {
    fn default() -> Self {
        Self::new()
    }
}

impl<P: Process, B: Bus + 'static> Declared<B> for Declaration<P>
where
    P::Ports<B>: 'static,
{
    fn binary(&self) -> &'static str {
        P::BINARY
    }
    fn needs(&self) -> Needs {
        P::NEEDS
    }
    fn census(&self) -> Census {
        census::<P>()
    }
    fn check(&self, table: &toml::Table, setting: &Setting) -> Result<(), SetupError> {
        P::params(table, setting).map(|_| ())
    }
    fn resource_file(
        &self,
        table: &toml::Table,
        setting: &Setting,
    ) -> Result<Option<String>, SetupError> {
        Ok(P::resource_file(&P::params(table, setting)?, setting))
    }
    fn prepare(
        &self,
        table: &toml::Table,
        setting: &Setting,
        kept: Option<Vec<u8>>,
    ) -> Result<Prepared<Box<dyn Any + Send>>, SetupError> {
        let (value, store, rejected) = P::prepare(&P::params(table, setting)?, setting, kept)?;
        Ok((Box::new(value), store, rejected))
    }
    fn launch(
        &self,
        table: &toml::Table,
        setting: &Setting,
        resource: &(dyn Any + Send),
        bus: &mut B,
    ) -> Result<Box<dyn Running>, SetupError> {
        let params = P::params(table, setting)?;
        let resource = resource
            .downcast_ref::<P::Resource>()
            .cloned()
            .ok_or_else(|| {
                SetupError::Prepare(format!("{}: resource of another type", P::BINARY))
            })?;
        let state = P::set_up(&params, setting, resource)?;
        let ports = P::open(bus)?;
        Ok(Box::new(Launched::<P, B> { state, ports }))
    }
}

/// Age of a stamped input at `now`, in ns (0 for stamps from the future).
pub fn age_ns(now_ns: u64, stamp_ns: u64) -> u64 {
    now_ns.saturating_sub(stamp_ns)
}

/// Seconds to nanoseconds.
pub fn ns(s: f64) -> u64 {
    (s * 1e9).max(0.0) as u64
}
