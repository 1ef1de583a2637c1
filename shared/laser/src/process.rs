//! `laser_front` / `laser_rear` as processes: one scanner's driver each, the side fixed when it
//! is built (`LaserDriver<false>` writes `laser/front`, `LaserDriver<true>` `laser/rear`), so
//! its topics stay typed and named at compile time. The cycle reads what the device sent
//! without waiting, steps the protocol, writes its commands, publishes the newest scan and,
//! once a second or on a change of state, the device's status. A device that is missing or
//! lost is opened again every `reopen_s`; until it streams again nothing is published and
//! the scan topic goes stale, so mapping and safety stop the chair.

use crate::protocol::{by_name, ScannerProtocol, PROTOCOLS};
use crate::session::SessionConfig;
use rolland_devices::{resolve, DriverLink, EMULATED};
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};

/// `[processes.laser_front.params]` (and `laser_rear`).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LaserParams {
    /// The scanner's serial device: its path (`/dev/serial/by-id/…`), or `emulated:NAME` for
    /// the simulator's emulated scanner of this run.
    pub device: String,
    /// One of [`PROTOCOLS`].
    pub protocol: String,
    /// Line speed (a USB scanner's ACM port ignores it).
    pub baud: u32,
    /// Steps merged per beam (a scan must fit the message's 528 beams: the UTM-30LX needs 3).
    pub cluster: u8,
    /// How often a missing or lost device is opened again, s.
    pub reopen_s: f64,
}

impl Default for LaserParams {
    fn default() -> Self {
        Self {
            device: String::new(),
            protocol: "scip2".into(),
            baud: 115_200,
            cluster: 1,
            reopen_s: 1.0,
        }
    }
}

impl LaserParams {
    fn validate(&self, section: &str, live: bool) -> Result<(), String> {
        if self.device.trim().is_empty() {
            return Err(format!(
                "{section}.device: must name the scanner's serial device"
            ));
        }
        if !PROTOCOLS.contains(&self.protocol.as_str()) {
            return Err(format!(
                "{section}.protocol = \"{}\": must be one of {PROTOCOLS:?}",
                self.protocol
            ));
        }
        if !(1..=99).contains(&self.cluster) {
            return Err(format!(
                "{section}.cluster = {}: must be in 1..=99",
                self.cluster
            ));
        }
        if !(self.reopen_s.is_finite() && (0.05..=60.0).contains(&self.reopen_s)) {
            return Err(format!(
                "{section}.reopen_s = {}: must be in 0.05..=60",
                self.reopen_s
            ));
        }
        // Before a run starts, a real device that is not there stops it at once; a running
        // driver whose device goes away waits for it instead.
        let real = !self.device.starts_with(EMULATED);
        if !live && real && !std::path::Path::new(&self.device).exists() {
            return Err(format!(
                "{section}.device: {}: no such device (is the scanner plugged in and powered?)",
                self.device
            ));
        }
        Ok(())
    }
}

/// One scanner's driver; `REAR` says which.
pub struct LaserDriver<const REAR: bool> {
    device: DriverLink,
    protocol: Box<dyn ScannerProtocol>,
    received: Vec<u8>,
    send: Vec<u8>,
    status: DeviceStatus,
    /// The counts of the device's earlier openings (its protocol starts from 0 each time).
    earlier: DeviceStatus,
    next_status_ns: u64,
}

impl<const REAR: bool> LaserDriver<REAR> {
    const SCANS: Topic<LaserScan> = if REAR {
        topics::LASER_REAR
    } else {
        topics::LASER_FRONT
    };
    const STATUS: Topic<DeviceStatus> = if REAR {
        topics::LASER_REAR_DEVICE
    } else {
        topics::LASER_FRONT_DEVICE
    };

