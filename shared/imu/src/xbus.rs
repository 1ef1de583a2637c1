//! XSens MT low-level communication: Xbus messages. A message is the preamble `0xFA`, the bus
//! identifier (`0xFF`: the master), the message id, the data length (`0xFF`: two length bytes
//! follow), the data and a checksum byte that makes the sum of every byte after the preamble
//! zero (mod 256). Numbers are big-endian. [`FrameReader`] finds messages in a byte stream and
//! resynchronises on the next preamble after garbage, a bad checksum or a cut-off message.

/// The first byte of every message.
pub const PREAMBLE: u8 = 0xFA;
/// The bus identifier of messages to and from the master (a device on its own).
pub const BID_MASTER: u8 = 0xFF;

/// Message ids (the MT low-level protocol's); a device acknowledges a command with id + 1.
pub mod mid {
    pub const REQ_DID: u8 = 0x00;
    pub const DEVICE_ID: u8 = 0x01;
    pub const SET_PERIOD: u8 = 0x04;
    pub const GO_TO_MEASUREMENT: u8 = 0x10;
    pub const GO_TO_CONFIG: u8 = 0x30;
    pub const MT_DATA: u8 = 0x32;
    pub const WAKE_UP: u8 = 0x3E;
    pub const ERROR: u8 = 0x42;
    pub const SET_OUTPUT_MODE: u8 = 0xD0;
    pub const SET_OUTPUT_SETTINGS: u8 = 0xD2;
}

/// SetOutputMode: orientation data.
pub const OUTPUT_MODE_ORIENTATION: u16 = 0x0004;
/// SetOutputSettings: a sample counter in every MTData, orientation as Euler angles.
pub const OUTPUT_SETTINGS_EULER_COUNTER: u32 = 0x0000_0005;
/// SetPeriod's unit: the period in 1/115200 s (100 Hz: 1152).
pub const PERIOD_UNIT_HZ: u32 = 115_200;

/// Data bytes a message may carry here (the orientation modes need 14; a longer one is noise).
pub const MAX_DATA: usize = 254;

/// Why bytes are not a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum XbusError {
    /// The bytes after the preamble do not sum to zero.
    #[error("checksum wrong (message id {mid:#04x})")]
    Checksum { mid: u8 },
    /// A message for another bus identifier.
    #[error("bus identifier {0:#04x}, not the master's")]
    Bus(u8),
    /// Longer than any message of the modes used (an extended length, or noise).
    #[error("{0} data bytes, more than {MAX_DATA}")]
    TooLong(usize),
    /// MTData shorter or longer than the output mode set makes it.
    #[error("MTData of {0} bytes, not the 14 of Euler angles and a counter")]
    DataLength(usize),
    /// A value that is not a finite angle.
    #[error("an angle that is not finite")]
    NotFinite,
}

/// One message: its id and data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    pub mid: u8,
    pub len: usize,
    pub data: [u8; MAX_DATA],
}

impl Frame {
    pub fn new(mid: u8, data: &[u8]) -> Self {
        let len = data.len().min(MAX_DATA);
        let mut d = [0; MAX_DATA];
        d[..len].copy_from_slice(&data[..len]);
        Self { mid, len, data: d }
    }

    pub fn data(&self) -> &[u8] {
        &self.data[..self.len]
    }

    /// The message as bytes, preamble to checksum, appended to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let body = [BID_MASTER, self.mid, self.len as u8];
        out.push(PREAMBLE);
        out.extend_from_slice(&body);
        out.extend_from_slice(self.data());
        let sum = body
            .iter()
            .chain(self.data())
            .fold(0u8, |s, &b| s.wrapping_add(b));
        out.push(0u8.wrapping_sub(sum));
    }
}

/// One orientation sample of MTData (Euler angles, degrees, and the sample counter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Euler {
    pub roll_deg: f32,
    pub pitch_deg: f32,
    pub yaw_deg: f32,
    pub counter: u16,
}

impl Euler {
    /// MTData's 14 bytes in the mode set: roll, pitch, yaw (f32), the sample counter (u16).
    pub fn decode(data: &[u8]) -> Result<Self, XbusError> {
        let [r0, r1, r2, r3, p0, p1, p2, p3, y0, y1, y2, y3, c0, c1] = *data else {
            return Err(XbusError::DataLength(data.len()));
        };
        let e = Self {
            roll_deg: f32::from_be_bytes([r0, r1, r2, r3]),
            pitch_deg: f32::from_be_bytes([p0, p1, p2, p3]),
            yaw_deg: f32::from_be_bytes([y0, y1, y2, y3]),
            counter: u16::from_be_bytes([c0, c1]),
        };
        let finite = [e.roll_deg, e.pitch_deg, e.yaw_deg]
            .iter()
            .all(|a| a.is_finite());
        finite.then_some(e).ok_or(XbusError::NotFinite)
    }

    pub fn encode(&self) -> [u8; 14] {
        let mut d = [0; 14];
        d[0..4].copy_from_slice(&self.roll_deg.to_be_bytes());
        d[4..8].copy_from_slice(&self.pitch_deg.to_be_bytes());
        d[8..12].copy_from_slice(&self.yaw_deg.to_be_bytes());
        d[12..14].copy_from_slice(&self.counter.to_be_bytes());
        d
    }
}

/// Bytes kept while waiting for the rest of a message; more is a stream without messages.
const MAX_BUFFER: usize = 4096;

/// Finds messages in the bytes read.
#[derive(Debug, Clone, Default)]
pub struct FrameReader {
    buf: Vec<u8>,
    /// Bytes skipped looking for a preamble (garbage).
    pub skipped: u64,
}

impl FrameReader {
    pub fn new() -> Self {
        Self {
            buf: Vec::with_capacity(MAX_BUFFER),
            skipped: 0,
        }
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
        if self.buf.len() > MAX_BUFFER {
            let cut = self.buf.len() - MAX_BUFFER;
            self.skipped += cut as u64;
            self.buf.drain(..cut);
        }
    }

    /// The next message, a broken one (skipped: the search goes on after its preamble), or
    /// `None` until more bytes come.
    pub fn next_frame(&mut self) -> Option<Result<Frame, XbusError>> {
        let start = self.buf.iter().position(|&b| b == PREAMBLE);
        let start = start.unwrap_or(self.buf.len());
        self.skipped += start as u64;
        self.buf.drain(..start);
        let [_, bid, mid, len, ..] = self.buf[..] else {
            return None;
        };
        let len = usize::from(len);
        if len > MAX_DATA {
            self.buf.drain(..1);
            return Some(Err(XbusError::TooLong(len)));
        }
        let total = 4 + len + 1;
        if self.buf.len() < total {
            return None;
        }
        let sum = self.buf[1..total]
            .iter()
            .fold(0u8, |s, &b| s.wrapping_add(b));
        let result = match (sum, bid) {
            (0, BID_MASTER) => Ok(Frame::new(mid, &self.buf[4..4 + len])),
            (0, other) => Err(XbusError::Bus(other)),
            _ => Err(XbusError::Checksum { mid }),
        };
        // A good message is consumed; after a bad one the search resumes past its preamble.
        let consumed = if result.is_ok() { total } else { 1 };
        self.buf.drain(..consumed);
        Some(result)
    }
}

#[cfg(test)]
mod tests;
