//! The SSVEP BCI's decision (`cargo bench --bench bci`): one block of 1 s, 8 channels at
//! 256 Hz, through the minimum-energy detector for all four lights (projection, eigen-
//! decomposition, spatial filter, periodograms), and the bci process's whole step on an
//! `eeg/window` (the block cut out of the window, the decision, the decoder). The process
//! decides every 0.5 s: target ≤ 5 ms, a small share of its 50 ms period.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;
use rolland_bci::{
    BciParams, BciState, DetectorParams, EegGenerator, EegParams, EegRing, SsvepDetector,
};
use rolland_messages::*;

fn eeg(light: Option<usize>) -> EegGenerator {
    let mut g = EegGenerator::new(EegParams::default(), 3);
    g.attend(light);
    g
}

fn bench_bci(c: &mut Criterion) {
    let mut g = eeg(Some(1));
    let mut s = [0f32; MAX_EEG_CHANNELS];
    let block = DMatrix::from_fn(256, 8, |_, c| {
        if c == 0 {
            g.next_sample(&mut s);
        }
        s[c] as f64
    });
    let mut d = SsvepDetector::new(DetectorParams::default(), 256.0);
    c.bench_function("bci: one block, four lights", |b| {
        b.iter(|| d.decide(&block).map(|x| x.best).unwrap_or(9))
    });
    let (mut ring, mut window, mut out) = (
        EegRing::default(),
        Box::<EegWindow>::default(),
        BciCommand::default(),
    );
    let mut state = BciState::new(BciParams::default());
    let mut g = eeg(Some(2));
    c.bench_function("bci: the process step on a window", |b| {
        b.iter(|| {
            // Half a second more EEG: one decision per step.
            for _ in 0..128 {
                g.next_sample(ring.next_slot());
            }
            ring.fill(&mut window, 256.0, 8);
            state.step(&window, &mut out).unwrap_or(false)
        })
    });
}

criterion_group!(benches, bench_bci);
criterion_main!(benches);
