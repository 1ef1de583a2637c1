//! The planner and the safety layer agree: every point of a trajectory the default planner
//! sends — its pose, and the pose off it sideways by the tracking allowance, with its (v, ω) —
//! passes the safety layer's own virtual-sensor check (the table and the exact decision,
//! default parameters) against the evidence grid of the world.
//! So braking on an autonomous trajectory is left to what is new, not to the plan. Negative
//! control: the thesis's CBCPP alone (`planner = "cbcpp"`) sends trajectories the layer brakes.

use rolland_chair::ChairConfig;
use rolland_messages::{GRID_RESOLUTION_M, GRID_SIDE};
use rolland_navigation::planning::{PlannerKind, PlanningParams};
use rolland_planning::{MillimetreGrid, Planner};
use rolland_safety_layer::{CheckScratch, GridView, SensorConfig, VirtualSensorTable};
use rolland_world::{DoorSide, DoorWorld, OccupancyMap};

/// The world around `centre` as the mapping publishes it: evidence (255 occupied) and
/// distances (mm), 300 × 300 cells.
fn grids(map: &OccupancyMap, centre: [f64; 2]) -> (Vec<u8>, Vec<u16>, [f64; 2]) {
    let res = GRID_RESOLUTION_M as f64;
    let half = GRID_SIDE as f64 * res / 2.0;
    let origin = [
        (centre[0] / res).round() * res - half,
        (centre[1] / res).round() * res - half,
    ];
    let mut evidence = vec![0u8; GRID_SIDE * GRID_SIDE];
    let mut occupied = vec![false; GRID_SIDE * GRID_SIDE];
    for r in 0..GRID_SIDE {
        for c in 0..GRID_SIDE {
            let x = origin[0] + (c as f64 + 0.5) * res;
            let y = origin[1] + (r as f64 + 0.5) * res;
            if map.is_occupied(x, y) {
                evidence[r * GRID_SIDE + c] = 255;
                occupied[r * GRID_SIDE + c] = true;
            }
        }
    }
    let mut dt = rolland_grids::DistanceTransform::new(GRID_SIDE, GRID_SIDE);
    dt.compute(|i| occupied[i]);
    let mm = dt
        .dist2()
        .iter()
        .map(|&d| ((d as f64).sqrt() * res * 1000.0).round().min(65535.0) as u16)
        .collect();
    (evidence, mm, origin)
}

struct Scene {
    world: DoorWorld,
    start: [f64; 3],
    goal: [f64; 3],
}

fn scenes() -> Vec<Scene> {
    let door = |door_m: f64, corridor_m: f64, side: DoorSide| DoorWorld {
        door_m,
        corridor_m,
        side,
        door_x_m: 2.0,
        dead_end_x_m: None,
    };
    let mut out = Vec::new();
    for (d, c) in [(0.9, 1.3), (1.0, 1.5), (0.85, 1.8), (1.0, 1.2), (1.2, 2.3)] {
        for side in [DoorSide::Right, DoorSide::Left] {
            for x in [-0.5, 0.0, 0.5] {
                let w = door(d, c, side);
                let (face, into) = w.wall();
                out.push(Scene {
                    world: w,
                    start: [x, c / 2.0, 0.0],
                    goal: [
                        2.0 + d / 2.0,
                        face + into,
                        into * std::f64::consts::FRAC_PI_2,
                    ],
                });
            }
        }
    }
    out
}

/// (trajectories planned, points checked, points the safety layer refused).
fn refused(kind: PlannerKind, table: &VirtualSensorTable) -> (usize, usize, usize) {
    let chair = ChairConfig::rolland3();
    let params = PlanningParams {
        planner: kind,
        ..PlanningParams::default()
    };
    let config = params.config(&chair, "planning").unwrap();
    let mut planner = Planner::new(config, &chair.geometry.footprint, 0.025);
    let mut scratch = CheckScratch::default();
    let (mut plans, mut points, mut bad) = (0, 0, 0);
    for s in scenes() {
        let map = s.world.map();
        let (evidence, mm, origin) = grids(&map, [s.start[0], s.start[1]]);
        let res = GRID_RESOLUTION_M as f64;
        let field = MillimetreGrid::new(&mm, GRID_SIDE, GRID_SIDE, origin, res).unwrap();
        let view = GridView {
            cells: &evidence,
            side: GRID_SIDE,
            origin_x: origin[0],
            origin_y: origin[1],
            occupied: 128,
            unseen: None,
        };
        let Some(plan) = planner.plan(&field, s.start, s.goal).0 else {
            continue;
        };
        plans += 1;
        // As tracked: on the planned pose, and off it sideways by the tracking allowance.
        let a = params.tracking_allowance_m;
        for p in &plan.trajectory {
            let (s, c) = p.theta.sin_cos();
            for off in [0.0, a, -a] {
                points += 1;
                let pose = (p.x - s * off, p.y + c * off, p.theta);
                if !table.check(&view, pose, p.v, p.omega, &mut scratch).clear {
                    bad += 1;
                }
            }
        }
    }
    (plans, points, bad)
}

#[test]
fn every_point_of_the_default_planners_trajectories_passes_the_virtual_sensor_check() {
    let chair = ChairConfig::rolland3();
    let table =
        VirtualSensorTable::build(&chair, &SensorConfig::default(), GRID_RESOLUTION_M as f64)
            .unwrap();
    let (plans, points, bad) = refused(PlannerKind::Combined, &table);
    println!("combined: {plans} trajectories, {points} points, {bad} refused");
    assert!(plans >= 20, "the scenes have curves: {plans}");
    assert_eq!(bad, 0, "{bad} of {points} points refused");
    // Negative control: the thesis's CBCPP passes the jambs closer than the layer allows a
    // chair a little off its path.
    let (plans, points, bad) = refused(PlannerKind::Cbcpp, &table);
    println!("cbcpp: {plans} trajectories, {points} points, {bad} refused");
    assert!(
        bad > 0,
        "{plans} trajectories, {points} points: none refused"
    );
}
