//! CANopen (CiA 301) messages on 11-bit identifiers: the function code in the top four bits,
//! the node in the low seven. NMT commands, SYNC, emergencies, process data objects (PDO), the
//! expedited SDO transfers a driver sets a drive up with, and heartbeats. Decoding never
//! panics: a frame of the wrong length for its kind is an error, never a message.

use crate::can::CanFrame;

/// NMT commands (byte 0 of an NMT message).
pub mod nmt {
    pub const START: u8 = 0x01;
    pub const STOP: u8 = 0x02;
    pub const PRE_OPERATIONAL: u8 = 0x80;
    pub const RESET_NODE: u8 = 0x81;
    pub const RESET_COMMUNICATION: u8 = 0x82;
}

/// A node's NMT state, as its heartbeat says.
pub mod state {
    pub const BOOT_UP: u8 = 0x00;
    pub const STOPPED: u8 = 0x04;
    pub const OPERATIONAL: u8 = 0x05;
    pub const PRE_OPERATIONAL: u8 = 0x7F;
}

/// Function codes (identifier = code + node).
const SYNC_ID: u16 = 0x080;
const EMCY: u16 = 0x080;
const TPDO: [u16; 4] = [0x180, 0x280, 0x380, 0x480];
const RPDO: [u16; 4] = [0x200, 0x300, 0x400, 0x500];
const SDO_RESPONSE: u16 = 0x580;
const SDO_REQUEST: u16 = 0x600;
const HEARTBEAT: u16 = 0x700;

/// An SDO transfer's first byte (the command specifier) for what is used here.
pub mod sdo {
    /// Expedited download (a write) of 1, 2 or 4 bytes, sizes indicated.
    pub const DOWNLOAD_1: u8 = 0x2F;
    pub const DOWNLOAD_2: u8 = 0x2B;
    pub const DOWNLOAD_4: u8 = 0x23;
    /// The server's answer to a download.
    pub const DOWNLOAD_OK: u8 = 0x60;
    /// An upload (read) request, and the server's abort.
    pub const UPLOAD: u8 = 0x40;
    pub const ABORT: u8 = 0x80;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Message {
    /// To `node` (0: every node).
    Nmt {
        command: u8,
        node: u8,
    },
    Sync,
    /// An emergency: its error code, the error register and five manufacturer bytes.
    Emergency {
        node: u8,
        code: u16,
        register: u8,
        vendor: [u8; 5],
    },
    /// Process data, `pdo` 1..=4: from a node (transmit) or to it (receive).
    Tpdo {
        node: u8,
        pdo: u8,
        len: u8,
        data: [u8; 8],
    },
    Rpdo {
        node: u8,
        pdo: u8,
        len: u8,
        data: [u8; 8],
    },
    /// An SDO request to a node's server, or its answer: the command byte, the object and
    /// four data bytes.
    SdoRequest {
        node: u8,
        command: u8,
        index: u16,
        sub: u8,
        data: [u8; 4],
    },
    SdoResponse {
        node: u8,
        command: u8,
        index: u16,
        sub: u8,
        data: [u8; 4],
    },
    Heartbeat {
        node: u8,
        state: u8,
    },
}

/// Why a frame is not a CANopen message of the kinds used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CanOpenError {
    #[error("identifier {id:#05x}: {len} bytes, its kind has {expected}")]
    Length {
        id: u16,
        len: u8,
        expected: &'static str,
    },
    #[error("identifier {0:#05x}: a remote request")]
    Remote(u16),
    #[error("identifier {0:#05x}: not a kind of message used here")]
    Unused(u16),
}

fn frame(id: u16, data: &[u8]) -> CanFrame {
    // Identifiers here are below 0x780 and data at most 8 bytes.
    CanFrame::new(id & 0x7FF, &data[..data.len().min(8)]).unwrap_or_default()
}

