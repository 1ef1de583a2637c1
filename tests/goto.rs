//! Journeys to named places in the running set (lockstep, the built-in office and its own
//! annotations): `[[goto]]` "kitchen", then "reception" — each reached through its room's
//! door with 0 collisions, the chair localised on the floor plan throughout. An unknown
//! name is refused with the name in the report and the chair stays where it is (negative
//! control: the same scenario with a known name drives off).

mod common;

use rolland_run::report::Report;
use rolland_world::scenario::Scenario;

fn run(scenario: Scenario) -> Report {
    common::lockstep_report(&scenario)
}

#[test]
fn goto_reaches_the_named_places_of_the_office() {
    let s = Scenario::load(&common::repo().join("scenarios/office_goto.toml")).unwrap();
    let r = run(s);
    println!("{:?}\n{:?}", r.journeys, r.localisation);
    assert_eq!(r.collisions, 0);
    let places: Vec<(&str, &str)> = r
        .journeys
        .iter()
        .map(|j| (j.place.as_str(), j.state.as_str()))
        .collect();
    assert_eq!(places, [("kitchen", "arrived"), ("reception", "arrived")]);
    let at = |x: f64, y: f64| (r.final_pose[0] - x).hypot(r.final_pose[1] - y);
    assert!(at(4.0, 3.6) < 0.3, "at the reception: {:?}", r.final_pose);
    assert!(r.localisation.mean_error_m <= 0.05, "{:?}", r.localisation);
}

fn one_goto(place: &str) -> Report {
    let text = format!(
        "name = \"goto\"\nduration_s = 12\n[world]\nbuiltin = \"office\"\n[start]\n\
         pose = [1.5, 6.0, 0.0]\n[[goto]]\nt = 3\nplace = \"{place}\"\n"
    );
    run(Scenario::parse(&text, std::path::Path::new("goto.toml")).unwrap())
}

#[test]
fn an_unknown_place_is_refused_with_its_name_and_the_chair_stays() {
    let r = one_goto("kitchenette");
    let j = &r.journeys[0];
    assert_eq!(
        (j.place.as_str(), j.state.as_str()),
        ("kitchenette", "unknown place")
    );
    assert!(r.distance_m < 0.01, "the chair stayed: {} m", r.distance_m);
    // Negative control: a known place starts the chair.
    let r = one_goto("kitchen");
    assert_eq!(r.journeys[0].state, "driving");
    assert!(
        r.distance_m > 2.0,
        "driving to the kitchen: {} m",
        r.distance_m
    );
}

/// The long run's short form (`rolland experiment long-run --quick`): the building tour's
/// first three journeys — an office off the main corridor, the library through the seminar
/// room, the seminar room's lectern — every one reached, 0 collisions.
#[test]
fn goto_reaches_named_places_in_the_built_in_building() {
    let mut s = Scenario::load(&common::repo().join("scenarios/building_tour.toml")).unwrap();
    let tour = s.tour.as_mut().unwrap();
    tour.places.truncate(3);
    s.duration_s = 300.0;
    let r = run(s);
    println!("{:?}\n{:?}", r.journeys, r.localisation);
    assert_eq!(r.collisions, 0);
    let states: Vec<&str> = r.journeys.iter().map(|j| j.state.as_str()).collect();
    assert_eq!(states, ["arrived"; 3], "{:?}", r.journeys);
    assert!(r.localisation.mean_error_m <= 0.05, "{:?}", r.localisation);
    // Doors found in the scans while driving (`map/doors`): 14 of 14 passed, 0 false here.
    let d = &r.doors;
    let passed = d.found.len() + d.missed.len();
    assert!(passed >= 10, "the route passes doors: {d:?}");
    assert!(
        d.found.len() * 8 >= passed * 7,
        "at least 7 in 8 found: {d:?}"
    );
    assert!(d.not_annotated.len() <= 1, "false doors: {d:?}");
}

/// `rolland goto` on the real process set over iceoryx2: an unknown name is refused with
/// the name (the command fails, the report holds it), a known one is taken — at once, or
/// once the localiser tracks (on a busy machine it may not yet at 6 s: "waiting" keeps the
/// journey) — and the chair drives off towards it.
#[test]
fn rolland_goto_sends_a_running_set_to_a_named_place() {
    let _g = common::serial();
    common::warm_table_cache();
    let dir = tempfile::tempdir().unwrap();
    let dep = common::sim_deployment(dir.path(), "sim.toml", &[]);
    let scenario = common::write(
        dir.path(),
        "still.toml",
        "name = \"goto\"\nduration_s = 30\n[world]\nbuiltin = \"office\"\n[start]\n\
         pose = [1.5, 6.0, 0.0]\n",
    );
    let id = common::run_id("goto");
    let mut run = common::spawn_run(dir.path(), &dep, &scenario, &id);
    std::thread::sleep(std::time::Duration::from_secs(6));
    let goto = |place: &str| {
        let out = std::process::Command::new(common::bin("rolland"))
            .args(["goto", place, "--run-id", &id])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        (out.status.success(), text)
    };
    let (ok, unknown) = goto("kitchenette");
    let (ok2, known) = goto("kitchen");
    let _ = run.wait();
    assert!(!ok && unknown.contains("kitchenette"), "{unknown}");
    assert!(
        ok2 && (known.contains("driving to `kitchen`") || known.contains("`kitchen`: waiting")),
        "{known}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r.json")).unwrap()).unwrap();
    let journeys = report["journeys"].as_array().expect("journeys");
    assert_eq!(journeys[0]["place"], "kitchenette", "{journeys:?}");
    assert_eq!(journeys[0]["state"], "unknown place", "{journeys:?}");
    assert_eq!(journeys[1]["place"], "kitchen", "{journeys:?}");
    let state = journeys[1]["state"].as_str().unwrap_or("");
    assert!(["driving", "arrived"].contains(&state), "{journeys:?}");
    assert!(report["distance_m"].as_f64().unwrap() > 2.0, "{report:#}");
    assert_eq!(report["collisions"], 0);
}
