//! iceoryx2 ports for Rolland messages.
//!
//! Every run of a deployment gets its own [`RunIdentity`]: an iceoryx2 file prefix (shared
//! memory in `/dev/shm`) and root directory (node and service files), so two runs or parallel
//! tests on one machine never see each other. Every topic is a publish-subscribe service plus
//! an event service of the same name; publishing notifies the event so that processes that
//! name the topic as a trigger wake at once.

#[cfg(feature = "fault-injection")]
use crate::fault::{Decision, FaultBook};
/// Without fault injection a publisher has nothing to decide.
#[cfg(not(feature = "fault-injection"))]
type Decision = ();
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
#[cfg(feature = "fault-injection")]
use rolland_messages::{copy_payload, topics, FaultOrder};
use rolland_messages::{Bus, Message, PortError, PortFailure, Reader, Topic, Writer};
use std::cell::RefCell;
#[cfg(feature = "fault-injection")]
use std::collections::VecDeque;
use std::path::PathBuf;
use std::rc::Rc;
#[cfg(feature = "fault-injection")]
use std::rc::Weak;

/// A failed iceoryx2 operation: what kind of failure, on what, and iceoryx2's own words.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {what}: {detail}")]
pub struct IpcError {
    pub failure: IpcFailure,
    pub what: String,
    pub detail: String,
}

/// The kinds of [`IpcError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IpcFailure {
    /// The run's configuration or node could not be set up, or its nodes not listed.
    Setup,
    /// A port operation (open, loan, send, receive, notify) failed.
    Port(PortFailure),
}

fn err(failure: IpcFailure, what: impl Into<String>, detail: impl core::fmt::Debug) -> IpcError {
    IpcError {
        failure,
        what: what.into(),
        detail: format!("{detail:?}"),
    }
}

const SETUP: IpcFailure = IpcFailure::Setup;
const OPEN: IpcFailure = IpcFailure::Port(PortFailure::Open);
const LOAN: IpcFailure = IpcFailure::Port(PortFailure::Loan);
const SEND: IpcFailure = IpcFailure::Port(PortFailure::Send);
const NOTIFY: IpcFailure = IpcFailure::Port(PortFailure::Notify);
const RECEIVE: IpcFailure = IpcFailure::Port(PortFailure::Receive);

/// Samples a subscriber may hold at once: the newest kept one plus incoming ones.
const MAX_BORROWED: usize = 4;
/// Queue per subscriber; older samples are overwritten (safe overflow), newest kept.
const BUFFER: usize = 16;
/// Payloads above this many bytes (the grids, the EEG window) allow fewer readers.
const LARGE_PAYLOAD: usize = 16 * 1024;

/// The environment variables through which a run reaches its processes.
pub const ENV_PREFIX: &str = "ROLLAND_IPC_PREFIX";
pub const ENV_ROOT: &str = "ROLLAND_IPC_ROOT";

/// Where one run's shared memory and management files live.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunIdentity {
    /// iceoryx2 file prefix, e.g. `rl4242x1a2b_`.
    pub prefix: String,
    /// iceoryx2 root directory, e.g. `/tmp/rolland/rl4242x1a2b/`.
    pub root: PathBuf,
}

impl RunIdentity {
    /// A fresh identity, unique on this machine (pid and clock).
    pub fn unique() -> Self {
        let id = format!("rl{}x{:x}", std::process::id(), crate::monotonic_ns());
        Self::named(&id)
    }

    /// A fixed identity: `rolland clear` and tools attach to a running deployment by its id.
    pub fn named(id: &str) -> Self {
        Self {
            prefix: format!("{id}_"),
            root: std::env::temp_dir().join("rolland").join(id),
        }
    }

    /// The id that [`RunIdentity::named`] takes.
    pub fn id(&self) -> &str {
        self.prefix.trim_end_matches('_')
    }

    /// From `ROLLAND_IPC_PREFIX`/`ROLLAND_IPC_ROOT`, or the id `rolland` when unset (a process
    /// started by hand joins the default run).
    pub fn from_env() -> Self {
        match (std::env::var(ENV_PREFIX), std::env::var(ENV_ROOT)) {
            (Ok(prefix), Ok(root)) => Self {
                prefix,
                root: PathBuf::from(root),
            },
            _ => Self::named("rolland"),
        }
    }

