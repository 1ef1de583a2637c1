//! Doors found in the laser scans (thesis A.1 §6.3) along the building tour: the simulated
//! chair's two scanners every 0.5 m along the routes between the tour's places, the doors
//! found (seen in three or more scans) matched against the building's annotated doors that
//! the chair came within 3 m of. The thesis found 14 of the 16 rooms beside its course, with
//! no false door. Negative control: with the Voronoi test left out (no route-graph lines to
//! cross), wall pieces and furniture gaps pass for doors.

mod common;

use rolland_routegraph::door_detection::{DoorFinder, DoorScore};
use rolland_routegraph::{Annotations, RouteGraph, VoronoiParams};
use rolland_simulator::SimState;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;

/// Poses every `step` m along the tour's routes (map frame, heading along the route).
fn tour_poses(
    graph: &RouteGraph,
    map: &rolland_world::OccupancyMap,
    s: &Scenario,
) -> Vec<[f64; 3]> {
    let mut at = [s.start[0], s.start[1]];
    let mut poses = Vec::new();
    for place in &s.tour.as_ref().unwrap().places {
        let route = graph.route(map, at, place).unwrap();
        for w in route.waypoints.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let th = (b[1] - a[1]).atan2(b[0] - a[0]);
            let n = (len / 0.5).ceil() as usize;
            for k in 0..n {
                let f = k as f64 / n as f64;
                poses.push([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), th]);
            }
        }
        at = *route.waypoints.last().unwrap();
    }
    poses
}

fn doors_along_the_tour(voronoi_test: bool) -> (DoorScore, usize) {
    let s = Scenario::load(&common::repo().join("scenarios/building_tour.toml")).unwrap();
    let chair = rolland_chair::ChairConfig::rolland3();
    let map = s
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    let annotations = Annotations::builtin("building").unwrap();
    let doors = annotations.doors.clone();
    let graph = RouteGraph::build(&map, annotations, &VoronoiParams::default()).unwrap();
    let lines = voronoi_test.then(|| graph.voronoi.paths.clone());
    let mut quiet = s.clone();
    quiet.walkers.clear();
    let mut sim = SimState::new(map.clone(), &chair, &quiet, 0);
    let poses = tour_poses(&graph, &map, &s);
    let mut finder = DoorFinder::new(lines, rolland_messages::MAX_BEAMS);
    let mut scans = [
        <rolland_messages::LaserScan as rolland_messages::Zeroable>::boxed(),
        <rolland_messages::LaserScan as rolland_messages::Zeroable>::boxed(),
    ];
    let mounts = [chair.scanners.front.pose, chair.scanners.rear.pose];
    for pose in &poses {
        sim.place_at(*pose);
        for (which, scan) in scans.iter_mut().enumerate() {
            sim.render_scan(which, 0, scan);
        }
        let beams = |k: usize| rolland_world::ScanView {
            mount: mounts[k],
            angle_min: scans[k].angle_min as f64,
            angle_increment: scans[k].angle_increment as f64,
            range_max: scans[k].range_max as f64,
            ranges: &scans[k].ranges[..scans[k].beam_count as usize],
        };
        finder.look(*pose, &[beams(0), beams(1)]);
    }
    let found = finder.doors;
    let passed = |d: &rolland_routegraph::Door| {
        poses
            .iter()
            .any(|p| (p[0] - d.at[0]).hypot(p[1] - d.at[1]) <= 3.0)
    };
    (found.score(&doors, passed, 0.4), poses.len())
}

#[test]
fn doors_are_found_in_the_scans_along_the_building_tour() {
    let (score, poses) = doors_along_the_tour(true);
    println!(
        "{poses} poses: found {} of {} doors passed, missed {:?}, false {:?}",
        score.found.len(),
        score.found.len() + score.missed.len(),
        score.missed,
        score.false_doors
    );
    let passed = score.found.len() + score.missed.len();
    assert!(passed >= 14, "the tour passes most doors: {passed}");
    assert!(
        score.found.len() * 8 >= passed * 7,
        "at least 7 in 8 found: {score:?}"
    );
    assert!(score.false_doors.len() <= 1, "{:?}", score.false_doors);
    // Negative control: without the route graph's lines to cross, false doors appear.
    let (loose, _) = doors_along_the_tour(false);
    println!(
        "without the Voronoi test: {} false doors",
        loose.false_doors.len()
    );
    assert!(loose.false_doors.len() > score.false_doors.len() + 5);
}
