//! The simulated chair's devices on pseudo-terminals (`params.emulate`): the scanners (SCIP
//! 2.0), the head tracker (an XSens MT's Xbus) and the base (two CiA 402 drives behind an
//! slcan adapter). Instead of publishing a sensor's topic, the
//! simulator speaks the device's own bytes on a pseudo-terminal linked
//! at `<run folder>/devices/NAME`, and the real driver process reads it there as it would the
//! chair's device (`device = "emulated:NAME"`). Only in a live set.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_base::adapter::SlcanAdapter;
use rolland_base::can::CanFrame;
use rolland_base::canopen::Message;
use rolland_base::drive::Cia402Drive;
use rolland_base::session::BaseConfig;
use rolland_chair::ScannerConfig;
use rolland_devices::{emulated_path, EmulatedPort};
use rolland_imu::emulator::MtTracker;
use rolland_laser::emulator::{ScipModel, ScipScanner};
use rolland_messages::{
    FaultOrder, HeadOrientation, FAULT_DEVICE_BUS_OFF, FAULT_DEVICE_CORRUPT, FAULT_DEVICE_DROP,
    FAULT_DEVICE_HEARTBEAT_LOST, FAULT_DEVICE_UNPLUG, FAULT_NONE,
};
use std::path::{Path, PathBuf};

/// The devices the simulator can emulate, by the name their link has.
pub const DEVICES: [&str; 4] = rolland_messages::DEVICE_NAMES;
/// The head tracker's place in [`DEVICES`] (the scanners are 0 and 1).
pub const HEAD_TRACKER: usize = 2;
/// The base (two drives behind an slcan adapter).
pub const BASE: usize = 3;

/// A device fault being carried out: a share of the frames, until when, its draws.
struct Share {
    fraction: f64,
    until_ns: u64,
    rng: ChaCha8Rng,
}

impl Share {
    fn of(order: &FaultOrder) -> Self {
        Self {
            fraction: order.fraction,
            until_ns: order.until_ns,
            rng: ChaCha8Rng::seed_from_u64(order.seed),
        }
    }

    /// Whether this frame is hit (and the fault still on).
    fn hits(share: &mut Option<Share>, now_ns: u64) -> bool {
        match share {
            Some(s) if now_ns < s.until_ns => s.rng.gen::<f64>() < s.fraction,
            _ => false,
        }
    }
}

/// An emulated device's plug: its pseudo-terminal (none while unplugged), the bytes each way
/// and the device faults done to what it sends.
struct Plug {
    port: Option<EmulatedPort>,
    link: PathBuf,
    corrupt: Option<Share>,
    drop: Option<Share>,
    unplugged_until: Option<u64>,
    received: Vec<u8>,
    sent: Vec<u8>,
}

impl Plug {
    fn create(link: PathBuf) -> Result<Self, String> {
        Ok(Self {
            port: Some(EmulatedPort::create(&link).map_err(|e| e.to_string())?),
            link,
            corrupt: None,
            drop: None,
            unplugged_until: None,
            received: Vec::with_capacity(256),
            sent: Vec::with_capacity(4096),
        })
    }

    /// Plugs back in when the unplugging ends (true: the device is powered up afresh), then
    /// reads what the driver sent into `received`; false while unplugged.
    fn poll(&mut self, now_ns: u64) -> (bool, bool) {
        let mut replugged = false;
        if self.unplugged_until.is_some_and(|t| now_ns >= t) {
            if let Ok(port) = EmulatedPort::create(&self.link) {
                (self.port, self.unplugged_until) = (Some(port), None);
                self.sent.clear();
                replugged = true;
            }
        }
        self.received.clear();
        match self.port.as_mut() {
            Some(port) => {
                port.read_available(&mut self.received);
                (replugged, true)
            }
            None => (replugged, false),
        }
    }

    /// A device fault for this device (`FAULT_NONE`: every one ends, plugged back).
    fn on_fault(&mut self, order: &FaultOrder, now_ns: u64) {
        match order.kind {
            FAULT_DEVICE_CORRUPT => self.corrupt = Some(Share::of(order)),
            FAULT_DEVICE_DROP => self.drop = Some(Share::of(order)),
            FAULT_DEVICE_UNPLUG => {
                self.port = None; // its link goes with it
                self.unplugged_until = Some(order.until_ns);
            }
            FAULT_NONE => {
                (self.corrupt, self.drop) = (None, None);
                self.unplugged_until = self.unplugged_until.map(|_| now_ns);
            }
            _ => {}
        }
    }

