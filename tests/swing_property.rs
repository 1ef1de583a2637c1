//! The swing property, at the safety layer's own level: over random poses 0–50 cm from walls,
//! corridor ends, corners, door jambs and table legs (any heading), with a command from the
//! chair's whole (v, ω) range (reversing turns weighted up), the chair at rest or already
//! moving, the check either refuses (or slows) the command, or the command it grants — held
//! by the base until it goes stale, then braked as the base's watchdog brakes — keeps the whole
//! footprint out of every occupied cell of the world.
//!
//! The grid is the one the chair has: the simulator's scans (noise included) from where it
//! stands — and, when moving, from the poses it came through — laid in by mapping. The
//! scanners do not see beside the chair (190° each, front and back), so a chair just started
//! has never seen its sides. Negative control: the same check with the unseen cells taken as
//! free (what the check did before) lets the chair swing into walls. A chair at rest touching
//! only what no scan from where it stands can show (beside its tapered front, or within one
//! grid cell: [`beside_the_taper`]) is counted apart, and must stay under 1 in 1 000.
//!
//! Never trapped, with it: at every pose at rest with an escape free in the world, the check
//! grants one of ten escape commands.
//!
//! `ROLLAND_SWING_CASES=N` sets the number of cases (CI: 6 000; docs/RESULTS.md's figure: 100 000).

mod common;

use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_chair::{integrate_pose, BaseWatchdog, ChairConfig};
use rolland_mapping::{MappingParams, MappingState};
use rolland_messages::*;
use rolland_safety::{SafetyInputs, SafetyMode, SafetyParams, SafetyState};
use rolland_safety_layer::table::BlindZones;
use rolland_safety_layer::{ConvexFootprint, VirtualSensorTable};
use rolland_simulator::SimState as Simulator;
use rolland_world::scenario::Scenario;
use rolland_world::{Footprint, OccupancyMap};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

const RES: f64 = 0.025;
const SIZE_M: f64 = 6.0;
const C: f64 = SIZE_M / 2.0;
const MS: u64 = 1_000_000;
/// The simulator's (and the base's) control period, s.
const BASE_DT: f64 = 0.01;

/// A scene around the centre: (name, rectangles as centre, half extents, rotation).
type Block = ([f64; 2], [f64; 2], f64);

fn scene(rng: &mut ChaCha8Rng) -> (&'static str, Vec<Block>) {
    let rot = rng.gen_range(-PI..PI);
    let at = |dx: f64, dy: f64, hx: f64, hy: f64| -> Block {
        let (s, c) = rot.sin_cos();
        ([C + c * dx - s * dy, C + s * dx + c * dy], [hx, hy], rot)
    };
    match rng.gen_range(0..5) {
        0 => ("wall", vec![at(0.0, 0.6, 3.0, 0.05)]),
        1 => (
            "corridor end",
            vec![
                at(0.0, 0.75, 3.0, 0.05),
                at(0.0, -0.75, 3.0, 0.05),
                at(-1.0, 0.0, 0.05, 0.8),
            ],
        ),
        2 => (
            "corner",
            vec![at(0.0, 0.6, 3.0, 0.05), at(0.6, 0.0, 0.05, 3.0)],
        ),
        3 => {
            let door = rng.gen_range(0.8..1.0) / 2.0;
            (
                "door jamb",
                vec![
                    at(-door - 1.5, 0.6, 1.5, 0.06),
                    at(door + 1.5, 0.6, 1.5, 0.06),
                ],
            )
        }
        _ => {
            let legs = [(-0.6, -0.4), (0.6, -0.4), (-0.6, 0.4), (0.6, 0.4)];
            let l = rng.gen_range(0.015..0.03);
            (
                "table legs",
                legs.iter().map(|&(x, y)| at(x, y, l, l)).collect(),
            )
        }
    }
}

/// The world of a scene: a cell is occupied if its centre lies in a rectangle.
fn world(blocks: &[Block]) -> OccupancyMap {
    let n = (SIZE_M / RES) as usize;
    let mut m = OccupancyMap::new(n, n, RES, 0.0, 0.0);
    for row in 0..n {
        for col in 0..n {
            let (x, y) = ((col as f64 + 0.5) * RES, (row as f64 + 0.5) * RES);
            let inside = blocks.iter().any(|&([bx, by], [hx, hy], rot)| {
                let (s, c) = rot.sin_cos();
                let (dx, dy) = (x - bx, y - by);
                (c * dx + s * dy).abs() <= hx && (-s * dx + c * dy).abs() <= hy
            });
            if inside {
                m.set_occupied(col, row, true);
            }
        }
    }
    m.finish()
}

