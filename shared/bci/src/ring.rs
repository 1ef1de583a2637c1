//! The newest 2 s of an EEG, as an amplifier's driver keeps them: a ring of samples, copied
//! out oldest first into an `eeg/window`.

use rolland_messages::*;

pub struct EegRing {
    samples: Box<[f32; EEG_WINDOW_SAMPLES * MAX_EEG_CHANNELS]>,
    /// The index of the sample after the newest.
    end: u64,
}

impl Default for EegRing {
    fn default() -> Self {
        Self {
            samples: Box::new([0.0; EEG_WINDOW_SAMPLES * MAX_EEG_CHANNELS]),
            end: 0,
        }
    }
}

impl EegRing {
    /// The slot of the next sample (`MAX_EEG_CHANNELS` values), taken as written.
    pub fn next_slot(&mut self) -> &mut [f32] {
        let i = (self.end % EEG_WINDOW_SAMPLES as u64) as usize * MAX_EEG_CHANNELS;
        self.end += 1;
        &mut self.samples[i..i + MAX_EEG_CHANNELS]
    }

    /// The index of the sample after the newest.
    pub fn end(&self) -> u64 {
        self.end
    }

    /// The newest samples into `w`, oldest first.
    pub fn fill(&self, w: &mut EegWindow, sample_rate_hz: f64, channels: usize) {
        let count = self.end.min(EEG_WINDOW_SAMPLES as u64) as usize;
        let first = self.end - count as u64;
        for k in 0..count {
            let i = ((first + k as u64) % EEG_WINDOW_SAMPLES as u64) as usize;
            let (src, dst) = (i * MAX_EEG_CHANNELS, k * MAX_EEG_CHANNELS);
            w.samples[dst..dst + MAX_EEG_CHANNELS]
                .copy_from_slice(&self.samples[src..src + MAX_EEG_CHANNELS]);
        }
        w.sample_rate_hz = sample_rate_hz as f32;
        w.channels = channels as u32;
        w.count = count as u32;
        w.end_index = self.end;
    }
}
