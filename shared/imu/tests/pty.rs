//! The Xbus session against the emulated XSens MT over a real pseudo-terminal (the bytes the
//! tracker's USB serial converter carries): configuration, measurement, a spoilt stream and a
//! tracker that falls silent. No test here decides anything by how long something took: each
//! waits, up to a generous limit, for what must happen.

use rolland_imu::emulator::MtTracker;
use rolland_imu::session::{ImuConfig, ImuSession, Phase, Sample};
use rolland_imu::xbus::FrameReader;
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The head the emulated tracker measures, degrees (roll, pitch, yaw).
const HEAD_DEG: (f64, f64, f64) = (5.0, -3.0, 20.0);

#[derive(Clone, Copy, PartialEq)]
enum Tracker {
    Good,
    /// One byte of every sample changed: its checksum no longer fits.
    Spoilt,
    /// Silent (unplugged) once it has sent this many samples.
    SilentAfter(usize),
}

fn now_ns(t0: Instant) -> u64 {
    t0.elapsed().as_nanos() as u64 + 1_000_000_000
}

/// The emulated tracker on the pty's master side until `stop`.
fn tracker(mut port: TTYPort, t0: Instant, stop: Arc<AtomicBool>, kind: Tracker) {
    let mut device = MtTracker::default();
    let mut buf = [0u8; 256];
    let mut sent = 0;
    let _ = port.set_timeout(Duration::from_millis(2));
    while !stop.load(Ordering::Relaxed) {
        let mut out = Vec::new();
        if let Ok(n) = port.read(&mut buf) {
            device.receive(now_ns(t0), &buf[..n], &mut out);
        }
        let at = out.len();
        device.tick(now_ns(t0), HEAD_DEG, &mut out);
        sent += usize::from(out.len() > at);
        match kind {
            Tracker::Spoilt if out.len() > at + 6 => out[at + 6] ^= 0x01,
            Tracker::SilentAfter(n) if sent > n => out.truncate(at),
            _ => {}
        }
        if port.write_all(&out).is_err() {
            return;
        }
    }
}

/// The driver's side: steps the session on what it reads until `done` or 20 s; every sample.
fn drive(
    mut port: TTYPort,
    t0: Instant,
    done: impl Fn(&ImuSession) -> bool,
) -> (ImuSession, Vec<Sample>) {
    let mut session = ImuSession::new(ImuConfig::default());
    let (mut reader, mut samples) = (FrameReader::new(), Vec::new());
    let mut buf = [0u8; 4096];
    let _ = port.set_timeout(Duration::from_millis(2));
    while !done(&session) && t0.elapsed() < Duration::from_secs(20) {
        if let Ok(n) = port.read(&mut buf) {
            reader.push(&buf[..n]);
        }
        let mut frame = reader.next_frame();
        loop {
            let out = session.step(now_ns(t0), frame.take());
            samples.extend(out.sample);
            if let Some(f) = out.send {
                let mut bytes = Vec::new();
                f.encode(&mut bytes);
                let _ = port.write_all(&bytes);
            }
            frame = reader.next_frame();
            if frame.is_none() {
                break;
            }
        }
    }
    (session, samples)
}

fn with_tracker(kind: Tracker, done: impl Fn(&ImuSession) -> bool) -> (ImuSession, Vec<Sample>) {
    let (master, slave) = TTYPort::pair().expect("a pseudo-terminal pair");
    let (t0, stop) = (Instant::now(), Arc::new(AtomicBool::new(false)));
    let flag = stop.clone();
    let device = std::thread::spawn(move || tracker(master, t0, flag, kind));
    let result = drive(slave, t0, done);
    stop.store(true, Ordering::Relaxed);
    let _ = device.join();
    result
}

#[test]
fn the_driver_configures_the_emulated_tracker_and_reads_its_samples_over_a_pty() {
    let (s, samples) = with_tracker(Tracker::Good, |s| s.counters.samples >= 100);
    assert_eq!(s.phase, Phase::Measuring);
    assert!(s.counters.samples >= 100, "{:?}", s.counters);
    // (A stalled machine may let the tracker look silent for 50 ms: a restart is no error.)
    assert_eq!(s.counters.broken, 0, "{:?}", s.counters);
    let last = samples.last().expect("samples");
    let deg = (
        last.roll.to_degrees(),
        last.pitch.to_degrees(),
        last.yaw.to_degrees(),
    );
    let near = |a: f64, b: f64| (a - b).abs() < 0.01;
    assert!(
        near(deg.0, HEAD_DEG.0) && near(deg.1, HEAD_DEG.1) && near(deg.2, HEAD_DEG.2),
        "{deg:?}"
    );
}

#[test]
fn spoilt_samples_give_no_sample_are_counted_and_the_tracker_is_restarted() {
    // Negative control of the test above: every sample spoilt by one byte.
    let done = |s: &ImuSession| s.counters.restarts >= 1 && s.counters.broken >= 5;
    let (s, samples) = with_tracker(Tracker::Spoilt, done);
    assert!(samples.is_empty(), "{:?}", s.counters);
    assert!(done(&s), "{:?}", s.counters);
}

#[test]
fn a_tracker_that_falls_silent_is_restarted_and_gives_no_more_samples() {
    let done = |s: &ImuSession| s.counters.restarts >= 1;
    let (s, samples) = with_tracker(Tracker::SilentAfter(20), done);
    assert!(done(&s), "{:?}", s.counters);
    assert!(
        (1..=20).contains(&samples.len()),
        "{} {:?}",
        samples.len(),
        s.counters
    );
    assert!(
        matches!(s.phase, Phase::Recovering { .. } | Phase::Config),
        "{:?}",
        s.phase
    );
}
