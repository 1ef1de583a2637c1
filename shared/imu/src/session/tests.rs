use super::*;
use crate::emulator::MtTracker;
use crate::xbus::FrameReader;

/// The session and an emulated tracker, stepped every 2 ms for `ms` from `start_s`, the head
/// at (1°, −12°, 30°); the samples published.
fn run(tracker: &mut MtTracker, session: &mut ImuSession, start_s: u64, ms: u64) -> Vec<Sample> {
    let (mut to_device, mut to_pc) = (Vec::new(), Vec::new());
    let mut reader = FrameReader::new();
    let mut samples = Vec::new();
    for k in 0..ms / 2 {
        let now = start_s * 1_000_000_000 + k * 2_000_000;
        tracker.receive(now, &to_device, &mut to_pc);
        to_device.clear();
        tracker.tick(now, (1.0, -12.0, 30.0), &mut to_pc);
        reader.push(&to_pc);
        to_pc.clear();
        let mut frame = reader.next_frame();
        loop {
            let out = session.step(now, frame);
            if let Some(f) = out.send {
                f.encode(&mut to_device);
            }
            samples.extend(out.sample);
            frame = reader.next_frame();
            if frame.is_none() {
                break;
            }
        }
    }
    samples
}

#[test]
fn the_tracker_is_configured_for_euler_angles_and_measures_at_100_hz() {
    let mut tracker = MtTracker::default();
    let mut session = ImuSession::new(ImuConfig::default());
    let samples = run(&mut tracker, &mut session, 1, 2_000);
    assert_eq!(session.phase, Phase::Measuring);
    // About 2 s at 100 Hz, less the handshake.
    assert!((180..=200).contains(&samples.len()), "{}", samples.len());
    let s = samples[samples.len() - 1];
    assert!((s.pitch.to_degrees() + 12.0).abs() < 1e-4 && (s.yaw.to_degrees() - 30.0).abs() < 1e-4);
    // Stamped 10 ms apart by the tracker's counter.
    let gaps: Vec<u64> = samples
        .windows(2)
        .map(|w| w[1].stamped.stamp_ns - w[0].stamped.stamp_ns)
        .collect();
    assert!(
        gaps[150..]
            .iter()
            .all(|&g| g.abs_diff(10_000_000) <= 2_000_000),
        "{gaps:?}"
    );
    assert_eq!(session.counters.broken + session.counters.refused, 0);
}

#[test]
fn negative_control_a_tracker_that_refuses_to_measure_gives_no_sample_and_is_started_over() {
    let mut tracker = MtTracker::default();
    tracker.refuse_measurement = true;
    let mut session = ImuSession::new(ImuConfig::default());
    let samples = run(&mut tracker, &mut session, 1, 3_000);
    assert!(samples.is_empty());
    assert!(session.counters.refused >= 2, "{:?}", session.counters);
    assert!(session.counters.restarts >= 2, "{:?}", session.counters);
}

#[test]
fn a_tracker_that_falls_silent_is_started_over_and_measures_again() {
    let mut tracker = MtTracker::default();
    let mut session = ImuSession::new(ImuConfig::default());
    assert!(!run(&mut tracker, &mut session, 1, 1_000).is_empty());
    // Powered off and on: it forgets its configuration and sends nothing.
    tracker = MtTracker::default();
    let again = run(&mut tracker, &mut session, 2, 3_000);
    assert!(
        session.counters.timeouts >= 1 && session.counters.restarts >= 1,
        "{:?}",
        session.counters
    );
    assert_eq!(session.phase, Phase::Measuring);
    assert!(again.len() > 100, "{}", again.len());
}
