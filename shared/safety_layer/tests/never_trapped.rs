//! Never trapped: over random poses 1–15 cm from walls, corners, door jambs and table legs (any
//! heading), wherever an escape command is free — its whole braking manoeuvre keeps the margin
//! from every occupied cell it comes near and approaches none it is already within — the safety
//! layer grants it; and nothing it grants collides. The oracle is independent of the layer:
//! every integration step of the manoeuvre, each occupied cell as a parry2d cuboid against the
//! footprint as a parry2d convex polygon. Negative controls: the table alone (no exact
//! decision) and the table as it was before it (`old_table.rs`) trap.
//!
//! `ROLLAND_TRAP_POSES=N` sets the number of poses (CI: 1 500; docs/RESULTS.md's figure: 10 000).

mod old_table;

use nalgebra::{Isometry2, Point2, Vector2};
use parry2d_f64::query;
use parry2d_f64::shape::{ConvexPolygon, Cuboid};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_chair::{integrate_pose, ChairConfig};
use rolland_safety_layer::{CheckScratch, GridView, SensorConfig, VirtualSensorTable};
use std::f64::consts::PI;

const RES: f64 = 0.025;
const SIDE: usize = 300;
/// Escape commands: back, forward, turning on the spot, and curves either way.
const COMMANDS: [(f64, f64); 10] = [
    (-0.3, 0.0),
    (-0.1, 0.0),
    (0.1, 0.0),
    (0.3, 0.0),
    (0.0, 0.5),
    (0.0, -0.5),
    (-0.3, 0.5),
    (-0.3, -0.5),
    (0.3, 0.5),
    (0.3, -0.5),
];

/// An obstacle: a rectangle (centre, half extents, rotation).
#[derive(Clone, Copy, Debug)]
struct Block {
    x: f64,
    y: f64,
    hx: f64,
    hy: f64,
    rot: f64,
}

/// A scene around the grid centre: a wall, a corner, a door with its jambs, or table legs.
fn scene(rng: &mut ChaCha8Rng) -> (&'static str, Vec<Block>) {
    let (cx, cy) = (SIDE as f64 * RES / 2.0, SIDE as f64 * RES / 2.0);
    let rot = rng.gen_range(-PI..PI);
    let at = |dx: f64, dy: f64| {
        let (s, c) = rot.sin_cos();
        (cx + c * dx - s * dy, cy + s * dx + c * dy)
    };
    let block = |dx: f64, dy: f64, hx: f64, hy: f64| {
        let (x, y) = at(dx, dy);
        Block { x, y, hx, hy, rot }
    };
    match rng.gen_range(0..4) {
        0 => ("wall", vec![block(0.0, -0.6, 3.0, 0.05)]),
        1 => (
            "corner",
            vec![block(0.0, -0.6, 3.0, 0.05), block(0.6, 0.0, 0.05, 3.0)],
        ),
        2 => {
            let door = rng.gen_range(0.8..1.0) / 2.0;
            (
                "door jamb",
                vec![
                    block(-door - 1.5, -0.6, 1.5, 0.06),
                    block(door + 1.5, -0.6, 1.5, 0.06),
                ],
            )
        }
        _ => {
            let leg = 0.02;
            let legs = [(-0.6, -0.4), (0.6, -0.4), (-0.6, 0.4), (0.6, 0.4)];
            (
                "table legs",
                legs.iter().map(|&(x, y)| block(x, y, leg, leg)).collect(),
            )
        }
    }
}

fn iso(x: f64, y: f64, th: f64) -> Isometry2<f64> {
    Isometry2::new(Vector2::new(x, y), th)
}

struct Oracle {
    footprint: ConvexPolygon,
    cell: Cuboid,
    chair: ChairConfig,
    margin: f64,
}

impl Oracle {
    /// Signed distance between the footprint at `pose` and the cell square at (x, y).
    fn sd(&self, pose: (f64, f64, f64), x: f64, y: f64) -> f64 {
        let a = iso(pose.0, pose.1, pose.2);
        let b = iso(x, y, 0.0);
        match query::contact(&a, &self.footprint, &b, &self.cell, 10.0) {
            Ok(Some(c)) => c.dist,
            _ => 10.0,
        }
    }

    /// Every integration step of the braking manoeuvre from (v, ω) at `pose`: 0.1 s at the
    /// command, then v and ω falling linearly to rest together, in the time the slower of
    /// them needs at its limit (the chair stops along its arc).
    fn manoeuvre(&self, pose: (f64, f64, f64), v: f64, w: f64) -> Vec<(f64, f64, f64)> {
        let l = &self.chair.limits;
        let dt = 0.001;
        let stop_s = (v.abs() / l.decel_max).max(w.abs() / l.alpha_max);
        let (mut p, mut t) = (pose, 0.0);
        let mut out = vec![p];
        while t < 0.1 + stop_s {
            let k = (1.0 - (t + dt - 0.1).max(0.0) / stop_s.max(1e-9)).max(0.0);
            p = integrate_pose(p.0, p.1, p.2, v * k, w * k, dt);
            t += dt;
            out.push(p);
        }
        out
    }

