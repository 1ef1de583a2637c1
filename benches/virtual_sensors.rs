//! The virtual-sensor table: build time and size, and one check against a cluttered grid
//! (`cargo bench --bench virtual_sensors`).

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_chair::ChairConfig;
use rolland_safety_layer::{SensorConfig, VirtualSensorTable};
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let chair = ChairConfig::rolland3();
    let cfg = SensorConfig::default();
    let t0 = Instant::now();
    let table = VirtualSensorTable::build(&chair, &cfg, 0.025).unwrap();
    println!(
        "table: built in {:.3} s (one core), {:.1} MB",
        t0.elapsed().as_secs_f64(),
        table.size_bytes() as f64 / 1e6
    );
    // A cluttered grid: every 7th cell occupied, so no check can stop early.
    let side = 300;
    let cells: Vec<u8> = (0..side * side)
        .map(|i| if i % 7 == 0 { 255 } else { 0 })
        .collect();
    c.bench_function(
        "virtual sensor check, full speed (largest sensor), cluttered grid",
        |b| b.iter(|| table.check(&cells, side, 150, 150, 0.7, 1.5, 0.0, 128)),
    );
    c.bench_function("virtual sensor check, full speed turning", |b| {
        b.iter(|| table.check(&cells, side, 150, 150, -2.0, 1.5, 1.2, 128))
    });
    let mut group = c.benchmark_group("table build");
    group.sample_size(10);
    group.bench_function("virtual sensor table build (one core)", |b| {
        b.iter(|| VirtualSensorTable::build(&chair, &cfg, 0.025).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
