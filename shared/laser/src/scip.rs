//! SCIP 2.0, the protocol of Hokuyo's URG/UTM scanners ("Communication Protocol Specification
//! For SCIP2.0 Standard"). A command is one ASCII line ending in LF. A reply echoes the command
//! line, then a status line (two characters and a checksum), then its data lines, and ends with
//! an empty line. A line's checksum is the sum of its bytes, lower 6 bits, plus 0x30 (for the
//! `KEY:value;` lines of VV and PP, of the bytes before the `;`). Numbers in data lines take
//! 6 bits per character (+ 0x30), most significant first, in 2, 3 or 4 characters; a scan's
//! data runs on over lines of at most 64 characters.
//!
//! Only the codec is here (no I/O): the driver writes [`Command::encode`]'s bytes and feeds
//! what it reads to a [`ReplyReader`]; the emulator does the reverse with [`Reply::encode`].

use thiserror::Error;

pub const LF: u8 = b'\n';
/// A data line holds at most this many characters before its checksum.
pub const DATA_LINE: usize = 64;
/// No SCIP reply is longer (a UTM-30LX's 1081 steps in 3 characters are 3.3 kB), bytes.
pub const MAX_REPLY: usize = 8192;
/// Steps in a scan at most (the UTM-30LX has 1081, the URG-04LX 769).
pub const MAX_STEPS: usize = 1440;

/// Status of a command done; of a scan of continuous acquisition (MD).
pub const STATUS_OK: [u8; 2] = *b"00";
pub const STATUS_SCAN: [u8; 2] = *b"99";

/// What was wrong with a reply. The reader goes on with the next one.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ScipError {
    /// A line's checksum character is not the sum of its bytes.
    #[error("line {line}: checksum {found:?}, {expected:?} was due")]
    Checksum {
        line: usize,
        expected: char,
        found: char,
    },
    /// A character outside SCIP's 0x30..=0x6F where a number is encoded.
    #[error("line {line}: byte {byte:#04x} is not a SCIP digit")]
    Digit { line: usize, byte: u8 },
    /// The reply ends before the lines its command's replies have.
    #[error("reply cut short: no {0}")]
    Short(&'static str),
    /// The echo is no command this codec knows, or its parameters do not parse.
    #[error("echo {0:?} is no known command")]
    Echo(String),
    /// A scan's data holds a different number of steps than its echo asks for.
    #[error("{found} steps where the echo asks for {expected}")]
    Steps { expected: usize, found: usize },
    /// A line, or the reply, longer than SCIP's.
    #[error("line {line}: {len} bytes, longer than SCIP's")]
    TooLong { line: usize, len: usize },
    /// A `KEY:value;` line of VV or PP without its `:` or `;`.
    #[error("line {line}: not KEY:value;")]
    Field { line: usize },
}

/// The checksum character of `bytes`.
pub fn checksum(bytes: &[u8]) -> u8 {
    let sum = bytes.iter().fold(0u32, |s, &b| s.wrapping_add(b as u32));
    (sum & 0x3F) as u8 + 0x30
}

/// `v`'s lowest 6·`chars` bits in SCIP's characters.
pub fn encode_number(v: u32, chars: usize, out: &mut Vec<u8>) {
    for k in (0..chars).rev() {
        out.push(((v >> (6 * k)) & 0x3F) as u8 + 0x30);
    }
}

/// The number SCIP's characters `chars` encode (`line`: for the error).
pub fn decode_number(chars: &[u8], line: usize) -> Result<u32, ScipError> {
    chars.iter().try_fold(0u32, |v, &b| match b {
        0x30..=0x6F => Ok((v << 6) | (b - 0x30) as u32),
        _ => Err(ScipError::Digit { line, byte: b }),
    })
}

/// A command to the scanner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// `SCIP2.0`: a SCIP 1.1 device (early URG-04LX) switches to SCIP 2.0.
    Scip2,
    /// `VV`: vendor, product, firmware, protocol, serial number.
    Version,
    /// `PP`: model, range, steps, scan speed.
    Parameters,
    /// `BM`: laser on.
    LaserOn,
    /// `QT`: laser off; continuous acquisition ends.
    Quit,
    /// `RS`: reset to the state after power-on.
    Reset,
    /// `MD`: continuous acquisition of 3-character distances over steps `start..=end`,
    /// `cluster` neighbouring steps merged, every (`skip` + 1)-th scan, `scans` scans (0: for
    /// ever).
    Measure {
        start: u16,
        end: u16,
        cluster: u8,
        skip: u8,
        scans: u8,
    },
    /// `GD`: one scan of 3-character distances.
    Get { start: u16, end: u16, cluster: u8 },
    /// `TM0` enter time adjustment, `TM1` read the device's clock, `TM2` leave.
    Time(u8),
}

