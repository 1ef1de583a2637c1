use super::*;
use crate::annotation::{inside, Annotations};
use crate::route_graph::RouteGraph;
use crate::voronoi::VoronoiParams;
use rolland_world::OccupancyMap;
use std::sync::OnceLock;

fn building() -> &'static (RouteGraph, OccupancyMap) {
    static B: OnceLock<(RouteGraph, OccupancyMap)> = OnceLock::new();
    B.get_or_init(|| {
        let map = rolland_world::builtin_world("building").unwrap();
        let a = Annotations::builtin("building").unwrap();
        (
            RouteGraph::build(&map, a, &VoronoiParams::default()).unwrap(),
            map,
        )
    })
}

fn interpret(start: [f64; 3], text: &str) -> Result<Interpretation, DescriptionError> {
    let (g, map) = building();
    let it = Interpreter::new(g, map, InterpretParams::default());
    let start = [start[0], start[1], start[2].to_radians()];
    it.interpret(start, &parse(text)?)
}

fn in_region(i: &Interpretation, name: &str) -> bool {
    let (g, _) = building();
    let r = g
        .annotations
        .regions
        .iter()
        .find(|r| r.name == name)
        .unwrap();
    inside(&r.polygon, [i.target[0], i.target[1]])
}

/// In office 1.02, facing its door.
const OFFICE_102: [f64; 3] = [10.0, 19.5, -90.0];

#[test]
fn the_briefs_description_parses_into_router_turn_and_the_take_of_a_door() {
    let d = parse("Leave the room, turn right, take the second door on the left.").unwrap();
    let elements: Vec<&Element> = d.phrases.iter().flat_map(|p| &p.elements).collect();
    let right = NatLangDir::RIGHT;
    let left = NatLangDir::LEFT;
    let until = Relation::Until {
        index: 2,
        feature: Feature::Door,
        side: Some(true),
    };
    let expected = [
        Element::Router(Relation::OutOf("room".into())),
        Element::Turn(right),
        Element::Router(until),
        Element::Turn(left),
        Element::Router(Relation::Through("door".into())),
    ];
    assert_eq!(elements, expected.iter().collect::<Vec<_>>());
    // One phrase, a controller and a router; "and" inside "between" does not split.
    let d = parse("go along the main corridor until the first junction on the left").unwrap();
    assert_eq!(d.phrases.len(), 1);
    assert!(
        matches!(d.phrases[0].elements[..], [Element::Controller(Relation::Along(ref c)), Element::Router(Relation::Until { index: 1, feature: Feature::Junction, side: Some(true) })] if c == "main corridor")
    );
    let d = parse("stop between door 1.03 and door 0.03").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.phrases.len(), 1, "{d:?}");
    let d = parse("the kitchen is on the right; turn 90 degrees to the left").unwrap();
    assert_eq!(
        d.phrases[0].elements,
        [Element::Router(Relation::Direction(
            right,
            "kitchen".into()
        ))]
    );
    assert_eq!(d.phrases[1].elements, [Element::Turn(left)]);
}

#[test]
fn a_phrase_outside_the_grammar_is_refused_with_its_words_and_place() {
    let e = parse("leave the room, fly to the moon").unwrap_err();
    assert_eq!(
        e,
        DescriptionError::NotUnderstood {
            phrase: "fly to the moon".into(),
            index: 2
        }
    );
    assert!(e.to_string().contains("fly to the moon"), "{e}");
    assert_eq!(parse(" , . ").unwrap_err(), DescriptionError::Empty);
    // "take the second door" names no side: not understood rather than guessed.
    assert!(matches!(
        parse("take the second door"),
        Err(DescriptionError::NotUnderstood { .. })
    ));
}

#[test]
fn doors_are_counted_on_the_side_named_and_the_count_decides_the_room() {
    let first = interpret(
        OFFICE_102,
        "leave the room, turn left, take the first door on the left",
    )
    .unwrap();
    assert!(in_region(&first, "room 1.03"), "{first:?}");
    // Negative controls: the other side, and the count from another office, change the room.
    let right = interpret(
        OFFICE_102,
        "leave the room, turn left, take the first door on the right",
    )
    .unwrap();
    assert!(in_region(&right, "room 0.03"), "{right:?}");
    let from_101 = [2.95, 19.5, -90.0];
    let first = interpret(
        from_101,
        "leave the room, turn left, take the first door on the left",
    )
    .unwrap();
    let second = interpret(
        from_101,
        "leave the room, turn left, take the second door on the left",
    )
    .unwrap();
    assert!(
        in_region(&first, "room 1.02") && in_region(&second, "room 1.03"),
        "{first:?} {second:?}"
    );
    // The turn matters: to the right the first door on the left is across the corridor.
    let west = interpret(
        OFFICE_102,
        "leave the room, turn right, take the first door on the left",
    )
    .unwrap();
    assert!(in_region(&west, "room 0.01"), "{west:?}");
}