    pub fn export(&self, cmd: &mut std::process::Command) {
        cmd.env(ENV_PREFIX, &self.prefix).env(ENV_ROOT, &self.root);
    }

    pub fn iceoryx_config(&self) -> Result<Config, IpcError> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.prefix.as_bytes())
            .map_err(|e| err(SETUP, format!("prefix `{}`", self.prefix), e))?;
        let mut root = self.root.display().to_string();
        if !root.ends_with('/') {
            root.push('/');
        }
        config.global.set_root_path(
            &Path::new(root.as_bytes()).map_err(|e| err(SETUP, format!("root `{root}`"), e))?,
        );
        Ok(config)
    }
}

/// One process's iceoryx2 node.
pub struct Ipc {
    node: Node<ipc::Service>,
    config: Config,
    pub run: RunIdentity,
    #[cfg(feature = "fault-injection")]
    faults: Option<Rc<FaultHooks>>,
}

/// A process's fault-injection hooks: the orders it listens to and the publishers that may
/// hold delayed messages.
#[cfg(feature = "fault-injection")]
struct FaultHooks {
    book: RefCell<FaultBook>,
    orders: RefCell<Latest<FaultOrder>>,
    publishers: RefCell<Vec<Weak<RefCell<dyn Release>>>>,
}

/// A publisher's delayed messages, released by the process's cycle loop when they are due.
#[cfg(feature = "fault-injection")]
trait Release {
    /// Sends what is due at `now_ns`; the time the next held message is due.
    fn release_due(&mut self, now_ns: u64) -> Result<Option<u64>, IpcError>;
}

