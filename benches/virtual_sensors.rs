//! The virtual-sensor table: cold build (one core and all cores) against a start from the
//! cache, its size, and checks against a cluttered grid — the table scan alone and with the
//! exact decision of the cells it finds (`cargo bench --bench virtual_sensors`).

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_chair::ChairConfig;
use rolland_safety_layer::{cache, CheckScratch, GridView, SensorConfig, VirtualSensorTable};
use std::time::Instant;

/// Median of `n` timings of `f`, s.
fn median_s(n: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[n / 2]
}

fn starts(chair: &ChairConfig, cfg: &SensorConfig) -> VirtualSensorTable {
    let res = 0.025;
    let one = median_s(3, || {
        VirtualSensorTable::build_with_threads(chair, cfg, res, 1).unwrap();
    });
    let all = median_s(3, || {
        VirtualSensorTable::build(chair, cfg, res).unwrap();
    });
    let (table, bytes, _) = cache::from_cached_or_build(chair, cfg, res, None).unwrap();
    let bytes = bytes.unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(cache::file_name(chair, cfg, res));
    std::fs::write(&path, &bytes).unwrap();
    // A cached start: read the file and decode it (checksum, structure, two buckets rebuilt).
    let cached = median_s(5, || {
        let b = std::fs::read(&path).unwrap();
        let (_, store, _) = cache::from_cached_or_build(chair, cfg, res, Some(&b)).unwrap();
        assert!(store.is_none());
    });
    println!(
        "table: {:.1} MB; cold build {one:.3} s on one core, {all:.3} s on {} cores; \
         cached start {cached:.4} s = {:.3}× the cold start on all cores",
        table.size_bytes() as f64 / 1e6,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        cached / all
    );
    table
}

fn bench(c: &mut Criterion) {
    let chair = ChairConfig::rolland3();
    let cfg = SensorConfig::default();
    let table = starts(&chair, &cfg);
    // A cluttered grid: every 7th cell occupied, so no check can stop early.
    let side = 300;
    let cluttered: Vec<u8> = (0..side * side)
        .map(|i| if i % 7 == 0 { 255 } else { 0 })
        .collect();
    // A corridor 1.3 m wide, the chair 2 cm from its right wall: the table's rim finds the
    // wall, the exact decision clears it cell by cell (the costly case beside walls).
    let mut corridor = vec![0u8; side * side];
    for c in 0..side {
        corridor[140 * side + c] = 255;
        corridor[(140 + 53) * side + c] = 255;
    }
    fn grid(cells: &[u8]) -> GridView<'_> {
        GridView {
            cells,
            side: 300,
            origin_x: 0.0,
            origin_y: 0.0,
            occupied: 128,
            unseen: None,
        }
    }
    let centre = (150.5 * 0.025, 150.5 * 0.025);
    let beside = (150.5 * 0.025, 141.0 * 0.025 + 0.31 + 0.02);
    let mut s = CheckScratch::default();
    let g = grid(&cluttered);
    c.bench_function("check, full speed, cluttered grid (blocked)", |b| {
        b.iter(|| table.check(&g, (centre.0, centre.1, 0.7), 1.5, 0.0, &mut s))
    });
    c.bench_function("check, full speed turning, cluttered grid (blocked)", |b| {
        b.iter(|| table.check(&g, (centre.0, centre.1, -2.0), 1.5, 1.2, &mut s))
    });
    let g = grid(&corridor);
    let along = table.check(&g, (beside.0, beside.1, 0.0), 1.5, 0.0, &mut s);
    assert!(along.clear && along.cells_hit > 50, "{along:?}");
    c.bench_function(
        &format!(
            "check, full speed along a wall 2 cm off ({} cells decided exactly, clear)",
            along.cells_hit
        ),
        |b| b.iter(|| table.check(&g, (beside.0, beside.1, 0.0), 1.5, 0.0, &mut s)),
    );
    let empty = vec![0u8; side * side];
    let g = grid(&empty);
    c.bench_function("check, full speed, empty grid", |b| {
        b.iter(|| table.check(&g, (centre.0, centre.1, 0.7), 1.5, 0.0, &mut s))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
