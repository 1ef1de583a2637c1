//! A synthetic multi-channel EEG after the signal model of thesis A.8 eq. 1.1.5: on channel
//! i, the SSVEP of the attended light (its fundamental and harmonics, a gain and phase per
//! channel), background brain activity mixed onto the channels (two alpha rhythms near 10 Hz
//! and broadband sources), 50 Hz mains, and sensor noise; seeded.
//!
//! The SNR is the SSVEP's power over the background's (brain and sensor noise, mains left
//! out), both averaged over the channels, in dB, over the whole band: an SNR of −20 dB is a
//! per-bin SNR of about +1 dB in a block of 1 s.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rolland_messages::MAX_EEG_CHANNELS;
use std::f64::consts::TAU;

/// The stimulation frequencies of the four lights, Hz (thesis A.8: 13–16 Hz).
pub const STIMULATION_HZ: [f64; 4] = [13.0, 14.0, 15.0, 16.0];
/// The harmonics the brain follows a light with, relative amplitude of each.
const HARMONIC_GAIN: [f64; 3] = [1.0, 0.5, 0.25];
const ALPHA_HZ: [f64; 2] = [9.5, 10.5];
const BROADBAND_SOURCES: usize = 4;
const SOURCES: usize = ALPHA_HZ.len() + BROADBAND_SOURCES;
/// How fast the SSVEP follows attention, s.
const ONSET_S: f64 = 0.3;

/// `[eeg]` of a simulated BCI user.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EegParams {
    pub sample_rate_hz: f64,
    pub channels: usize,
    /// SSVEP over background, dB (see the module's text).
    pub snr_db: f64,
    /// The share of the brain's background that is alpha rhythm.
    pub alpha_share: f64,
    /// The share of the background that is sensor noise (independent per channel).
    pub sensor_share: f64,
    /// Mains power relative to the background (an unshielded office: about 1).
    pub mains_share: f64,
    /// The background's RMS per channel, µV.
    pub background_uv: f64,
}

impl Default for EegParams {
    fn default() -> Self {
        Self {
            sample_rate_hz: 256.0,
            channels: 8,
            snr_db: -16.0,
            alpha_share: 0.4,
            sensor_share: 0.2,
            mains_share: 1.0,
            background_uv: 10.0,
        }
    }
}

impl EegParams {
    /// Checks the ranges, naming `section.field`.
    pub fn validate(&self, section: &str) -> Result<(), String> {
        let bad = |f: &str, why: &str| Err(format!("{section}.{f}: {why}"));
        if !(128.0..=2048.0).contains(&self.sample_rate_hz) {
            return bad("sample_rate_hz", "must be within 128–2048 Hz");
        }
        if !(1..=MAX_EEG_CHANNELS).contains(&self.channels) {
            return bad("channels", &format!("must be within 1–{MAX_EEG_CHANNELS}"));
        }
        if !(-60.0..=40.0).contains(&self.snr_db) {
            return bad("snr_db", "must be within −60–40 dB");
        }
        let share = |v: f64| (0.0..=1.0).contains(&v);
        if !share(self.alpha_share) || !share(self.sensor_share) {
            return bad(
                "alpha_share",
                "alpha_share and sensor_share must be within 0–1",
            );
        }
        if !(0.0..=100.0).contains(&self.mains_share) {
            return bad("mains_share", "must be within 0–100");
        }
        if !(self.background_uv > 0.0 && self.background_uv <= 1000.0) {
            return bad("background_uv", "must be within 0–1000 µV");
        }
        Ok(())
    }
}

/// An autoregressive source of unit variance: AR(2) resonating at a frequency (alpha) or
/// AR(1) low-pass (broadband).
#[derive(Debug, Clone, Copy, Default)]
struct Source {
    a1: f64,
    a2: f64,
    drive: f64,
    x1: f64,
    x2: f64,
}

impl Source {
    fn resonator(hz: f64, fs: f64) -> Self {
        let r = 0.985_f64;
        let (a1, a2) = (2.0 * r * (TAU * hz / fs).cos(), -r * r);
        // Stationary variance of AR(2) per unit drive: (1 − a2) / ((1 + a2)((1 − a2)² − a1²)).
        let var = (1.0 - a2) / ((1.0 + a2) * ((1.0 - a2).powi(2) - a1 * a1));
        Self::with(a1, a2, var)
    }
    fn low_pass() -> Self {
        let a1 = 0.9_f64;
        Self::with(a1, 0.0, 1.0 / (1.0 - a1 * a1))
    }
    fn with(a1: f64, a2: f64, var: f64) -> Self {
        Self {
            a1,
            a2,
            drive: 1.0 / var.sqrt(),
            ..Default::default()
        }
    }
    fn next(&mut self, w: f64) -> f64 {
        let x = self.a1 * self.x1 + self.a2 * self.x2 + self.drive * w;
        (self.x2, self.x1) = (self.x1, x);
        x
    }
}

/// The EEG of one simulated user, sample by sample.
pub struct EegGenerator {
    p: EegParams,
    rng: ChaCha8Rng,
    index: u64,
    sources: [Source; SOURCES],
    /// Source j onto channel i, scaled so each channel's background has unit variance.
    mixing: [[f64; MAX_EEG_CHANNELS]; SOURCES],
    sensor_sd: [f64; MAX_EEG_CHANNELS],
    ssvep_gain: [f64; MAX_EEG_CHANNELS],
    phase: [[f64; HARMONIC_GAIN.len()]; MAX_EEG_CHANNELS],
    mains_gain: [f64; MAX_EEG_CHANNELS],
    /// The SSVEP's fundamental amplitude for the SNR (background of unit variance).
    amplitude: f64,
    attended: Option<usize>,
    /// Each light's SSVEP envelope, 0–1: follows attention with `ONSET_S`.
    envelope: [f64; STIMULATION_HZ.len()],
}

