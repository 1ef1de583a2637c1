//! The EEG amplifier of a simulated BCI user: the synthetic EEG (`rolland_bci::eeg`) sampled
//! on the simulation's clock, published as the newest 2 s (`eeg/window`) every 1/8 s, as an
//! amplifier's driver delivers blocks.

use rolland_bci::{EegGenerator, EegParams, EegRing};
use rolland_messages::*;

/// A window is published every this many new samples (1/8 s at 256 Hz).
const PUBLISH_EVERY: u64 = 32;
/// A simulator that was held catches up at most this much per step, s.
const MAX_CATCH_UP_S: f64 = 10.0;

pub struct EegAmp {
    eeg: EegGenerator,
    ring: EegRing,
    published: u64,
}

impl EegAmp {
    pub fn new(snr_db: f64, seed: u64) -> Self {
        let p = EegParams {
            snr_db,
            ..Default::default()
        };
        Self {
            eeg: EegGenerator::new(p, seed),
            ring: EegRing::default(),
            published: 0,
        }
    }

    /// Samples up to `t` s since the start with `light` looked at; whether a window is due.
    pub fn advance(&mut self, t: f64, light: Option<usize>) -> bool {
        self.eeg.attend(light);
        let fs = self.eeg.params().sample_rate_hz;
        let due = (t.max(0.0) * fs) as u64;
        let due = due.min(self.eeg.index() + (MAX_CATCH_UP_S * fs) as u64);
        while self.eeg.index() < due {
            self.eeg.next_sample(self.ring.next_slot());
        }
        self.eeg.index() >= self.published + PUBLISH_EVERY
    }

    /// The newest samples, oldest first, into `w`.
    pub fn fill(&mut self, w: &mut EegWindow) {
        let p = self.eeg.params();
        self.ring.fill(w, p.sample_rate_hz, p.channels);
        self.published = self.ring.end();
    }
}
