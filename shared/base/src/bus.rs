//! The base driver's CAN bus, by either transport: an slcan adapter on a serial device
//! (`device = "/dev/…"` or `emulated:base`) or a SocketCAN interface (`socketcan:can0`). The
//! driver sees CANopen messages in and out, whichever it is.

use crate::canopen::Message;
use crate::socketcan::{SocketCanLink, SOCKETCAN};
use crate::transport::SlcanTransport;
use rolland_devices::{DriverLink, LinkState};
use std::path::PathBuf;

pub enum CanBus {
    Slcan(Box<SlcanBus>),
    SocketCan(SocketCanLink),
}

/// An slcan adapter: its serial link, the line codec and the byte buffers of a cycle.
pub struct SlcanBus {
    device: DriverLink,
    transport: SlcanTransport,
    received: Vec<u8>,
    send: Vec<u8>,
}

impl CanBus {
    pub fn slcan(path: PathBuf, baud: u32, reopen_ns: u64) -> Self {
        CanBus::Slcan(Box::new(SlcanBus {
            device: DriverLink::new("base", path, baud, reopen_ns),
            transport: SlcanTransport::default(),
            received: Vec::with_capacity(8192),
            send: Vec::with_capacity(256),
        }))
    }

    /// The SocketCAN interface a `device` parameter names, if it names one.
    pub fn socketcan_interface(device: &str) -> Option<&str> {
        device.strip_prefix(SOCKETCAN)
    }

    /// Opens the bus when due; true: opened now (the drives' session starts afresh).
    pub fn open_when_due(&mut self, now_ns: u64) -> bool {
        match self {
            CanBus::SocketCan(link) => link.open_when_due(now_ns),
            CanBus::Slcan(b) => {
                let opened = b.device.open_when_due(now_ns);
                if opened {
                    b.send.clear();
                    SlcanTransport::open(&mut b.send);
                    b.device.write(&b.send);
                    b.transport = SlcanTransport::default();
                }
                opened
            }
        }
    }

    /// The messages come since the last call, in order; true if the bus has gone off.
    pub fn receive(&mut self, messages: &mut Vec<Message>) -> bool {
        match self {
            CanBus::SocketCan(link) => link.receive(messages).bus_off,
            CanBus::Slcan(b) => {
                b.received.clear();
                if b.device.read(&mut b.received) {
                    b.transport.receive(&b.received, messages);
                }
                // A bus off shows on slcan as refused frames and silent drives.
                false
            }
        }
    }

    pub fn send(&mut self, messages: &[Message]) {
        match self {
            CanBus::SocketCan(link) => link.send(messages),
            CanBus::Slcan(b) => {
                b.send.clear();
                for m in messages {
                    SlcanTransport::send(m, &mut b.send);
                }
                b.device.write(&b.send);
            }
        }
    }

    /// Counts since the bus was last opened: lines broken, frames refused.
    pub fn counts(&self) -> (u32, u32) {
        match self {
            CanBus::SocketCan(link) => (0, link.refused),
            CanBus::Slcan(b) => (b.transport.broken, b.transport.refused),
        }
    }

    pub fn link(&self) -> &dyn LinkState {
        match self {
            CanBus::SocketCan(link) => link,
            CanBus::Slcan(b) => &b.device,
        }
    }
}
