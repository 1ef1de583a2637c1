//! `base` as a process: the base's driver. Every cycle it reads what the bus passed on (an slcan
//! adapter's serial device, or a SocketCAN interface), steps the two drives' session with the wheel speeds the [`BaseWatchdog`] allows
//! (`cmd/safe` fresh and the supervisor's go, else braking at the deceleration limit — the
//! simulator's very rule), writes the frames, and publishes `odom` from the drives' encoder
//! positions. A drive fault, emergency, silent drive or a bus gone off stops both drives; once
//! both are heard again for `fault_reset_s` they are reset and set up anew. Without encoder
//! data no `odom` is published: it goes stale and safety stops the chair.

use crate::bus::CanBus;
use crate::canopen::Message;
use crate::session::{BaseConfig, BaseSession};
use crate::socketcan::SocketCanLink;
use rolland_chair::{integrate_pose, wheel_speeds, BaseWatchdog, StopModel};
use rolland_devices::status::StatusKeeper;
use rolland_devices::{check_device, driver_path};
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};

/// `[processes.base.params]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseParams {
    /// The slcan adapter's serial device (`/dev/serial/by-id/…`, or `emulated:base`), or a
    /// SocketCAN interface (`socketcan:can0`).
    pub device: String,
    pub baud: u32,
    /// The left and right drives' node ids.
    pub nodes: [u8; 2],
    /// Encoder counts per metre of wheel travel; each drive's sign (a mirrored motor: −1).
    pub counts_per_m: f64,
    pub direction: [f64; 2],
    /// The drives' heartbeat period, and how long they may miss the PC's, ms.
    pub heartbeat_ms: u16,
    pub pc_heartbeat_timeout_ms: u16,
    pub reopen_s: f64,
    /// A stopped base is reset this long after both drives are heard again, s.
    pub fault_reset_s: f64,
}

impl Default for BaseParams {
    fn default() -> Self {
        let c = BaseConfig::default();
        Self {
            device: String::new(),
            baud: 115_200,
            nodes: c.nodes,
            counts_per_m: c.counts_per_m,
            direction: c.direction,
            heartbeat_ms: c.heartbeat_ms,
            pc_heartbeat_timeout_ms: c.pc_heartbeat_timeout_ms,
            reopen_s: 1.0,
            fault_reset_s: 1.0,
        }
    }
}

impl BaseParams {
    fn validate(&self, section: &str, live: bool) -> Result<(), String> {
        match CanBus::socketcan_interface(&self.device) {
            Some(iface) => check_interface(&format!("{section}.device"), iface, live)?,
            None => check_device(
                &format!("{section}.device"),
                &self.device,
                live,
                "CAN adapter",
            )?,
        }
        let node_ok = |n: u8| (1..=127).contains(&n) && n != crate::session::PC_NODE;
        if !(self.nodes.iter().all(|&n| node_ok(n)) && self.nodes[0] != self.nodes[1]) {
            return Err(format!(
                "{section}.nodes = {:?}: two node ids in 1..=126",
                self.nodes
            ));
        }
        if !(self.counts_per_m.is_finite() && self.counts_per_m >= 1.0) {
            return Err(format!(
                "{section}.counts_per_m = {}: must be ≥ 1",
                self.counts_per_m
            ));
        }
        if !self.direction.iter().all(|d| *d == 1.0 || *d == -1.0) {
            return Err(format!(
                "{section}.direction = {:?}: each 1 or -1",
                self.direction
            ));
        }
        if !(10..=1000).contains(&self.heartbeat_ms)
            || !(20..=1000).contains(&self.pc_heartbeat_timeout_ms)
        {
            return Err(format!("{section}.heartbeat_ms = {}, pc_heartbeat_timeout_ms = {}: 10..=1000 and 20..=1000 ms", self.heartbeat_ms, self.pc_heartbeat_timeout_ms));
        }
        for (name, v) in [
            ("reopen_s", self.reopen_s),
            ("fault_reset_s", self.fault_reset_s),
        ] {
            if !(v.is_finite() && (0.05..=60.0).contains(&v)) {
                return Err(format!("{section}.{name} = {v}: must be in 0.05..=60"));
            }
        }
        Ok(())
    }

    /// The bus the device names: a SocketCAN interface, else an slcan adapter's serial device.
    fn bus(&self, setting: &Setting) -> Result<CanBus, SetupError> {
        let reopen_ns = (self.reopen_s * 1e9) as u64;
        if let Some(iface) = CanBus::socketcan_interface(&self.device) {
            return Ok(CanBus::SocketCan(SocketCanLink::new(iface, reopen_ns)));
        }
        let path = driver_path(&self.device, setting.live, setting.run_dir).map_err(|why| {
            SetupError::Params(format!("processes.{}.params.device: {why}", setting.name))
        })?;
        Ok(CanBus::slcan(path, self.baud, reopen_ns))
    }

