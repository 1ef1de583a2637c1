//! What the laser process asks of a scanner's protocol: bytes in, commands out, the newest
//! scan as a `LaserScan`, and its state and counts. SCIP 2.0 is [`Scip`]; another protocol
//! (SICK's continuous data output) is one more implementation and one name in
//! [`by_name`].

use crate::beams::to_laser_scan;
use crate::scip::ReplyReader;
use crate::session::{Phase, Session, SessionConfig};
use rolland_messages::{
    DeviceStatus, LaserScan, Zeroable, DEVICE_RECOVERING, DEVICE_STARTING, DEVICE_STREAMING,
};

/// One scanner's protocol, as a step function (clock passed in, no I/O).
pub trait ScannerProtocol: Send {
    /// One step at `now_ns` with the bytes read since the last: commands to send are
    /// appended to `send`; true if a good scan came among them ([`ScannerProtocol::scan`]).
    fn step(&mut self, now_ns: u64, received: &[u8], send: &mut Vec<u8>) -> bool;
    /// The newest good scan, stamped on the PC's clock, beam angles in the scanner's frame.
    fn scan(&self) -> &LaserScan;
    /// The device was (re)opened: start the conversation from the beginning.
    fn restart(&mut self);
    /// Its state and counts into `status` (`DEVICE_*`, frames, broken, refused, timeouts,
    /// restarts, drift, latency); the process fills in the rest.
    fn status(&self, now_ns: u64, status: &mut DeviceStatus);
}

/// The protocols a `protocol` parameter may name.
pub const PROTOCOLS: [&str; 1] = ["scip2"];

/// The protocol named `name` (one of [`PROTOCOLS`]).
pub fn by_name(name: &str, config: SessionConfig) -> Option<Box<dyn ScannerProtocol>> {
    match name {
        "scip2" => Some(Box::new(Scip::new(config))),
        _ => None,
    }
}

/// SCIP 2.0 (Hokuyo URG/UTM): the reply reader, the session and the beams.
pub struct Scip {
    config: SessionConfig,
    reader: ReplyReader,
    session: Session,
    scan: Box<LaserScan>,
    /// Scans the codec read but that could not be a `LaserScan` (too many beams).
    unusable: u32,
    latency_ns: u64,
}

impl Scip {
    pub fn new(config: SessionConfig) -> Self {
        Self {
            reader: ReplyReader::new(),
            session: Session::new(config.clone()),
            config,
            scan: LaserScan::boxed(),
            unusable: 0,
            latency_ns: 0,
        }
    }

    pub fn session(&self) -> &Session {
        &self.session
    }
}

impl ScannerProtocol for Scip {
    fn step(&mut self, now_ns: u64, received: &[u8], send: &mut Vec<u8>) -> bool {
        self.reader.push(received);
        let mut fresh = false;
        let mut reply = self.reader.next_reply();
        loop {
            let out = self.session.step(now_ns, reply);
            if let Some(command) = out.send {
                command.encode(send);
            }
            if let (Some((scan, stamped)), Some(g)) = (out.scan, self.session.geometry) {
                self.latency_ns = stamped.latency_ns;
                match to_laser_scan(&scan, &g, 0, stamped.stamp_ns, 0, &mut self.scan) {
                    Ok(()) => fresh = true,
                    Err(_) => self.unusable += 1,
                }
            }
            match self.reader.next_reply() {
                Some(r) => reply = Some(r),
                None => break,
            }
        }
        fresh
    }

    fn scan(&self) -> &LaserScan {
        &self.scan
    }

    fn restart(&mut self) {
        *self = Self::new(self.config.clone());
    }

    fn status(&self, now_ns: u64, status: &mut DeviceStatus) {
        let c = &self.session.counters;
        status.state = match self.session.phase {
            Phase::Streaming => DEVICE_STREAMING,
            Phase::Recovering { .. } => DEVICE_RECOVERING,
            _ => DEVICE_STARTING,
        };
        status.frames = c.scans;
        status.broken = c.broken;
        status.refused = c.refused + self.unusable;
        status.timeouts = c.timeouts;
        status.restarts = c.restarts;
        status.drift_ppm = self.session.clock.drift_ppm(now_ns).unwrap_or(f64::NAN);
        status.latency_ns = self.latency_ns;
    }
}