impl Command {
    /// The command line, LF included.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let text = match *self {
            Self::Scip2 => "SCIP2.0".to_string(),
            Self::Version => "VV".into(),
            Self::Parameters => "PP".into(),
            Self::LaserOn => "BM".into(),
            Self::Quit => "QT".into(),
            Self::Reset => "RS".into(),
            Self::Measure {
                start,
                end,
                cluster,
                skip,
                scans,
            } => format!(
                "MD{:04}{:04}{:02}{:01}{:02}",
                start.min(9999),
                end.min(9999),
                cluster.min(99),
                skip.min(9),
                scans.min(99)
            ),
            Self::Get {
                start,
                end,
                cluster,
            } => format!(
                "GD{:04}{:04}{:02}",
                start.min(9999),
                end.min(9999),
                cluster.min(99)
            ),
            Self::Time(k) => format!("TM{}", k.min(2)),
        };
        out.extend_from_slice(text.as_bytes());
        out.push(LF);
    }
}

/// The command a line (without its LF) asks for: what a scanner — the emulator — reads.
pub fn parse_command(line: &[u8]) -> Result<Command, ScipError> {
    let bad = || ScipError::Echo(String::from_utf8_lossy(line).into());
    let d = |at, n| digits(line, at, n).ok_or_else(bad);
    let fixed = match line {
        b"SCIP2.0" => Some(Command::Scip2),
        b"VV" => Some(Command::Version),
        b"PP" => Some(Command::Parameters),
        b"BM" => Some(Command::LaserOn),
        b"QT" => Some(Command::Quit),
        b"RS" => Some(Command::Reset),
        b"TM0" => Some(Command::Time(0)),
        b"TM1" => Some(Command::Time(1)),
        b"TM2" => Some(Command::Time(2)),
        _ => None,
    };
    if let Some(c) = fixed {
        return Ok(c);
    }
    let (start, end, cluster) = (d(2, 4)? as u16, d(6, 4)? as u16, d(10, 2)? as u8);
    match (line.get(..2), line.len()) {
        (Some(b"GD"), 12) => Ok(Command::Get {
            start,
            end,
            cluster,
        }),
        (Some(b"MD"), 15) => Ok(Command::Measure {
            start,
            end,
            cluster,
            skip: d(12, 1)? as u8,
            scans: d(13, 2)? as u8,
        }),
        _ => Err(bad()),
    }
}

/// One scan of MD or GD: distances in mm (below 20: the device's error codes), one per
/// (cluster of) step(s) from `start`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Scan {
    pub command: [u8; 2],
    pub status: [u8; 2],
    pub start: u16,
    pub end: u16,
    pub cluster: u8,
    /// The device's clock when the scan was taken, ms (24 bits: it wraps every 4.66 h).
    pub timestamp_ms: u32,
    pub ranges_mm: Vec<u32>,
}

impl Scan {
    /// The steps its echo asks for.
    pub fn steps(&self) -> usize {
        steps(self.start, self.end, self.cluster)
    }
}

fn steps(start: u16, end: u16, cluster: u8) -> usize {
    let c = cluster.max(1) as usize;
    (end as usize + 1)
        .saturating_sub(start as usize)
        .div_ceil(c)
}

/// A reply, checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// A reply without data (BM, QT, RS, SCIP2.0, TM0/TM2, MD's acknowledgement, or any
    /// command refused: a status other than "00").
    Status { command: [u8; 2], status: [u8; 2] },
    /// VV or PP: their `KEY:value` lines.
    Info {
        command: [u8; 2],
        fields: Vec<(String, String)>,
    },
    /// TM1: the device's clock, ms (24 bits).
    Time { time_ms: u32 },
    /// MD or GD: a scan.
    Scan(Scan),
}

