//! An emulated CiA 402 drive on a CANopen bus (the device side, no I/O): NMT, the SDO server
//! for the objects of profile-velocity mode, RPDO1 (controlword, target velocity) taken in
//! operational, TPDO1 (statusword, velocity actual) and TPDO2 (position actual) sent on each
//! SYNC, its heartbeat, and the consumer heartbeat a real drive is set up with: the PC's
//! heartbeat not heard for the consumer time, the drive faults (emergency 0x8130) and brakes to
//! rest at its quick-stop deceleration on its own.

use crate::canopen::{nmt, sdo, state, Message};
use crate::cia402::{object, DriveState, PROFILE_VELOCITY_MODE};

/// The emergency code of a heartbeat (life guard) error.
pub const EMCY_HEARTBEAT: u16 = 0x8130;
/// SDO abort: the object does not exist.
const ABORT_NO_OBJECT: u32 = 0x0602_0000;

#[derive(Debug, Clone)]
pub struct Cia402Drive {
    pub node: u8,
    nmt: u8,
    pub state: DriveState,
    mode: i8,
    target: i32,
    /// Counts/s and counts.
    pub velocity: f64,
    pub position: f64,
    accel: f64,
    decel: f64,
    quick_decel: f64,
    producer_ms: u16,
    /// The node whose heartbeat it consumes and the time it may be missed, ms.
    consumer: Option<(u8, u16)>,
    heard_ns: Option<u64>,
    next_heartbeat_ns: u64,
    last_ns: Option<u64>,
    booted: bool,
}

impl Cia402Drive {
    pub fn new(node: u8) -> Self {
        Self {
            node,
            nmt: state::PRE_OPERATIONAL,
            state: DriveState::SwitchOnDisabled,
            mode: 0,
            target: 0,
            velocity: 0.0,
            position: 0.0,
            accel: 10_000.0,
            decel: 10_000.0,
            quick_decel: 50_000.0,
            producer_ms: 0,
            consumer: None,
            heard_ns: None,
            next_heartbeat_ns: 0,
            last_ns: None,
            booted: false,
        }
    }

    /// A message on the bus; the drive's answers go into `out`.
    pub fn receive(&mut self, now_ns: u64, m: &Message, out: &mut Vec<Message>) {
        match *m {
            Message::Nmt { command, node } if node == 0 || node == self.node => match command {
                nmt::START => self.nmt = state::OPERATIONAL,
                nmt::STOP => self.nmt = state::STOPPED,
                nmt::PRE_OPERATIONAL => self.nmt = state::PRE_OPERATIONAL,
                nmt::RESET_NODE | nmt::RESET_COMMUNICATION => *self = Self::new(self.node),
                _ => {}
            },
            Message::SdoRequest {
                node,
                command,
                index,
                sub,
                data,
            } if node == self.node => {
                out.push(self.sdo(command, index, sub, data));
            }
            Message::Rpdo {
                node,
                pdo: 1,
                len: 6,
                data,
            } if node == self.node && self.nmt == state::OPERATIONAL => {
                let cw = u16::from_le_bytes([data[0], data[1]]);
                self.state = self.state.on_controlword(cw);
                self.target = i32::from_le_bytes([data[2], data[3], data[4], data[5]]);
            }
            Message::Sync if self.nmt == state::OPERATIONAL => self.send_pdos(out),
            Message::Heartbeat { node, .. } if self.consumer.is_some_and(|(n, _)| n == node) => {
                self.heard_ns = Some(now_ns);
            }
            _ => {}
        }
    }

