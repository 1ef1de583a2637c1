//! `laser_front` / `laser_rear` as processes: one scanner's driver each, the side fixed when it
//! is built (`LaserDriver<false>` writes `laser/front`, `LaserDriver<true>` `laser/rear`), so
//! its topics stay typed and named at compile time. The cycle reads what the device sent
//! without waiting, steps the protocol, writes its commands, publishes the newest scan and,
//! once a second or on a change of state, the device's status. A device that is missing or
//! lost is opened again every `reopen_s`; until it streams again nothing is published and
//! the scan topic goes stale, so mapping and safety stop the chair.

use crate::protocol::{by_name, ScannerProtocol, PROTOCOLS};
use crate::session::SessionConfig;
use rolland_devices::{resolve, LinkError, SerialLink, EMULATED};
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};
use std::path::PathBuf;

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
    path: PathBuf,
    baud: u32,
    reopen_ns: u64,
    link: Option<SerialLink>,
    next_open_ns: u64,
    protocol: Box<dyn ScannerProtocol>,
    received: Vec<u8>,
    send: Vec<u8>,
    status: DeviceStatus,
    /// The counts of the device's earlier openings (its protocol starts from 0 each time).
    earlier: DeviceStatus,
    next_status_ns: u64,
    /// Why the device could not be opened, last said (said again only when it changes).
    said: Option<LinkError>,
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

    /// Opens the device when it is due; says why not when that changes.
    fn open_when_due(&mut self, now_ns: u64) {
        if self.link.is_some() || now_ns < self.next_open_ns {
            return;
        }
        self.next_open_ns = now_ns + self.reopen_ns;
        match SerialLink::open(&self.path, self.baud) {
            Ok(link) => {
                eprintln!("{}: {} opened", Self::SCANS.name, link.path());
                self.link = Some(link);
                self.status.opens += 1;
                // The protocol's counts of the last opening, kept before it starts over.
                self.protocol.status(now_ns, &mut self.status);
                add_counts(&mut self.earlier, &self.status);
                self.protocol.restart();
                self.said = None;
            }
            Err(e) if self.said.as_ref() != Some(&e) => {
                eprintln!(
                    "{}: {e}; trying again every {} ms",
                    Self::SCANS.name,
                    self.reopen_ns / 1_000_000
                );
                self.said = Some(e);
            }
            Err(_) => {}
        }
    }

    /// Reads, steps the protocol, writes; true if a scan came.
    fn exchange(&mut self, now_ns: u64) -> bool {
        let Some(link) = self.link.as_mut() else {
            return false;
        };
        self.received.clear();
        self.send.clear();
        let read = link.read_available(&mut self.received);
        if let Err(e) = read {
            return self.lose(e);
        }
        let scan = self.protocol.step(now_ns, &self.received, &mut self.send);
        let written = match self.send.is_empty() {
            true => Ok(()),
            false => link.write_all(&self.send),
        };
        match written {
            Ok(()) => scan,
            Err(e) => self.lose(e),
        }
    }

    fn lose(&mut self, e: LinkError) -> bool {
        eprintln!("{}: {e}", Self::SCANS.name);
        self.link = None;
        self.status.lost += 1;
        false
    }

    fn status_due(&mut self, now_ns: u64) -> bool {
        let was = self.status.state;
        self.protocol.status(now_ns, &mut self.status);
        let mut total = self.earlier;
        add_counts(&mut total, &self.status);
        (self.status.frames, self.status.broken, self.status.refused) =
            (total.frames, total.broken, total.refused);
        (self.status.timeouts, self.status.restarts) = (total.timeouts, total.restarts);
        if self.link.is_none() {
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
        Ok(Self {
            path,
            baud: params.baud,
            reopen_ns: (params.reopen_s * 1e9) as u64,
            link: None,
            next_open_ns: 0,
            protocol,
            received: Vec::with_capacity(16 * 1024),
            send: Vec::with_capacity(256),
            status,
            earlier: DeviceStatus::zeroed(),
            next_status_ns: 0,
            said: None,
        })
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut LaserPorts<B>) -> Result<(), StepError> {
        self.open_when_due(now_ns);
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
