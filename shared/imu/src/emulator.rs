//! An XSens MT as bytes (the device side, no I/O): it reads the PC's Xbus messages, keeps the
//! configuration they set, acknowledges each, and in measurement sends MTData (Euler angles and
//! its sample counter) every period — what the simulator's emulate mode puts on a
//! pseudo-terminal, fed by the simulated head.

use crate::xbus::{mid, Euler, Frame, FrameReader, OUTPUT_MODE_ORIENTATION};
use crate::xbus::{OUTPUT_SETTINGS_EULER_COUNTER, PERIOD_UNIT_HZ};

/// The MT's error code for a command it does not take (in an Error message).
pub const ERROR_INVALID: u8 = 0x04;

#[derive(Debug, Clone)]
pub struct MtTracker {
    reader: FrameReader,
    measuring: bool,
    period: u16,
    mode: u16,
    settings: u32,
    next_ns: u64,
    counter: u16,
    /// Answers GoToMeasurement with Error instead (a fault to inject).
    pub refuse_measurement: bool,
}

impl Default for MtTracker {
    fn default() -> Self {
        Self {
            reader: FrameReader::new(),
            measuring: false,
            period: 1152,
            mode: 0,
            settings: 0,
            next_ns: 0,
            counter: 0,
            refuse_measurement: false,
        }
    }
}

impl MtTracker {
    /// Bytes from the PC; the answers to every message completed go into `out`.
    pub fn receive(&mut self, now_ns: u64, bytes: &[u8], out: &mut Vec<u8>) {
        self.reader.push(bytes);
        while let Some(f) = self.reader.next_frame() {
            if let Ok(f) = f {
                self.answer(now_ns, &f).encode(out);
            }
        }
    }

    fn answer(&mut self, now_ns: u64, f: &Frame) -> Frame {
        let ack = Frame::new(f.mid.wrapping_add(1), &[]);
        let error = Frame::new(mid::ERROR, &[ERROR_INVALID]);
        match (f.mid, f.data()) {
            (mid::GO_TO_CONFIG, []) => {
                self.measuring = false;
                ack
            }
            (mid::SET_PERIOD, &[a, b]) if !self.measuring => {
                self.period = u16::from_be_bytes([a, b]).max(1);
                ack
            }
            (mid::SET_OUTPUT_MODE, &[a, b]) if !self.measuring => {
                self.mode = u16::from_be_bytes([a, b]);
                ack
            }
            (mid::SET_OUTPUT_SETTINGS, &[a, b, c, d]) if !self.measuring => {
                self.settings = u32::from_be_bytes([a, b, c, d]);
                ack
            }
            (mid::GO_TO_MEASUREMENT, []) if self.can_measure() => {
                self.measuring = true;
                self.next_ns = now_ns + self.period_ns();
                ack
            }
            _ => error,
        }
    }

    /// Only the configuration this emulator serves: Euler angles and a sample counter.
    fn can_measure(&self) -> bool {
        !self.refuse_measurement
            && self.mode == OUTPUT_MODE_ORIENTATION
            && self.settings == OUTPUT_SETTINGS_EULER_COUNTER
    }

    fn period_ns(&self) -> u64 {
        u64::from(self.period) * 1_000_000_000 / u64::from(PERIOD_UNIT_HZ)
    }

    /// Whether a sample is due by `now_ns`.
    pub fn due(&self, now_ns: u64) -> bool {
        self.measuring && now_ns >= self.next_ns
    }

    /// The sample due by `now_ns`, of the head's `(roll, pitch, yaw)` in degrees.
    pub fn tick(&mut self, now_ns: u64, head_deg: (f64, f64, f64), out: &mut Vec<u8>) {
        if !self.due(now_ns) {
            return;
        }
        // Behind by more than a period (the machine stalled): the next a period from now.
        self.next_ns = (self.next_ns + self.period_ns()).max(now_ns);
        let (roll, pitch, yaw) = head_deg;
        let e = Euler {
            roll_deg: roll as f32,
            pitch_deg: pitch as f32,
            yaw_deg: yaw as f32,
            counter: self.counter,
        };
        self.counter = self.counter.wrapping_add(1);
        Frame::new(mid::MT_DATA, &e.encode()).encode(out);
    }
}