struct Setup {
    chair: ChairConfig,
    footprint: Footprint,
    states: Vec<(SafetyMode, SafetyState)>,
    watchdog: BaseWatchdog,
}

impl Setup {
    fn new(table: Arc<VirtualSensorTable>) -> Self {
        let chair = chair();
        let states = [SafetyMode::Assist, SafetyMode::Brake, SafetyMode::Steer]
            .into_iter()
            .map(|mode| {
                let p = SafetyParams {
                    mode,
                    ..SafetyParams::default()
                };
                (
                    mode,
                    SafetyState::with_table(&chair, &p, Some(table.clone())),
                )
            })
            .collect();
        Self {
            footprint: Footprint::new(&chair.geometry.footprint, RES * 0.5),
            watchdog: BaseWatchdog::new(&chair),
            chair,
            states,
        }
    }
}

fn chair() -> ChairConfig {
    rolland_chair::load_chair_file(&repo().join("rt_config/chair.toml")).unwrap()
}

fn table() -> Arc<VirtualSensorTable> {
    SafetyParams::default()
        .build_table(&chair())
        .unwrap()
        .unwrap()
}

/// One random case: the command, the chair's motion, its pose.
#[derive(Debug, Clone, Copy)]
struct Case {
    pose: (f64, f64, f64),
    moving: (f64, f64),
    command: (f64, f64),
    mode: usize,
}

fn command(rng: &mut ChaCha8Rng, chair: &ChairConfig) -> (f64, f64) {
    let l = &chair.limits;
    if rng.gen_bool(0.5) {
        // A reversing turn: the case that swung the nose into walls.
        let w = rng.gen_range(0.5..l.omega_max) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        (rng.gen_range(-l.v_reverse_max..0.0), w)
    } else {
        (
            rng.gen_range(-l.v_reverse_max..l.v_max),
            rng.gen_range(-l.omega_max..l.omega_max),
        )
    }
}

/// The poses the chair came through at (v, ω) before reaching `pose`, newest last.
fn approach(pose: (f64, f64, f64), (v, w): (f64, f64)) -> Vec<(f64, f64, f64)> {
    (1..=12)
        .rev()
        .map(|k| integrate_pose(pose.0, pose.1, pose.2, -v, -w, 0.04 * k as f64))
        .collect()
}

/// The evidence grid the chair has at `pose`: scans from the approach and from the pose,
/// laid in by mapping; `unseen_free` marks what no scanner saw as free (the negative
/// control: how the check read the grid before).
fn evidence(
    sim: &mut Simulator,
    world: &OccupancyMap,
    s: &Setup,
    case: &Case,
    t0: u64,
    unseen_free: bool,
) -> Box<EvidenceGrid> {
    let mut mapping = MappingState::new(&s.chair, &MappingParams::default());
    let mut scan = LaserScan::boxed();
    let mut poses: Vec<_> = if case.moving == (0.0, 0.0) {
        Vec::new()
    } else {
        approach(case.pose, case.moving)
            .into_iter()
            .filter(|p| !world.footprint_collides(&s.footprint, p.0, p.1, p.2))
            .collect()
    };
    poses.push(case.pose);
    let n = poses.len() as u64;
    for (k, p) in poses.iter().enumerate() {
        sim.place_at([p.0, p.1, p.2]);
        for which in 0..2 {
            let stamp = t0 - (n - k as u64) * 40 * MS + which as u64 * 20 * MS;
            sim.render_scan(which, stamp, &mut scan);
            let odom = Pose2 {
                x: p.0,
                y: p.1,
                theta: p.2,
            };
            mapping.integrate(&scan, &odom).unwrap();
        }
    }
    let mut grid = EvidenceGrid::boxed();
    mapping.write_grid(&mut grid);
    grid.header = Header {
        seq: 1,
        stamp_ns: t0,
        origin_ns: t0,
    };
    if unseen_free {
        for c in grid.cells.iter_mut() {
            if *c == EVIDENCE_UNKNOWN {
                *c = EVIDENCE_UNKNOWN - 1;
            }
        }
    }
    grid
}