    /// The data frame appended to `sent` from `at`: dropped or spoilt as the faults say.
    fn frame_sent(&mut self, at: usize, now_ns: u64) {
        let frame = self.sent.len() - at;
        if frame > 0 && Share::hits(&mut self.drop, now_ns) {
            self.sent.truncate(at);
        } else if frame > 0 && Share::hits(&mut self.corrupt, now_ns) {
            // One bit of a byte in the middle of the frame: its checksum no longer fits.
            self.sent[at + frame / 2] ^= 0x01;
        }
    }

    /// Sends what is waiting.
    fn flush(&mut self) {
        if let Some(port) = self.port.as_mut() {
            port.send(&self.sent);
        }
        self.sent.clear();
    }
}

/// A scanner speaking SCIP 2.0 with the chair's scanner's field of view, beams and rate.
pub struct EmulatedScanner {
    plug: Plug,
    device: ScipScanner,
    /// Each step's direction, rad in the scanner's frame, and what it measured, mm.
    angles: Vec<f64>,
    ranges_mm: Vec<u32>,
}

impl EmulatedScanner {
    /// Scanner `s` linked as `name` in `run_dir`; its counter starts at 0 at `now_ns`, as a
    /// device's does when it is powered.
    pub fn create(
        run_dir: &Path,
        name: &str,
        s: &ScannerConfig,
        now_ns: u64,
    ) -> Result<Self, String> {
        let plug = Plug::create(emulated_path(run_dir, name))?;
        let beams = s.beams.min(rolland_messages::MAX_BEAMS) as u16;
        let model = ScipModel::covering(s.fov_deg, beams, s.rate_hz, s.range_max_m);
        let angles = (model.amin..=model.amax).map(|k| model.angle(k)).collect();
        let mut device = ScipScanner::new(model);
        device.counter_lag_ms = now_ns / 1_000_000;
        Ok(Self {
            plug,
            device,
            angles,
            ranges_mm: vec![0; usize::from(beams)],
        })
    }

    /// Answers what the driver sent; true if a scan is due (measure it into
    /// [`EmulatedScanner::beams`], then [`EmulatedScanner::send_scan`]).
    pub fn answer(&mut self, now_ns: u64) -> bool {
        let (replugged, plugged) = self.plug.poll(now_ns);
        if replugged {
            let mut device = ScipScanner::new(self.device.model.clone());
            device.counter_lag_ms = now_ns / 1_000_000;
            self.device = device;
        }
        if !plugged {
            return false;
        }
        let plug = &mut self.plug;
        self.device.receive(now_ns, &plug.received, &mut plug.sent);
        self.device.due(now_ns)
    }

    pub fn on_fault(&mut self, order: &FaultOrder, now_ns: u64) {
        self.plug.on_fault(order, now_ns);
    }

    /// Each step's direction (rad, the scanner's frame) and its range to fill (mm).
    pub fn beams(&mut self) -> (&[f64], &mut [u32]) {
        (&self.angles, &mut self.ranges_mm)
    }

    /// Sends the scan measured (unless a fault drops or spoils it), and every answer waiting.
    pub fn send_scan(&mut self, now_ns: u64) {
        let (ranges, amin) = (&self.ranges_mm, self.device.model.amin);
        let range = |step: u16| {
            let k = step.checked_sub(amin).map(usize::from);
            k.and_then(|k| ranges.get(k)).copied().unwrap_or(0)
        };
        let at = self.plug.sent.len();
        self.device.tick(now_ns, range, &mut self.plug.sent);
        self.plug.frame_sent(at, now_ns);
        self.plug.flush();
    }

    /// Sends the answers waiting.
    pub fn flush(&mut self) {
        self.plug.flush();
    }
}

/// The head tracker: an XSens MT speaking Xbus, measuring the simulated head.
pub struct EmulatedTracker {
    plug: Plug,
    device: MtTracker,
}

impl EmulatedTracker {
    pub fn create(run_dir: &Path, name: &str) -> Result<Self, String> {
        Ok(Self {
            plug: Plug::create(emulated_path(run_dir, name))?,
            device: MtTracker::default(),
        })
    }

