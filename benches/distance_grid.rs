//! The exact distance grid (`cargo bench --bench distance_grid`): today's transform against a
//! copy of the one before it, in the same run, on a grid mapping built in the office world
//! and on a cluttered random grid; and the mapping step with and without the distance grid.

#[path = "baseline/distance_transform_before.rs"]
mod before;
#[allow(dead_code)]
#[path = "common/office.rs"]
mod office;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rolland_mapping::OCCUPIED;
use rolland_messages::*;

/// The evidence grid after a second of scans at a start pose of the office world.
fn office_grid() -> Vec<u8> {
    office::office_mapping([3.0, 6.0, 0.3]).cells().to_vec()
}

fn clutter_grid(density: f64) -> Vec<u8> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    (0..GRID_CELLS)
        .map(|_| if rng.gen_bool(density) { 255 } else { 0 })
        .collect()
}

/// Today's and the old transform timed alternately, 1000 rounds: on this shared machine the
/// speed drifts over seconds, and alternating puts the two under the same drift. Prints both
/// medians and their ratio.
fn interleaved(
    name: &str,
    now: &mut rolland_grids::DistanceTransform,
    old: &mut before::DistanceTransform,
    cells: &[u8],
) {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..1000 {
        let t = std::time::Instant::now();
        now.compute(|i| cells[i] >= OCCUPIED);
        a.push(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        old.compute(|i| cells[i] >= OCCUPIED);
        b.push(t.elapsed().as_secs_f64());
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (ma, mb) = (median(&mut a), median(&mut b));
    eprintln!(
        "{name}, interleaved medians: today {:.3} ms, before {:.3} ms: {:.2}× faster",
        ma * 1e3,
        mb * 1e3,
        mb / ma
    );
}

fn bench(c: &mut Criterion) {
    for (name, cells) in [
        ("office", office_grid()),
        ("clutter 5 %", clutter_grid(0.05)),
    ] {
        let occupied = cells.iter().filter(|&&c| c >= OCCUPIED).count();
        eprintln!("{name}: {occupied} occupied cells of {GRID_CELLS}");
        let mut now = rolland_grids::DistanceTransform::new(GRID_SIDE, GRID_SIDE);
        let mut old = before::DistanceTransform::new(GRID_SIDE, GRID_SIDE);
        now.compute(|i| cells[i] >= OCCUPIED);
        old.compute(|i| cells[i] >= OCCUPIED);
        assert_eq!(now.dist2(), old.dist2(), "{name}: the same distances");
        interleaved(name, &mut now, &mut old, &cells);
        let mut g = c.benchmark_group(format!("exact distance grid 300x300, {name}"));
        g.bench_function("today", |b| {
            b.iter(|| now.compute(|i| cells[i] >= OCCUPIED))
        });
        g.bench_function("before (3b566c3)", |b| {
            b.iter(|| old.compute(|i| cells[i] >= OCCUPIED))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
