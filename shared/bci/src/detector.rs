//! The Bremen BCI's SSVEP detector (thesis A.8 §1.3, after Friman et al. 2007): per
//! stimulation frequency, the SSVEP model's sines and cosines are projected out of the block
//! (eq. 1.1.6), the minimum-energy spatial filter is made of the minor eigenvectors of what is
//! left, holding ~10 % of its variance, and the test statistic is the SNR of the harmonics in
//! the filtered signals, averaged over components and harmonics. A light is detected when
//! its statistic is the largest and passes the threshold.

use crate::eeg::STIMULATION_HZ;
use nalgebra::{DMatrix, SymmetricEigen};
use rustfft::{num_complex::Complex, Fft, FftPlanner};
use std::f64::consts::TAU;
use std::sync::Arc;

pub const LIGHTS: usize = STIMULATION_HZ.len();

/// `[processes.bci.params.detector]`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorParams {
    /// A block's length, s (thesis: 1 s).
    pub block_s: f64,
    /// Harmonics in the SSVEP model, the fundamental included.
    pub harmonics: usize,
    /// The share of the SSVEP-free variance the spatial filter keeps (thesis: ~10 %).
    pub variance_share: f64,
    /// The background at a harmonic is estimated over this far either side of it, Hz.
    pub noise_band_hz: f64,
    /// The test statistic a light must pass to be detected.
    pub threshold: f64,
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            block_s: 1.0,
            harmonics: 2,
            variance_share: 0.1,
            noise_band_hz: 3.0,
            threshold: 4.0,
        }
    }
}

impl DetectorParams {
    pub fn validate(&self, section: &str) -> Result<(), String> {
        let bad = |f: &str, why: &str| Err(format!("{section}.{f}: {why}"));
        if !(0.25..=4.0).contains(&self.block_s) {
            return bad("block_s", "must be within 0.25–4 s");
        }
        if !(1..=4).contains(&self.harmonics) {
            return bad("harmonics", "must be within 1–4");
        }
        if !(self.variance_share > 0.0 && self.variance_share < 1.0) {
            return bad("variance_share", "must be within 0–1 (exclusive)");
        }
        if !(1.0..=5.0).contains(&self.noise_band_hz) {
            return bad("noise_band_hz", "must be within 1–5 Hz");
        }
        if !(self.threshold.is_finite() && self.threshold > 1.0) {
            return bad(
                "threshold",
                "must be above 1 (the statistic of noise alone)",
            );
        }
        Ok(())
    }
}

/// One block's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The light detected, if any.
    pub light: Option<usize>,
    /// The light with the largest statistic, and every light's statistic.
    pub best: usize,
    pub statistics: [f64; LIGHTS],
}

/// Why a block could not be decided.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DetectError {
    /// The block is not `samples × channels` as the detector was made for.
    #[error(
        "the block is {rows}×{cols}, the detector wants {samples} samples of 1–{channels} channels"
    )]
    Shape {
        rows: usize,
        cols: usize,
        samples: usize,
        channels: usize,
    },
    /// A sample is NaN or infinite.
    #[error("a sample is not finite")]
    NotFinite,
    /// Every channel is flat: no filter can be made.
    #[error("the block carries no signal")]
    Flat,
}

/// The detector for one sample rate; decides one block at a time.
pub struct SsvepDetector {
    p: DetectorParams,
    samples: usize,
    /// Per light: the model's sines and cosines (samples × 2·harmonics), and (XᵀX)⁻¹.
    models: Vec<(DMatrix<f64>, DMatrix<f64>)>,
    periodogram: Periodogram,
}

/// The FFT of one filtered signal, and the background read off it.
struct Periodogram {
    fft: Arc<dyn Fft<f64>>,
    spectrum: Vec<Complex<f64>>,
    /// Bin width, and how far either side of a harmonic the background is read, Hz.
    df: f64,
    band: f64,
}

impl SsvepDetector {
    pub fn new(p: DetectorParams, sample_rate_hz: f64) -> Self {
        let samples = (p.block_s * sample_rate_hz).round() as usize;
        let models = STIMULATION_HZ
            .iter()
            .map(|&f| {
                let x = DMatrix::from_fn(samples, 2 * p.harmonics, |t, c| {
                    let w = TAU * f * (c / 2 + 1) as f64 * t as f64 / sample_rate_hz;
                    if c % 2 == 0 {
                        w.sin()
                    } else {
                        w.cos()
                    }
                });
                let gram = x.transpose() * &x;
                // Sines and cosines of distinct harmonics are independent: the Gram matrix is
                // invertible for any block of more than a period.
                let inv = gram
                    .try_inverse()
                    .unwrap_or_else(|| DMatrix::zeros(2 * p.harmonics, 2 * p.harmonics));
                (x, inv)
            })
            .collect();
        let periodogram = Periodogram {
            fft: FftPlanner::new().plan_fft_forward(samples),
            spectrum: vec![Complex::default(); samples],
            df: sample_rate_hz / samples as f64,
            band: p.noise_band_hz,
        };
        Self {
            p,
            samples,
            models,
            periodogram,
        }
    }

