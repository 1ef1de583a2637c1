//! A SCIP 2.0 scanner as bytes (the device side, no I/O): it reads the PC's command lines,
//! answers them as its [`ScipModel`] (a Hokuyo UTM-30LX, or the chair's own scanner as a SCIP
//! device) does, and after `MD` sends a scan every period of the ranges it is given — what the
//! simulator's emulate mode puts on a pseudo-terminal, fed by its world. Its counter runs
//! `counter_lag_ms` behind the PC's clock.

use crate::scip::{parse_command, Command, Reply, Scan, LF, STATUS_OK, STATUS_SCAN};

/// What a scanner answers to `PP`, and how often it scans.
#[derive(Debug, Clone, PartialEq)]
pub struct ScipModel {
    pub name: String,
    pub dmin_mm: u32,
    pub dmax_mm: u32,
    /// Steps per full turn, the front step, the first and last step measured.
    pub ares: u32,
    pub afrt: u16,
    pub amin: u16,
    pub amax: u16,
    pub period_ns: u64,
}

impl ScipModel {
    /// The Hokuyo UTM-30LX: 270° in 1081 steps of 0.25°, 40 Hz, 23 mm – 60 m.
    pub fn utm_30lx() -> Self {
        Self {
            name: "UTM-30LX".into(),
            dmin_mm: 23,
            dmax_mm: 60_000,
            ares: 1440,
            afrt: 540,
            amin: 0,
            amax: 1080,
            period_ns: 25_000_000,
        }
    }

    /// A scanner of `beams` steps over `fov_deg`, centred ahead, at `rate_hz`, to
    /// `range_max_m`: the chair's own scanner (chair.toml) as a SCIP device. The step is
    /// rounded to a whole number of steps per turn (the LS4's 190° in 528 beams: 999 per turn,
    /// 189.9°).
    pub fn covering(fov_deg: f64, beams: u16, rate_hz: f64, range_max_m: f64) -> Self {
        let beams = beams.max(2);
        let ares = (360.0 * f64::from(beams - 1) / fov_deg.max(1.0)).round() as u32;
        Self {
            name: format!("emulated {beams} beams"),
            dmin_mm: 20,
            dmax_mm: (range_max_m * 1000.0).round() as u32,
            ares: ares.max(4),
            afrt: (beams - 1) / 2,
            amin: 0,
            amax: beams - 1,
            period_ns: (1e9 / rate_hz.max(1.0)) as u64,
        }
    }

    /// The direction of step `step` from the scanner's front, rad (counter-clockwise).
    pub fn angle(&self, step: u16) -> f64 {
        (f64::from(step) - f64::from(self.afrt)) * std::f64::consts::TAU / f64::from(self.ares)
    }

    fn parameters(&self) -> Vec<(String, String)> {
        let rpm = 60_000_000_000 / self.period_ns.max(1);
        [
            ("MODL", self.name.clone()),
            ("DMIN", self.dmin_mm.to_string()),
            ("DMAX", self.dmax_mm.to_string()),
            ("ARES", self.ares.to_string()),
            ("AMIN", self.amin.to_string()),
            ("AMAX", self.amax.to_string()),
            ("AFRT", self.afrt.to_string()),
            ("SCAN", rpm.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

impl Default for ScipModel {
    fn default() -> Self {
        Self::utm_30lx()
    }
}

#[derive(Debug, Clone, Default)]
pub struct ScipScanner {
    pub model: ScipModel,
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
    pub fn new(model: ScipModel) -> Self {
        Self {
            model,
            ..Self::default()
        }
    }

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
        let info = |command: &[u8; 2], fields: Vec<(String, String)>| Reply::Info {
            command: *command,
            fields,
        };
        let vendor = [("VEND", "Rolland emulator"), ("PROT", "SCIP 2.0")];
        let amax = self.model.amax;
        let reply = match parse_command(line) {
            Ok(Command::Scip2) => status(b"SC", *b"0E"),
            Ok(Command::Version) => info(
                b"VV",
                vendor.map(|(k, v)| (k.to_string(), v.to_string())).into(),
            ),
            Ok(Command::Parameters) => info(b"PP", self.model.parameters()),
            Ok(Command::Measure { .. }) if self.refuse_md.is_some() => {
                status(b"MD", self.refuse_md.unwrap_or(*b"0E"))
            }
            Ok(Command::Measure {
                start,
                end,
                cluster,
                ..
            }) if start <= end && end <= amax => {
                self.streaming = Some((line.to_vec(), start, end, cluster));
                self.next_scan_ns = now_ns + self.model.period_ns;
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

    /// Whether a scan is due by `now_ns` (streaming, and its period is up).
    pub fn due(&self, now_ns: u64) -> bool {
        self.streaming.is_some() && now_ns >= self.next_scan_ns
    }

    /// The scan due by `now_ns`, if streaming: `range_mm(step)` is each step's distance.
    pub fn tick(&mut self, now_ns: u64, range_mm: impl Fn(u16) -> u32, out: &mut Vec<u8>) {
        if !self.due(now_ns) {
            return;
        }
        let Some((echo, start, end, cluster)) = &self.streaming else {
            return;
        };
        // Behind by more than a period (the machine stalled): the next scan a period from now.
        self.next_scan_ns = (self.next_scan_ns + self.model.period_ns).max(now_ns);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chairs_scanner_as_a_scip_device_keeps_its_field_of_view_and_rate() {
        let ls4 = ScipModel::covering(190.0, 528, 25.0, 50.0);
        assert_eq!(
            (ls4.ares, ls4.afrt, ls4.amax, ls4.dmax_mm),
            (999, 263, 527, 50_000)
        );
        let fov = (ls4.angle(527) - ls4.angle(0)).to_degrees();
        assert!((fov - 190.0).abs() < 0.5, "{fov}");
        assert!(ls4.angle(0) < 0.0 && ls4.angle(527) > 0.0);
        assert_eq!(ls4.period_ns, 40_000_000);
        let pp = ls4.parameters();
        assert!(
            pp.contains(&("SCAN".to_string(), "1500".to_string())),
            "{pp:?}"
        );
    }
}
