//! The base's bus through a SocketCAN interface (`device = "socketcan:can0"`): a kernel CAN
//! driver instead of a serial adapter. Raw frames, non-blocking; the interface opened again
//! every `reopen_ns` while it is missing or down. The controller's error frames are asked for:
//! one saying the bus is off stops the base (as on the chair, a bus-off drive loses the PC's
//! heartbeat and stops by itself).

use crate::can::CanFrame;
use crate::canopen::Message;
use rolland_devices::LinkState;
use socketcan::{CanSocket, EmbeddedFrame, Id, Socket, SocketOptions, StandardId};
use std::io::ErrorKind;

/// The prefix of a SocketCAN interface in a `device` parameter.
pub const SOCKETCAN: &str = "socketcan:";

/// The error class of a bus gone off (linux/can/error.h, CAN_ERR_BUSOFF).
const CAN_ERR_BUSOFF: u32 = 0x40;

/// What came from the bus since the last read.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// The controller said its bus is off.
    pub bus_off: bool,
}

pub struct SocketCanLink {
    iface: String,
    socket: Option<CanSocket>,
    reopen_ns: u64,
    next_open_ns: u64,
    said: Option<String>,
    pub opens: u32,
    pub lost: u32,
    /// Frames that are not CANopen messages of the kinds used (extended ids, foreign
    /// traffic); frames the kernel would not send (a full queue, a bus off).
    pub foreign: u32,
    pub refused: u32,
}

impl SocketCanLink {
    pub fn new(iface: &str, reopen_ns: u64) -> Self {
        Self {
            iface: iface.to_string(),
            socket: None,
            reopen_ns,
            next_open_ns: 0,
            said: None,
            opens: 0,
            lost: 0,
            foreign: 0,
            refused: 0,
        }
    }

    /// Opens the interface when it is closed and a try is due; true: opened now.
    pub fn open_when_due(&mut self, now_ns: u64) -> bool {
        if self.socket.is_some() || now_ns < self.next_open_ns {
            return false;
        }
        self.next_open_ns = now_ns + self.reopen_ns;
        match open(&self.iface) {
            Ok(s) => {
                eprintln!("base: socketcan {} opened", self.iface);
                (self.socket, self.said) = (Some(s), None);
                self.opens += 1;
                true
            }
            Err(e) => {
                let why = e.to_string();
                if self.said.as_ref() != Some(&why) {
                    let ms = self.reopen_ns / 1_000_000;
                    eprintln!(
                        "base: socketcan {}: {why}; trying again every {ms} ms",
                        self.iface
                    );
                    self.said = Some(why);
                }
                false
            }
        }
    }

    /// Every frame waiting, as CANopen messages in order into `messages`.
    pub fn receive(&mut self, messages: &mut Vec<Message>) -> Received {
        let mut r = Received::default();
        while let Some(socket) = self.socket.as_ref() {
            match socket.read_frame() {
                Ok(socketcan::CanFrame::Error(e)) => {
                    r.bus_off |= e.error_bits() & CAN_ERR_BUSOFF != 0
                }
                Ok(f) => match from_socketcan(&f).and_then(|f| Message::decode(&f).ok()) {
                    Some(m) => messages.push(m),
                    None => self.foreign += 1,
                },
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) => self.lose(&e),
            }
        }
        r
    }

    /// Sends each message as a frame; a frame the kernel refuses is counted.
    pub fn send(&mut self, messages: &[Message]) {
        for m in messages {
            let Some(socket) = self.socket.as_ref() else {
                return;
            };
            let Some(frame) = to_socketcan(&m.encode()) else {
                continue;
            };
            match socket.write_frame(&frame) {
                Ok(()) => {}
                // A full queue (ENOBUFS) or a controller off the bus: this frame is lost.
                Err(e) if is_refusal(&e) => self.refused += 1,
                Err(e) => self.lose(&e),
            }
        }
    }

    fn lose(&mut self, e: &std::io::Error) {
        eprintln!("base: socketcan {}: {e}; opened again", self.iface);
        self.socket = None;
        self.lost += 1;
    }
}

impl LinkState for SocketCanLink {
    fn is_open(&self) -> bool {
        self.socket.is_some()
    }
    fn opens(&self) -> u32 {
        self.opens
    }
    fn lost(&self) -> u32 {
        self.lost
    }
}

fn open(iface: &str) -> std::io::Result<CanSocket> {
    let s = CanSocket::open(iface)?;
    s.set_nonblocking(true)?;
    s.set_error_filter_accept_all()?;
    Ok(s)
}

fn is_refusal(e: &std::io::Error) -> bool {
    matches!(
        e.raw_os_error(),
        Some(libc_errno::ENOBUFS) | Some(libc_errno::EAGAIN) | Some(libc_errno::ENETDOWN)
    )
}

/// The errno values a send may be refused with (linux asm-generic/errno.h).
mod libc_errno {
    pub const EAGAIN: i32 = 11;
    pub const ENETDOWN: i32 = 100;
    pub const ENOBUFS: i32 = 105;
}

/// Our frame as SocketCAN's (every frame of ours has an 11-bit id).
pub fn to_socketcan(f: &CanFrame) -> Option<socketcan::CanFrame> {
    let id = StandardId::new(f.id)?;
    match f.rtr {
        true => socketcan::CanFrame::new_remote(id, usize::from(f.len)),
        false => socketcan::CanFrame::new(id, f.data()),
    }
}

/// SocketCAN's frame as ours; `None` for an extended id or an error frame.
pub fn from_socketcan(f: &socketcan::CanFrame) -> Option<CanFrame> {
    let Id::Standard(id) = f.id() else {
        return None;
    };
    match f {
        socketcan::CanFrame::Data(d) => CanFrame::new(id.as_raw(), d.data()),
        socketcan::CanFrame::Remote(r) => {
            let len = u8::try_from(r.dlc()).ok().filter(|&l| l <= 8)?;
            Some(CanFrame {
                id: id.as_raw(),
                rtr: true,
                len,
                data: [0; 8],
            })
        }
        socketcan::CanFrame::Error(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_cross_into_socketcan_and_back_unchanged() {
        let data = CanFrame::new(0x201, &[1, 2, 3, 4, 5]).unwrap();
        let remote = CanFrame {
            id: 0x701,
            rtr: true,
            len: 1,
            data: [0; 8],
        };
        for f in [data, remote, CanFrame::new(0x80, &[]).unwrap()] {
            let s = to_socketcan(&f).unwrap();
            assert_eq!(from_socketcan(&s), Some(f));
        }
        let bad = CanFrame { id: 0x800, ..data };
        assert!(to_socketcan(&bad).is_none(), "12-bit id");
        let ext = socketcan::CanFrame::new(socketcan::ExtendedId::new(0x1234).unwrap(), &[1]);
        assert_eq!(from_socketcan(&ext.unwrap()), None);
    }

    #[test]
    fn a_missing_interface_is_tried_again_not_fatal() {
        let mut link = SocketCanLink::new("rollandnone0", 1_000_000_000);
        assert!(!link.open_when_due(0));
        assert!(!link.open_when_due(500_000_000), "not due yet");
        assert!(!link.is_open());
        let mut m = Vec::new();
        assert_eq!(link.receive(&mut m), Received::default());
        link.send(&[Message::Sync]);
        assert!(m.is_empty() && link.opens == 0);
    }
}
