//! The base session over an slcan adapter on a real pseudo-terminal (what a USB–CAN adapter's
//! tty carries), the emulated adapter and two emulated CiA 402 drives on the device side: frame
//! level, no kernel CAN interface needed. No test here decides anything by how long something
//! took: each waits, up to a generous limit, for what must happen.

use rolland_base::adapter::SlcanAdapter;
use rolland_base::canopen::Message;
use rolland_base::drive::Cia402Drive;
use rolland_base::session::{BaseConfig, BaseFault, BaseSession};
use rolland_base::transport::SlcanTransport;
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn now_ns(t0: Instant) -> u64 {
    t0.elapsed().as_nanos() as u64 + 1_000_000_000
}

/// The adapter and its bus of two drives on the pty's device side until `stop`; `bus_off`
/// turns the bus off from then on.
fn device(mut port: TTYPort, t0: Instant, stop: Arc<AtomicBool>, bus_off: Arc<AtomicBool>) {
    let mut adapter = SlcanAdapter::default();
    let mut drives = [Cia402Drive::new(1), Cia402Drive::new(2)];
    let _ = port.set_timeout(Duration::from_millis(2));
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        let now = now_ns(t0);
        adapter.bus_off = bus_off.load(Ordering::Relaxed);
        let (mut to_pc, mut to_bus, mut said) = (Vec::new(), Vec::new(), Vec::new());
        if let Ok(n) = port.read(&mut buf) {
            adapter.receive(&buf[..n], &mut to_pc, &mut to_bus);
        }
        for d in drives.iter_mut() {
            for f in &to_bus {
                if let Ok(m) = Message::decode(f) {
                    d.receive(now, &m, &mut said);
                }
            }
            d.step(now, &mut said);
        }
        for m in &said {
            adapter.from_bus(&m.encode(), &mut to_pc);
        }
        if port.write_all(&to_pc).is_err() {
            return;
        }
    }
}

/// The PC's side: the session every 10 ms over the transport, until `done` or 20 s.
fn pc(
    mut port: TTYPort,
    t0: Instant,
    wheels: [f64; 2],
    done: impl Fn(&BaseSession) -> bool,
) -> (BaseSession, SlcanTransport) {
    let mut session = BaseSession::new(BaseConfig::default());
    let mut transport = SlcanTransport::default();
    let mut out = Vec::new();
    SlcanTransport::open(&mut out);
    let _ = port.write_all(&out);
    let _ = port.set_timeout(Duration::from_millis(1));
    let mut buf = [0u8; 4096];
    let end = Instant::now() + Duration::from_secs(20);
    let mut next = Instant::now();
    while Instant::now() < end && !done(&session) {
        let mut messages = Vec::new();
        while let Ok(n) = port.read(&mut buf) {
            transport.receive(&buf[..n], &mut messages);
        }
        let now = now_ns(t0);
        for m in &messages {
            session.receive(now, m);
        }
        if Instant::now() >= next {
            next += Duration::from_millis(10);
            let mut send = Vec::new();
            session.step(now, wheels, &mut send);
            out.clear();
            for m in &send {
                SlcanTransport::send(m, &mut out);
            }
            let _ = port.write_all(&out);
        }
    }
    (session, transport)
}

fn with_device(
    bus_off_after: Option<Duration>,
    wheels: [f64; 2],
    done: impl Fn(&BaseSession) -> bool,
) -> (BaseSession, SlcanTransport) {
    let (driver_side, device_side) = TTYPort::pair().expect("a pseudo-terminal");
    let t0 = Instant::now();
    let (stop, bus_off) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicBool::new(false)),
    );
    let (s, b) = (stop.clone(), bus_off.clone());
    let dev = std::thread::spawn(move || device(device_side, t0, s, b));
    if let Some(after) = bus_off_after {
        let b = bus_off.clone();
        std::thread::spawn(move || {
            std::thread::sleep(after);
            b.store(true, Ordering::Relaxed);
        });
    }
    let result = pc(driver_side, t0, wheels, done);
    stop.store(true, Ordering::Relaxed);
    let _ = dev.join();
    result
}

#[test]
fn the_drives_are_set_up_and_enabled_over_slcan_and_the_wheels_follow() {
    let follows = |s: &BaseSession| {
        s.ready()
            && (s.wheels[0].velocity - 0.4).abs() < 1e-3
            && (s.wheels[1].velocity - 0.2).abs() < 1e-3
    };
    let (s, t) = with_device(None, [0.4, 0.2], follows);
    assert!(follows(&s), "{:?} {:?}", s.wheels, s.fault);
    assert_eq!((t.broken, t.foreign), (0, 0));
}

#[test]
fn a_bus_that_goes_off_stops_the_base() {
    // Enabled and moving first, then the bus goes off: the drives fall silent to the PC.
    let stopped = |s: &BaseSession| s.fault.is_some();
    let (s, t) = with_device(Some(Duration::from_secs(3)), [0.4, 0.4], stopped);
    assert!(
        matches!(s.fault, Some(BaseFault::Silent(_))),
        "{:?}",
        s.fault
    );
    assert!(
        t.refused > 0,
        "the adapter refuses the frames sent on a bus that is off"
    );
}
