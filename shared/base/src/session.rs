//! The driver's conversation with the base's two CiA 402 drives, as a pure step function
//! (clock passed in, no I/O): each drive set up by SDO (profile velocity, its ramps, its
//! heartbeat, and the PC's heartbeat to consume), NMT start, then every cycle SYNC, each
//! drive's RPDO1 (controlword towards operation enabled, target velocity) and the PC's
//! heartbeat; the drives' TPDOs (statusword, velocity, position) give the wheels' motion. A
//! drive whose heartbeat stops, that sends an emergency or reports a fault, or an SDO refused,
//! means stop: every target is 0 and `fault` says why, until `clear_fault`. A drive found in
//! its fault state before it was enabled in this session (left from a silent PC or a driver
//! restarted) is reset: the new session is the attendant's or the driver's decision to go on.

use crate::canopen::{nmt, sdo, sdo_write, state, Message};
use crate::cia402::{object, DriveState, PROFILE_VELOCITY_MODE};

/// The PC's node id on the bus (its heartbeat's).
pub const PC_NODE: u8 = 0x7F;

#[derive(Debug, Clone, PartialEq)]
pub struct BaseConfig {
    /// Node ids of the left and right drives.
    pub nodes: [u8; 2],
    /// Encoder counts per metre of wheel travel, and the sign of each drive (a mirrored motor).
    pub counts_per_m: f64,
    pub direction: [f64; 2],
    /// The drives' ramps and quick stop, m/s².
    pub accel: f64,
    pub decel: f64,
    pub quick_stop_decel: f64,
    /// The drives' heartbeat period, and how long they wait for the PC's (sent five times
    /// within it) before they stop on their own, ms.
    pub heartbeat_ms: u16,
    pub pc_heartbeat_timeout_ms: u16,
    /// An SDO answer not come in this long is asked again.
    pub sdo_timeout_ns: u64,
}

impl Default for BaseConfig {
    fn default() -> Self {
        Self {
            nodes: [1, 2],
            counts_per_m: 10_000.0,
            direction: [1.0, -1.0],
            accel: 1.0,
            decel: 2.0,
            quick_stop_decel: 3.0,
            heartbeat_ms: 50,
            pc_heartbeat_timeout_ms: rolland_chair::DRIVES_PC_TIMEOUT_MS,
            sdo_timeout_ns: 200_000_000,
        }
    }
}

/// Why the base stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseFault {
    /// Drive `k` (0 left, 1 right) fell silent (no heartbeat for three periods).
    Silent(usize),
    /// Drive `k` sent emergency `code`.
    Emergency(usize, u16),
    /// Drive `k` reports the fault state.
    DriveFault(usize),
    /// Drive `k` refused a set-up write (`index`).
    Refused(usize, u16),
    /// The CAN controller reported its bus off (SocketCAN's error frame).
    BusOff,
}

/// One wheel as its drive reports it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wheel {
    pub state: Option<DriveState>,
    /// m/s and m along the ground, signs corrected.
    pub velocity: f64,
    pub position: f64,
    /// When its newest TPDO2 (position) came.
    pub stamp_ns: u64,
    pub heard_ns: Option<u64>,
    /// It has been enabled in this session: a fault from now on stops the base (before, it is
    /// one left from before — a PC that was silent, a driver restarted — and is reset).
    pub enabled: bool,
}

#[derive(Debug, Clone)]
pub struct BaseSession {
    pub config: BaseConfig,
    /// Set-up writes done per drive (all done: started).
    written: [usize; 2],
    sdo_sent_ns: [Option<u64>; 2],
    started: bool,
    pub wheels: [Wheel; 2],
    pub fault: Option<BaseFault>,
    next_heartbeat_ns: u64,
    /// Counts: SDO answers that did not come, emergencies.
    pub sdo_timeouts: u32,
    pub emergencies: u32,
}

impl BaseSession {
    pub fn new(config: BaseConfig) -> Self {
        Self {
            config,
            written: [0; 2],
            sdo_sent_ns: [None; 2],
            started: false,
            wheels: [Wheel::default(); 2],
            fault: None,
            next_heartbeat_ns: 0,
            sdo_timeouts: 0,
            emergencies: 0,
        }
    }

    /// Both drives enabled and no fault: the wheels follow their targets.
    pub fn ready(&self) -> bool {
        self.fault.is_none()
            && self
                .wheels
                .iter()
                .all(|w| w.state == Some(DriveState::OperationEnabled))
    }

    /// The set-up writes of drive `k`, in order.
    fn setup(&self, k: usize) -> [Message; 6] {
        let (c, node) = (&self.config, self.config.nodes[k]);
        let per_s2 = |a: f64| (a * c.counts_per_m).round() as u32;
        let consumer = (u32::from(PC_NODE) << 16) | u32::from(c.pc_heartbeat_timeout_ms);
        [
            sdo_write(
                node,
                object::MODES_OF_OPERATION,
                0,
                PROFILE_VELOCITY_MODE as u8 as u32,
                1,
            ),
            sdo_write(node, object::PROFILE_ACCELERATION, 0, per_s2(c.accel), 4),
            sdo_write(node, object::PROFILE_DECELERATION, 0, per_s2(c.decel), 4),
            sdo_write(
                node,
                object::QUICK_STOP_DECELERATION,
                0,
                per_s2(c.quick_stop_decel),
                4,
            ),
            sdo_write(
                node,
                object::PRODUCER_HEARTBEAT,
                0,
                u32::from(c.heartbeat_ms),
                2,
            ),
            sdo_write(node, object::CONSUMER_HEARTBEAT, 1, consumer, 4),
        ]
    }

