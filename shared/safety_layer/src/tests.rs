//! The table against the exact manoeuvre: every cell that could block is in the sensor, and
//! the verdicts that matter beside walls.

use crate::exact::ExactSweep;
use crate::{CheckScratch, GridView, SensorConfig, VirtualSensorTable};
use rand::{Rng, SeedableRng};
use rolland_chair::ChairConfig;
use std::collections::HashSet;
use std::f64::consts::PI;
use std::sync::OnceLock;

const RES: f64 = 0.025;
const SIDE: usize = 300;

fn table() -> &'static VirtualSensorTable {
    static T: OnceLock<VirtualSensorTable> = OnceLock::new();
    T.get_or_init(|| {
        VirtualSensorTable::build(&ChairConfig::rolland3(), &SensorConfig::default(), RES)
            .unwrap_or_else(|e| panic!("{e}"))
    })
}

/// A grid with the chair's cell at (150, 150) and its origin at 0.
fn grid(cells: &[u8]) -> GridView<'_> {
    GridView {
        cells,
        side: SIDE,
        origin_x: 0.0,
        origin_y: 0.0,
        occupied: 128,
        unseen: None,
    }
}

fn centre() -> (f64, f64) {
    (150.5 * RES, 150.5 * RES)
}

fn check(cells: &[u8], pose: (f64, f64, f64), v: f64, w: f64) -> crate::Check {
    table().check(&grid(cells), pose, v, w, &mut CheckScratch::default())
}