impl Ipc {
    pub fn open(run: &RunIdentity, node_name: &str) -> Result<Self, IpcError> {
        // iceoryx2's own warnings (e.g. about a peer that died) are noise in the chair's log;
        // IOX2_LOG_LEVEL still overrides.
        set_log_level_from_env_or(LogLevel::Error);
        let config = run.iceoryx_config()?;
        let name = NodeName::new(node_name)
            .map_err(|e| err(SETUP, format!("node name `{node_name}`"), e))?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            // Signals are handled by the runtime (signals.rs), not by iceoryx2.
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| err(SETUP, "create node", e))?;
        Ok(Self {
            node,
            config,
            run: run.clone(),
            #[cfg(feature = "fault-injection")]
            faults: None,
        })
    }

    /// Listens to `fault/inject` for orders to `process`; publishers created after this carry
    /// them out. Only for deployments with `fault_injection = true`.
    #[cfg(feature = "fault-injection")]
    pub fn enable_fault_injection(&mut self, process: &str) -> Result<(), IpcError> {
        let orders = self.subscriber(topics::FAULT_INJECT)?;
        self.faults = Some(Rc::new(FaultHooks {
            book: RefCell::new(FaultBook::new(process)),
            orders: RefCell::new(orders),
            publishers: RefCell::new(Vec::new()),
        }));
        Ok(())
    }

    /// A build without the `fault-injection` feature (the chair's) refuses a deployment that
    /// asks for it, rather than run without what it asked for.
    #[cfg(not(feature = "fault-injection"))]
    pub fn enable_fault_injection(&mut self, process: &str) -> Result<(), IpcError> {
        let why = "built without the `fault-injection` feature; set `fault_injection = false`";
        Err(err(SETUP, format!("fault injection for `{process}`"), why))
    }

    /// Without the `fault-injection` feature there is never anything held back.
    #[cfg(not(feature = "fault-injection"))]
    pub fn fault_tick(&self, _now_ns: u64) -> Result<Option<u64>, IpcError> {
        Ok(None)
    }

    /// Takes new fault orders and sends the delayed messages that are due. Returns when the
    /// next held message is due (the cycle loop wakes for it), `None` if none is held.
    #[cfg(feature = "fault-injection")]
    pub fn fault_tick(&self, now_ns: u64) -> Result<Option<u64>, IpcError> {
        let Some(h) = &self.faults else {
            return Ok(None);
        };
        {
            let mut book = h.book.borrow_mut();
            h.orders.borrow_mut().drain(|o| book.on_order(o))?;
            book.expire(now_ns);
        }
        let mut next: Option<u64> = None;
        let mut publishers = h.publishers.borrow_mut();
        publishers.retain(|w| w.strong_count() > 0);
        for p in publishers.iter().filter_map(Weak::upgrade) {
            if let Some(due) = p.borrow_mut().release_due(now_ns)? {
                next = Some(next.map_or(due, |n| n.min(due)));
            }
        }
        Ok(next)
    }

    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    fn service_name(name: &str) -> Result<ServiceName, IpcError> {
        ServiceName::new(name).map_err(|e| err(OPEN, format!("service name `{name}`"), e))
    }

    fn pubsub<T: Message>(
        &self,
        name: &str,
    ) -> Result<
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>,
        IpcError,
    > {
        // Every side opens with the same settings, so whoever comes first creates the service.
        // Every process and tool reads the small topics (fault/inject: all of them); a large
        // one's shared memory grows with its readers (a grid's: 1.8 MB each), and few read it.
        let max_subscribers = match core::mem::size_of::<T>() {
            n if n > LARGE_PAYLOAD => 12,
            _ => 24,
        };
        self.node
            .service_builder(&Self::service_name(name)?)
            .publish_subscribe::<T>()
            .max_publishers(4)
            .max_subscribers(max_subscribers)
            .history_size(1)
            .subscriber_max_buffer_size(BUFFER)
            .subscriber_max_borrowed_samples(MAX_BORROWED)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| err(OPEN, format!("open service `{name}`"), e))
    }

    fn event(
        &self,
        name: &str,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, IpcError> {
        self.node
            .service_builder(&Self::service_name(name)?)
            .event()
            .max_notifiers(4)
            .max_listeners(8)
            .open_or_create()
            .map_err(|e| err(OPEN, format!("open event `{name}`"), e))
    }

    pub fn publisher<T: Message>(&self, topic: Topic<T>) -> Result<Pub<T>, IpcError> {
        self.publisher_named(topic.name)
    }

    pub fn publisher_named<T: Message>(&self, name: &str) -> Result<Pub<T>, IpcError> {
        let publisher = self
            .pubsub::<T>(name)?
            .publisher_builder()
            .create()
            .map_err(|e| err(OPEN, format!("publisher `{name}`"), e))?;
        let notifier = self
            .event(name)?
            .notifier_builder()
            .create()
            .map_err(|e| err(OPEN, format!("notifier `{name}`"), e))?;
        let core = Rc::new(RefCell::new(PubCore {
            publisher,
            notifier,
            seq: 0,
            name: name.to_string(),
            #[cfg(feature = "fault-injection")]
            held: VecDeque::new(),
            #[cfg(feature = "fault-injection")]
            frozen: None,
            #[cfg(feature = "fault-injection")]
            stalled: None,
        }));
        #[cfg(feature = "fault-injection")]
        if let Some(h) = &self.faults {
            let weak: Weak<RefCell<dyn Release>> = Rc::downgrade(&core) as _;
            h.publishers.borrow_mut().push(weak);
        }
        Ok(Pub {
            core,
            #[cfg(feature = "fault-injection")]
            hooks: self.faults.clone(),
        })
    }

    pub fn subscriber<T: Message>(&self, topic: Topic<T>) -> Result<Latest<T>, IpcError> {
        self.subscriber_named(topic.name)
    }

    pub fn subscriber_named<T: Message>(&self, name: &str) -> Result<Latest<T>, IpcError> {
        let subscriber = self
            .pubsub::<T>(name)?
            .subscriber_builder()
            .create()
            .map_err(|e| err(OPEN, format!("subscriber `{name}`"), e))?;
        Ok(Latest {
            subscriber,
            newest: None,
            received: 0,
            name: name.to_string(),
        })
    }

    /// A listener on a topic's event service (for trigger wake-ups).
    pub fn listener(&self, name: &str) -> Result<Listener<ipc::Service>, IpcError> {
        self.event(name)?
            .listener_builder()
            .create()
            .map_err(|e| err(OPEN, format!("listener `{name}`"), e))
    }

    /// Removes the resources of dead nodes of this run (e.g. a process killed with SIGKILL).
    /// The processes must have been reaped first, or iceoryx2 still sees them as alive.
    pub fn cleanup_dead_nodes(&self) -> (usize, usize) {
        let s = self.node.try_cleanup_dead_nodes();
        (s.cleanups as usize, s.failed_cleanups as usize)
    }

    /// Names of the nodes of this run that are alive, dead, or inaccessible.
    pub fn list_nodes(&self) -> Result<NodeCensus, IpcError> {
        list_nodes(&self.config)
    }
}