impl Message {
    pub fn encode(&self) -> CanFrame {
        match *self {
            Message::Nmt { command, node } => frame(0, &[command, node]),
            Message::Sync => frame(SYNC_ID, &[]),
            Message::Emergency {
                node,
                code,
                register,
                vendor: v,
            } => {
                let c = code.to_le_bytes();
                let bytes = [c[0], c[1], register, v[0], v[1], v[2], v[3], v[4]];
                frame(EMCY + u16::from(node), &bytes)
            }
            Message::Tpdo {
                node,
                pdo,
                len,
                data,
            } => frame(
                TPDO[pdo_index(pdo)] + u16::from(node),
                &data[..usize::from(len.min(8))],
            ),
            Message::Rpdo {
                node,
                pdo,
                len,
                data,
            } => frame(
                RPDO[pdo_index(pdo)] + u16::from(node),
                &data[..usize::from(len.min(8))],
            ),
            Message::SdoRequest {
                node,
                command,
                index,
                sub,
                data,
            } => frame(
                SDO_REQUEST + u16::from(node),
                &sdo_bytes(command, index, sub, data),
            ),
            Message::SdoResponse {
                node,
                command,
                index,
                sub,
                data,
            } => frame(
                SDO_RESPONSE + u16::from(node),
                &sdo_bytes(command, index, sub, data),
            ),
            Message::Heartbeat { node, state } => frame(HEARTBEAT + u16::from(node), &[state]),
        }
    }

    pub fn decode(f: &CanFrame) -> Result<Self, CanOpenError> {
        if f.rtr {
            return Err(CanOpenError::Remote(f.id));
        }
        let (code, node) = (f.id & 0x780, (f.id & 0x7F) as u8);
        let d = f.data();
        let wrong = |expected| CanOpenError::Length {
            id: f.id,
            len: f.len,
            expected,
        };
        match (code, node) {
            (0, 0) => match d {
                &[command, node] => Ok(Message::Nmt { command, node }),
                _ => Err(wrong("2")),
            },
            (SYNC_ID, 0) => match d {
                [] => Ok(Message::Sync),
                _ => Err(wrong("0")),
            },
            (EMCY, n) => match d {
                &[c0, c1, register, v0, v1, v2, v3, v4] => Ok(Message::Emergency {
                    node: n,
                    code: u16::from_le_bytes([c0, c1]),
                    register,
                    vendor: [v0, v1, v2, v3, v4],
                }),
                _ => Err(wrong("8")),
            },
            (c, n) if TPDO.contains(&c) && n > 0 => Ok(Message::Tpdo {
                node: n,
                pdo: pdo_number(&TPDO, c),
                len: f.len,
                data: f.data,
            }),
            (c, n) if RPDO.contains(&c) && n > 0 => Ok(Message::Rpdo {
                node: n,
                pdo: pdo_number(&RPDO, c),
                len: f.len,
                data: f.data,
            }),
            (SDO_RESPONSE | SDO_REQUEST, n) if n > 0 => {
                let &[command, i0, i1, sub, a, b, c, e] = d else {
                    return Err(wrong("8"));
                };
                let (index, data) = (u16::from_le_bytes([i0, i1]), [a, b, c, e]);
                Ok(match code {
                    SDO_RESPONSE => Message::SdoResponse {
                        node: n,
                        command,
                        index,
                        sub,
                        data,
                    },
                    _ => Message::SdoRequest {
                        node: n,
                        command,
                        index,
                        sub,
                        data,
                    },
                })
            }
            (HEARTBEAT, n) if n > 0 => match d {
                &[state] => Ok(Message::Heartbeat { node: n, state }),
                _ => Err(wrong("1")),
            },
            _ => Err(CanOpenError::Unused(f.id)),
        }
    }
}

fn pdo_index(pdo: u8) -> usize {
    usize::from(pdo.clamp(1, 4) - 1)
}

fn pdo_number(codes: &[u16; 4], code: u16) -> u8 {
    codes
        .iter()
        .position(|&c| c == code)
        .map_or(1, |k| k as u8 + 1)
}

fn sdo_bytes(command: u8, index: u16, sub: u8, data: [u8; 4]) -> [u8; 8] {
    let i = index.to_le_bytes();
    [command, i[0], i[1], sub, data[0], data[1], data[2], data[3]]
}

/// An expedited SDO write of `value` (`bytes` 1, 2 or 4 of it) to `node`'s object `index:sub`.
pub fn sdo_write(node: u8, index: u16, sub: u8, value: u32, bytes: u8) -> Message {
    let command = match bytes {
        1 => sdo::DOWNLOAD_1,
        2 => sdo::DOWNLOAD_2,
        _ => sdo::DOWNLOAD_4,
    };
    Message::SdoRequest {
        node,
        command,
        index,
        sub,
        data: value.to_le_bytes(),
    }
}

#[cfg(test)]
mod tests;
