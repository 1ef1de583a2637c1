//! The runtime's own cost per cycle: the cycle accounting and the heartbeat (loan, fill in
//! place, send, notify over iceoryx2). Target ≤ 5 µs (`cargo bench --bench runtime_cycle`).

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_messages::{Heartbeat, Name};
use rolland_runtime::ipc::{cleanup_run, RunIdentity};
use rolland_runtime::{monotonic_ns, CycleStats, Ipc};

fn bench(c: &mut Criterion) {
    let run = RunIdentity::named(&format!("benchrt{}", std::process::id()));
    {
        let ipc = Ipc::open(&run, "bench").unwrap();
        let mut hb = ipc.publisher_named::<Heartbeat>("bench/heartbeat").unwrap();
        // A subscriber as the supervisor has one, so the send really delivers.
        let mut sub = ipc
            .subscriber_named::<Heartbeat>("bench/heartbeat")
            .unwrap();
        let mut stats = CycleStats::new(20_000_000, 10_000_000);
        let name = Name::new("bench");
        let mut planned = monotonic_ns();
        c.bench_function("cycle accounting + heartbeat publish", |b| {
            b.iter(|| {
                let woke = monotonic_ns();
                let done = monotonic_ns();
                stats.record(planned, woke, done);
                hb.publish_with(done, done, |m| stats.fill_heartbeat(m, &name, 1, 0, done))
                    .unwrap();
                planned += 20_000_000;
            });
            let _ = sub.update();
        });
        c.bench_function("cycle accounting only", |b| {
            b.iter(|| {
                let woke = monotonic_ns();
                stats.record(planned, woke, woke + 1000);
                planned += 20_000_000;
            })
        });
    }
    let _ = cleanup_run(&run);
}

criterion_group!(benches, bench);
criterion_main!(benches);