/// How many nodes a run has in each state.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct NodeCensus {
    pub alive: Vec<String>,
    pub dead: usize,
    pub other: usize,
}

fn list_nodes(config: &Config) -> Result<NodeCensus, IpcError> {
    let mut census = NodeCensus::default();
    Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(view) => census.alive.push(
                view.details()
                    .as_ref()
                    .map(|d| d.name().to_string())
                    .unwrap_or_else(|| "?".to_string()),
            ),
            NodeState::Dead(_) => census.dead += 1,
            _ => census.other += 1,
        }
        CallbackProgression::Continue
    })
    .map_err(|e| err(SETUP, "list nodes", e))?;
    Ok(census)
}

/// Cleans up what a finished run left: dead nodes through the API, then the run's root
/// directory once no node of it is left. Returns the census found before cleaning.
pub fn cleanup_run(run: &RunIdentity) -> Result<NodeCensus, IpcError> {
    let config = run.iceoryx_config()?;
    if !run.root.exists() {
        return Ok(NodeCensus::default());
    }
    let census = list_nodes(&config)?;
    Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    })
    .map_err(|e| err(SETUP, "list nodes", e))?;
    let after = list_nodes(&config)?;
    if after.alive.is_empty() && after.dead == 0 {
        // SAFETY: no node of this run is left, so nobody uses its global management segment
        // (the one file iceoryx2 keeps per prefix); the run's prefix is ours alone.
        let _ = unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&config) };
        let _ = std::fs::remove_dir_all(&run.root);
    }
    Ok(census)
}

/// Shared-memory files of a run still in `/dev/shm` (for tests: none may be left).
pub fn leftover_shm_files(run: &RunIdentity) -> Vec<String> {
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&run.prefix))
                .collect()
        })
        .unwrap_or_default()
}

/// A publisher that writes samples in place and wakes the topic's listeners.
pub struct Pub<T: Message> {
    core: Rc<RefCell<PubCore<T>>>,
    #[cfg(feature = "fault-injection")]
    hooks: Option<Rc<FaultHooks>>,
}

struct PubCore<T: Message> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    seq: u64,
    name: String,
    /// Messages a delay fault holds back, with the time each is due.
    #[cfg(feature = "fault-injection")]
    held: VecDeque<(u64, Box<T>)>,
    /// The payload a frozen-data fault keeps sending.
    #[cfg(feature = "fault-injection")]
    frozen: Option<Box<T>>,
    /// The stamps a stalled-clock fault keeps sending.
    #[cfg(feature = "fault-injection")]
    stalled: Option<(u64, u64)>,
}

impl<T: Message> Pub<T> {
    /// Loans a zero-filled sample, lets `fill` write the payload in place (no stack copy of
    /// large payloads), sets the header and sends it.
    pub fn publish_with(
        &mut self,
        stamp_ns: u64,
        origin_ns: u64,
        fill: impl FnOnce(&mut T),
    ) -> Result<(), IpcError> {
        self.send(Some((stamp_ns, origin_ns)), fill)
    }

    /// As [`Pub::publish_with`], but the stamps are those `fill` writes into the header
    /// (for steps that know them only once they have run); only `seq` is set here.
    pub fn publish_filled(&mut self, fill: impl FnOnce(&mut T)) -> Result<(), IpcError> {
        self.send(None, fill)
    }

    fn send(
        &mut self,
        stamps: Option<(u64, u64)>,
        fill: impl FnOnce(&mut T),
    ) -> Result<(), IpcError> {
        let mut core = self.core.borrow_mut();
        #[cfg(not(feature = "fault-injection"))]
        let decision = ();
        #[cfg(feature = "fault-injection")]
        let decision = match &self.hooks {
            Some(h) => {
                let now = crate::monotonic_ns();
                // Held messages go first: a delay must not reorder the topic.
                core.release_due(now)?;
                h.book.borrow_mut().decide(&core.name, now)
            }
            None => Decision::default(),
        };
        core.send(stamps, fill, &decision)
    }

    /// Publishes a copy of `msg` with a fresh sequence number; stamps as in `msg.header()`.
    pub fn publish_copy(&mut self, msg: &T) -> Result<(), IpcError>
    where
        T: Copy,
    {
        let h = *msg.header();
        self.publish_with(h.stamp_ns, h.origin_ns, |p| *p = *msg)
    }
}