    pub fn on_fault(&mut self, order: &FaultOrder, now_ns: u64) {
        self.plug.on_fault(order, now_ns);
    }

    /// Answers the driver and sends the sample due of the head's orientation (rad).
    pub fn serve(&mut self, now_ns: u64, head: &HeadOrientation) {
        let (replugged, plugged) = self.plug.poll(now_ns);
        if replugged {
            self.device = MtTracker::default(); // powered up afresh: configured anew
        }
        if !plugged {
            return;
        }
        let plug = &mut self.plug;
        self.device.receive(now_ns, &plug.received, &mut plug.sent);
        let at = plug.sent.len();
        let deg = (
            head.roll.to_degrees(),
            head.pitch.to_degrees(),
            head.yaw.to_degrees(),
        );
        self.device.tick(now_ns, deg, &mut plug.sent);
        plug.frame_sent(at, now_ns);
        plug.flush();
    }
}

/// The base: two CiA 402 drives (nodes 1 and 2, the base driver's default units) behind an
/// slcan adapter; the chair moves as the drives turn. Its own faults: the left drive's
/// heartbeats lost on their way to the PC, the adapter's bus off — each until its order ends.
pub struct EmulatedBase {
    plug: Plug,
    adapter: SlcanAdapter,
    drives: [Cia402Drive; 2],
    config: BaseConfig,
    to_bus: Vec<CanFrame>,
    said: Vec<Message>,
    heartbeat_lost_until: Option<u64>,
    bus_off_until: Option<u64>,
}

impl EmulatedBase {
    pub fn create(run_dir: &Path, name: &str) -> Result<Self, String> {
        let config = BaseConfig::default();
        Ok(Self {
            plug: Plug::create(emulated_path(run_dir, name))?,
            adapter: SlcanAdapter::default(),
            drives: config.nodes.map(Cia402Drive::new),
            config,
            to_bus: Vec::with_capacity(16),
            said: Vec::with_capacity(16),
            heartbeat_lost_until: None,
            bus_off_until: None,
        })
    }

    pub fn on_fault(&mut self, order: &FaultOrder, now_ns: u64) {
        match order.kind {
            FAULT_DEVICE_HEARTBEAT_LOST => self.heartbeat_lost_until = Some(order.until_ns),
            FAULT_DEVICE_BUS_OFF => self.bus_off_until = Some(order.until_ns),
            FAULT_NONE => (self.heartbeat_lost_until, self.bus_off_until) = (None, None),
            _ => {}
        }
        self.plug.on_fault(order, now_ns);
    }

    /// Answers the driver, steps the drives to `now_ns`: the wheels' ground speeds, m/s (left,
    /// right). Unplugged, the adapter is gone and the drives, hearing the PC no longer, stop.
    pub fn serve(&mut self, now_ns: u64) -> [f64; 2] {
        let (replugged, plugged) = self.plug.poll(now_ns);
        if replugged {
            self.adapter = SlcanAdapter::default(); // powered up afresh: closed
        }
        self.to_bus.clear();
        self.said.clear();
        self.adapter.bus_off = self.bus_off_until.is_some_and(|t| now_ns < t);
        if plugged {
            let plug = &mut self.plug;
            self.adapter
                .receive(&plug.received, &mut plug.sent, &mut self.to_bus);
        }
        for d in self.drives.iter_mut() {
            for f in &self.to_bus {
                if let Ok(m) = Message::decode(f) {
                    d.receive(now_ns, &m, &mut self.said);
                }
            }
            d.step(now_ns, &mut self.said);
        }
        if plugged {
            let lost = self.heartbeat_lost_until.is_some_and(|t| now_ns < t);
            let left = self.config.nodes[0];
            for m in &self.said {
                if lost && matches!(m, Message::Heartbeat { node, .. } if *node == left) {
                    continue; // the left drive's heartbeat lost on its way to the PC
                }
                let at = self.plug.sent.len();
                self.adapter.from_bus(&m.encode(), &mut self.plug.sent);
                self.plug.frame_sent(at, now_ns);
            }
            self.plug.flush();
        }
        let c = &self.config;
        [0, 1].map(|k| self.drives[k].velocity * c.direction[k] / c.counts_per_m)
    }
}
