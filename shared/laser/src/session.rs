//! The driver's conversation with a SCIP 2.0 scanner, as a pure step function (clock passed
//! in, no I/O): the handshake — `SCIP2.0`, `VV`, `PP` (the scanner's geometry), `MD` — then
//! continuous acquisition, each scan stamped on the PC's clock. A reply that does not come
//! within `reply_timeout_ns` is asked for again; a scanner silent for `silent_ns` while
//! streaming, or one that refuses, is stopped (`QT`) and the handshake starts over after
//! `retry_ns`. Nothing it does makes up a scan: while it recovers, no scan is published, so
//! the scan topic goes stale and the chair stops.

use crate::scip::{Command, Reply, Scan, ScipError, STATUS_OK, STATUS_SCAN};
use rolland_devices::clock::{DeviceClock, Stamped};

#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    pub reply_timeout_ns: u64,
    pub silent_ns: u64,
    pub retry_ns: u64,
    /// Steps wanted (clipped to the scanner's AMIN..=AMAX) and merged per beam.
    pub start: u16,
    pub end: u16,
    pub cluster: u8,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            reply_timeout_ns: 500_000_000,
            silent_ns: 200_000_000,
            retry_ns: 1_000_000_000,
            start: 0,
            end: 9999,
            cluster: 1,
        }
    }
}

/// The scanner's geometry from `PP`: steps per turn, the front step, the valid steps, range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Geometry {
    pub ares: u32,
    pub afrt: u32,
    pub amin: u32,
    pub amax: u32,
    pub dmin_mm: u32,
    pub dmax_mm: u32,
}

impl Geometry {
    fn from_fields(fields: &[(String, String)]) -> Option<Self> {
        let get = |k: &str| {
            let (_, v) = fields.iter().find(|(key, _)| key == k)?;
            v.trim().parse::<u32>().ok()
        };
        let g = Self {
            ares: get("ARES")?,
            afrt: get("AFRT")?,
            amin: get("AMIN")?,
            amax: get("AMAX")?,
            dmin_mm: get("DMIN")?,
            dmax_mm: get("DMAX")?,
        };
        (g.ares > 0 && g.amin <= g.amax && g.dmin_mm < g.dmax_mm).then_some(g)
    }

    /// The angle of step `step` from the scanner's front, rad (counter-clockwise).
    pub fn angle(&self, step: f64) -> f64 {
        (step - self.afrt as f64) * std::f64::consts::TAU / self.ares as f64
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Scip2,
    Version,
    Parameters,
    Measure,
    Streaming,
    /// Stopped after a fault; the handshake starts again at `until_ns`.
    Recovering {
        until_ns: u64,
    },
}

/// What went wrong, counted for the driver's report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    pub scans: u64,
    /// Replies that did not parse (checksum, garbage, cut off).
    pub broken: u32,
    /// Replies with a status other than done (or parameters without the geometry).
    pub refused: u32,
    /// Replies that did not come, and silences while streaming.
    pub timeouts: u32,
    /// Times the handshake started over.
    pub restarts: u32,
}

/// What to do this step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Output {
    pub send: Option<Command>,
    pub scan: Option<(Scan, Stamped)>,
}

#[derive(Debug, Clone)]
pub struct Session {
    pub config: SessionConfig,
    pub phase: Phase,
    pub geometry: Option<Geometry>,
    pub counters: Counters,
    pub clock: DeviceClock,
    /// When the phase's command was sent (or the last scan came, streaming).
    since_ns: u64,
    /// The phase's command is due (entering a phase, or its reply timed out).
    due: bool,
}

impl Session {
    pub fn new(config: SessionConfig) -> Self {
        Self {
            config,
            phase: Phase::Scip2,
            geometry: None,
            counters: Counters::default(),
            clock: DeviceClock::default(),
            since_ns: 0,
            due: true,
        }
    }

