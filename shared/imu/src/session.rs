//! The driver's conversation with an XSens MT, as a pure step function (clock passed in, no
//! I/O): GoToConfig, SetPeriod (100 Hz), SetOutputMode (orientation), SetOutputSettings (Euler
//! angles and a sample counter), GoToMeasurement, then an MTData sample every period, stamped
//! by the tracker's sample counter mapped onto the PC's clock. A command not acknowledged
//! within `reply_timeout_ns` is sent again; a tracker silent for `silent_ns` while measuring,
//! or one that answers Error, is put back into configuration and started over after
//! `retry_ns`. Nothing it does makes up a sample: while it recovers nothing is published, so
//! `imu/head` goes stale and the head joystick stops the chair.

use crate::xbus::{mid, Euler, Frame, XbusError, OUTPUT_MODE_ORIENTATION};
use crate::xbus::{OUTPUT_SETTINGS_EULER_COUNTER, PERIOD_UNIT_HZ};
use rolland_devices::clock::{DeviceClock, Stamped};

#[derive(Debug, Clone, PartialEq)]
pub struct ImuConfig {
    pub reply_timeout_ns: u64,
    pub silent_ns: u64,
    pub retry_ns: u64,
    /// The sample period in SetPeriod's unit (1/115200 s; 1152: 100 Hz).
    pub period: u16,
}

impl Default for ImuConfig {
    fn default() -> Self {
        Self {
            reply_timeout_ns: 500_000_000,
            silent_ns: 50_000_000,
            retry_ns: 1_000_000_000,
            period: 1152,
        }
    }
}

impl ImuConfig {
    /// One sample period, ms (10 at 100 Hz).
    pub fn period_ms(&self) -> f64 {
        f64::from(self.period) * 1000.0 / f64::from(PERIOD_UNIT_HZ)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Config,
    Period,
    OutputMode,
    OutputSettings,
    Measure,
    Measuring,
    Recovering { until_ns: u64 },
}

/// What went wrong, counted for the driver's report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    pub samples: u64,
    /// Messages that did not parse (checksum, garbage, cut off, malformed MTData).
    pub broken: u32,
    /// Error messages from the tracker.
    pub refused: u32,
    pub timeouts: u32,
    pub restarts: u32,
}

/// One orientation, radians, stamped on the PC's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    pub stamped: Stamped,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Output {
    pub send: Option<Frame>,
    pub sample: Option<Sample>,
}

#[derive(Debug, Clone)]
pub struct ImuSession {
    pub config: ImuConfig,
    pub phase: Phase,
    pub counters: Counters,
    pub clock: DeviceClock,
    since_ns: u64,
    due: bool,
}

impl ImuSession {
    pub fn new(config: ImuConfig) -> Self {
        // The 16-bit sample counter wraps every 65536 periods.
        let wrap_ms = (65_536.0 * config.period_ms()).round() as u64;
        Self {
            clock: DeviceClock::wrapping_at(wrap_ms),
            config,
            phase: Phase::Config,
            counters: Counters::default(),
            since_ns: 0,
            due: true,
        }
    }

    /// One step at `now_ns`, with the message read since the last (if any).
    pub fn step(&mut self, now_ns: u64, frame: Option<Result<Frame, XbusError>>) -> Output {
        let mut out = Output::default();
        match frame {
            Some(Ok(f)) => self.on_frame(now_ns, &f, &mut out),
            Some(Err(_)) => self.counters.broken += 1,
            None => {}
        }
        if out.send.is_none() {
            out.send = self.on_time(now_ns);
        }
        out
    }