impl EegGenerator {
    pub fn new(p: EegParams, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ SEED_MASK);
        let fs = p.sample_rate_hz;
        let mut sources = [Source::low_pass(); SOURCES];
        for (s, hz) in sources.iter_mut().zip(ALPHA_HZ) {
            *s = Source::resonator(hz, fs);
        }
        let mut mixing = [[0.0; MAX_EEG_CHANNELS]; SOURCES];
        let (alpha_w, broad_w) = (
            (p.alpha_share / ALPHA_HZ.len() as f64).sqrt(),
            ((1.0 - p.alpha_share) / BROADBAND_SOURCES as f64).sqrt(),
        );
        for (j, row) in mixing.iter_mut().enumerate() {
            let w = if j < ALPHA_HZ.len() { alpha_w } else { broad_w };
            for m in row.iter_mut().take(p.channels) {
                *m = w * gauss(&mut rng);
            }
        }
        let mut sensor_sd = [0.0; MAX_EEG_CHANNELS];
        for (i, sd) in sensor_sd.iter_mut().enumerate().take(p.channels) {
            // The brain's share scaled to 1 − sensor_share, the sensor's the rest.
            let brain: f64 = mixing.iter().map(|r| r[i] * r[i]).sum();
            let scale = ((1.0 - p.sensor_share) / brain.max(1e-12)).sqrt();
            mixing.iter_mut().for_each(|r| r[i] *= scale);
            *sd = p.sensor_share.sqrt();
        }
        let mut ssvep_gain = [0.0; MAX_EEG_CHANNELS];
        let mut phase = [[0.0; HARMONIC_GAIN.len()]; MAX_EEG_CHANNELS];
        let mut mains_gain = [0.0; MAX_EEG_CHANNELS];
        for i in 0..p.channels {
            ssvep_gain[i] = rng.gen_range(0.4..1.0);
            phase[i]
                .iter_mut()
                .for_each(|f| *f = rng.gen_range(0.0..TAU));
            mains_gain[i] = rng.gen_range(0.5..1.5) * (2.0 * p.mains_share).sqrt();
        }
        let n = p.channels as f64;
        let mean_gain2 = ssvep_gain.iter().map(|g| g * g).sum::<f64>() / n;
        let harmonics2: f64 = HARMONIC_GAIN.iter().map(|h| h * h).sum();
        let snr = 10f64.powf(p.snr_db / 10.0);
        let amplitude = (2.0 * snr / (mean_gain2 * harmonics2)).sqrt();
        Self {
            p,
            rng,
            index: 0,
            sources,
            mixing,
            sensor_sd,
            ssvep_gain,
            phase,
            mains_gain,
            amplitude,
            attended: None,
            envelope: [0.0; STIMULATION_HZ.len()],
        }
    }

    pub fn params(&self) -> &EegParams {
        &self.p
    }

    /// The light the user attends to (index into [`STIMULATION_HZ`]), or none.
    pub fn attend(&mut self, light: Option<usize>) {
        self.attended = light.filter(|&l| l < STIMULATION_HZ.len());
    }

    /// The index of the next sample.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The next sample of every channel, µV, into `out[..channels]`.
    pub fn next_sample(&mut self, out: &mut [f32]) {
        let fs = self.p.sample_rate_hz;
        let t = self.index as f64 / fs;
        self.index += 1;
        let follow = 1.0 - (-1.0 / (ONSET_S * fs)).exp();
        for (l, e) in self.envelope.iter_mut().enumerate() {
            let target = if self.attended == Some(l) { 1.0 } else { 0.0 };
            *e += follow * (target - *e);
        }
        let mut z = [0.0; SOURCES];
        for (zj, s) in z.iter_mut().zip(self.sources.iter_mut()) {
            *zj = s.next(gauss(&mut self.rng));
        }
        let mains = (TAU * 50.0 * t).sin();
        let scale = self.p.background_uv;
        for (i, o) in out.iter_mut().enumerate().take(self.p.channels) {
            let mut y: f64 = (0..SOURCES).map(|j| self.mixing[j][i] * z[j]).sum();
            y += self.sensor_sd[i] * gauss(&mut self.rng);
            y += self.mains_gain[i] * mains;
            y += self.ssvep(i, t);
            *o = (scale * y) as f32;
        }
    }

    fn ssvep(&self, channel: usize, t: f64) -> f64 {
        let mut y = 0.0;
        for (&f, &e) in STIMULATION_HZ.iter().zip(&self.envelope) {
            if e < 1e-4 {
                continue;
            }
            for (k, h) in HARMONIC_GAIN.iter().enumerate() {
                let w = TAU * f * (k + 1) as f64;
                y += e * h * (w * t + self.phase[channel][k]).sin();
            }
        }
        self.amplitude * self.ssvep_gain[channel] * y
    }
}

/// Keeps the EEG's random stream apart from others drawn from the same scenario seed.
const SEED_MASK: u64 = 0x5e7e_b00c;

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}