    /// One step at `now_ns`, with the reply read since the last (if any).
    pub fn step(&mut self, now_ns: u64, reply: Option<Result<Reply, ScipError>>) -> Output {
        let mut out = Output::default();
        match reply {
            Some(Ok(r)) => self.on_reply(now_ns, r, &mut out),
            Some(Err(_)) => self.counters.broken += 1,
            None => {}
        }
        if out.send.is_none() {
            out.send = self.on_time(now_ns);
        }
        out
    }

    fn on_time(&mut self, now_ns: u64) -> Option<Command> {
        let waited = now_ns.saturating_sub(self.since_ns);
        match self.phase {
            Phase::Recovering { until_ns } if now_ns >= until_ns => {
                self.counters.restarts += 1;
                self.enter(now_ns, Phase::Scip2)
            }
            Phase::Recovering { .. } => None,
            Phase::Streaming if waited > self.config.silent_ns => {
                self.counters.timeouts += 1;
                self.fault(now_ns)
            }
            Phase::Streaming => None,
            _ if self.due => {
                self.due = false;
                self.since_ns = now_ns;
                Some(self.command())
            }
            _ if waited > self.config.reply_timeout_ns => {
                self.counters.timeouts += 1;
                self.due = true;
                self.on_time(now_ns)
            }
            _ => None,
        }
    }

    fn on_reply(&mut self, now_ns: u64, r: Reply, out: &mut Output) {
        match (self.phase, r) {
            (Phase::Streaming | Phase::Measure, Reply::Scan(s)) if s.status == STATUS_SCAN => {
                let stamped = self.clock.stamp(now_ns, s.timestamp_ms);
                self.counters.scans += 1;
                self.phase = Phase::Streaming;
                self.since_ns = now_ns;
                out.scan = Some((s, stamped));
            }
            // SCIP2.0's answer, whatever its status (a device already in SCIP 2.0 refuses it).
            (Phase::Scip2, Reply::Status { command, .. }) if command == *b"SC" => {
                out.send = self.enter(now_ns, Phase::Version);
            }
            (Phase::Version, Reply::Info { command, .. }) if command == *b"VV" => {
                out.send = self.enter(now_ns, Phase::Parameters);
            }
            (Phase::Parameters, Reply::Info { command, fields }) if command == *b"PP" => {
                self.geometry = Geometry::from_fields(&fields);
                out.send = match self.geometry {
                    Some(_) => self.enter(now_ns, Phase::Measure),
                    None => self.refuse(now_ns),
                };
            }
            (Phase::Measure, Reply::Status { command, status }) if command == *b"MD" => {
                out.send = match status == STATUS_OK {
                    true => self.enter(now_ns, Phase::Streaming),
                    false => self.refuse(now_ns),
                };
            }
            (Phase::Streaming, Reply::Status { command, status })
                if command == *b"MD" && status != STATUS_OK =>
            {
                out.send = self.refuse(now_ns);
            }
            // Late answers to an earlier attempt (and QT's) are no news.
            _ => {}
        }
    }

    fn refuse(&mut self, now_ns: u64) -> Option<Command> {
        self.counters.refused += 1;
        self.fault(now_ns)
    }

    fn fault(&mut self, now_ns: u64) -> Option<Command> {
        self.phase = Phase::Recovering {
            until_ns: now_ns + self.config.retry_ns,
        };
        Some(Command::Quit)
    }

    fn enter(&mut self, now_ns: u64, phase: Phase) -> Option<Command> {
        self.phase = phase;
        self.since_ns = now_ns;
        self.due = false;
        match phase {
            Phase::Streaming | Phase::Recovering { .. } => None,
            _ => Some(self.command()),
        }
    }

    /// The command of the handshake's phase.
    fn command(&self) -> Command {
        match self.phase {
            Phase::Scip2 => Command::Scip2,
            Phase::Version => Command::Version,
            Phase::Parameters => Command::Parameters,
            _ => {
                let g = self.geometry.unwrap_or_default();
                let c = &self.config;
                Command::Measure {
                    start: (c.start as u32).max(g.amin) as u16,
                    end: (c.end as u32).min(g.amax) as u16,
                    cluster: c.cluster,
                    skip: 0,
                    scans: 0,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
