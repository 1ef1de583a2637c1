//! `imu` as a process: the head tracker's driver. The cycle reads what the tracker sent
//! without waiting, steps the session, writes its commands, publishes the newest sample on
//! `imu/head` (stamped by the tracker's counter) and the device's status on `imu/head/device`.
//! A tracker missing or lost is opened again every `reopen_s`; until it measures again nothing
//! is published, `imu/head` goes stale and the head joystick stops the chair.

use crate::session::{ImuConfig, ImuSession, Phase};
use crate::xbus::{FrameReader, PERIOD_UNIT_HZ};
use rolland_devices::status::StatusKeeper;
use rolland_devices::{check_device, driver_path, DriverLink};
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};

/// `[processes.imu.params]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuParams {
    /// The tracker's serial device (`/dev/serial/by-id/…`, or `emulated:head-tracker`).
    pub device: String,
    pub baud: u32,
    /// Samples per second the tracker is set to (100: the head joystick's rate).
    pub rate_hz: f64,
    /// How often a missing or lost tracker is opened again, s.
    pub reopen_s: f64,
}

impl Default for ImuParams {
    fn default() -> Self {
        Self {
            device: String::new(),
            baud: 115_200,
            rate_hz: 100.0,
            reopen_s: 1.0,
        }
    }
}

impl ImuParams {
    fn validate(&self, section: &str, live: bool) -> Result<(), String> {
        check_device(
            &format!("{section}.device"),
            &self.device,
            live,
            "head tracker",
        )?;
        if !(self.rate_hz.is_finite() && (10.0..=400.0).contains(&self.rate_hz)) {
            return Err(format!(
                "{section}.rate_hz = {}: must be in 10..=400",
                self.rate_hz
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

    fn session(&self) -> ImuConfig {
        ImuConfig {
            period: (f64::from(PERIOD_UNIT_HZ) / self.rate_hz).round() as u16,
            ..ImuConfig::default()
        }
    }
}

pub struct ImuDriver {
    device: DriverLink,
    config: ImuConfig,
    session: ImuSession,
    reader: FrameReader,
    received: Vec<u8>,
    send: Vec<u8>,
    current: DeviceStatus,
    status: StatusKeeper,
}

impl ImuDriver {
    /// Opens the device when due, reads, steps the session, writes; the newest sample.
    fn exchange(&mut self, now_ns: u64) -> Option<HeadOrientation> {
        if self.device.open_when_due(now_ns) {
            self.status.reopened(&self.current);
            self.session = ImuSession::new(self.config.clone());
            self.reader = FrameReader::new();
        }
        self.received.clear();
        self.send.clear();
        if !self.device.read(&mut self.received) {
            return None;
        }
        self.reader.push(&self.received);
        let mut newest = None;
        let mut frame = self.reader.next_frame();
        loop {
            let out = self.session.step(now_ns, frame);
            if let Some(f) = out.send {
                f.encode(&mut self.send);
            }
            if let Some(s) = out.sample {
                self.current.latency_ns = s.stamped.latency_ns;
                let mut h = HeadOrientation::zeroed();
                let t = s.stamped.stamp_ns;
                h.header = Header {
                    seq: 0,
                    stamp_ns: t,
                    origin_ns: t,
                };
                (h.roll, h.pitch, h.yaw) = (s.roll, s.pitch, s.yaw);
                newest = Some(h);
            }
            frame = self.reader.next_frame();
            if frame.is_none() {
                break;
            }
        }
        self.device.write(&self.send);
        newest.filter(|_| self.device.is_open())
    }

    fn status_due(&mut self, now_ns: u64) -> bool {
        let (s, c) = (&self.session, &self.session.counters);
        self.current.state = match s.phase {
            Phase::Measuring => DEVICE_STREAMING,
            Phase::Recovering { .. } => DEVICE_RECOVERING,
            _ => DEVICE_STARTING,
        };
        (self.current.frames, self.current.broken) = (c.samples, c.broken);
        (
            self.current.refused,
            self.current.timeouts,
            self.current.restarts,
        ) = (c.refused, c.timeouts, c.restarts);
        self.current.drift_ppm = s.clock.drift_ppm(now_ns).unwrap_or(f64::NAN);
        self.status.update(now_ns, &self.current, &self.device)
    }
}

impl rolland_process::Process for ImuDriver {
    const BINARY: &'static str = "rolland-imu";
    type Params = ImuParams;
    type Resource = ();
    type Ports<B: Bus> = ImuPorts<B>;

    fn check(params: &ImuParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params", setting.name);
        params
            .validate(&section, setting.live)
            .map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<ImuPorts<B>, PortError> {
        Ok(ImuPorts {
            head: bus.writer(topics::IMU_HEAD)?,
            status: bus.writer(topics::IMU_HEAD_DEVICE)?,
        })
    }
    fn set_up(params: &ImuParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let path = driver_path(&params.device, setting.live, setting.run_dir).map_err(|why| {
            SetupError::Params(format!("processes.{}.params.device: {why}", setting.name))
        })?;
        let reopen_ns = (params.reopen_s * 1e9) as u64;
        let config = params.session();
        Ok(Self {
            device: DriverLink::new(topics::IMU_HEAD.name, path, params.baud, reopen_ns),
            session: ImuSession::new(config.clone()),
            config,
            reader: FrameReader::new(),
            received: Vec::with_capacity(4096),
            send: Vec::with_capacity(64),
            current: DeviceStatus::zeroed(),
            status: StatusKeeper::default(),
        })
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut ImuPorts<B>) -> Result<(), StepError> {
        if let Some(h) = self.exchange(now_ns) {
            let t = h.header.stamp_ns;
            p.head.write(Some((t, t)), |m| copy_payload(m, &h))?;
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

/// The ports of an [`ImuDriver`].
pub struct ImuPorts<B: Bus> {
    head: B::Writer<HeadOrientation>,
    status: B::Writer<DeviceStatus>,
}
