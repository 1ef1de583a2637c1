//! The `bci` process: cuts blocks out of `eeg/window`, decides one every `step_s`, and
//! publishes each decision on `hmi/bci` (a command, or none). Silent while the EEG is missing,
//! stale or malformed: hmi takes a silent BCI for dead and stops the chair.

use crate::decoder::BciDecoder;
use crate::detector::{DetectorParams, SsvepDetector};
use crate::{LIGHT_COMMANDS, STIMULATION_HZ};
use nalgebra::DMatrix;
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};

/// `[processes.bci.params]`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BciParams {
    pub detector: DetectorParams,
    /// A decision this often, s (blocks overlap when shorter than `detector.block_s`).
    pub step_s: f64,
    /// Decisions in a row for the same light that make a command.
    pub confirm: u32,
    /// EEG older than this is stale: no decision, s.
    pub stale_s: f64,
}

impl Default for BciParams {
    fn default() -> Self {
        Self {
            detector: DetectorParams::default(),
            step_s: 0.5,
            confirm: 2,
            stale_s: 0.5,
        }
    }
}

impl BciParams {
    pub fn validate(&self, section: &str) -> Result<(), String> {
        self.detector.validate(&format!("{section}.detector"))?;
        if !(0.1..=self.detector.block_s).contains(&self.step_s) {
            return Err(format!(
                "{section}.step_s: must be within 0.1 s and detector.block_s"
            ));
        }
        if !(1..=10).contains(&self.confirm) {
            return Err(format!("{section}.confirm: must be within 1–10"));
        }
        if !(0.05..=5.0).contains(&self.stale_s) {
            return Err(format!("{section}.stale_s: must be within 0.05–5 s"));
        }
        Ok(())
    }
}

pub struct BciState {
    p: BciParams,
    /// Made for the amplifier's sample rate with its first window.
    detector: Option<(f32, SsvepDetector)>,
    decoder: BciDecoder,
    /// The amplifier index the next block ends at.
    next_end: u64,
    blocks: u64,
    /// Blocks skipped because the EEG came too late to hold them.
    pub skipped: u64,
}

impl BciState {
    pub fn new(p: BciParams) -> Self {
        Self {
            p,
            detector: None,
            decoder: BciDecoder::new(p.confirm),
            next_end: 0,
            blocks: 0,
            skipped: 0,
        }
    }

    /// The next block's decision, if the window holds it; `Refused` for a malformed window.
    pub fn step(&mut self, w: &EegWindow, out: &mut BciCommand) -> Result<bool, String> {
        let (channels, count) = (w.channels as usize, w.count as usize);
        if !(1..=MAX_EEG_CHANNELS).contains(&channels) || count > EEG_WINDOW_SAMPLES {
            return Err(format!("eeg/window: {channels} channels, {count} samples"));
        }
        if !(128.0..=2048.0).contains(&w.sample_rate_hz) {
            return Err(format!("eeg/window: sample rate {} Hz", w.sample_rate_hz));
        }
        let rate = w.sample_rate_hz;
        if self.detector.as_ref().is_none_or(|(r, _)| *r != rate) {
            let d = SsvepDetector::new(self.p.detector, rate as f64);
            self.next_end = 0;
            self.detector = Some((rate, d));
        }
        let Some((_, detector)) = self.detector.as_mut() else {
            return Ok(false);
        };
        let n = detector.block_samples();
        let first = w.end_index.saturating_sub(count as u64);
        if self.next_end < first + n as u64 {
            // The first block, or one the window no longer holds: the newest one whole.
            self.skipped += (self.next_end != 0) as u64;
            self.next_end = (first + n as u64).max(self.next_end);
        }
        if w.end_index < self.next_end || count < n {
            return Ok(false);
        }
        let start = (self.next_end - n as u64 - first) as usize;
        let block = DMatrix::from_fn(n, channels, |t, c| {
            w.samples[(start + t) * MAX_EEG_CHANNELS + c] as f64
        });
        let step = ((self.p.step_s * rate as f64).round() as u64).max(1);
        self.next_end += step;
        self.blocks += 1;
        let decision = detector
            .decide(&block)
            .map_err(|e| format!("eeg/window: {e}"))?;
        let command = self.decoder.step(decision.light);
        *out = BciCommand {
            header: out.header,
            command: command.map_or(BCI_NONE, |l| LIGHT_COMMANDS[l]),
            frequency_hz: decision.light.map_or(0.0, |l| STIMULATION_HZ[l] as f32),
            statistic: decision.statistics[decision.best],
            threshold: detector.params().threshold,
            block: self.blocks,
        };
        Ok(true)
    }
}

impl rolland_process::Process for BciState {
    const BINARY: &'static str = "rolland-bci";
    type Params = BciParams;
    type Resource = ();
    type Ports<B: Bus> = BciPorts<B>;

    fn check(params: &BciParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params", setting.name);
        params.validate(&section).map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<BciPorts<B>, PortError> {
        Ok(BciPorts {
            eeg: bus.reader(topics::EEG_WINDOW)?,
            bci: bus.writer(topics::HMI_BCI)?,
        })
    }
    fn set_up(params: &BciParams, _: &Setting, (): ()) -> Result<Self, SetupError> {
        Ok(BciState::new(*params))
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut BciPorts<B>) -> Result<(), StepError> {
        p.eeg.refresh()?;
        let Some(w) = p.eeg.latest() else {
            return Ok(());
        };
        let age_s = now_ns.saturating_sub(w.header.stamp_ns) as f64 * 1e-9;
        if age_s > self.p.stale_s {
            return Ok(());
        }
        let mut out = BciCommand::default();
        match self.step(w, &mut out) {
            Ok(false) => Ok(()),
            Ok(true) => {
                let stamps = (now_ns, w.header.origin_ns);
                p.bci.write(Some(stamps), |m| *m = out)?;
                Ok(())
            }
            Err(e) => Err(StepError::Refused(e)),
        }
    }
}

/// The ports of [`BciState`] as a process.
pub struct BciPorts<B: Bus> {
    eeg: B::Reader<EegWindow>,
    bci: B::Writer<BciCommand>,
}
