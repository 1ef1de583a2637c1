//! A SCIP 2.0 scanner as bytes (the device side, no I/O): it reads the PC's command lines,
//! answers them as a Hokuyo UTM-30LX does, and after `MD` sends a scan every 25 ms of the
//! ranges it is given — what `rolland emulate` will put on a pseudo-terminal, fed by the
//! simulator's world. Its counter runs `counter_lag_ms` behind the PC's clock.

use crate::scip::{parse_command, Command, Reply, Scan, LF, STATUS_OK, STATUS_SCAN};

/// A scan every this long, ns (the UTM-30LX's 40 Hz).
pub const SCAN_PERIOD_NS: u64 = 25_000_000;

/// The UTM-30LX's parameters, as `PP` gives them.
pub const UTM_30LX: [(&str, &str); 8] = [
    ("MODL", "UTM-30LX"),
    ("DMIN", "23"),
    ("DMAX", "60000"),
    ("ARES", "1440"),
    ("AMIN", "0"),
    ("AMAX", "1080"),
    ("AFRT", "540"),
    ("SCAN", "2400"),
];

#[derive(Debug, Clone, Default)]
pub struct ScipScanner {
    /// The MD being served: its echo, steps and cluster.
    streaming: Option<(Vec<u8>, u16, u16, u8)>,
    next_scan_ns: u64,
    pub counter_lag_ms: u64,
    /// Answers MD with this status instead of starting (a fault to inject: `None`, it starts).
    pub refuse_md: Option<[u8; 2]>,
    /// The command line being received.
    line: Vec<u8>,
}

impl ScipScanner {
    /// Bytes from the PC; the answers to every command line completed go into `out`.
    pub fn receive(&mut self, now_ns: u64, bytes: &[u8], out: &mut Vec<u8>) {
        for &b in bytes {
            match b {
                LF | b'\r' => {
                    let line = std::mem::take(&mut self.line);
                    if !line.is_empty() {
                        self.answer(now_ns, &line, out);
                    }
                }
                // A line longer than any command is noise: start over.
                _ if self.line.len() >= 64 => self.line.clear(),
                _ => self.line.push(b),
            }
        }
    }

    fn answer(&mut self, now_ns: u64, line: &[u8], out: &mut Vec<u8>) {
        let status = |command: &[u8; 2], status| Reply::Status {
            command: *command,
            status,
        };
        let info = |command: &[u8; 2], f: &[(&str, &str)]| Reply::Info {
            command: *command,
            fields: f
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        };
        let reply = match parse_command(line) {
            Ok(Command::Scip2) => status(b"SC", *b"0E"),
            Ok(Command::Version) => {
                info(b"VV", &[("VEND", "Rolland emulator"), ("PROT", "SCIP 2.0")])
            }
            Ok(Command::Parameters) => info(b"PP", &UTM_30LX),
            Ok(Command::Measure { .. }) if self.refuse_md.is_some() => {
                status(b"MD", self.refuse_md.unwrap_or(*b"0E"))
            }
            Ok(Command::Measure {
                start,
                end,
                cluster,
                ..
            }) if start <= end && end <= 1080 => {
                self.streaming = Some((line.to_vec(), start, end, cluster));
                self.next_scan_ns = now_ns + SCAN_PERIOD_NS;
                status(b"MD", STATUS_OK)
            }
            Ok(Command::Quit) => {
                self.streaming = None;
                status(b"QT", STATUS_OK)
            }
            Ok(Command::LaserOn) => status(b"BM", STATUS_OK),
            Ok(Command::Reset) => {
                self.streaming = None;
                status(b"RS", STATUS_OK)
            }
            // Parameters out of range, or a command this scanner does not have.
            Ok(_) | Err(_) => {
                let code = [
                    line.first().copied().unwrap_or(b'?'),
                    line.get(1).copied().unwrap_or(b'?'),
                ];
                status(&code, *b"0E")
            }
        };
        reply.encode(line, out);
    }

    /// The scan due by `now_ns`, if streaming: `range_mm(step)` is each step's distance.
    pub fn tick(&mut self, now_ns: u64, range_mm: impl Fn(u16) -> u32, out: &mut Vec<u8>) {
        let Some((echo, start, end, cluster)) = &self.streaming else {
            return;
        };
        if now_ns < self.next_scan_ns {
            return;
        }
        self.next_scan_ns += SCAN_PERIOD_NS;
        let c = (*cluster).max(1) as u16;
        let ranges_mm = (*start..=*end).step_by(c as usize).map(&range_mm).collect();
        let counter = (now_ns / 1_000_000).saturating_sub(self.counter_lag_ms);
        let scan = Scan {
            command: *b"MD",
            status: STATUS_SCAN,
            start: *start,
            end: *end,
            cluster: *cluster,
            timestamp_ms: (counter % (1 << 24)) as u32,
            ranges_mm,
        };
        Reply::Scan(scan).encode(echo, out);
    }
}