    pub(crate) fn session(&self, chair: &rolland_chair::ChairConfig) -> BaseConfig {
        BaseConfig {
            nodes: self.nodes,
            counts_per_m: self.counts_per_m,
            direction: self.direction,
            // The drives' own ramps leave the chair's limits to the watchdog.
            accel: chair.limits.accel_max * 2.0,
            decel: chair.limits.decel_max * 2.0,
            quick_stop_decel: StopModel::of(&chair.limits)
                .quick_stop_decel(chair.geometry.axle_width_m),
            heartbeat_ms: self.heartbeat_ms,
            pc_heartbeat_timeout_ms: self.pc_heartbeat_timeout_ms,
            ..BaseConfig::default()
        }
    }
}

/// A SocketCAN interface's name: as the kernel allows (1 to 15 bytes, no `/` or space); one
/// that does not exist is refused before a live run starts.
fn check_interface(field: &str, iface: &str, live: bool) -> Result<(), String> {
    let ok = (1..=15).contains(&iface.len()) && !iface.contains(['/', ' ', '\0']);
    if !ok {
        return Err(format!(
            "{field} = \"socketcan:{iface}\": not a network interface's name"
        ));
    }
    let exists = std::path::Path::new("/sys/class/net").join(iface).exists();
    if live && !exists {
        return Err(format!(
            "{field}: no such CAN interface `{iface}` (ip link show {iface})"
        ));
    }
    Ok(())
}

pub struct BaseDriver {
    bus: CanBus,
    config: BaseConfig,
    session: BaseSession,
    watchdog: BaseWatchdog,
    axle_m: f64,
    reset_ns: u64,
    /// What the watchdog lets the wheels do now (v, ω), and when it last decided.
    commanded: (f64, f64),
    last_ns: Option<u64>,
    /// Dead reckoning from the encoders: the pose, the positions and stamp last used.
    pose: (f64, f64, f64),
    encoders: Option<([f64; 2], u64)>,
    down_since: Option<u64>,
    messages: Vec<Message>,
    outgoing: Vec<Message>,
    current: DeviceStatus,
    status: StatusKeeper,
}

impl BaseDriver {
    /// Opens the bus when due; reads and hands the drives' messages to the session.
    fn receive(&mut self, now_ns: u64) {
        if self.bus.open_when_due(now_ns) {
            self.session = BaseSession::new(self.config.clone());
            self.encoders = None;
        }
        self.messages.clear();
        if self.bus.receive(&mut self.messages) {
            self.session.bus_off();
        }
        for m in &self.messages {
            self.session.receive(now_ns, m);
        }
    }

    /// The watchdog's decision, stepped into the drives' frames and written.
    fn command(
        &mut self,
        now_ns: u64,
        cmd: Option<&VelocityCommand>,
        stop: Option<&SupervisorStop>,
    ) -> u32 {
        let dt = self
            .last_ns
            .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9)
            .min(0.1);
        self.last_ns = Some(now_ns);
        let c = self.watchdog.command(
            now_ns,
            cmd.map(|c| (c.header.stamp_ns, c.v, c.omega)),
            stop.map(|s| (s.header.stamp_ns, s.stop != 0)),
            self.commanded.0,
            self.commanded.1,
            dt,
        );
        let down = !self.session.ready();
        // Drives not enabled: the command starts from rest when they are.
        self.commanded = if down { (0.0, 0.0) } else { (c.v, c.omega) };
        let (l, r) = wheel_speeds(self.commanded.0, self.commanded.1, self.axle_m);
        self.outgoing.clear();
        self.session.step(now_ns, [l, r], &mut self.outgoing);
        self.bus.send(&self.outgoing);
        (if c.watchdog_braking {
            BASE_WATCHDOG_BRAKING
        } else {
            0
        }) | (if c.supervisor_stop {
            BASE_SUPERVISOR_STOP
        } else {
            0
        }) | (if down { BASE_DRIVES_DOWN } else { 0 })
    }

    /// The odometry of the newest encoder positions, if they are new.
    fn odometry(&mut self, flags: u32, cmd: Option<&VelocityCommand>) -> Option<Odometry> {
        let [wl, wr] = self.session.wheels;
        let stamp = wl.stamp_ns.min(wr.stamp_ns);
        if stamp == 0 || self.encoders.is_some_and(|(_, t)| t == stamp) {
            return None;
        }
        let now = [wl.position, wr.position];
        if let Some((before, _)) = self.encoders {
            let (dl, dr) = (now[0] - before[0], now[1] - before[1]);
            let (x, y, th) = self.pose;
            self.pose = integrate_pose(x, y, th, (dl + dr) / 2.0, (dr - dl) / self.axle_m, 1.0);
        }
        self.encoders = Some((now, stamp));
        let mut o = Odometry::zeroed();
        o.header = Header {
            seq: 0,
            stamp_ns: stamp,
            origin_ns: stamp,
        };
        o.pose = Pose2::new(self.pose.0, self.pose.1, self.pose.2);
        (o.v, o.omega) = (
            (wl.velocity + wr.velocity) / 2.0,
            (wr.velocity - wl.velocity) / self.axle_m,
        );
        o.flags = flags;
        o.cmd_stamp_ns = match (cmd, flags) {
            (Some(c), 0) => c.header.stamp_ns,
            _ => 0,
        };
        Some(o)
    }

    /// A stopped base is reset once both drives have been heard again for `reset_ns`.
    fn reset_when_healthy(&mut self, now_ns: u64) {
        if self.session.fault.is_none() {
            self.down_since = None;
            return;
        }
        let since = *self.down_since.get_or_insert(now_ns);
        let heard = self.session.wheels.iter().all(|w| {
            w.heard_ns
                .is_some_and(|t| now_ns.saturating_sub(t) < 200_000_000)
        });
        if heard && now_ns.saturating_sub(since) >= self.reset_ns {
            eprintln!(
                "base: {:?}: drives heard again, reset and set up anew",
                self.session.fault
            );
            self.current.restarts += 1;
            self.session.clear_fault();
            self.down_since = None;
        }
    }

    fn status_due(&mut self, now_ns: u64) -> bool {
        self.current.state = match (self.session.ready(), self.session.fault) {
            (true, _) => DEVICE_STREAMING,
            (false, Some(_)) => DEVICE_RECOVERING,
            (false, None) => DEVICE_STARTING,
        };
        (self.current.broken, self.current.refused) = self.bus.counts();
        self.current.timeouts = self.session.sdo_timeouts;
        self.status.update(now_ns, &self.current, self.bus.link())
    }
}