impl<T: Message> PubCore<T> {
    /// A loaned sample, zero-filled in place (no stack copy of large payloads).
    fn loan_zeroed(
        &mut self,
    ) -> Result<iceoryx2::sample_mut::SampleMut<ipc::Service, T, ()>, IpcError> {
        let mut sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| err(LOAN, format!("loan on `{}`", self.name), e))?;
        // SAFETY: every Message is Zeroable: all-zero bytes are a valid value.
        Ok(unsafe {
            core::ptr::write_bytes(sample.payload_mut().as_mut_ptr(), 0, 1);
            sample.assume_init()
        })
    }

    fn send(
        &mut self,
        stamps: Option<(u64, u64)>,
        fill: impl FnOnce(&mut T),
        fault: &Decision,
    ) -> Result<(), IpcError> {
        let mut sample = self.loan_zeroed()?;
        let payload = sample.payload_mut();
        fill(payload);
        self.seq += 1;
        let h = payload.header_mut();
        h.seq = self.seq;
        if let Some((stamp_ns, origin_ns)) = stamps {
            h.stamp_ns = stamp_ns;
            h.origin_ns = origin_ns;
        }
        #[cfg(feature = "fault-injection")]
        if !fault.is_clean() || self.frozen.is_some() || self.stalled.is_some() {
            self.apply(payload, fault);
            if fault.drop {
                return Ok(()); // the loan goes back unsent; the sequence number stays used
            }
            if let Some(delay) = fault.delay_ns {
                let mut copy = T::boxed();
                copy_payload(&mut *copy, payload);
                self.held.push_back((crate::monotonic_ns() + delay, copy));
                return Ok(());
            }
        }
        #[cfg(feature = "fault-injection")]
        let duplicate = fault.duplicate.then(|| {
            let mut copy = T::boxed();
            copy_payload(&mut *copy, payload);
            copy
        });
        #[cfg(not(feature = "fault-injection"))]
        let () = *fault;
        sample
            .send()
            .map_err(|e| err(SEND, format!("send on `{}`", self.name), e))?;
        self.notify()?;
        #[cfg(feature = "fault-injection")]
        if let Some(copy) = duplicate {
            self.send_copy(&copy)?;
        }
        Ok(())
    }

    /// Carries out the corrupting part of a fault decision on a filled payload.
    #[cfg(feature = "fault-injection")]
    fn apply(&mut self, payload: &mut T, fault: &Decision) {
        if fault.frozen_data {
            match &self.frozen {
                Some(first) => {
                    let header = *payload.header();
                    copy_payload(payload, first);
                    *payload.header_mut() = header;
                }
                None => {
                    let mut first = T::boxed();
                    copy_payload(&mut *first, payload);
                    self.frozen = Some(first);
                }
            }
        } else {
            self.frozen = None;
        }
        if fault.stalled_clock {
            let h = payload.header_mut();
            let (stamp, origin) = *self.stalled.get_or_insert((h.stamp_ns, h.origin_ns));
            (h.stamp_ns, h.origin_ns) = (stamp, origin);
        } else {
            self.stalled = None;
        }
        if fault.non_finite {
            payload.corrupt(rolland_messages::FAULT_NON_FINITE, 0.0);
        }
        if let Some(m) = fault.jump_m {
            payload.corrupt(rolland_messages::FAULT_ODOM_JUMP, m);
        }
    }

    #[cfg(feature = "fault-injection")]
    fn send_copy(&mut self, msg: &T) -> Result<(), IpcError> {
        let mut sample = self.loan_zeroed()?;
        copy_payload(sample.payload_mut(), msg);
        sample
            .send()
            .map_err(|e| err(SEND, format!("send on `{}`", self.name), e))?;
        self.notify()
    }

    fn notify(&self) -> Result<(), IpcError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| err(NOTIFY, format!("notify on `{}`", self.name), e))
    }
}

#[cfg(feature = "fault-injection")]
impl<T: Message> Release for PubCore<T> {
    fn release_due(&mut self, now_ns: u64) -> Result<Option<u64>, IpcError> {
        while let Some((due, _)) = self.held.front() {
            if *due > now_ns {
                return Ok(Some(*due));
            }
            if let Some((_, msg)) = self.held.pop_front() {
                self.send_copy(&msg)?;
            }
        }
        Ok(None)
    }
}

