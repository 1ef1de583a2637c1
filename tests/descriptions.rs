//! Driving where a route description leads (issue 15 item 6), in the running set (lockstep,
//! the built-in office and its own annotations): `[[goto]] description = …` is interpreted by
//! the hmi's navigator on the floor plan from where the localiser puts the chair, and the
//! chair drives into the room meant, 0 collisions. Negative controls: the other side takes it
//! into the room across the corridor; a description outside the grammar is refused naming
//! the phrase, and the chair stays where it is.

mod common;

use rolland_run::report::Report;
use rolland_world::scenario::Scenario;

/// A 40 s drive from the corridor's west end, facing east, with one description at 3 s.
fn describe(text: &str) -> Report {
    let text = format!(
        "name = \"describe\"\nduration_s = 40\n[world]\nbuiltin = \"office\"\n[start]\n\
         pose = [1.5, 6.0, 0.0]\n[[goto]]\nt = 3\ndescription = \"{text}\"\n"
    );
    common::lockstep_report(&Scenario::parse(&text, std::path::Path::new("describe.toml")).unwrap())
}

/// Whether the chair ended in the annotated room.
fn in_room(r: &Report, room: &str) -> bool {
    let a = rolland_routegraph::Annotations::builtin("office").unwrap();
    let region = a.regions.iter().find(|g| g.name == room).unwrap();
    rolland_routegraph::annotation::inside(&region.polygon, [r.final_pose[0], r.final_pose[1]])
}

#[test]
fn a_description_drives_the_chair_into_the_room_it_means() {
    let r = describe("take the second door on the left");
    let j = &r.journeys[0];
    println!("{:?} {:?}", r.journeys, r.final_pose);
    assert_eq!(
        (j.place.as_str(), j.state.as_str()),
        ("room 1.02", "arrived"),
        "{j:?}"
    );
    assert!(j.note.contains("target"), "{j:?}");
    assert!(in_room(&r, "room 1.02"), "{:?}", r.final_pose);
    assert_eq!(r.collisions, 0);
    // Negative control: the same count on the right is the room across the corridor.
    let r = describe("take the second door on the right");
    assert!(
        in_room(&r, "room 0.02"),
        "{:?} {:?}",
        r.journeys,
        r.final_pose
    );
    assert_eq!(r.collisions, 0);
}

#[test]
fn a_description_outside_the_grammar_is_refused_and_the_chair_stays() {
    let r = describe("leave the room, fly to the moon");
    let j = &r.journeys[0];
    assert_eq!(j.state, "not understood", "{j:?}");
    assert!(j.note.contains("fly to the moon"), "{j:?}");
    assert!(r.distance_m < 0.01, "the chair stayed: {} m", r.distance_m);
    // In the corridor there is no room to leave: no match, naming the phrase.
    let r = describe("leave the room");
    assert_eq!(r.journeys[0].state, "not understood");
    assert!(
        r.journeys[0].note.contains("leave the room"),
        "{:?}",
        r.journeys
    );
    assert!(r.distance_m < 0.01, "the chair stayed: {} m", r.distance_m);
}