impl Reply {
    /// The reply's bytes as the device sends them (`echo`: the command line without LF),
    /// empty line included. What the emulator sends.
    pub fn encode(&self, echo: &[u8], out: &mut Vec<u8>) {
        out.extend_from_slice(echo);
        out.push(LF);
        let status_line = |status: [u8; 2], out: &mut Vec<u8>| {
            out.extend_from_slice(&status);
            out.push(checksum(&status));
            out.push(LF);
        };
        match self {
            Self::Status { status, .. } => status_line(*status, out),
            Self::Info { fields, .. } => {
                status_line(STATUS_OK, out);
                for (k, v) in fields {
                    let text = format!("{k}:{v}");
                    out.extend_from_slice(text.as_bytes());
                    out.push(b';');
                    out.push(checksum(text.as_bytes()));
                    out.push(LF);
                }
            }
            Self::Time { time_ms } => {
                status_line(STATUS_OK, out);
                number_line(*time_ms, 4, out);
            }
            Self::Scan(s) => {
                status_line(s.status, out);
                number_line(s.timestamp_ms, 4, out);
                let mut data = Vec::with_capacity(3 * s.ranges_mm.len());
                for &r in &s.ranges_mm {
                    encode_number(r, 3, &mut data);
                }
                for line in data.chunks(DATA_LINE) {
                    out.extend_from_slice(line);
                    out.push(checksum(line));
                    out.push(LF);
                }
            }
        }
        out.push(LF);
    }
}

fn number_line(v: u32, chars: usize, out: &mut Vec<u8>) {
    let at = out.len();
    encode_number(v, chars, out);
    let sum = checksum(&out[at..]);
    out.push(sum);
    out.push(LF);
}

/// A line's content without its checksum character, the checksum checked.
fn checked(line: &[u8], index: usize) -> Result<&[u8], ScipError> {
    let (&sum, body) = line.split_last().ok_or(ScipError::Short("checksum"))?;
    let expected = checksum(body);
    match sum == expected {
        true => Ok(body),
        false => Err(ScipError::Checksum {
            line: index,
            expected: expected as char,
            found: sum as char,
        }),
    }
}

/// One reply from its lines (`block`: the bytes up to the empty line that ends it, without
/// it; lines split at LF).
pub fn parse_reply(block: &[u8]) -> Result<Reply, ScipError> {
    if block.len() > MAX_REPLY {
        return Err(ScipError::TooLong {
            line: 0,
            len: block.len(),
        });
    }
    let mut lines = block.split(|&b| b == LF);
    let echo = lines.next().ok_or(ScipError::Short("echo"))?;
    let status_line = lines.next().ok_or(ScipError::Short("status"))?;
    let status: [u8; 2] = match checked(status_line, 1)? {
        [a, b] => [*a, *b],
        // A SCIP 1.1 device's single-character status (its answer to "SCIP2.0" and others).
        [a] => [b'0', *a],
        _ => return Err(ScipError::Short("two-character status")),
    };
    let code: [u8; 2] = match echo {
        [a, b, ..] => [*a, *b],
        _ => return Err(ScipError::Echo(String::from_utf8_lossy(echo).into())),
    };
    let with_data = matches!(status, STATUS_OK | STATUS_SCAN);
    match (&code, with_data) {
        (b"MD" | b"GD", true) => scan(code, status, echo, &mut lines),
        (b"VV" | b"PP" | b"II", true) => info(code, &mut lines),
        (b"TM", true) if echo == b"TM1" => {
            let line = lines.next().ok_or(ScipError::Short("time"))?;
            let time_ms = decode_number(checked(line, 2)?, 2)?;
            Ok(Reply::Time { time_ms })
        }
        (b"MD" | b"GD" | b"VV" | b"PP" | b"II" | b"TM" | b"BM" | b"QT" | b"RS" | b"SC", _) => {
            Ok(Reply::Status {
                command: code,
                status,
            })
        }
        _ => Err(ScipError::Echo(String::from_utf8_lossy(echo).into())),
    }
}

/// Decimal digits `text[at..at + n]`.
fn digits(echo: &[u8], at: usize, n: usize) -> Option<u32> {
    let d = echo.get(at..at + n)?;
    d.iter().try_fold(0u32, |v, &b| {
        b.is_ascii_digit().then(|| v * 10 + (b - b'0') as u32)
    })
}

