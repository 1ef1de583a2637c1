//! Hot paths of the step functions (`cargo bench --bench steps`): the simulator's step and
//! scan ray casting, laying a scan into the evidence grid, and the safety check (and its
//! steering mode's worst case, every candidate tried).

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_chair::ChairConfig;
use rolland_mapping::{MappingParams, MappingState};
use rolland_messages::*;
use rolland_safety::{SafetyInputs, SafetyMode, SafetyParams, SafetyState};
use rolland_simulator::SimState;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let chair = ChairConfig::rolland3();
    let scenario = Scenario::parse(
        "duration_s = 10\n[world]\nbuiltin = \"office\"\n[start]\npose = [3.0, 6.0, 0.3]\n",
        Path::new("bench.toml"),
    )
    .unwrap();
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    let mut sim = SimState::new(world, &chair, &scenario, 0);
    let mut scan: Box<LaserScan> = Box::new(unsafe { core::mem::zeroed() });
    let h = Header {
        seq: 1,
        stamp_ns: 0,
        origin_ns: 0,
    };
    let mut t = 0u64;
    c.bench_function("sim step (100 Hz tick, footprint clearance)", |b| {
        b.iter(|| {
            t += 10_000_000;
            let cmd = VelocityCommand {
                header: Header { stamp_ns: t, ..h },
                v: 0.0,
                omega: 0.0,
                ..Default::default()
            };
            let stop = SupervisorStop {
                header: Header { stamp_ns: t, ..h },
                ..Default::default()
            };
            sim.step(t, Some(&cmd), Some(&stop))
        })
    });
    c.bench_function("sim render scan (528 beams ray-cast)", |b| {
        b.iter(|| sim.render_scan(0, t, &mut scan))
    });
    let mut mapping = MappingState::new(&chair, &MappingParams::default());
    let pose = Pose2::new(0.0, 0.0, 0.3);
    c.bench_function(
        "mapping integrate scan into evidence grid + distance grid",
        |b| {
            b.iter(|| {
                let r = mapping.integrate(&scan, &pose);
                mapping.update_distance();
                r
            })
        },
    );
    c.bench_function("mapping integrate scan into evidence grid", |b| {
        b.iter(|| mapping.integrate(&scan, &pose))
    });
    let mut dt = rolland_grids::DistanceTransform::new(GRID_SIDE, GRID_SIDE);
    let cells = mapping.cells().to_vec();
    c.bench_function("exact distance grid 300x300 with nearest cells", |b| {
        b.iter(|| dt.compute(|i| cells[i] >= rolland_mapping::OCCUPIED))
    });
    let mut dist: Box<DistanceGrid> = Box::new(unsafe { core::mem::zeroed() });
    c.bench_function("mapping write distance grid (540 KB, in place)", |b| {
        b.iter(|| mapping.write_distance(&mut dist))
    });
    let mut grid: Box<EvidenceGrid> = Box::new(unsafe { core::mem::zeroed() });
    c.bench_function("mapping write grid (90 KB, in place)", |b| {
        b.iter(|| mapping.write_grid(&mut grid))
    });
    let mut safety = SafetyState::new(&chair, &SafetyParams::default()).unwrap();
    let odom = Odometry {
        header: h,
        ..Default::default()
    };
    let stop = SupervisorStop {
        header: h,
        ..Default::default()
    };
    let desired = VelocityCommand {
        header: h,
        v: 0.5,
        ..Default::default()
    };
    grid.header = h;
    c.bench_function(
        "safety step (limits, staleness, virtual-sensor check)",
        |b| {
            b.iter(|| {
                safety.step(
                    1_000_000,
                    &SafetyInputs {
                        desired: Some(&desired),
                        odom: Some(&odom),
                        grid: Some(&grid),
                        stop: Some(&stop),
                    },
                )
            })
        },
    );
    // A wall 1 cm in front of the footprint: the request and every steering candidate are
    // unsafe, so the steer mode tries all of them before it brakes.
    let mut walled: Box<EvidenceGrid> = Box::new(unsafe { core::mem::zeroed() });
    mapping.write_grid(&mut walled);
    walled.header = h;
    let res = walled.resolution as f64;
    let col = ((0.85 - walled.origin_x) / res).floor() as usize;
    for row in 0..GRID_SIDE {
        walled.cells[row * GRID_SIDE + col] = 255;
    }
    let p = SafetyParams {
        mode: SafetyMode::Steer,
        ..Default::default()
    };
    let mut steer = SafetyState::new(&chair, &p).unwrap();
    let fast = VelocityCommand { v: 1.5, ..desired };
    c.bench_function(
        "safety step, steer mode, blocked (every candidate tried)",
        |b| {
            b.iter(|| {
                steer.step(
                    1_000_000,
                    &SafetyInputs {
                        desired: Some(&fast),
                        odom: Some(&odom),
                        grid: Some(&walled),
                        stop: Some(&stop),
                    },
                )
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
