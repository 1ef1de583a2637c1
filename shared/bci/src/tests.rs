use super::*;
use nalgebra::DMatrix;
use rolland_messages::*;

fn block(g: &mut EegGenerator, samples: usize) -> DMatrix<f64> {
    let ch = g.params().channels;
    let mut s = [0f32; MAX_EEG_CHANNELS];
    let mut m = DMatrix::zeros(samples, ch);
    for t in 0..samples {
        g.next_sample(&mut s);
        for c in 0..ch {
            m[(t, c)] = s[c] as f64;
        }
    }
    m
}

fn power(m: &DMatrix<f64>) -> f64 {
    m.iter().map(|v| v * v).sum::<f64>() / m.len() as f64
}

#[test]
fn the_eeg_has_the_snr_it_was_made_with() {
    for snr_db in [-20.0, -10.0, 0.0] {
        let p = EegParams {
            snr_db,
            mains_share: 0.0,
            ..Default::default()
        };
        let (mut on, mut off) = (EegGenerator::new(p, 7), EegGenerator::new(p, 7));
        on.attend(Some(2));
        // Past the onset, then 20 s: the difference is the SSVEP alone (same random stream).
        let (_, _) = (block(&mut on, 512), block(&mut off, 512));
        let (a, b) = (block(&mut on, 5120), block(&mut off, 5120));
        let measured = 10.0 * (power(&(&a - &b)) / power(&b)).log10();
        assert!(
            (measured - snr_db).abs() < 0.5,
            "{snr_db} dB made, {measured:.2} dB measured"
        );
    }
}

#[test]
fn the_eeg_is_seeded() {
    let p = EegParams::default();
    let a = block(&mut EegGenerator::new(p, 1), 64);
    assert_eq!(a, block(&mut EegGenerator::new(p, 1), 64));
    assert_ne!(a, block(&mut EegGenerator::new(p, 2), 64));
}

/// Share of blocks (1 s) decided for each light attended, and for none.
fn detect(snr_db: f64, threshold: f64, variance_share: f64, blocks: usize) -> (f64, f64) {
    let p = EegParams {
        snr_db,
        ..Default::default()
    };
    let dp = DetectorParams {
        threshold,
        variance_share,
        ..Default::default()
    };
    let mut d = SsvepDetector::new(dp, p.sample_rate_hz);
    let n = d.block_samples();
    let (mut right, mut false_light) = (0, 0);
    for seed in 0..blocks as u64 {
        let light = (seed % 4) as usize;
        let mut g = EegGenerator::new(p, seed);
        g.attend(Some(light));
        block(&mut g, n); // the SSVEP's onset
        right += (d.decide(&block(&mut g, n)).unwrap().light == Some(light)) as usize;
        g.attend(None);
        block(&mut g, n);
        false_light += d.decide(&block(&mut g, n)).unwrap().light.is_some() as usize;
    }
    (
        right as f64 / blocks as f64,
        false_light as f64 / blocks as f64,
    )
}

#[test]
fn an_attended_light_is_detected_and_noise_alone_rarely_is() {
    let (right, false_light) = detect(-14.0, DetectorParams::default().threshold, 0.1, 80);
    assert!(right >= 0.9, "{right} of blocks right at −14 dB");
    assert!(
        false_light <= 0.05,
        "{false_light} of noise blocks detected"
    );
}

#[test]
fn negative_control_a_threshold_at_the_noises_own_level_detects_noise() {
    let (_, false_light) = detect(-14.0, 1.0, 0.1, 80);
    assert!(
        false_light > 0.5,
        "{false_light}: threshold 1 must take noise for a light"
    );
}

#[test]
fn negative_control_without_the_minimum_energy_filter_weak_ssveps_are_missed() {
    // Keeping all but the largest components is nearly no spatial filter: the background
    // (alpha, mains, broadband) stays in and the same SNR is missed far more often.
    let (with, _) = detect(-20.0, 4.0, 0.1, 80);
    let (without, _) = detect(-20.0, 4.0, 0.95, 80);
    assert!(
        with > without + 0.2,
        "filtered {with}, unfiltered {without}"
    );
}

#[test]
fn malformed_blocks_are_refused_by_name() {
    let mut d = SsvepDetector::new(DetectorParams::default(), 256.0);
    let mut m = DMatrix::from_element(256, 4, 1.0);
    m[(3, 2)] = f64::NAN;
    assert_eq!(d.decide(&m), Err(DetectError::NotFinite));
    assert_eq!(d.decide(&DMatrix::zeros(256, 4)), Err(DetectError::Flat));
    assert!(matches!(
        d.decide(&DMatrix::zeros(100, 4)),
        Err(DetectError::Shape { .. })
    ));
}