/// What the check did with the case: granted a command (clear or slowed), and whether the
/// chair, executing it, touched the world.
fn decide(
    s: &mut Setup,
    world: &OccupancyMap,
    grid: &EvidenceGrid,
    case: &Case,
    t0: u64,
) -> (bool, Hit) {
    let h = |seq| Header {
        seq,
        stamp_ns: t0,
        origin_ns: t0,
    };
    let desired = VelocityCommand {
        header: h(1),
        v: case.command.0,
        omega: case.command.1,
        ..Default::default()
    };
    let odom = Odometry {
        header: h(1),
        pose: Pose2 {
            x: case.pose.0,
            y: case.pose.1,
            theta: case.pose.2,
        },
        v: case.moving.0,
        omega: case.moving.1,
        ..Default::default()
    };
    let stop = SupervisorStop {
        header: h(1),
        ..Default::default()
    };
    let state = &mut s.states[case.mode].1;
    // The check before this one granted the motion the chair has, 20 ms ago.
    let mut memory = state.memory();
    memory = SafetyMemory {
        v: case.moving.0,
        omega: case.moving.1,
        hold_scale: 1.0,
        clear_streak: 0,
        last_ns: t0 - 20 * MS,
        seen: [0; 3],
        last_odom_seq: 0,
        odom_suspect_until_ns: 0,
        ..memory
    };
    state.restore(&memory);
    let input = SafetyInputs {
        desired: Some(&desired),
        odom: Some(&odom),
        grid: Some(grid),
        stop: Some(&stop),
    };
    let (cmd, check) = state.step(t0, &input);
    let granted =
        matches!(check.verdict, VERDICT_CLEAR | VERDICT_ASSIST) && (cmd.v, cmd.omega) != (0.0, 0.0);
    if !granted {
        return (false, Hit::None);
    }
    let hit = match executes_into_world(s, world, case, (t0, cmd.v, cmd.omega)) {
        None => Hit::None,
        Some(at) if case.moving == (0.0, 0.0) && beside_the_taper(s, world, case.pose, at) => {
            Hit::BesideTheTaper
        }
        Some(_) => Hit::Elsewhere,
    };
    (true, hit)
}

/// Whether the granted command touched the world, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hit {
    None,
    /// Only where a chair just started can know nothing (see [`beside_the_taper`]).
    BesideTheTaper,
    Elsewhere,
}

/// Whether every occupied cell the footprint at `at` touches lay, seen from the chair at rest
/// at `start`, where a chair just started (or whose mapping just restarted) cannot know
/// anything: in the scanners' blind zones, and either beside its tapered front (inside the
/// footprint's widest sides drawn straight forward to the front scanner: driving straight
/// ahead sweeps it) or with its centre within one grid cell of the footprint (no cell of the
/// 2.5 cm grid can hold it apart from the chair, and the check lets a chair overlapping a
/// cell move along it). No scan from where the chair stands can show either.
fn beside_the_taper(
    s: &Setup,
    world: &OccupancyMap,
    start: (f64, f64, f64),
    at: (f64, f64, f64),
) -> bool {
    let fp = &s.chair.geometry.footprint;
    let [_, x_max, y_min, y_max] = s.chair.footprint_bounds();
    let front_x = s.chair.scanners.front.pose[0].min(x_max);
    let mut taper: Vec<[f64; 2]> = fp.clone();
    taper.extend([[front_x, y_min], [front_x, y_max]]);
    let taper = ConvexFootprint::hull(&taper).expect("the chair file's footprint");
    let taper = taper.vertices();
    let views = BlindZones::of(&s.chair);
    let in_frame = |p: (f64, f64, f64), x: f64, y: f64| {
        let (sn, cs) = p.2.sin_cos();
        let (dx, dy) = (x - p.0, y - p.1);
        [cs * dx + sn * dy, -sn * dx + cs * dy]
    };
    let (c0, r0) = world.cell_of(at.0 - 1.0, at.1 - 1.0);
    let (c1, r1) = world.cell_of(at.0 + 1.0, at.1 + 1.0);
    let mut touched = 0;
    for r in r0..=r1 {
        for c in c0..=c1 {
            if !world.is_occupied_cell(c, r) {
                continue;
            }
            let x = world.origin_x + (c as f64 + 0.5) * RES;
            let y = world.origin_y + (r as f64 + 0.5) * RES;
            // The cell's square reaches the outline (its centre within half a diagonal).
            if signed_distance(fp, in_frame(at, x, y)) > RES * 0.71 {
                continue;
            }
            touched += 1;
            let p = in_frame(start, x, y);
            let beside = signed_distance(taper, p) <= RES / 2.0 || signed_distance(fp, p) <= RES;
            if !(views.blind(p[0], p[1]) && beside) {
                return false;
            }
        }
    }
    touched > 0
}

