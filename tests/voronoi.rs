//! The local Voronoi graph in the running set (lockstep): along the office corridor, standing
//! and driving at 0.6 m/s past its seven doors, every graph/voronoi has the corridor's places
//! — a junction at each door in view, once found never lost for more than a frame — and no
//! spurious place lasts more than one frame. Negative control: c_d far below the thesis's
//! 70 cm makes the diagram of every bump and corner, and spurious places stay. The route sets
//! (hmi/routes) name every route the same from frame to frame; negative control: names kept
//! only for a target that has not moved are lost while driving.

mod common;

use rolland_routegraph::StabilityParams;
use rolland_run::graph_stability::{office_corridor_stability, route_name_stability};
use rolland_run::lockstep::run_lockstep;
use rolland_run::recorder::RunTrace;
use rolland_runtime::Deployment;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;

fn run(edits: &[(&str, &str)]) -> RunTrace {
    let dir = tempfile::tempdir().unwrap();
    let deployment = common::sim_deployment(dir.path(), "sim.toml", edits);
    let deployment = Deployment::load(&deployment).unwrap();
    let chair = rolland_chair::load_chair_file(&deployment.chair_path).unwrap();
    let scenario =
        Scenario::load(&common::repo().join("scenarios/office_corridor_graph.toml")).unwrap();
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    let (report, trace) = run_lockstep(&deployment, &chair, &scenario, &world).unwrap();
    assert_eq!(report.collisions, 0);
    assert!(report.distance_m > 15.0, "{}", report.distance_m);
    trace
}

#[test]
fn the_corridors_graph_has_its_door_junctions_and_no_spurious_place_beyond_a_frame() {
    let trace = run(&[]);
    let p = StabilityParams::default();
    for (phase, span) in [("standing", (3.0, 10.0)), ("driving", (10.5, 41.0))] {
        let s = office_corridor_stability(&trace, span, &p);
        println!("{phase}: {s:?}");
        assert!(s.frames >= 60, "{phase}: {s:?}");
        assert!(s.longest_spurious_frames <= 1, "{phase}: {s:?}");
        assert!(s.longest_vanished_frames <= 1, "{phase}: {s:?}");
        assert_eq!(s.known_found, s.known_viewed, "{phase}: {s:?}");
    }
    let driving = office_corridor_stability(&trace, (10.5, 41.0), &p);
    assert_eq!(
        driving.known_viewed, 8,
        "7 doors and the west end: {driving:?}"
    );
    // The route sets beside the graphs keep every route's name.
    for (phase, span) in [("standing", (3.0, 10.0)), ("driving", (10.5, 41.0))] {
        let names = route_name_stability(&trace, span);
        println!("{phase} names: {names:?}");
        assert!(
            names.frames >= 60 && names.routes_per_frame >= 3.0,
            "{phase}: {names:?}"
        );
        assert_eq!(names.name_changes, 0, "{phase}: {names:?}");
    }
}

#[test]
fn negative_control_names_kept_only_for_an_unmoved_target_change_while_driving() {
    let trace = run(&[
        ("same_target_m = 1.0 ", "same_target_m = 0.05 "),
        ("remember_s = 5.0 ", "remember_s = 0.0 "),
    ]);
    let names = route_name_stability(&trace, (10.5, 41.0));
    println!("{names:?}");
    assert!(names.name_changes > 0, "{names:?}");
}

#[test]
fn negative_control_a_gap_far_below_c_d_leaves_spurious_places() {
    let trace = run(&[("min_gap_m = 0.7 ", "min_gap_m = 0.2 ")]);
    let s = office_corridor_stability(&trace, (10.5, 41.0), &StabilityParams::default());
    println!("{s:?}");
    assert!(s.longest_spurious_frames > 1, "{s:?}");
}
