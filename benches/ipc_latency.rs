//! iceoryx2 publish-subscribe wake-up latency between two processes of the set: this process
//! publishes a ping and notifies; `rolland-fixture --mode echo` blocks on the event (no busy
//! waiting), wakes, and answers with its wake-up time. One-way latency = wake-up − send stamp,
//! both CLOCK_MONOTONIC. Criterion measures the round trip; the one-way p50/p99/max are
//! printed after it (`cargo bench --bench ipc_latency`).

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_messages::VelocityCommand;
use rolland_runtime::ipc::{cleanup_run, RunIdentity};
use rolland_runtime::{monotonic_ns, Ipc};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

struct Echo {
    child: Child,
}

impl Drop for Echo {
    fn drop(&mut self) {
        // SAFETY: SIGTERM to our own child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let _ = self.child.wait();
    }
}

fn fixture() -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/ipc_latency-… → target/<profile>/rolland-fixture
    exe.parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("rolland-fixture")
}

fn bench(c: &mut Criterion) {
    let run = RunIdentity::named(&format!("bench{}", std::process::id()));
    let ipc = Ipc::open(&run, "bench").unwrap();
    let mut ping = ipc
        .publisher_named::<VelocityCommand>("bench/ping")
        .unwrap();
    let mut pong = ipc
        .subscriber_named::<VelocityCommand>("bench/pong")
        .unwrap();
    let pong_listener = ipc.listener("bench/pong").unwrap();
    let mut cmd = Command::new(fixture());
    cmd.args(["--mode", "echo"]);
    run.export(&mut cmd);
    let echo = Echo {
        child: cmd
            .spawn()
            .expect("build the fixture first: cargo build --bins --release"),
    };
    std::thread::sleep(Duration::from_millis(300));

    let mut one_way = Vec::new();
    let mut round_trip = |record: bool, one_way: &mut Vec<u64>| -> bool {
        let t = monotonic_ns();
        ping.publish_with(t, t, |_| {}).unwrap();
        let deadline = Instant::now() + Duration::from_millis(500);
        loop {
            let _ = pong_listener.timed_wait(|_| {}, Duration::from_millis(50));
            let mut got = false;
            pong.drain(|p| {
                if p.header.origin_ns == t {
                    got = true;
                    if record {
                        one_way.push(p.v as u64);
                    }
                }
            })
            .unwrap();
            if got {
                return true;
            }
            if Instant::now() > deadline {
                return false;
            }
        }
    };
    // Warm up until the echo answers.
    let start = Instant::now();
    while !round_trip(false, &mut one_way) {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "echo fixture does not answer"
        );
    }
    c.bench_function(
        "iceoryx2 ping-pong round trip (2 processes, blocking wake-ups)",
        |b| b.iter(|| round_trip(false, &mut Vec::new())),
    );
    for _ in 0..20_000 {
        round_trip(true, &mut one_way);
        // Paced like a real topic (about 1 kHz), not back-to-back.
        std::thread::sleep(Duration::from_micros(500));
    }
    one_way.sort_unstable();
    let n = one_way.len();
    let q = |p: f64| one_way[((p * n as f64).ceil() as usize).clamp(1, n) - 1] as f64 / 1e3;
    println!(
        "one-way wake-up latency over {n} samples: p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
        q(0.5),
        q(0.99),
        q(0.999),
        one_way[n - 1] as f64 / 1e3
    );
    drop(echo);
    drop(pong);
    drop(ping);
    drop(pong_listener);
    drop(ipc);
    let _ = cleanup_run(&run);
}

criterion_group!(benches, bench);
criterion_main!(benches);