    fn sdo(&mut self, command: u8, index: u16, sub: u8, data: [u8; 4]) -> Message {
        let v = u32::from_le_bytes(data);
        let ok = match (command, index, sub) {
            (sdo::DOWNLOAD_2, object::CONTROLWORD, 0) => {
                self.state = self.state.on_controlword(v as u16);
                true
            }
            (sdo::DOWNLOAD_1, object::MODES_OF_OPERATION, 0) => {
                self.mode = v as u8 as i8;
                true
            }
            (sdo::DOWNLOAD_4, object::TARGET_VELOCITY, 0) => {
                self.target = v as i32;
                true
            }
            (sdo::DOWNLOAD_4, object::PROFILE_ACCELERATION, 0) => set(&mut self.accel, v),
            (sdo::DOWNLOAD_4, object::PROFILE_DECELERATION, 0) => set(&mut self.decel, v),
            (sdo::DOWNLOAD_4, object::QUICK_STOP_DECELERATION, 0) => set(&mut self.quick_decel, v),
            (sdo::DOWNLOAD_2, object::PRODUCER_HEARTBEAT, 0) => {
                self.producer_ms = v as u16;
                true
            }
            (sdo::DOWNLOAD_4, object::CONSUMER_HEARTBEAT, 1) => {
                let (node, ms) = (((v >> 16) & 0x7F) as u8, (v & 0xFFFF) as u16);
                self.consumer = (ms > 0).then_some((node, ms));
                self.heard_ns = None;
                true
            }
            _ => false,
        };
        let (command, data) = match ok {
            true => (sdo::DOWNLOAD_OK, [0; 4]),
            false => (sdo::ABORT, ABORT_NO_OBJECT.to_le_bytes()),
        };
        Message::SdoResponse {
            node: self.node,
            command,
            index,
            sub,
            data,
        }
    }

    fn send_pdos(&self, out: &mut Vec<Message>) {
        let sw = self.state.statusword().to_le_bytes();
        let v = (self.velocity.round() as i32).to_le_bytes();
        let p = (self.position.round() as i32).to_le_bytes();
        let tpdo1 = [sw[0], sw[1], v[0], v[1], v[2], v[3], 0, 0];
        out.push(Message::Tpdo {
            node: self.node,
            pdo: 1,
            len: 6,
            data: tpdo1,
        });
        out.push(Message::Tpdo {
            node: self.node,
            pdo: 2,
            len: 4,
            data: [p[0], p[1], p[2], p[3], 0, 0, 0, 0],
        });
    }

    /// Time passes to `now_ns`: the wheel follows its target within the ramps (or brakes when
    /// not enabled), the heartbeat is sent and the PC's watched.
    pub fn step(&mut self, now_ns: u64, out: &mut Vec<Message>) {
        if !self.booted {
            self.booted = true;
            out.push(Message::Heartbeat {
                node: self.node,
                state: state::BOOT_UP,
            });
        }
        self.watch_heartbeat(now_ns, out);
        let dt = self
            .last_ns
            .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.last_ns = Some(now_ns);
        let enabled =
            self.state == DriveState::OperationEnabled && self.mode == PROFILE_VELOCITY_MODE;
        let (goal, rate) = match enabled {
            true if f64::from(self.target).abs() > self.velocity.abs() => {
                (f64::from(self.target), self.accel)
            }
            true => (f64::from(self.target), self.decel),
            false => (0.0, self.quick_decel),
        };
        let dv = (goal - self.velocity).clamp(-rate * dt, rate * dt);
        self.velocity += dv;
        self.position += self.velocity * dt;
        if self.producer_ms > 0 && now_ns >= self.next_heartbeat_ns {
            self.next_heartbeat_ns = now_ns + u64::from(self.producer_ms) * 1_000_000;
            out.push(Message::Heartbeat {
                node: self.node,
                state: self.nmt,
            });
        }
    }

    fn watch_heartbeat(&mut self, now_ns: u64, out: &mut Vec<Message>) {
        let (Some((_, ms)), Some(heard)) = (self.consumer, self.heard_ns) else {
            return;
        };
        let lost = now_ns.saturating_sub(heard) > u64::from(ms) * 1_000_000;
        if lost && self.state != DriveState::Fault {
            self.state = DriveState::Fault;
            self.heard_ns = None; // once per loss; watched again when heard again
            out.push(Message::Emergency {
                node: self.node,
                code: EMCY_HEARTBEAT,
                register: 0x11,
                vendor: [0; 5],
            });
        }
    }
}

fn set(slot: &mut f64, v: u32) -> bool {
    *slot = f64::from(v.max(1));
    true
}

#[cfg(test)]
mod tests;
