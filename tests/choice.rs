//! Choosing routes without hands in the running set (lockstep, the built-in office): a
//! simulated participant calibrates the head tracker, then chooses routes from the display by
//! nods — along the corridor, then through a door into a room — and the chair ends in the room
//! the participant meant, with 0 collisions. Negative control: the same participant meaning
//! the room across the corridor ends there instead (the chair goes where it is told, not
//! somewhere the route set happens to offer).

mod common;

use rolland_run::report::Report;
use rolland_world::scenario::Scenario;
use std::path::Path;

fn run(course_end: &str) -> Report {
    let path = common::repo().join("scenarios/office_routes.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace("[8.95, 6.0], [8.95, 9.0]]", course_end);
    common::lockstep_report(&Scenario::parse(&text, Path::new(&path)).unwrap())
}

#[test]
fn the_participant_drives_into_the_room_meant_by_nods() {
    let north = run("[8.95, 6.0], [8.95, 9.0]]");
    println!("north: {:?} {:.1} m", north.final_pose, north.distance_m);
    assert_eq!(north.collisions, 0);
    let [x, y, _] = north.final_pose;
    assert!(
        (6.0..12.0).contains(&x) && y > 7.2,
        "in the northern room: {:?}",
        north.final_pose
    );
    // A room across the corridor (its door, 1 m, at x = 4.0).
    let south = run("[4.0, 6.0], [4.0, 3.0]]");
    println!("south: {:?} {:.1} m", south.final_pose, south.distance_m);
    assert_eq!(south.collisions, 0);
    let [x, y, _] = south.final_pose;
    assert!(
        (0.0..8.0).contains(&x) && y < 4.8,
        "in the southern room: {:?}",
        south.final_pose
    );
}