#[test]
fn every_cell_the_manoeuvre_comes_within_the_margin_of_is_in_the_sensor() {
    let t = table();
    let chair = ChairConfig::rolland3();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut sweep = ExactSweep::default();
    let mut checked = 0;
    for _ in 0..60 {
        // Any heading, command and chair position inside its cell.
        let th = rng.gen_range(-PI..PI);
        let v = rng.gen_range(-0.5..1.5);
        let w = rng.gen_range(-1.2..1.2);
        let (ox, oy) = (rng.gen_range(0.0..RES), rng.gen_range(0.0..RES));
        let pose = (150.0 * RES + ox, 150.0 * RES + oy, th);
        sweep.prepare(&chair.limits, t.footprint(), 0.1, pose, v, w);
        let sensor: HashSet<(i64, i64)> = t.cells(th, v, w).collect();
        let limit = t.config().margin_m + sweep.gap() / 2.0;
        for dr in -70i64..=70 {
            for dc in -70i64..=70 {
                let x = (150 + dc) as f64 * RES + RES / 2.0;
                let y = (150 + dr) as f64 * RES + RES / 2.0;
                if sweep.min_distance(t.footprint(), RES / 2.0, x, y) < limit {
                    assert!(
                        sensor.contains(&(dc, dr)),
                        "θ {th:.3} v {v:.2} ω {w:.2} at ({ox:.4}, {oy:.4}): cell ({dc}, {dr}) missed"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}

#[test]
fn an_obstacle_ahead_blocks_driving_at_it_but_not_away_from_it() {
    let mut cells = vec![0u8; SIDE * SIDE];
    // A wall 1.2 m ahead of base_link (0.36 m ahead of the front), heading east.
    for r in 0..SIDE {
        cells[r * SIDE + 150 + 48] = 255;
    }
    let (x, y) = centre();
    let fast = check(&cells, (x, y, 0.0), 1.5, 0.0);
    assert!(!fast.clear && fast.cells_hit > 0);
    assert!(
        (fast.nearest_hit_m - 1.2).abs() < 0.03,
        "{}",
        fast.nearest_hit_m
    );
    assert!(
        check(&cells, (x, y, 0.0), 0.2, 0.0).clear,
        "slowly: stops in time"
    );
    assert!(check(&cells, (x, y, 0.0), -0.5, 0.0).clear, "backing away");
    assert!(check(&cells, (x, y, PI), 1.5, 0.0).clear, "facing away");
    // Negative control: no wall, full speed is clear.
    assert!(check(&vec![0u8; SIDE * SIDE], (x, y, 0.0), 1.5, 0.0).clear);
}

/// A wall along the grid's x axis, `gap_m` from the chair's right side (heading 0).
fn wall_on_the_right(gap_m: f64) -> (Vec<u8>, (f64, f64, f64)) {
    let mut cells = vec![0u8; SIDE * SIDE];
    let r = 140usize;
    for c in 0..SIDE {
        cells[r * SIDE + c] = 255;
    }
    // The wall's cells end at y = 141·RES; the chair's right side is 0.31 m from base_link.
    let y = 141.0 * RES + 0.31 + gap_m;
    (cells, (150.3 * RES, y, 0.0))
}

#[test]
fn a_wall_beside_the_chair_is_passed_along_but_not_turned_into() {
    let (cells, pose) = wall_on_the_right(0.12);
    assert!(check(&cells, pose, 0.8, 0.0).clear, "along the wall");
    assert!(check(&cells, pose, 0.8, 0.3).clear, "curving away");
    assert!(!check(&cells, pose, 1.0, -1.2).clear, "turning into it");
    // 2 cm off: the table's rim reaches it, the exact decision still lets the chair drive
    // along it and away from it.
    let (cells, pose) = wall_on_the_right(0.02);
    assert!(check(&cells, pose, 0.8, 0.0).clear, "along, 2 cm off");
    assert!(
        check(&cells, pose, 0.8, 0.15).clear,
        "curving away, 2 cm off"
    );
    // Turning left about the rear axle swings the rear corner 2 cm to the right: into it.
    assert!(
        !check(&cells, pose, 0.3, 0.5).clear,
        "the rear swings into it"
    );
    assert!(!check(&cells, pose, 0.5, -0.6).clear, "into it");
    assert!(check(&cells, pose, 0.5, -0.6).cells_hit > 0);
}

#[test]
fn the_chair_left_against_a_wall_turned_towards_it_can_back_away_and_turn_away() {
    // The pose of the report: 8.7 cm from the wall, turned 14° towards it (the wall on the
    // right, heading −14°). From rest the first command after the ramp is small; check the
    // commands themselves, the strongest case.
    let (cells, (x, _, _)) = wall_on_the_right(0.0);
    let th = -14f64.to_radians();
    // Nearest point of the hull to the wall: the front right corner (0.84, −0.20) or
    // (0.80, −0.26) turned by θ.
    let lowest = [[0.84, -0.20], [0.80, -0.26], [0.40, -0.31], [-0.18, -0.31]]
        .iter()
        .map(|p: &[f64; 2]| th.sin() * p[0] + th.cos() * p[1])
        .fold(f64::INFINITY, f64::min);
    let pose = (x, 141.0 * RES + 0.087 - lowest, th);
    for (v, w, what) in [
        (-0.3, 0.0, "straight back"),
        (-0.3, 0.5, "back, turning"),
        (0.0, 0.5, "turning away on the spot"),
        (0.3, 0.5, "forward, turning away"),
    ] {
        assert!(check(&cells, pose, v, w).clear, "{what} is refused");
    }
    assert!(
        !check(&cells, pose, 1.0, -0.6).clear,
        "into the wall at speed"
    );
}

#[test]
fn the_table_fits_its_budget_and_is_the_same_on_any_number_of_threads() {
    let t = table();
    assert!(t.size_bytes() < 64 << 20, "{} bytes", t.size_bytes());
    let cfg = SensorConfig {
        theta_buckets: 24,
        ..Default::default()
    };
    let chair = ChairConfig::rolland3();
    let one = VirtualSensorTable::build_with_threads(&chair, &cfg, RES, 1).unwrap();
    let three = VirtualSensorTable::build_with_threads(&chair, &cfg, RES, 3).unwrap();
    assert_eq!(crate::cache::encode(&one), crate::cache::encode(&three));
}
