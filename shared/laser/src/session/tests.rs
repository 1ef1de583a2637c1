use super::*;
use crate::emulator::ScipScanner;
use crate::scip::ReplyReader;

const MS: u64 = 1_000_000;

/// The emulated UTM-30LX (its counter 1000 ms behind the PC's clock), gone silent — sending
/// nothing more — from `silent_from_ns`.
#[derive(Clone)]
struct Device {
    scanner: ScipScanner,
    silent_from_ns: u64,
}

impl Device {
    fn new() -> Self {
        let mut scanner = ScipScanner::default();
        scanner.counter_lag_ms = 1000;
        Self {
            scanner,
            silent_from_ns: u64::MAX,
        }
    }

    fn answer(&mut self, now_ns: u64, c: Command, out: &mut Vec<u8>) {
        let mut line = Vec::new();
        c.encode(&mut line);
        self.scanner.receive(now_ns, &line, out);
    }

    fn tick(&mut self, now_ns: u64, out: &mut Vec<u8>) {
        if now_ns < self.silent_from_ns {
            self.scanner.tick(now_ns, |_| 1500, out);
        }
    }
}

/// Runs session and device for `secs` in 5 ms steps; the scans' stamps.
fn run(session: &mut Session, device: &mut Device, from_ns: u64, secs: f64) -> Vec<Stamped> {
    let mut reader = ReplyReader::new();
    let mut stamps = Vec::new();
    let steps = (secs * 200.0) as u64;
    for k in 0..steps {
        let now = from_ns + k * 5 * MS;
        let mut wire = Vec::new();
        device.tick(now, &mut wire);
        reader.push(&wire);
        let mut reply = reader.next_reply();
        loop {
            let out = session.step(now, reply.take());
            if let Some(c) = out.send {
                let mut answer = Vec::new();
                device.answer(now, c, &mut answer);
                reader.push(&answer);
            }
            stamps.extend(out.scan.map(|(_, s)| s));
            reply = reader.next_reply();
            if reply.is_none() {
                break;
            }
        }
    }
    stamps
}

fn config() -> SessionConfig {
    SessionConfig {
        cluster: 3,
        ..SessionConfig::default()
    }
}

#[test]
fn the_handshake_reads_the_geometry_and_scans_stream_stamped() {
    let (mut session, mut device) = (Session::new(config()), Device::new());
    let stamps = run(&mut session, &mut device, 10_000 * MS, 2.0);
    assert_eq!(session.phase, Phase::Streaming);
    let g = session.geometry.unwrap();
    assert_eq!((g.ares, g.afrt, g.amax), (1440, 540, 1080));
    assert!((g.angle(0.0).to_degrees() + 135.0).abs() < 1e-9);
    assert!(stamps.len() >= 75, "{} scans in 2 s at 40 Hz", stamps.len());
    assert!(stamps.windows(2).all(|w| w[1].stamp_ns > w[0].stamp_ns));
    assert_eq!(session.counters.restarts, 0);
}

#[test]
fn a_silent_scanner_is_stopped_and_started_again() {
    let (mut session, mut device) = (Session::new(config()), Device::new());
    run(&mut session, &mut device, 10_000 * MS, 1.0);
    // Negative control: a scanner that keeps streaming is never restarted.
    let mut quiet = session.clone();
    let mut steady = device.clone();
    run(&mut quiet, &mut steady, 11_000 * MS, 2.0);
    assert_eq!((quiet.counters.timeouts, quiet.counters.restarts), (0, 0));
    // Silent from 11 s for half a second: timed out, stopped, no scans, started again.
    device.silent_from_ns = 11_000 * MS;
    let during = run(&mut session, &mut device, 11_000 * MS, 0.5);
    assert!(during.is_empty());
    assert_eq!(session.counters.timeouts, 1);
    assert!(matches!(session.phase, Phase::Recovering { .. }));
    device.silent_from_ns = u64::MAX;
    let after = run(&mut session, &mut device, 11_500 * MS, 2.0);
    assert_eq!(session.counters.restarts, 1);
    assert_eq!(session.phase, Phase::Streaming);
    assert!(!after.is_empty());
}

#[test]
fn a_refused_acquisition_is_counted_and_retried() {
    let (mut session, mut device) = (Session::new(config()), Device::new());
    device.scanner.refuse_md = Some(*b"10");
    let stamps = run(&mut session, &mut device, 10_000 * MS, 2.5);
    assert!(stamps.is_empty());
    assert_eq!(session.counters.refused, 3, "{:?}", session.counters);
    assert_eq!(session.counters.restarts, 2);
}

#[test]
fn a_broken_reply_while_streaming_is_counted_and_passed_over() {
    let (mut session, mut device) = (Session::new(config()), Device::new());
    run(&mut session, &mut device, 10_000 * MS, 1.0);
    let before = session.counters.scans;
    let out = session.step(11_000 * MS, Some(Err(ScipError::Short("status"))));
    assert!(out.scan.is_none() && out.send.is_none());
    assert_eq!(session.counters.broken, 1);
    run(&mut session, &mut device, 11_000 * MS, 0.5);
    assert!(session.counters.scans > before);
    assert_eq!(session.phase, Phase::Streaming);
}