    /// Samples per block.
    pub fn block_samples(&self) -> usize {
        self.samples
    }

    pub fn params(&self) -> &DetectorParams {
        &self.p
    }

    /// Decides a block: `samples × channels`, µV.
    pub fn decide(&mut self, y: &DMatrix<f64>) -> Result<Decision, DetectError> {
        if y.nrows() != self.samples || y.ncols() == 0 || y.ncols() > 64 {
            return Err(DetectError::Shape {
                rows: y.nrows(),
                cols: y.ncols(),
                samples: self.samples,
                channels: 64,
            });
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(DetectError::NotFinite);
        }
        if y.iter().all(|v| v.abs() < 1e-12) {
            return Err(DetectError::Flat);
        }
        let mut statistics = [0.0; LIGHTS];
        for (l, s) in statistics.iter_mut().enumerate() {
            *s = self.statistic(l, y);
        }
        let best = (0..LIGHTS)
            .max_by(|&a, &b| statistics[a].total_cmp(&statistics[b]))
            .unwrap_or(0);
        let light = (statistics[best] >= self.p.threshold).then_some(best);
        Ok(Decision {
            light,
            best,
            statistics,
        })
    }

    /// T of eq. 1.1.6 for light `l`.
    fn statistic(&mut self, l: usize, y: &DMatrix<f64>) -> f64 {
        let (x, inv) = &self.models[l];
        // Ỹ = Y − X(XᵀX)⁻¹XᵀY: the block without any SSVEP of this light.
        let free = y - x * (inv * (x.transpose() * y));
        let w = minor_components(&(free.transpose() * &free), self.p.variance_share);
        let (s, s_free) = (y * &w, free * &w);
        let mut sum = 0.0;
        for c in 0..w.ncols() {
            for k in 0..self.p.harmonics {
                let sin = x.column(2 * k).dot(&s.column(c));
                let cos = x.column(2 * k + 1).dot(&s.column(c));
                let power = sin * sin + cos * cos;
                let hz = STIMULATION_HZ[l] * (k + 1) as f64;
                let noise = self.periodogram.background(s_free.column(c).iter(), hz);
                sum += power / noise.max(1e-300);
            }
        }
        sum / (w.ncols() * self.p.harmonics) as f64
    }
}

impl Periodogram {
    /// The periodogram of the SSVEP-free filtered signal around `hz`, its own bin left out: the
    /// background at the harmonic, in the same units as the harmonic's power.
    fn background<'a>(&mut self, signal: impl Iterator<Item = &'a f64>, hz: f64) -> f64 {
        for (o, v) in self.spectrum.iter_mut().zip(signal) {
            *o = Complex::new(*v, 0.0);
        }
        self.fft.process(&mut self.spectrum);
        let (mut sum, mut n) = (0.0, 0);
        let half = self.spectrum.len() / 2;
        for (b, c) in self.spectrum.iter().enumerate().take(half) {
            let off = (b as f64 * self.df - hz).abs();
            if off > 0.5 * self.df && off <= self.band {
                sum += c.norm_sqr();
                n += 1;
            }
        }
        sum / n.max(1) as f64
    }
}

/// The spatial filter: the eigenvectors of `cov` with the smallest eigenvalues, as many as hold
/// together no more than `share` of its trace (at least one), as columns.
fn minor_components(cov: &DMatrix<f64>, share: f64) -> DMatrix<f64> {
    let eig = SymmetricEigen::new(cov.clone());
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let total: f64 = eig.eigenvalues.iter().map(|v| v.max(0.0)).sum();
    let mut kept = 0.0;
    let mut n = 0;
    for &i in &order {
        let v = eig.eigenvalues[i].max(0.0);
        if n > 0 && kept + v > share * total {
            break;
        }
        kept += v;
        n += 1;
    }
    DMatrix::from_fn(cov.nrows(), n, |r, c| eig.eigenvectors[(r, order[c])])
}
