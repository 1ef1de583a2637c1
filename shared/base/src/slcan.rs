//! slcan, the serial-line CAN protocol of common USB–CAN adapters (Lawicel CANUSB and its
//! kin): ASCII lines ending in CR. A standard frame is `t` + 3 hex digits of identifier + one
//! of length + 2 hex digits per byte (`r` for a remote request); `S0`–`S8` set the bit rate
//! (`S6`: 500 kbit/s), `O` opens the channel, `C` closes it. The adapter answers each command
//! with CR, or BEL (0x07) for an error, and passes on every frame the bus carries as such a
//! line. Extended (29-bit) frames (`T`, `R`) are read and reported as not CANopen's.

use crate::can::CanFrame;

pub const CR: u8 = b'\r';
pub const BEL: u8 = 0x07;

/// A command to the adapter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// `S0`..`S8`: 10, 20, 50, 100, 125, 250, 500, 800, 1000 kbit/s.
    Bitrate(u8),
    Open,
    Close,
    Send(CanFrame),
}

/// What an adapter's line (or byte) says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// A frame from the bus (or, to an adapter, one to send).
    Frame(CanFrame),
    /// CR alone: the last command done.
    Ok,
    /// BEL: the last command refused.
    Refused,
    /// A command line (what the PC sends; an adapter's emulator reads these).
    Command(Command),
}

/// Why a line is not slcan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SlcanError {
    #[error("`{0}`: not a hexadecimal digit")]
    Hex(char),
    #[error("a frame line of {found} characters, its length says {expected}")]
    Length { expected: usize, found: usize },
    #[error("a data length of {0}, more than 8")]
    Dlc(u8),
    /// A 29-bit frame: CANopen uses 11-bit identifiers only.
    #[error("an extended (29-bit) frame")]
    Extended,
    #[error("a line starting with `{0}`: not an slcan command or frame")]
    Unknown(char),
    #[error("a line longer than any slcan line")]
    TooLong,
}

fn hex_digit(v: u8) -> u8 {
    b"0123456789ABCDEF"[usize::from(v & 0xF)]
}

/// `c` appended as a command line.
pub fn encode(c: &Command, out: &mut Vec<u8>) {
    match c {
        Command::Bitrate(n) => out.extend_from_slice(&[b'S', b'0' + n.min(&8)]),
        Command::Open => out.push(b'O'),
        Command::Close => out.push(b'C'),
        Command::Send(f) => encode_frame(f, out),
    }
    out.push(CR);
}

/// A frame as its slcan characters, without the CR.
fn encode_frame(f: &CanFrame, out: &mut Vec<u8>) {
    out.push(if f.rtr { b'r' } else { b't' });
    out.extend_from_slice(&[
        hex_digit((f.id >> 8) as u8),
        hex_digit((f.id >> 4) as u8),
        hex_digit(f.id as u8),
        hex_digit(f.len),
    ]);
    if !f.rtr {
        for &b in f.data() {
            out.extend_from_slice(&[hex_digit(b >> 4), hex_digit(b)]);
        }
    }
}

/// A frame from the bus as the adapter sends it: its line, CR included.
pub fn encode_received(f: &CanFrame, out: &mut Vec<u8>) {
    encode_frame(f, out);
    out.push(CR);
}

fn hex(b: u8) -> Result<u8, SlcanError> {
    match b {
        b'0'..=b'9' => Ok(b - b'0'),
        b'A'..=b'F' => Ok(b - b'A' + 10),
        b'a'..=b'f' => Ok(b - b'a' + 10),
        _ => Err(SlcanError::Hex(b as char)),
    }
}

/// One line (without its CR).
pub fn parse_line(line: &[u8]) -> Result<Event, SlcanError> {
    let Some((&kind, rest)) = line.split_first() else {
        return Ok(Event::Ok);
    };
    match kind {
        b't' | b'r' => parse_frame(kind == b'r', rest).map(Event::Frame),
        b'T' | b'R' => Err(SlcanError::Extended),
        b'S' if rest.len() == 1 && (b'0'..=b'8').contains(&rest[0]) => {
            Ok(Event::Command(Command::Bitrate(rest[0] - b'0')))
        }
        b'O' if rest.is_empty() => Ok(Event::Command(Command::Open)),
        b'C' if rest.is_empty() => Ok(Event::Command(Command::Close)),
        other => Err(SlcanError::Unknown(other as char)),
    }
}

fn parse_frame(rtr: bool, s: &[u8]) -> Result<CanFrame, SlcanError> {
    if s.len() < 4 {
        return Err(SlcanError::Length {
            expected: 4,
            found: s.len(),
        });
    }
    let id = (u16::from(hex(s[0])?) << 8) | (u16::from(hex(s[1])?) << 4) | u16::from(hex(s[2])?);
    let len = hex(s[3])?;
    if len > 8 {
        return Err(SlcanError::Dlc(len));
    }
    let expected = 4 + if rtr { 0 } else { 2 * usize::from(len) };
    if s.len() != expected {
        return Err(SlcanError::Length {
            expected,
            found: s.len(),
        });
    }
    let mut data = [0u8; 8];
    if !rtr {
        for (k, d) in data.iter_mut().take(usize::from(len)).enumerate() {
            *d = (hex(s[4 + 2 * k])? << 4) | hex(s[5 + 2 * k])?;
        }
    }
    Ok(CanFrame { id, rtr, len, data })
}

/// The longest slcan line: `T` + 8 + 1 + 16 characters.
const MAX_LINE: usize = 26;

/// Finds lines (and BEL bytes) in the bytes read from an adapter, or from the PC.
#[derive(Debug, Clone, Default)]
pub struct LineReader {
    line: Vec<u8>,
    /// The current line overran: dropped up to its CR.
    overrun: bool,
    pending: std::collections::VecDeque<u8>,
}

impl LineReader {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.pending.extend(bytes);
    }

    /// The next line or BEL read; `None` until more bytes come.
    pub fn next_event(&mut self) -> Option<Result<Event, SlcanError>> {
        while let Some(b) = self.pending.pop_front() {
            match b {
                BEL => return Some(Ok(Event::Refused)),
                CR | b'\n' => {
                    let line = std::mem::take(&mut self.line);
                    if std::mem::take(&mut self.overrun) {
                        return Some(Err(SlcanError::TooLong));
                    }
                    if b == b'\n' && line.is_empty() {
                        continue; // a LF after a CR
                    }
                    return Some(parse_line(&line));
                }
                _ if self.line.len() >= MAX_LINE => self.overrun = true,
                _ => self.line.push(b),
            }
        }
        None
    }
}

#[cfg(test)]
mod tests;