impl rolland_process::Process for BaseDriver {
    const BINARY: &'static str = "rolland-base";
    type Params = BaseParams;
    type Resource = ();
    type Ports<B: Bus> = BasePorts<B>;

    fn check(params: &BaseParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params", setting.name);
        params
            .validate(&section, setting.live)
            .map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<BasePorts<B>, PortError> {
        Ok(BasePorts {
            cmd_safe: bus.reader(topics::CMD_SAFE)?,
            stop: bus.reader(topics::SUPERVISOR_STOP)?,
            odom: bus.writer(topics::ODOM)?,
            status: bus.writer(topics::BASE_DEVICE)?,
        })
    }
    fn set_up(params: &BaseParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let config = params.session(setting.chair);
        Ok(Self {
            bus: params.bus(setting)?,
            session: BaseSession::new(config.clone()),
            config,
            watchdog: BaseWatchdog::new(setting.chair),
            axle_m: setting.chair.geometry.axle_width_m,
            reset_ns: (params.fault_reset_s * 1e9) as u64,
            commanded: (0.0, 0.0),
            last_ns: None,
            pose: (0.0, 0.0, 0.0),
            encoders: None,
            down_since: None,
            messages: Vec::with_capacity(64),
            outgoing: Vec::with_capacity(8),
            current: DeviceStatus {
                drift_ppm: f64::NAN, // the drives' clocks are not used
                ..DeviceStatus::zeroed()
            },
            status: StatusKeeper::default(),
        })
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut BasePorts<B>) -> Result<(), StepError> {
        p.cmd_safe.refresh()?;
        p.stop.refresh()?;
        self.receive(now_ns);
        self.reset_when_healthy(now_ns);
        let flags = self.command(now_ns, p.cmd_safe.latest(), p.stop.latest());
        if let Some(o) = self.odometry(flags, p.cmd_safe.latest()) {
            let t = o.header.stamp_ns;
            p.odom.write(Some((t, t)), |m| copy_payload(m, &o))?;
            self.status.published();
            self.current.frames += 1;
        }
        if self.status_due(now_ns) {
            let status = self.status.status();
            p.status
                .write(Some((now_ns, now_ns)), |m| copy_payload(m, status))?;
        }
        Ok(())
    }
}

/// The ports of a [`BaseDriver`].
pub struct BasePorts<B: Bus> {
    cmd_safe: B::Reader<VelocityCommand>,
    stop: B::Reader<SupervisorStop>,
    odom: B::Writer<Odometry>,
    status: B::Writer<DeviceStatus>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_device(device: &str) -> BaseParams {
        BaseParams {
            device: device.into(),
            ..BaseParams::default()
        }
    }

    #[test]
    fn a_socketcan_interface_is_named_as_the_kernel_allows_and_must_exist_in_a_live_run() {
        let field = "processes.base.params";
        let e = with_device("socketcan:")
            .validate(field, false)
            .unwrap_err();
        assert!(e.contains("processes.base.params.device"), "{e}");
        let long = with_device("socketcan:a_name_far_too_long");
        assert!(long.validate(field, false).is_err());
        let missing = with_device("socketcan:rollandnone0");
        assert!(
            missing.validate(field, false).is_ok(),
            "not live: not looked for"
        );
        let e = missing.validate(field, true).unwrap_err();
        assert!(e.contains("no such CAN interface `rollandnone0`"), "{e}");
        // The loopback exists on every Linux machine: only its name is judged here.
        assert!(with_device("socketcan:lo").validate(field, true).is_ok());
    }
}