/// A subscriber that keeps the newest sample (zero-copy: the sample stays in shared memory).
pub struct Latest<T: Message> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    newest: Option<Sample<ipc::Service, T, ()>>,
    received: u64,
    name: String,
}

impl<T: Message> Latest<T> {
    /// Takes everything queued and keeps the newest; true if anything new arrived.
    pub fn update(&mut self) -> Result<bool, IpcError> {
        let mut any = false;
        loop {
            match self.subscriber.receive() {
                Ok(Some(s)) => {
                    self.newest = Some(s);
                    self.received += 1;
                    any = true;
                }
                Ok(None) => return Ok(any),
                Err(e) => return Err(err(RECEIVE, format!("receive on `{}`", self.name), e)),
            }
        }
    }

    /// Calls `f` on every queued sample in order, keeping the last one (for recorders).
    pub fn drain(&mut self, mut f: impl FnMut(&T)) -> Result<usize, IpcError> {
        let mut n = 0;
        loop {
            match self.subscriber.receive() {
                Ok(Some(s)) => {
                    f(s.payload());
                    self.newest = Some(s);
                    self.received += 1;
                    n += 1;
                }
                Ok(None) => return Ok(n),
                Err(e) => return Err(err(RECEIVE, format!("receive on `{}`", self.name), e)),
            }
        }
    }

    pub fn get(&self) -> Option<&T> {
        self.newest.as_ref().map(|s| s.payload())
    }

    pub fn received(&self) -> u64 {
        self.received
    }
}

impl From<IpcError> for PortError {
    fn from(e: IpcError) -> Self {
        let failure = match e.failure {
            IpcFailure::Port(f) => f,
            IpcFailure::Setup => PortFailure::Open,
        };
        PortError {
            topic: e.what,
            failure,
            detail: e.detail,
        }
    }
}

impl<T: Message> Reader<T> for Latest<T> {
    fn refresh(&mut self) -> Result<bool, PortError> {
        Ok(self.update()?)
    }
    fn latest(&self) -> Option<&T> {
        self.get()
    }
}

impl<T: Message> Writer<T> for Pub<T> {
    fn write(
        &mut self,
        stamps: Option<(u64, u64)>,
        fill: impl FnOnce(&mut T),
    ) -> Result<(), PortError> {
        Ok(self.send(stamps, fill)?)
    }
}

/// The real-time bus: every port a process declares is an iceoryx2 service of this run.
impl Bus for Ipc {
    type Reader<M: Message> = Latest<M>;
    type Writer<M: Message> = Pub<M>;
    fn reader<M: Message>(&mut self, topic: Topic<M>) -> Result<Latest<M>, PortError> {
        Ok(Ipc::subscriber(self, topic)?)
    }
    fn writer<M: Message>(&mut self, topic: Topic<M>) -> Result<Pub<M>, PortError> {
        Ok(Ipc::publisher(self, topic)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ipc() -> Ipc {
        Ipc::open(&RunIdentity::unique(), "fault_feature_test").expect("a node")
    }

    /// The default build carries the fault hooks: a deployment may enable them.
    #[cfg(feature = "fault-injection")]
    #[test]
    fn the_default_build_can_inject_faults() {
        let mut ipc = ipc();
        assert!(ipc.enable_fault_injection("sim").is_ok());
        assert!(ipc.faults.is_some());
        let _ = cleanup_run(&ipc.run.clone());
    }

    /// The chair's build (`cargo test -p rolland-runtime --no-default-features --lib`) refuses
    /// a deployment that asks for fault hooks, by name; that it has none is the assertion
    /// below, checked whenever it compiles.
    #[cfg(not(feature = "fault-injection"))]
    #[test]
    fn a_chair_build_has_no_fault_hooks_and_refuses_to_pretend() {
        let mut ipc = ipc();
        let e = ipc.enable_fault_injection("sim").unwrap_err();
        assert!(
            e.to_string()
                .contains("built without the `fault-injection` feature"),
            "{e}"
        );
        let _ = cleanup_run(&ipc.run.clone());
    }
}

// The chair's build: a publisher is its port and nothing else. Checked as it compiles, so
// `.ci/run`'s `cargo check --no-default-features --bins` fails if a hook is left in.
#[cfg(not(feature = "fault-injection"))]
const _: () = assert!(
    std::mem::size_of::<Pub<rolland_messages::VelocityCommand>>() == std::mem::size_of::<Rc<()>>(),
    "a publisher of the chair's build carries more than its port"
);
