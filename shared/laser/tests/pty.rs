//! The SCIP session against the emulated scanner over a real pseudo-terminal (the bytes a
//! USB scanner's tty carries). No test here decides anything by how long something took:
//! each waits, up to a generous limit, for what must happen.

use rolland_laser::emulator::ScipScanner;
use rolland_laser::scip::ReplyReader;
use rolland_laser::session::{Phase, Session, SessionConfig};
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn now_ns(t0: Instant) -> u64 {
    t0.elapsed().as_nanos() as u64 + 1_000_000_000
}

/// The emulated scanner on the pty's master side until `stop`; `spoil` changes one byte of
/// everything it sends after the handshake (a corrupt line).
fn scanner(mut port: TTYPort, t0: Instant, stop: Arc<AtomicBool>, spoil: bool) {
    let mut device = ScipScanner::default();
    let mut buf = [0u8; 256];
    let _ = port.set_timeout(Duration::from_millis(2));
    while !stop.load(Ordering::Relaxed) {
        let mut out = Vec::new();
        if let Ok(n) = port.read(&mut buf) {
            device.receive(now_ns(t0), &buf[..n], &mut out);
        }
        let at = out.len();
        device.tick(now_ns(t0), |step| 1000 + step as u32, &mut out);
        if spoil && out.len() > at + 40 {
            out[at + 30] ^= 0x01;
        }
        if !write_all(&mut port, &out, &stop) {
            return;
        }
    }
}

/// All of `bytes`, waiting while the pty is full (a busy machine's reader may lag); `false`
/// once the port fails or the test is over.
fn write_all(port: &mut TTYPort, mut bytes: &[u8], stop: &AtomicBool) -> bool {
    while !bytes.is_empty() {
        match port.write(bytes) {
            Ok(n) => bytes = &bytes[n..],
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut && !stop.load(Ordering::Relaxed) => {
            }
            Err(_) => return false,
        }
    }
    true
}

/// The driver's side: steps the session on what it reads until `done` or 20 s.
fn drive(mut port: TTYPort, t0: Instant, done: impl Fn(&Session) -> bool) -> Session {
    let mut session = Session::new(SessionConfig {
        cluster: 3,
        ..SessionConfig::default()
    });
    let mut reader = ReplyReader::new();
    let mut buf = [0u8; 4096];
    let _ = port.set_timeout(Duration::from_millis(5));
    while !done(&session) && t0.elapsed() < Duration::from_secs(20) {
        if let Ok(n) = port.read(&mut buf) {
            reader.push(&buf[..n]);
        }
        let mut reply = reader.next_reply();
        loop {
            let out = session.step(now_ns(t0), reply.take());
            if let Some(c) = out.send {
                let mut line = Vec::new();
                c.encode(&mut line);
                let _ = port.write_all(&line);
            }
            reply = reader.next_reply();
            if reply.is_none() {
                break;
            }
        }
    }
    session
}

fn with_scanner(spoil: bool, done: impl Fn(&Session) -> bool) -> Session {
    let (master, slave) = TTYPort::pair().expect("a pseudo-terminal pair");
    let (t0, stop) = (Instant::now(), Arc::new(AtomicBool::new(false)));
    let flag = stop.clone();
    let device = std::thread::spawn(move || scanner(master, t0, flag, spoil));
    let session = drive(slave, t0, done);
    stop.store(true, Ordering::Relaxed);
    let _ = device.join();
    session
}

#[test]
fn the_driver_talks_the_emulated_scanner_into_streaming_over_a_pty() {
    let s = with_scanner(false, |s| s.counters.scans >= 40);
    assert_eq!(s.phase, Phase::Streaming);
    assert!(s.counters.scans >= 40, "{:?}", s.counters);
    let g = s.geometry.expect("PP read");
    assert_eq!((g.ares, g.afrt), (1440, 540));
    assert_eq!(s.counters.broken, 0);
}

#[test]
fn corrupt_scans_give_no_scan_and_the_scanner_is_restarted() {
    // Negative control of the test above: every scan spoilt by one byte.
    let s = with_scanner(true, |s| s.counters.restarts >= 1 && s.counters.broken >= 5);
    assert_eq!(s.counters.scans, 0, "{:?}", s.counters);
    assert!(
        s.counters.broken >= 5 && s.counters.restarts >= 1,
        "{:?}",
        s.counters
    );
}
