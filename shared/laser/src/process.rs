//! `laser_front` / `laser_rear` as processes: one scanner's driver each, the side fixed when it
//! is built (`LaserDriver<false>` writes `laser/front`, `LaserDriver<true>` `laser/rear`), so
//! its topics stay typed and named at compile time. The cycle reads what the device sent
//! without waiting, steps the protocol, writes its commands, publishes the newest scan and,
//! once a second or on a change of state, the device's status. A device that is missing or
//! lost is opened again every `reopen_s`; until it streams again nothing is published and
//! the scan topic goes stale, so mapping and safety stop the chair.

use crate::protocol::{by_name, ScannerProtocol, PROTOCOLS};
use crate::session::SessionConfig;
use rolland_devices::status::StatusKeeper;
use rolland_devices::{check_device, driver_path, DriverLink};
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
        check_device(&format!("{section}.device"), &self.device, live, "scanner")?;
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
        Ok(())
    }
}

/// One scanner's driver; `REAR` says which.
pub struct LaserDriver<const REAR: bool> {
    device: DriverLink,
    protocol: Box<dyn ScannerProtocol>,
    received: Vec<u8>,
    send: Vec<u8>,
    /// The protocol's state and counts, and the device's across its openings.
    current: DeviceStatus,
    status: StatusKeeper,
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
            self.protocol.status(now_ns, &mut self.current);
            self.status.reopened(&self.current);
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
        self.protocol.status(now_ns, &mut self.current);
        self.status.update(now_ns, &self.current, &self.device)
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
        let path = driver_path(&params.device, setting.live, setting.run_dir).map_err(|why| {
            SetupError::Params(format!("processes.{}.params.device: {why}", setting.name))
        })?;
        let config = SessionConfig {
            cluster: params.cluster,
            ..SessionConfig::default()
        };
        let protocol = by_name(&params.protocol, config).ok_or_else(|| {
            SetupError::Params(format!(
                "processes.{}.params.protocol: unknown protocol {}",
                setting.name, params.protocol
            ))
        })?;
        let reopen_ns = (params.reopen_s * 1e9) as u64;
        Ok(Self {
            device: DriverLink::new(Self::SCANS.name, path, params.baud, reopen_ns),
            protocol,
            received: Vec::with_capacity(16 * 1024),
            send: Vec::with_capacity(256),
            current: DeviceStatus::zeroed(),
            status: StatusKeeper::default(),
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
            self.status.published();
        }
        if self.status_due(now_ns) {
            let status = self.status.status();
            p.status
                .write(Some((now_ns, now_ns)), |m| copy_payload(m, status))?;
        }
        Ok(())
    }
}

/// The ports of a [`LaserDriver`].
pub struct LaserPorts<B: Bus> {
    scans: B::Writer<LaserScan>,
    status: B::Writer<DeviceStatus>,
}
