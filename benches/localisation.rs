//! One Monte Carlo localisation update (`cargo bench --bench localisation`): prediction by
//! 6 cm of odometry, correction by both scanners (30 beams each), resampling — with the filter
//! converged (its KLD bound holds it near the minimum of 300 particles) and spread over the
//! whole office (5 000 particles, global localisation); target ≤ 5 ms per update.

#[allow(dead_code)]
#[path = "common/office.rs"]
mod office;

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_localisation::{LikelihoodField, Mcl, MclParams, ScanView};
use rolland_messages::*;

fn bench(c: &mut Criterion) {
    let (chair, map, mut sim) = office::office_sim([8.5, 6.0, 0.0]);
    let mut scans = [LaserScan::boxed(), LaserScan::boxed()];
    for (i, s) in scans.iter_mut().enumerate() {
        sim.render_scan(i, 0, s);
    }
    let mounts = [chair.scanners.front.pose, chair.scanners.rear.pose];
    let views: Vec<ScanView> = scans
        .iter()
        .zip(mounts)
        .map(|(s, mount)| ScanView {
            mount,
            angle_min: s.angle_min as f64,
            angle_increment: s.angle_increment as f64,
            range_max: s.range_max as f64,
            ranges: &s.ranges[..s.beam_count as usize],
        })
        .collect();
    let field = LikelihoodField::new(&map, 0.1, 0.3);
    let mut g = c.benchmark_group("localisation update, office");
    for (name, global) in [("converged", false), ("global, 5000 particles", true)] {
        // Held at 5 000 particles (the KLD bound would shrink a converging cloud).
        let params = match global {
            true => MclParams {
                min_particles: 5000,
                ..MclParams::default()
            },
            false => MclParams::default(),
        };
        let mut mcl = Mcl::new(field.clone(), params, 1);
        match global {
            true => mcl.init_global(),
            false => mcl.init_at([8.5, 6.0, 0.0], 0.05, 0.03),
        }
        let mut x = 0.0;
        let mut update = || {
            // A jitter of odometry, so the motion model runs; the scans stay those of the pose.
            x = if x == 0.0 { 0.06 } else { 0.0 };
            mcl.predict([x, 0.0, 0.0]);
            mcl.correct(&views);
            mcl.estimate().particles
        };
        for _ in 0..20 {
            update();
        }
        println!("{name}: {} particles", update());
        g.bench_function(name, |b| b.iter(&mut update));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