    fn on_frame(&mut self, now_ns: u64, f: &Frame, out: &mut Output) {
        let acked = |m: u8| f.mid == m + 1;
        match self.phase {
            Phase::Measuring | Phase::Measure if f.mid == mid::MT_DATA => {
                match Euler::decode(f.data()) {
                    Ok(e) => out.sample = Some(self.sample(now_ns, &e)),
                    Err(_) => self.counters.broken += 1,
                }
            }
            _ if f.mid == mid::ERROR => out.send = self.fault(now_ns, true),
            // A tracker powered up announces itself; acknowledged, it stays in configuration.
            _ if f.mid == mid::WAKE_UP => {
                self.enter(now_ns, Phase::Period);
                out.send = Some(Frame::new(mid::WAKE_UP + 1, &[]));
                self.due = true;
            }
            Phase::Config if acked(mid::GO_TO_CONFIG) => {
                out.send = self.enter(now_ns, Phase::Period)
            }
            Phase::Period if acked(mid::SET_PERIOD) => {
                out.send = self.enter(now_ns, Phase::OutputMode)
            }
            Phase::OutputMode if acked(mid::SET_OUTPUT_MODE) => {
                out.send = self.enter(now_ns, Phase::OutputSettings)
            }
            Phase::OutputSettings if acked(mid::SET_OUTPUT_SETTINGS) => {
                out.send = self.enter(now_ns, Phase::Measure)
            }
            Phase::Measure if acked(mid::GO_TO_MEASUREMENT) => {
                out.send = self.enter(now_ns, Phase::Measuring)
            }
            // Late acknowledgements of an earlier attempt are no news.
            _ => {}
        }
    }

    fn sample(&mut self, now_ns: u64, e: &Euler) -> Sample {
        let device_ms = (f64::from(e.counter) * self.config.period_ms()).round() as u32;
        let stamped = self.clock.stamp(now_ns, device_ms);
        self.counters.samples += 1;
        self.phase = Phase::Measuring;
        self.since_ns = now_ns;
        Sample {
            roll: f64::from(e.roll_deg).to_radians(),
            pitch: f64::from(e.pitch_deg).to_radians(),
            yaw: f64::from(e.yaw_deg).to_radians(),
            stamped,
        }
    }

    fn on_time(&mut self, now_ns: u64) -> Option<Frame> {
        let waited = now_ns.saturating_sub(self.since_ns);
        match self.phase {
            Phase::Recovering { until_ns } if now_ns >= until_ns => {
                self.counters.restarts += 1;
                self.enter(now_ns, Phase::Config)
            }
            Phase::Recovering { .. } => None,
            Phase::Measuring if waited > self.config.silent_ns => self.fault(now_ns, false),
            Phase::Measuring => None,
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

    /// Back to configuration (it stops measuring) and a fresh start after `retry_ns`.
    fn fault(&mut self, now_ns: u64, refused: bool) -> Option<Frame> {
        match refused {
            true => self.counters.refused += 1,
            false => self.counters.timeouts += 1,
        }
        self.phase = Phase::Recovering {
            until_ns: now_ns + self.config.retry_ns,
        };
        Some(Frame::new(mid::GO_TO_CONFIG, &[]))
    }

    fn enter(&mut self, now_ns: u64, phase: Phase) -> Option<Frame> {
        self.phase = phase;
        self.since_ns = now_ns;
        self.due = false;
        match phase {
            Phase::Measuring | Phase::Recovering { .. } => None,
            _ => Some(self.command()),
        }
    }

    /// The command of the configuration's phase.
    fn command(&self) -> Frame {
        match self.phase {
            Phase::Period => Frame::new(mid::SET_PERIOD, &self.config.period.to_be_bytes()),
            Phase::OutputMode => {
                Frame::new(mid::SET_OUTPUT_MODE, &OUTPUT_MODE_ORIENTATION.to_be_bytes())
            }
            Phase::OutputSettings => Frame::new(
                mid::SET_OUTPUT_SETTINGS,
                &OUTPUT_SETTINGS_EULER_COUNTER.to_be_bytes(),
            ),
            Phase::Measure => Frame::new(mid::GO_TO_MEASUREMENT, &[]),
            _ => Frame::new(mid::GO_TO_CONFIG, &[]),
        }
    }
}

#[cfg(test)]
mod tests;