#[test]
fn junctions_lead_into_the_side_corridors_and_a_named_goal_ends_there() {
    let text = "leave the room, turn left, go along the corridor until the first junction on the \
                left, turn left, go until the first door on the right, the cafeteria is on the right";
    let i = interpret(OFFICE_102, text).unwrap();
    assert!(in_region(&i, "cafeteria"), "{i:?}");
    assert!(i.score > 0.25 && i.score <= 1.0 && i.nodes >= 5, "{i:?}");
    // Negative control: the junction on the right goes south, where no cafeteria is.
    let wrong = text.replace(
        "junction on the left, turn left",
        "junction on the right, turn right",
    );
    let e = interpret(OFFICE_102, &wrong).unwrap_err();
    assert!(
        matches!(e, DescriptionError::NoMatch { ref phrase, .. } if phrase.contains("cafeteria")),
        "{e}"
    );
}

#[test]
fn a_wrong_description_gives_no_match_naming_the_phrase_that_failed() {
    let e = interpret(
        OFFICE_102,
        "leave the room, turn left, take the sixth door on the left",
    )
    .unwrap_err();
    assert_eq!(
        e,
        DescriptionError::NoMatch {
            phrase: "take the sixth door on the left".into(),
            after: "leave the room, turn left".into()
        }
    );
    // Standing in the corridor, there is no room to leave.
    let e = interpret([5.0, 15.2, 0.0], "leave the room").unwrap_err();
    assert!(
        matches!(e, DescriptionError::NoMatch { ref phrase, .. } if phrase == "leave the room"),
        "{e}"
    );
    let e = interpret(OFFICE_102, "leave the room and go to the kitchen").unwrap_err();
    assert!(
        matches!(e, DescriptionError::UnknownPlace { ref name, .. } if name == "kitchen"),
        "{e}"
    );
    let e = interpret(OFFICE_102, "go through the lift").unwrap_err();
    assert!(matches!(e, DescriptionError::WrongKind { .. }), "{e}");
    let e = interpret([0.0, 0.0, 0.0], "go to the lift").unwrap_err();
    assert!(matches!(e, DescriptionError::StartNotJoined(..)), "{e}");
}

#[test]
fn through_the_door_ends_behind_the_first_door_not_a_later_one() {
    // West into the seminar room, whose far wall has the library's door.
    let text = "turn left, go through the door";
    let i = interpret([22.0, 27.5, 90.0], text).unwrap();
    assert!(in_region(&i, "seminar room"), "{i:?}");
}

#[test]
fn c2_bounds_the_relata_a_door_beyond_it_is_not_found() {
    let (g, map) = building();
    let text = "leave the room, turn left, take the second door on the left";
    let d = parse(text).unwrap();
    let start = [10.0, 19.5, -std::f64::consts::FRAC_PI_2];
    // From office 1.02 the second door east (door 1.04) is 16.3 m along the corridor.
    let near = Interpreter::new(g, map, InterpretParams::default());
    assert!(matches!(
        near.interpret(start, &d),
        Err(DescriptionError::NoMatch { .. })
    ));
    let far = InterpretParams {
        radius_m: 20.0,
        ..Default::default()
    };
    let i = Interpreter::new(g, map, far).interpret(start, &d).unwrap();
    assert!(in_region(&i, "room 1.04"), "{i:?}");
}

#[test]
fn the_benchmark_file_loads_and_a_broken_one_names_its_field() {
    let (g, map) = building();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/descriptions/building.toml");
    let cases = benchmark::load(&path, g).unwrap();
    assert!(cases.len() >= 30, "{}", cases.len());
    let it = Interpreter::new(g, map, InterpretParams::default());
    let right = cases
        .iter()
        .filter(|c| benchmark::correct(g, c, &benchmark::run(&it, c)))
        .count();
    assert!(
        right * 10 >= cases.len() * 9,
        "{right} of {} right",
        cases.len()
    );
    let dir = std::env::temp_dir().join(format!("rolland-descriptions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[[description]]\nstart = [1.0, 2.0, 0.0]\ntext = \"go\"\nexpect = \"atlantis\"\n",
    )
    .unwrap();
    let e = benchmark::load(&bad, g).unwrap_err().to_string();
    assert!(
        e.contains("bad.toml") && e.contains("description[0].expect") && e.contains("atlantis"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