    /// Opens the device when due, reads, steps the protocol, writes; true if a scan came.
    fn exchange(&mut self, now_ns: u64) -> bool {
        if self.device.open_when_due(now_ns) {
            // The protocol's counts of the last opening, kept before it starts over.
            self.protocol.status(now_ns, &mut self.status);
            add_counts(&mut self.earlier, &self.status);
            self.protocol.restart();
        }
        self.received.clear();
        self.send.clear();
        if !self.device.read(&mut self.received) {
            return false;
        }
        let scan = self.protocol.step(now_ns, &self.received, &mut self.send);
        self.device.write(&self.send);
        scan && self.device.is_open()
    }

    fn status_due(&mut self, now_ns: u64) -> bool {
        let was = self.status.state;
        self.protocol.status(now_ns, &mut self.status);
        let mut total = self.earlier;
        add_counts(&mut total, &self.status);
        (self.status.frames, self.status.broken, self.status.refused) =
            (total.frames, total.broken, total.refused);
        (self.status.timeouts, self.status.restarts) = (total.timeouts, total.restarts);
        (self.status.opens, self.status.lost) = (self.device.opens, self.device.lost);
        if !self.device.is_open() {
            self.status.state = DEVICE_ABSENT;
        }
        let due = now_ns >= self.next_status_ns || self.status.state != was;
        if due {
            self.next_status_ns = now_ns + 1_000_000_000;
        }
        due
    }
}

impl<const REAR: bool> rolland_process::Process for LaserDriver<REAR> {
    const BINARY: &'static str = if REAR {
        "rolland-laser-rear"
    } else {
        "rolland-laser-front"
    };
    type Params = LaserParams;
    type Resource = ();
    type Ports<B: Bus> = LaserPorts<B>;

    fn check(params: &LaserParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params", setting.name);
        params
            .validate(&section, setting.live)
            .map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<LaserPorts<B>, PortError> {
        Ok(LaserPorts {
            scans: bus.writer(Self::SCANS)?,
            status: bus.writer(Self::STATUS)?,
        })
    }
    fn set_up(params: &LaserParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let refuse = |why: String| {
            SetupError::Params(format!("processes.{}.params.device: {why}", setting.name))
        };
        if !setting.live {
            return Err(refuse(
                "a device driver runs only in a live set (rolland run)".into(),
            ));
        }
        let path = resolve(&params.device, setting.run_dir).map_err(|e| refuse(e.to_string()))?;
        let config = SessionConfig {
            cluster: params.cluster,
            ..SessionConfig::default()
        };
        let protocol = by_name(&params.protocol, config)
            .ok_or_else(|| refuse(format!("unknown protocol {}", params.protocol)))?;
        let mut status = DeviceStatus::zeroed();
        status.drift_ppm = f64::NAN;
        let reopen_ns = (params.reopen_s * 1e9) as u64;
        Ok(Self {
            device: DriverLink::new(Self::SCANS.name, path, params.baud, reopen_ns),
            protocol,
            received: Vec::with_capacity(16 * 1024),
            send: Vec::with_capacity(256),
            status,
            earlier: DeviceStatus::zeroed(),
            next_status_ns: 0,
        })
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut LaserPorts<B>) -> Result<(), StepError> {
        let scanner = u32::from(REAR);
        if self.exchange(now_ns) {
            let scan = self.protocol.scan();
            let stamp = scan.header.stamp_ns;
            p.scans.write(Some((stamp, stamp)), |m| {
                copy_payload(m, scan);
                m.scanner = scanner;
            })?;
            self.status.published += 1;
        }
        if self.status_due(now_ns) {
            p.status
                .write(Some((now_ns, now_ns)), |m| copy_payload(m, &self.status))?;
        }
        Ok(())
    }
}

/// Adds the protocol's counts of `from` to `into`.
fn add_counts(into: &mut DeviceStatus, from: &DeviceStatus) {
    into.frames += from.frames;
    into.broken += from.broken;
    into.refused += from.refused;
    into.timeouts += from.timeouts;
    into.restarts += from.restarts;
}

/// The ports of a [`LaserDriver`].
pub struct LaserPorts<B: Bus> {
    scans: B::Writer<LaserScan>,
    status: B::Writer<DeviceStatus>,
}
