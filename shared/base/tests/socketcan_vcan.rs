//! The base session over SocketCAN: the driver's [`SocketCanLink`] on a virtual CAN interface
//! (`vcan0`), two emulated CiA 402 drives on a second socket of the same interface. Needs
//! `vcan0` (`sudo modprobe vcan && sudo ip link add dev vcan0 type vcan && sudo ip link set up
//! vcan0`); skipped with a message where it does not exist. Waits for what must happen, up to a
//! generous limit; nothing is decided by how long it took.

use rolland_base::canopen::Message;
use rolland_base::drive::Cia402Drive;
use rolland_base::session::{BaseConfig, BaseSession};
use rolland_base::socketcan::{from_socketcan, to_socketcan, SocketCanLink};
use socketcan::{CanSocket, Socket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const IFACE: &str = "vcan0";

fn now_ns(t0: Instant) -> u64 {
    t0.elapsed().as_nanos() as u64 + 1_000_000_000
}

/// Two drives on their own socket of the interface until `stop`.
fn drives(t0: Instant, stop: Arc<AtomicBool>) {
    let Ok(socket) = CanSocket::open(IFACE) else {
        return;
    };
    let _ = socket.set_read_timeout(Duration::from_millis(2));
    let mut drives = [Cia402Drive::new(1), Cia402Drive::new(2)];
    while !stop.load(Ordering::Relaxed) {
        let now = now_ns(t0);
        let mut said = Vec::new();
        let heard = socket.read_frame().ok().as_ref().and_then(from_socketcan);
        for d in drives.iter_mut() {
            if let Some(m) = heard.as_ref().and_then(|f| Message::decode(f).ok()) {
                d.receive(now, &m, &mut said);
            }
            d.step(now, &mut said);
        }
        for f in said.iter().filter_map(|m| to_socketcan(&m.encode())) {
            let _ = socket.write_frame(&f);
        }
    }
}

#[test]
fn the_drives_are_set_up_and_enabled_over_socketcan_and_the_wheels_follow() {
    if !std::path::Path::new("/sys/class/net").join(IFACE).exists() {
        eprintln!("skipped: no {IFACE} on this machine (the SocketCAN transport needs a kernel CAN interface)");
        return;
    }
    let t0 = Instant::now();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let device = std::thread::spawn(move || drives(t0, s));
    let mut link = SocketCanLink::new(IFACE, 100_000_000);
    let mut session = BaseSession::new(BaseConfig::default());
    let follows = |s: &BaseSession| s.ready() && (s.wheels[0].velocity - 0.4).abs() < 1e-3;
    let end = Instant::now() + Duration::from_secs(20);
    while Instant::now() < end && !follows(&session) {
        let now = now_ns(t0);
        link.open_when_due(now);
        let mut messages = Vec::new();
        assert!(!link.receive(&mut messages).bus_off);
        for m in &messages {
            session.receive(now, m);
        }
        let mut send = Vec::new();
        session.step(now, [0.4, 0.4], &mut send);
        link.send(&send);
        std::thread::sleep(Duration::from_millis(10));
    }
    stop.store(true, Ordering::Relaxed);
    let _ = device.join();
    assert!(
        follows(&session),
        "{:?} {:?}",
        session.wheels,
        session.fault
    );
    assert_eq!((link.opens, link.lost, link.foreign), (1, 0, 0));
}