    /// A message from the bus.
    pub fn receive(&mut self, now_ns: u64, m: &Message) {
        let Some(k) = self.drive_of(m) else {
            return;
        };
        match *m {
            Message::SdoResponse { command, index, .. } if self.sdo_sent_ns[k].is_some() => {
                self.sdo_sent_ns[k] = None;
                match command {
                    sdo::DOWNLOAD_OK => self.written[k] += 1,
                    _ => self.stop(BaseFault::Refused(k, index)),
                }
            }
            Message::Tpdo {
                pdo: 1,
                len: 6,
                data,
                ..
            } => {
                let w = &mut self.wheels[k];
                let s = DriveState::of(u16::from_le_bytes([data[0], data[1]]));
                w.state = Some(s);
                w.enabled |= s == DriveState::OperationEnabled;
                let v = i32::from_le_bytes([data[2], data[3], data[4], data[5]]);
                w.velocity = f64::from(v) * self.config.direction[k] / self.config.counts_per_m;
                if s == DriveState::Fault && w.enabled {
                    self.stop(BaseFault::DriveFault(k));
                }
            }
            Message::Tpdo {
                pdo: 2,
                len: 4,
                data,
                ..
            } => {
                let p = i32::from_le_bytes([data[0], data[1], data[2], data[3]]);
                let w = &mut self.wheels[k];
                w.position = f64::from(p) * self.config.direction[k] / self.config.counts_per_m;
                w.stamp_ns = now_ns;
            }
            Message::Heartbeat { .. } => self.wheels[k].heard_ns = Some(now_ns),
            Message::Emergency { code, .. } if code != 0 => {
                self.emergencies += 1;
                self.stop(BaseFault::Emergency(k, code));
            }
            _ => {}
        }
    }

    fn drive_of(&self, m: &Message) -> Option<usize> {
        let node = match *m {
            Message::SdoResponse { node, .. }
            | Message::Tpdo { node, .. }
            | Message::Heartbeat { node, .. }
            | Message::Emergency { node, .. } => node,
            _ => return None,
        };
        self.config.nodes.iter().position(|&n| n == node)
    }

    fn stop(&mut self, why: BaseFault) {
        self.fault.get_or_insert(why);
    }

    /// The bus went off: nothing reaches the drives, which stop by themselves; so does the PC.
    pub fn bus_off(&mut self) {
        self.stop(BaseFault::BusOff);
    }

    /// Ends a fault (an attendant's decision): the drives' faults are reset, set-up again.
    pub fn clear_fault(&mut self) {
        *self = Self::new(self.config.clone());
    }

    /// One cycle at `now_ns` with the wheels' ground speeds wanted (m/s, left and right): the
    /// messages to send, in order, into `out`.
    pub fn step(&mut self, now_ns: u64, wheel_mps: [f64; 2], out: &mut Vec<Message>) {
        self.watch_heartbeats(now_ns);
        if !self.started {
            self.set_up(now_ns, out);
            return;
        }
        out.push(Message::Sync);
        for (k, &wanted) in wheel_mps.iter().enumerate() {
            let s = self.wheels[k].state.unwrap_or(DriveState::SwitchOnDisabled);
            let (cw, target) = match self.fault {
                None => (s.towards_operation(true), wanted),
                Some(_) => (crate::cia402::controlword::QUICK_STOP, 0.0),
            };
            let counts = (target * self.config.direction[k] * self.config.counts_per_m).round();
            let (c, t) = (cw.to_le_bytes(), (counts as i32).to_le_bytes());
            let data = [c[0], c[1], t[0], t[1], t[2], t[3], 0, 0];
            out.push(Message::Rpdo {
                node: self.config.nodes[k],
                pdo: 1,
                len: 6,
                data,
            });
        }
        if now_ns >= self.next_heartbeat_ns {
            // Five beats within the drives' wait: a late cycle or two is not a silent PC.
            let period_ms = (self.config.pc_heartbeat_timeout_ms / 5).max(1);
            self.next_heartbeat_ns = now_ns + u64::from(period_ms) * 1_000_000;
            out.push(Message::Heartbeat {
                node: PC_NODE,
                state: state::OPERATIONAL,
            });
        }
    }

    /// The next set-up write of each drive (one outstanding at a time), then NMT start.
    fn set_up(&mut self, now_ns: u64, out: &mut Vec<Message>) {
        for k in 0..2 {
            let writes = self.setup(k);
            let Some(w) = writes.get(self.written[k]) else {
                continue;
            };
            match self.sdo_sent_ns[k] {
                Some(t) if now_ns.saturating_sub(t) < self.config.sdo_timeout_ns => {}
                sent => {
                    self.sdo_timeouts += u32::from(sent.is_some());
                    self.sdo_sent_ns[k] = Some(now_ns);
                    out.push(*w);
                }
            }
        }
        if self.written.iter().all(|&n| n >= 6) {
            self.started = true;
            out.push(Message::Nmt {
                command: nmt::START,
                node: 0,
            });
        }
    }

    /// A drive heard once and then silent for three of its heartbeat periods has stopped.
    fn watch_heartbeats(&mut self, now_ns: u64) {
        let limit = 3 * u64::from(self.config.heartbeat_ms) * 1_000_000;
        for k in 0..2 {
            if let Some(t) = self.wheels[k].heard_ns {
                if now_ns.saturating_sub(t) > limit {
                    self.stop(BaseFault::Silent(k));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
