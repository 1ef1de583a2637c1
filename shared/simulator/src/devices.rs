//! The simulated chair's devices on pseudo-terminals (`params.emulate`): instead of publishing
//! a sensor's topic, the simulator speaks the device's own bytes on a pseudo-terminal linked
//! at `<run folder>/devices/NAME`, and the real driver process reads it there as it would the
//! chair's device (`device = "emulated:NAME"`). Only in a live set.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_chair::ScannerConfig;
use rolland_devices::{emulated_path, EmulatedPort};
use rolland_laser::emulator::{ScipModel, ScipScanner};
use rolland_messages::{
    FaultOrder, FAULT_DEVICE_CORRUPT, FAULT_DEVICE_DROP, FAULT_DEVICE_UNPLUG, FAULT_NONE,
};
use std::path::{Path, PathBuf};

/// The devices the simulator can emulate, by the name their link has.
pub const DEVICES: [&str; 2] = rolland_messages::DEVICE_NAMES;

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

/// A scanner speaking SCIP 2.0 with the chair's scanner's field of view, beams and rate.
pub struct EmulatedScanner {
    /// `None` while unplugged.
    port: Option<EmulatedPort>,
    link: PathBuf,
    device: ScipScanner,
    corrupt: Option<Share>,
    drop: Option<Share>,
    unplugged_until: Option<u64>,
    /// Each step's direction, rad in the scanner's frame, and what it measured, mm.
    angles: Vec<f64>,
    ranges_mm: Vec<u32>,
    received: Vec<u8>,
    sent: Vec<u8>,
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
        let link = emulated_path(run_dir, name);
        let port = Some(EmulatedPort::create(&link).map_err(|e| e.to_string())?);
        let beams = s.beams.min(rolland_messages::MAX_BEAMS) as u16;
        let model = ScipModel::covering(s.fov_deg, beams, s.rate_hz, s.range_max_m);
        let angles = (model.amin..=model.amax).map(|k| model.angle(k)).collect();
        let mut device = ScipScanner::new(model);
        device.counter_lag_ms = now_ns / 1_000_000;
        Ok(Self {
            port,
            link,
            device,
            corrupt: None,
            drop: None,
            unplugged_until: None,
            angles,
            ranges_mm: vec![0; usize::from(beams)],
            received: Vec::with_capacity(256),
            sent: Vec::with_capacity(4096),
        })
    }

    /// Answers what the driver sent; true if a scan is due (measure it into
    /// [`EmulatedScanner::beams`], then [`EmulatedScanner::send_scan`]).
    pub fn answer(&mut self, now_ns: u64) -> bool {
        self.replug_when_due(now_ns);
        let Some(port) = self.port.as_mut() else {
            return false;
        };
        self.received.clear();
        port.read_available(&mut self.received);
        self.device.receive(now_ns, &self.received, &mut self.sent);
        self.device.due(now_ns)
    }

    /// A device fault ordered for this device (`FAULT_NONE`: every one ends, plugged back).
    pub fn on_fault(&mut self, order: &FaultOrder, now_ns: u64) {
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

    /// Plugged in again when the unplugging ends: powered up afresh (not streaming, its
    /// counter from 0), on a new pseudo-terminal at the same link.
    fn replug_when_due(&mut self, now_ns: u64) {
        if self.unplugged_until.is_none_or(|t| now_ns < t) {
            return;
        }
        if let Ok(port) = EmulatedPort::create(&self.link) {
            self.port = Some(port);
            self.unplugged_until = None;
            let mut device = ScipScanner::new(self.device.model.clone());
            device.counter_lag_ms = now_ns / 1_000_000;
            self.device = device;
            self.sent.clear();
        }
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
        let at = self.sent.len();
        self.device.tick(now_ns, range, &mut self.sent);
        let frame = self.sent.len() - at;
        if frame > 0 && Share::hits(&mut self.drop, now_ns) {
            self.sent.truncate(at);
        } else if frame > 0 && Share::hits(&mut self.corrupt, now_ns) {
            // One bit of a byte in the middle of the frame: a line's checksum no longer fits.
            self.sent[at + frame / 2] ^= 0x01;
        }
        self.flush();
    }

    /// Sends the answers waiting.
    pub fn flush(&mut self) {
        if let Some(port) = self.port.as_mut() {
            port.send(&self.sent);
        }
        self.sent.clear();
    }
}