fn scan<'a>(
    command: [u8; 2],
    status: [u8; 2],
    echo: &[u8],
    lines: &mut impl Iterator<Item = &'a [u8]>,
) -> Result<Reply, ScipError> {
    let bad = || ScipError::Echo(String::from_utf8_lossy(echo).into());
    let (start, end, cluster) = match (digits(echo, 2, 4), digits(echo, 6, 4), digits(echo, 10, 2))
    {
        (Some(s), Some(e), Some(c)) if s <= e => (s as u16, e as u16, c as u8),
        _ => return Err(bad()),
    };
    // MD's first reply acknowledges the command; its scans follow with status "99".
    if command == *b"MD" && status == STATUS_OK {
        return Ok(Reply::Status { command, status });
    }
    let expected = steps(start, end, cluster);
    if expected > MAX_STEPS {
        return Err(bad());
    }
    let stamp = lines.next().ok_or(ScipError::Short("timestamp"))?;
    let timestamp_ms = decode_number(checked(stamp, 2)?, 2)?;
    let mut ranges_mm = Vec::with_capacity(expected);
    let mut carry = [0u8; 3];
    let mut held = 0;
    for (k, line) in lines.enumerate() {
        let index = k + 3;
        if line.len() > DATA_LINE + 1 {
            return Err(ScipError::TooLong {
                line: index,
                len: line.len(),
            });
        }
        // A value may run on into the next line.
        for &b in checked(line, index)? {
            carry[held] = b;
            held += 1;
            if held == 3 {
                ranges_mm.push(decode_number(&carry, index)?);
                held = 0;
            }
        }
        if ranges_mm.len() > expected {
            break;
        }
    }
    if held != 0 || ranges_mm.len() != expected {
        return Err(ScipError::Steps {
            expected,
            found: ranges_mm.len(),
        });
    }
    Ok(Reply::Scan(Scan {
        command,
        status,
        start,
        end,
        cluster,
        timestamp_ms,
        ranges_mm,
    }))
}

fn info<'a>(
    command: [u8; 2],
    lines: &mut impl Iterator<Item = &'a [u8]>,
) -> Result<Reply, ScipError> {
    let mut fields = Vec::new();
    for (k, line) in lines.enumerate() {
        let index = k + 2;
        let (&sum, body) = line.split_last().ok_or(ScipError::Field { line: index })?;
        let text = body
            .strip_suffix(b";")
            .ok_or(ScipError::Field { line: index })?;
        checked_sum(text, sum, index)?;
        let text = std::str::from_utf8(text).map_err(|_| ScipError::Field { line: index })?;
        let (key, value) = text
            .split_once(':')
            .ok_or(ScipError::Field { line: index })?;
        fields.push((key.to_string(), value.to_string()));
    }
    Ok(Reply::Info { command, fields })
}

fn checked_sum(text: &[u8], sum: u8, line: usize) -> Result<(), ScipError> {
    let expected = checksum(text);
    match sum == expected {
        true => Ok(()),
        false => Err(ScipError::Checksum {
            line,
            expected: expected as char,
            found: sum as char,
        }),
    }
}

/// Reads replies out of a byte stream as it arrives: a reply ends at an empty line. Garbage
/// or a cut-off reply spoils the reply it is part of, never the next one; a run of bytes
/// longer than any reply without an empty line is dropped (and reported) until one comes.
#[derive(Debug, Default)]
pub struct ReplyReader {
    buf: Vec<u8>,
    /// Dropping bytes until the next empty line (the buffer overflowed).
    dropping: bool,
    /// Where the search for the empty line goes on from.
    scanned: usize,
}

impl ReplyReader {
    pub fn new() -> Self {
        Self {
            buf: Vec::with_capacity(MAX_REPLY),
            ..Self::default()
        }
    }

    /// Bytes as they were read.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete reply, checked, if one has come; `Err` for one that was broken (or
    /// for bytes dropped).
    pub fn next_reply(&mut self) -> Option<Result<Reply, ScipError>> {
        loop {
            let from = self.scanned.saturating_sub(1);
            let end = self.buf[from..]
                .windows(2)
                .position(|w| w == [LF, LF])
                .map(|i| from + i);
            let Some(end) = end else {
                self.scanned = self.buf.len();
                if self.buf.len() > MAX_REPLY {
                    let len = self.buf.len();
                    self.buf.clear();
                    self.scanned = 0;
                    let first = !std::mem::replace(&mut self.dropping, true);
                    if first {
                        return Some(Err(ScipError::TooLong { line: 0, len }));
                    }
                }
                return None;
            };
            // Stray LFs before a reply are no part of it (nor a reply of their own).
            let start = self.buf[..end].iter().take_while(|&&b| b == LF).count();
            let block = &self.buf[start..end];
            let reply = (!block.is_empty() && !self.dropping).then(|| parse_reply(block));
            self.buf.drain(..end + 2);
            self.scanned = 0;
            self.dropping = false;
            if let Some(r) = reply {
                return Some(r);
            }
        }
    }
}

#[cfg(test)]
mod tests;