/// Distance from `p` to convex polygon `poly` (counter-clockwise), negative inside, m.
fn signed_distance(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    let mut outside = f64::NEG_INFINITY;
    let mut edge = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = ex.hypot(ey);
        // Outward normal distance of p beyond the edge's line (counter-clockwise polygon).
        outside = outside.max((ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / -len);
        let t = (((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (len * len)).clamp(0.0, 1.0);
        edge = edge.min((p[0] - a[0] - t * ex).hypot(p[1] - a[1] - t * ey));
    }
    if outside <= 0.0 {
        -edge
    } else {
        edge
    }
}

/// The base executing `cmd/safe` (reaching it one base period after the check) until it goes
/// stale, then braking on its own: the first pose where the footprint touches the world.
fn executes_into_world(
    s: &Setup,
    world: &OccupancyMap,
    case: &Case,
    cmd: (u64, f64, f64),
) -> Option<(f64, f64, f64)> {
    let (mut x, mut y, mut th) = case.pose;
    let (mut v, mut w) = case.moving;
    let mut now = cmd.0;
    for step in 0..1000 {
        let heard = (step > 0).then_some(cmd);
        let b = s.watchdog.command(
            now,
            heard.or(Some((cmd.0, v, w))),
            Some((now, false)),
            v,
            w,
            BASE_DT,
        );
        (v, w) = (b.v, b.omega);
        for _ in 0..5 {
            (x, y, th) = integrate_pose(x, y, th, v, w, BASE_DT / 5.0);
            if world.footprint_collides(&s.footprint, x, y, th) {
                return Some((x, y, th));
            }
        }
        now += (BASE_DT * 1e9) as u64;
        if (v, w) == (0.0, 0.0) && step > 0 {
            return None;
        }
    }
    None
}

#[derive(Default, Debug, Clone, Copy)]
struct Tally {
    cases: usize,
    granted: usize,
    /// Granted commands that touched the world elsewhere than [`Hit::BesideTheTaper`].
    violations: usize,
    /// … and only there (a chair just started).
    beside_the_taper: usize,
    control_granted: usize,
    control_violations: usize,
    /// Poses at rest with an escape that is free in the world.
    with_escape: usize,
    /// … of which the check refused every escape command.
    trapped: usize,
    /// … and the same with unseen space taken as free.
    control_trapped: usize,
}

/// Escape commands: back, forward, turning on the spot, and curves either way.
const ESCAPES: [(f64, f64); 10] = [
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

/// Never trapped: at a pose at rest, an escape free in the world exists — its execution keeps
/// the margin (1 cm) and a cell (2.5 cm: an obstacle's cell may reach that much nearer than
/// the obstacle) from everything — and the check grants none of them.
fn trapped(
    s: &mut Setup,
    world: &OccupancyMap,
    grid: &EvidenceGrid,
    case: &Case,
    t0: u64,
) -> Option<bool> {
    let mut free_any = false;
    let mut granted_any = false;
    for &command in &ESCAPES {
        let c = Case { command, ..*case };
        free_any |= keeps_clear(s, world, &c, 0.035);
        granted_any |= decide(s, world, grid, &c, t0).0;
    }
    free_any.then_some(!granted_any)
}

/// Whether `case.command`, held as the base holds it and then braked, keeps `clearance`.
fn keeps_clear(s: &Setup, world: &OccupancyMap, case: &Case, clearance: f64) -> bool {
    let (mut x, mut y, mut th) = case.pose;
    let (mut v, mut w) = (0.0, 0.0);
    let cmd = (0u64, case.command.0, case.command.1);
    let mut now = 0u64;
    for _ in 0..1000 {
        let b = s
            .watchdog
            .command(now, Some(cmd), Some((now, false)), v, w, BASE_DT);
        (v, w) = (b.v, b.omega);
        (x, y, th) = integrate_pose(x, y, th, v, w, BASE_DT);
        if world.footprint_clearance(&s.footprint, x, y, th) < clearance {
            return false;
        }
        now += (BASE_DT * 1e9) as u64;
        if (v, w) == (0.0, 0.0) && now > 200 * MS {
            return true;
        }
    }
    true
}

fn run(seed: u64, n: usize, table: Arc<VirtualSensorTable>) -> (Tally, Vec<String>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = Setup::new(table);
    let mut t = Tally::default();
    let mut examples = Vec::new();
    let scenario = Scenario::parse(
        "duration_s = 1\n[world]\nbuiltin = \"office\"\n[start]\npose = [3.0, 3.0, 0.0]\n",
        Path::new("swing.toml"),
    )
    .unwrap();
    let t0 = 10_000 * MS;
    while t.cases < n {
        let (kind, blocks) = scene(&mut rng);
        let world = world(&blocks);
        let mut sim = Simulator::new(world.clone(), &s.chair, &scenario, 0);
        for _ in 0..20 {
            let pose = (
                C + rng.gen_range(-1.2..1.2),
                C + rng.gen_range(-1.2..1.2),
                rng.gen_range(-PI..PI),
            );
            let clearance = world.standing_clearance(&s.footprint, pose.0, pose.1, pose.2);
            if !(0.002..=0.5).contains(&clearance) {
                continue;
            }
            let moving = if rng.gen_bool(0.5) {
                (0.0, 0.0)
            } else {
                command(&mut rng, &s.chair)
            };
            let mut case = Case {
                pose,
                moving,
                command: (0.0, 0.0),
                mode: rng.gen_range(0..3),
            };
            let grid = evidence(&mut sim, &world, &s, &case, t0, false);
            let control = evidence(&mut sim, &world, &s, &case, t0, true);
            if moving == (0.0, 0.0) {
                if let Some(held) = trapped(&mut s, &world, &grid, &case, t0) {
                    t.with_escape += 1;
                    t.trapped += held as usize;
                    t.control_trapped +=
                        trapped(&mut s, &world, &control, &case, t0).unwrap_or(false) as usize;
                    if held {
                        examples.push(format!(
                            "{kind}: trapped at {pose:?} (clearance {clearance:.3} m)"
                        ));
                    }
                }
            }
            // Several commands against the one grid.
            for _ in 0..5 {
                case.command = command(&mut rng, &s.chair);
                t.cases += 1;
                let (granted, hit) = decide(&mut s, &world, &grid, &case, t0);
                t.granted += granted as usize;
                if hit == Hit::BesideTheTaper {
                    t.beside_the_taper += 1;
                    examples.push(format!("{kind}, beside the taper: {case:?}"));
                }
                if hit == Hit::Elsewhere {
                    t.violations += 1;
                    examples.push(format!("{kind}: {case:?} (clearance {clearance:.3} m)"));
                }
                let (granted, hit) = decide(&mut s, &world, &control, &case, t0);
                t.control_granted += granted as usize;
                t.control_violations += (hit == Hit::Elsewhere) as usize;
            }
        }
    }
    (t, examples)
}

#[test]
fn nothing_the_safety_layer_grants_swings_the_chair_into_what_it_has_not_seen() {
    let n: usize = std::env::var("ROLLAND_SWING_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6000);
    let table = table();
    let threads = 2;
    let results: Vec<(Tally, Vec<String>)> = std::thread::scope(|sc| {
        let workers: Vec<_> = (0..threads)
            .map(|k| {
                let table = table.clone();
                sc.spawn(move || run(7 + k as u64, n.div_ceil(threads), table))
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    let mut t = Tally::default();
    let mut examples = Vec::new();
    for (x, e) in results {
        t.cases += x.cases;
        t.granted += x.granted;
        t.violations += x.violations;
        t.beside_the_taper += x.beside_the_taper;
        t.control_granted += x.control_granted;
        t.control_violations += x.control_violations;
        t.with_escape += x.with_escape;
        t.trapped += x.trapped;
        t.control_trapped += x.control_trapped;
        examples.extend(e);
    }
    eprintln!(
        "swing property: {} cases, {} granted, {} violations ({} more where a chair just \
         started can know nothing: unseen, beside its tapered front or within a grid cell); negative control (unseen taken \
         as free): {} granted, {} violations; never trapped: {} of {} poses at rest with a \
         free escape refused every escape ({} with unseen space taken as free)",
        t.cases,
        t.granted,
        t.violations,
        t.beside_the_taper,
        t.control_granted,
        t.control_violations,
        t.trapped,
        t.with_escape,
        t.control_trapped
    );
    for e in examples.iter().take(10) {
        eprintln!("  {e}");
    }
    assert_eq!(t.violations, 0, "granted commands that collide");
    // What no scan can show stays rare: under 1 in 1 000 cases.
    assert!(t.beside_the_taper * 1000 <= t.cases, "{t:?}");
    assert!(t.with_escape > 100, "{t:?}");
    assert_eq!(
        t.trapped, 0,
        "poses with a free escape where every escape was refused"
    );
    // Not a check that refuses everything: see the never-trapped tally for the escapes.
    assert!(t.granted > t.cases / 10, "{t:?}");
    assert!(
        t.control_violations > 0,
        "the negative control must swing into walls: {t:?}"
    );
}
