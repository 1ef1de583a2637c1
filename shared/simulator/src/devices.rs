//! The simulated chair's devices on pseudo-terminals (`params.emulate`): instead of publishing
//! a sensor's topic, the simulator speaks the device's own bytes on a pseudo-terminal linked
//! at `<run folder>/devices/NAME`, and the real driver process reads it there as it would the
//! chair's device (`device = "emulated:NAME"`). Only in a live set.

use rolland_chair::ScannerConfig;
use rolland_devices::{emulated_path, EmulatedPort};
use rolland_laser::emulator::{ScipModel, ScipScanner};
use std::path::Path;

/// The devices the simulator can emulate, by the name their link has.
pub const DEVICES: [&str; 2] = ["laser-front", "laser-rear"];

/// A scanner speaking SCIP 2.0 with the chair's scanner's field of view, beams and rate.
pub struct EmulatedScanner {
    port: EmulatedPort,
    device: ScipScanner,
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
        let port = EmulatedPort::create(&link).map_err(|e| e.to_string())?;
        let beams = s.beams.min(rolland_messages::MAX_BEAMS) as u16;
        let model = ScipModel::covering(s.fov_deg, beams, s.rate_hz, s.range_max_m);
        let angles = (model.amin..=model.amax).map(|k| model.angle(k)).collect();
        let mut device = ScipScanner::new(model);
        device.counter_lag_ms = now_ns / 1_000_000;
        Ok(Self {
            port,
            device,
            angles,
            ranges_mm: vec![0; usize::from(beams)],
            received: Vec::with_capacity(256),
            sent: Vec::with_capacity(4096),
        })
    }

    /// Answers what the driver sent; true if a scan is due (measure it into
    /// [`EmulatedScanner::beams`], then [`EmulatedScanner::send_scan`]).
    pub fn answer(&mut self, now_ns: u64) -> bool {
        self.received.clear();
        self.port.read_available(&mut self.received);
        self.device.receive(now_ns, &self.received, &mut self.sent);
        self.device.due(now_ns)
    }

    /// Each step's direction (rad, the scanner's frame) and its range to fill (mm).
    pub fn beams(&mut self) -> (&[f64], &mut [u32]) {
        (&self.angles, &mut self.ranges_mm)
    }

    /// Sends the scan measured, and every answer waiting.
    pub fn send_scan(&mut self, now_ns: u64) {
        let (ranges, amin) = (&self.ranges_mm, self.device.model.amin);
        let range = |step: u16| {
            let k = step.checked_sub(amin).map(usize::from);
            k.and_then(|k| ranges.get(k)).copied().unwrap_or(0)
        };
        self.device.tick(now_ns, range, &mut self.sent);
        self.flush();
    }

    /// Sends the answers waiting.
    pub fn flush(&mut self) {
        self.port.send(&self.sent);
        self.sent.clear();
    }
}