    /// Per occupied cell near the manoeuvre: (distance now, smallest distance after the start).
    fn distances(
        &self,
        cells: &[(f64, f64)],
        pose: (f64, f64, f64),
        v: f64,
        w: f64,
    ) -> Vec<(f64, f64)> {
        let poses = self.manoeuvre(pose, v, w);
        // No point of the chair moves further than this during the manoeuvre.
        let reach = poses
            .iter()
            .map(|p| {
                let d = rolland_chair::normalize_angle(p.2 - pose.2).abs();
                (p.0 - pose.0).hypot(p.1 - pose.1) + d * 0.9
            })
            .fold(0.0, f64::max);
        cells
            .iter()
            .filter_map(|&(x, y)| {
                let d0 = self.sd(pose, x, y);
                (d0 <= reach + self.margin + 0.01).then(|| {
                    let after = poses[1..]
                        .iter()
                        .map(|&p| self.sd(p, x, y))
                        .fold(f64::INFINITY, f64::min);
                    (d0, after)
                })
            })
            .collect()
    }

    /// Free: the margin (plus the layer's sampling allowance) kept from every cell further than
    /// that, and every cell within it strictly not approached.
    fn free(&self, near: &[(f64, f64)]) -> bool {
        near.iter().all(|&(d0, after)| {
            if d0 >= self.margin + 0.005 {
                after >= self.margin + 0.005
            } else {
                after > d0 + 1e-7
            }
        })
    }

    /// A collision of a granted command: a cell newly within 1 mm of the chair, or one it
    /// already touches approached by more than 1 mm.
    fn collides(&self, near: &[(f64, f64)]) -> bool {
        near.iter()
            .any(|&(d0, after)| after < (d0 - 0.001).min(0.001))
    }
}

/// Cell (col, row) occupied if its square meets an obstacle: an ideal evidence grid.
fn rasterise(blocks: &[Block], oracle: &Oracle) -> Vec<u8> {
    let mut cells = vec![0u8; SIDE * SIDE];
    for b in blocks {
        let shape = Cuboid::new(Vector2::new(b.hx, b.hy));
        let r = b.hx.hypot(b.hy) + RES;
        let (c0, c1) = (
            ((b.x - r) / RES).floor().max(0.0) as usize,
            ((b.x + r) / RES).ceil().min(SIDE as f64) as usize,
        );
        let (r0, r1) = (
            ((b.y - r) / RES).floor().max(0.0) as usize,
            ((b.y + r) / RES).ceil().min(SIDE as f64) as usize,
        );
        for row in r0..r1 {
            for col in c0..c1 {
                let (x, y) = ((col as f64 + 0.5) * RES, (row as f64 + 0.5) * RES);
                if query::intersection_test(
                    &iso(b.x, b.y, b.rot),
                    &shape,
                    &iso(x, y, 0.0),
                    &oracle.cell,
                )
                .unwrap_or(true)
                {
                    cells[row * SIDE + col] = 255;
                }
            }
        }
    }
    cells
}

/// A chair pose 1–15 cm from the scene (true clearance of the footprint), any heading.
fn pose_near(rng: &mut ChaCha8Rng, blocks: &[Block], oracle: &Oracle) -> Option<(f64, f64, f64)> {
    let (cx, cy) = (SIDE as f64 * RES / 2.0, SIDE as f64 * RES / 2.0);
    for _ in 0..200 {
        let pose = (
            cx + rng.gen_range(-1.2..1.2),
            cy + rng.gen_range(-1.2..1.2),
            rng.gen_range(-PI..PI),
        );
        let clearance = blocks
            .iter()
            .map(|b| {
                let shape = Cuboid::new(Vector2::new(b.hx, b.hy));
                match query::contact(
                    &iso(pose.0, pose.1, pose.2),
                    &oracle.footprint,
                    &iso(b.x, b.y, b.rot),
                    &shape,
                    10.0,
                ) {
                    Ok(Some(c)) => c.dist,
                    _ => 10.0,
                }
            })
            .fold(f64::INFINITY, f64::min);
        if (0.01..=0.15).contains(&clearance) {
            return Some(pose);
        }
    }
    None
}

#[derive(Default, Debug)]
struct Tally {
    poses: usize,
    with_escape: usize,
    trapped: usize,
    /// Free commands the layer refused (any pose).
    refused_free: usize,
    /// Granted commands that collide.
    granted_colliding: usize,
    table_only_trapped: usize,
    old_trapped: usize,
    back_free_refused: usize,
}