#[test]
fn a_look_is_one_command_and_the_next_needs_another_look() {
    let mut d = BciDecoder::new(2);
    let got: Vec<_> = [Some(0), Some(0), Some(0), Some(0)]
        .map(|l| d.step(l))
        .into();
    assert_eq!(got, vec![None, Some(0), None, None]);
    let got: Vec<_> = [None, Some(0), Some(0), Some(1), Some(1)]
        .map(|l| d.step(l))
        .into();
    assert_eq!(got, vec![None, None, Some(0), None, Some(1)]);
    // A single stray decision is no command.
    let got: Vec<_> = [Some(2), None, Some(3), Some(2)].map(|l| d.step(l)).into();
    assert_eq!(got, vec![None, None, None, None]);
}

/// `samples` more of `g` into `w` through an amplifier's ring.
fn window(g: &mut EegGenerator, ring: &mut EegRing, w: &mut EegWindow, samples: usize) {
    for _ in 0..samples {
        g.next_sample(ring.next_slot());
    }
    ring.fill(w, g.params().sample_rate_hz, g.params().channels);
}

#[test]
fn the_process_step_cuts_overlapping_blocks_and_sends_a_look_once() {
    let mut g = EegGenerator::new(
        EegParams {
            snr_db: -10.0,
            ..Default::default()
        },
        5,
    );
    let mut s = BciState::new(BciParams::default());
    let (mut w, mut ring) = (EegWindow::default(), EegRing::default());
    let mut out = BciCommand::default();
    g.attend(Some(1));
    let mut commands = Vec::new();
    for _ in 0..40 {
        window(&mut g, &mut ring, &mut w, 32); // 8 windows a second
        if s.step(&w, &mut out).unwrap() && out.command != BCI_NONE {
            commands.push((out.block, out.command));
        }
    }
    // 5 s of looking at "left": one command, from the second or third block on.
    assert_eq!(commands.len(), 1, "{commands:?}");
    assert_eq!(commands[0].1, BCI_LEFT);
    assert!(commands[0].0 <= 4, "{commands:?}");
    assert_eq!(
        out.block, 9,
        "a decision every 0.5 s after the first second"
    );
}

#[test]
fn the_process_step_refuses_a_malformed_window_and_resumes_after_a_gap() {
    let mut g = EegGenerator::new(EegParams::default(), 5);
    let mut s = BciState::new(BciParams::default());
    let (mut w, mut out) = (EegWindow::default(), BciCommand::default());
    let mut ring = EegRing::default();
    window(&mut g, &mut ring, &mut w, 256);
    assert!(s.step(&w, &mut out).unwrap());
    w.channels = 9;
    assert!(s.step(&w, &mut out).unwrap_err().contains("9 channels"));
    w.channels = 8;
    window(&mut g, &mut ring, &mut w, 128);
    let newest = (w.count as usize - 1) * MAX_EEG_CHANNELS;
    w.samples[newest + 3] = f32::NAN;
    assert!(s.step(&w, &mut out).unwrap_err().contains("not finite"));
    // 3 s later (the window holds 2): the newest block is decided, the missed ones skipped.
    window(&mut g, &mut ring, &mut w, 768);
    assert!(s.step(&w, &mut out).unwrap());
    assert_eq!(s.skipped, 1);
}

#[test]
fn wolpaw_bits_are_as_computed_by_hand() {
    use crate::evaluation::wolpaw_bits;
    assert!((wolpaw_bits(4, 1.0) - 2.0).abs() < 1e-12);
    // p = 0.9 of 4: 2 + 0.9·log2 0.9 + 0.1·log2(0.1/3) = 1.3725.
    assert!((wolpaw_bits(4, 0.9) - 1.372_5).abs() < 1e-4);
    assert_eq!(wolpaw_bits(4, 0.25), 0.0);
}

#[test]
fn a_session_is_accurate_at_a_good_snr_and_noise_gives_few_false_commands() {
    let s = Session {
        looks: 12,
        idle_s: 60.0,
        ..Default::default()
    };
    let good = evaluate(-14.0, &s, &BciParams::default(), 1);
    assert!(good.accuracy >= 0.9 && good.missed <= 1, "{good:?}");
    assert!(good.itr_bits_per_min > 10.0, "{good:?}");
    // Noise alone (no SSVEP to speak of): no command beyond the stated false rate.
    let none = evaluate(-60.0, &s, &BciParams::default(), 1);
    assert!(none.false_per_min <= 1.0, "{none:?}");
    assert!(none.correct <= 3, "{none:?}");
}

#[test]
fn negative_control_one_decision_per_command_takes_noise_for_commands() {
    // Without the confirmation (one decision a command) and a low threshold, noise alone
    // sends commands far above the stated rate.
    let p = BciParams {
        confirm: 1,
        detector: DetectorParams {
            threshold: 1.5,
            ..Default::default()
        },
        ..Default::default()
    };
    let s = Session {
        looks: 2,
        idle_s: 60.0,
        ..Default::default()
    };
    let none = evaluate(-60.0, &s, &p, 1);
    assert!(none.false_per_min > 5.0, "{none:?}");
}
