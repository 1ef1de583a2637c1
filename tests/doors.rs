//! Narrow doors and dead ends: the default (combined) planner brings the chair through the
//! doors of accessible buildings and out of a dead end, in lockstep on the whole process set;
//! the thesis's CBCPP alone (`planner = "cbcpp"`) is the negative control that stays stuck.

mod common;

use rolland_run::lockstep::run_lockstep;
use rolland_run::report::Report;
use rolland_runtime::Deployment;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;

/// A lockstep run of `scenario` (TOML text) with `planner`.
fn drive(planner: &str, scenario: &str) -> Report {
    let dir = tempfile::tempdir().unwrap();
    let deployment = common::sim_deployment(
        dir.path(),
        "sim.toml",
        &[(
            "[processes.planning.params]\n",
            &format!("[processes.planning.params]\nplanner = \"{planner}\"\n"),
        )],
    );
    let deployment = Deployment::load(&deployment).unwrap();
    let chair = rolland_chair::load_chair_file(&deployment.chair_path).unwrap();
    let scenario = Scenario::parse(scenario, &dir.path().join("s.toml")).unwrap();
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    run_lockstep(&deployment, &chair, &scenario, &world)
        .unwrap()
        .0
}

/// A 90 cm door in a 1.3 m corridor, the goal 1 m behind its wall; the chair starting at `x`
/// (the thesis's Table 4.1 start is 0, the door's near jamb at 2 m).
fn door_90(x: f64, duration_s: f64) -> String {
    format!(
        "duration_s = {duration_s}\nseed = 1\n[world.door]\ndoor_m = 0.9\ncorridor_m = 1.3\n\
         [start]\npose = [{x}, 0.65, 0.0]\n[[goal]]\nt = 0.5\npose = [2.45, -1.0, -1.5707963]\n"
    )
}

fn reached(r: &Report, goal_odom: [f64; 2]) -> bool {
    let n = &r.navigation;
    r.navigation.reached_t_s.is_some()
        && n.final_odom_pose
            .is_some_and(|p| (p[0] - goal_odom[0]).hypot(p[1] - goal_odom[1]) <= 0.10)
}

#[test]
fn a_90_cm_door_off_a_1_3_m_corridor_is_entered_from_the_thesis_start_and_from_further_back() {
    for (x, goal) in [(0.0, [2.45, -1.65]), (-1.0, [3.45, -1.65])] {
        let r = drive("combined", &door_90(x, 45.0));
        let n = &r.navigation;
        println!("start x = {x}: {n:?}, collisions {}", r.collisions);
        assert_eq!(r.collisions, 0);
        assert!(reached(&r, goal), "start x = {x}: {n:?}");
        // The planner and the safety layer agree: no braking on the way.
        assert!(n.autonomous_braking_ms <= 500.0, "{n:?}");
    }
}

#[test]
fn negative_control_the_thesis_cbcpp_alone_finds_no_path_from_further_back() {
    let r = drive("cbcpp", &door_90(-1.0, 30.0));
    let n = &r.navigation;
    assert_eq!(r.collisions, 0);
    assert!(!reached(&r, [3.45, -1.65]), "{n:?}");
    assert_eq!(n.final_status, "no path", "{n:?}");
    assert!(r.distance_m < 0.05, "it never moved: {}", r.distance_m);
}

/// A 1.6 m corridor closed at x = 5 m (too narrow to turn on the spot: that takes 1.74 m),
/// a door to a room at 2–2.9 m; the chair at 3.8 m facing the dead end, 36 cm from it.
fn dead_end(goal: [f64; 3]) -> String {
    format!(
        "duration_s = 60\nseed = 2\n[world.door]\ndoor_m = 0.9\ncorridor_m = 1.6\n\
         dead_end_x_m = 5.0\n[start]\npose = [3.8, 0.8, 0.0]\n[[goal]]\nt = 0.5\n\
         pose = [{}, {}, {}]\n",
        goal[0], goal[1], goal[2]
    )
}

#[test]
fn a_chair_facing_a_dead_end_backs_out_and_turns_where_there_is_room() {
    // Back the way it came, facing the other way: it must back and turn, back and turn.
    let goal = [0.5, 0.8, std::f64::consts::PI];
    let r = drive("combined", &dead_end(goal));
    let n = &r.navigation;
    println!("{n:?}, collisions {}", r.collisions);
    assert_eq!(r.collisions, 0);
    assert!(reached(&r, [0.5 - 3.8, 0.0]), "{n:?}");
    assert!(n.reversals >= 1, "it backed out: {n:?}");
    // Negative control: one curve cannot turn it round in the corridor (no path; it never
    // moves).
    let r = drive("cbcpp", &dead_end(goal));
    assert_eq!(r.collisions, 0);
    assert!(!reached(&r, [0.5 - 3.8, 0.0]), "{:?}", r.navigation);
}

#[test]
fn a_goal_the_dead_end_leaves_no_room_for_is_no_path_once_no_manoeuvre_exists() {
    // 70 cm before the dead end, facing it: the chair's front would be inside the wall. The
    // goal's cell is free, so the search runs — and finds nothing.
    let r = drive("combined", &dead_end([4.3, 0.8, 0.0]));
    let n = &r.navigation;
    assert_eq!(r.collisions, 0);
    assert_eq!(n.final_status, "no path", "{n:?}");
    assert!(n.reached_t_s.is_none());
    assert!(
        r.distance_m < 0.6,
        "it went nowhere it need not: {}",
        r.distance_m
    );
}