#[test]
fn wherever_an_escape_is_free_the_safety_layer_grants_one_and_nothing_granted_collides() {
    let n: usize = std::env::var("ROLLAND_TRAP_POSES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1500);
    let chair = ChairConfig::rolland3();
    let cfg = SensorConfig::default();
    let table = VirtualSensorTable::build(&chair, &cfg, RES).unwrap();
    let old =
        old_table::VirtualSensorTable::build(&chair, &old_table::SensorConfig::default(), RES)
            .unwrap();
    let pts: Vec<Point2<f64>> = table
        .footprint()
        .vertices()
        .iter()
        .map(|v| Point2::new(v[0], v[1]))
        .collect();
    let oracle = Oracle {
        footprint: ConvexPolygon::from_convex_hull(&pts).unwrap(),
        cell: Cuboid::new(Vector2::new(RES / 2.0, RES / 2.0)),
        chair: chair.clone(),
        margin: cfg.margin_m,
    };
    let threads = 2;
    let tallies: Vec<(Tally, Vec<String>)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|k| {
                let (table, old, oracle) = (&table, &old, &oracle);
                s.spawn(move || {
                    run(
                        k,
                        n / threads + (k < n % threads) as usize,
                        table,
                        old,
                        oracle,
                    )
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    let mut t = Tally::default();
    let mut examples = Vec::new();
    for (x, e) in tallies {
        t.poses += x.poses;
        t.with_escape += x.with_escape;
        t.trapped += x.trapped;
        t.refused_free += x.refused_free;
        t.granted_colliding += x.granted_colliding;
        t.table_only_trapped += x.table_only_trapped;
        t.old_trapped += x.old_trapped;
        t.back_free_refused += x.back_free_refused;
        examples.extend(e);
    }
    let pct = |k: usize| 100.0 * k as f64 / t.with_escape.max(1) as f64;
    eprintln!(
        "never trapped: {} poses, {} with a free escape; trapped: exact {} ({:.2} %), \
         table alone {} ({:.1} %), the table before the exact decision {} ({:.1} %); \
         free commands refused {}, backing straight free but refused {}, granted and colliding {}",
        t.poses,
        t.with_escape,
        t.trapped,
        pct(t.trapped),
        t.table_only_trapped,
        pct(t.table_only_trapped),
        t.old_trapped,
        pct(t.old_trapped),
        t.refused_free,
        t.back_free_refused,
        t.granted_colliding
    );
    for e in examples.iter().take(10) {
        eprintln!("  {e}");
    }
    assert!(t.poses >= n * 9 / 10, "poses generated: {}", t.poses);
    assert!(t.with_escape > t.poses / 2);
    assert_eq!(t.trapped, 0, "trapped with a free escape");
    assert_eq!(t.refused_free, 0, "a free escape command refused");
    assert_eq!(t.granted_colliding, 0, "a granted command collides");
    // Negative controls: without the exact decision, and with the table before it, the chair
    // is trapped where it need not be.
    assert!(
        t.table_only_trapped > 0,
        "the table alone must trap somewhere"
    );
    assert!(t.old_trapped > 0, "the old table must trap somewhere");
}

fn run(
    seed: usize,
    n: usize,
    table: &VirtualSensorTable,
    old: &old_table::VirtualSensorTable,
    oracle: &Oracle,
) -> (Tally, Vec<String>) {
    let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed as u64);
    let mut t = Tally::default();
    let mut examples = Vec::new();
    let mut scratch = CheckScratch::default();
    while t.poses < n {
        let (kind, blocks) = scene(&mut rng);
        let cells = rasterise(&blocks, oracle);
        let occupied: Vec<(f64, f64)> = (0..SIDE * SIDE)
            .filter(|&i| cells[i] >= 128)
            .map(|i| {
                (
                    ((i % SIDE) as f64 + 0.5) * RES,
                    ((i / SIDE) as f64 + 0.5) * RES,
                )
            })
            .collect();
        let grid = GridView {
            cells: &cells,
            side: SIDE,
            origin_x: 0.0,
            origin_y: 0.0,
            occupied: 128,
            unseen: None,
        };
        for _ in 0..4 {
            let Some(pose) = pose_near(&mut rng, &blocks, oracle) else {
                continue;
            };
            t.poses += 1;
            let (col, row) = ((pose.0 / RES).floor() as i64, (pose.1 / RES).floor() as i64);
            let (mut any_free, mut granted_any, mut table_any, mut old_any) =
                (false, false, false, false);
            for &(v, w) in &COMMANDS {
                let near = oracle.distances(&occupied, pose, v, w);
                let free = oracle.free(&near);
                let check = table.check(&grid, pose, v, w, &mut scratch);
                any_free |= free;
                granted_any |= check.clear;
                table_any |= check.cells_hit == 0;
                old_any |= old.check(&cells, SIDE, col, row, pose.2, v, w, 128).clear;
                if free && !check.clear {
                    t.refused_free += 1;
                    if (v, w) == (-0.3, 0.0) {
                        t.back_free_refused += 1;
                    }
                    examples.push(format!("{kind} at {pose:?}: ({v}, {w}) free but refused"));
                }
                if check.clear && oracle.collides(&near) {
                    t.granted_colliding += 1;
                    examples.push(format!("{kind} at {pose:?}: ({v}, {w}) granted, collides"));
                }
            }
            if any_free {
                t.with_escape += 1;
                t.trapped += !granted_any as usize;
                t.table_only_trapped += !table_any as usize;
                t.old_trapped += !old_any as usize;
            }
        }
    }
    (t, examples)
}
