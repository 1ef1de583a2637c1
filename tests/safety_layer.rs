//! The safety layer end to end in the lockstep runner, over many seeds: a scripted user
//! pushing full speed in random directions never collides with the virtual-sensor check,
//! and does collide without it (the negative control). In `assist` mode the chair still gets
//! through a door when the user steers roughly at it.

mod common;
use common::*;
use rand::{Rng, SeedableRng};
use rolland_chair::ChairConfig;
use rolland_process::params::parse_params;
use rolland_run::lockstep::run_lockstep_with;
use rolland_runtime::Deployment;
use rolland_safety::SafetyParams;
use rolland_safety_layer::VirtualSensorTable;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn deployment(edits: &[(&str, &str)]) -> Deployment {
    let mut text = std::fs::read_to_string(repo().join("rt_config/sim.toml")).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a));
        text = text.replace(a, b);
    }
    Deployment::parse(&text, &repo().join("rt_config/sim.toml")).unwrap()
}

fn chair() -> ChairConfig {
    rolland_chair::load_chair_file(&repo().join("rt_config/chair.toml")).unwrap()
}

/// One table for every run of this file (built from the default deployment's parameters).
fn table() -> Arc<VirtualSensorTable> {
    static T: OnceLock<Arc<VirtualSensorTable>> = OnceLock::new();
    T.get_or_init(|| {
        let d = deployment(&[]);
        let p: SafetyParams = parse_params(&d.processes["safety"].params, "safety").unwrap();
        p.build_table(&chair()).unwrap().unwrap()
    })
    .clone()
}

/// A user pushing full speed in random directions: a new (v, ω) every 0.8–2 s.
fn reckless_user(world: &str, start: [f64; 3], seed: u64, duration: f64) -> Scenario {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut text = format!(
        "duration_s = {duration}\nseed = {seed}\n[world]\nbuiltin = \"{world}\"\n[start]\npose = [{}, {}, {}]\n",
        start[0], start[1], start[2]
    );
    let mut t = 2.0;
    while t < duration {
        let v = [1.5, 1.5, 1.2, 0.8, -0.5][rng.gen_range(0..5)];
        let w: f64 = rng.gen_range(-1.2..1.2);
        text += &format!("[[user]]\nt = {t:.3}\nv = {v}\nomega = {w:.3}\n");
        t += rng.gen_range(0.8..2.0);
    }
    Scenario::parse(&text, Path::new("reckless.toml")).unwrap()
}

fn run(d: &Deployment, s: &Scenario, table: Option<Arc<VirtualSensorTable>>) -> serde_json::Value {
    let c = chair();
    let world = s
        .load_world(&Footprint::new(&c.geometry.footprint, 0.0125))
        .unwrap();
    let (report, _) = run_lockstep_with(d, &c, s, &world, table).unwrap();
    serde_json::to_value(report).unwrap()
}

fn starts(world: &str, seed: u64) -> [f64; 3] {
    let th = (seed as f64 * 2.399_963) % std::f64::consts::TAU - std::f64::consts::PI;
    match world {
        "office" => [3.0 + (seed % 5) as f64 * 3.0, 6.0, th],
        _ => [2.0, 4.0, th],
    }
}

#[test]
fn a_reckless_user_never_collides_with_the_safety_layer_in_office_and_clutter() {
    let d = deployment(&[]);
    let (mut interventions, mut distance) = (0.0, 0.0);
    for world in ["office", "clutter"] {
        for seed in 1..=6 {
            let s = reckless_user(world, starts(world, seed), seed, 25.0);
            let r = run(&d, &s, Some(table()));
            eprintln!(
                "{world} seed {seed}: {:.2} m, min clearance {:.3} m, interventions {:.0} ms",
                f(&r["distance_m"]),
                f(&r["min_clearance_m"]),
                f(&r["safety"]["interventions_ms"])
            );
            assert_eq!(r["collisions"], 0, "{world} seed {seed}: {r:#}");
            interventions += f(&r["safety"]["interventions_ms"]);
            distance += f(&r["distance_m"]);
        }
    }
    eprintln!("total over 12 runs: {distance:.1} m driven, interventions {interventions:.0} ms");
    // Not a chair frozen in place: the users got around (a chair started crossways in the
    // corridor may rightly be held where it stands).
    assert!(distance > 30.0, "{distance} m");
    assert!(
        interventions > 1000.0,
        "the users were reckless enough to need the safety layer"
    );
}

#[test]
fn negative_control_without_the_obstacle_check_the_same_users_collide() {
    let d = deployment(&[(
        "mode = \"assist\"",
        "mode = \"assist\"\nobstacle_check = false",
    )]);
    let mut collided = 0;
    for world in ["office", "clutter"] {
        for seed in 1..=6 {
            let s = reckless_user(world, starts(world, seed), seed, 25.0);
            let r = run(&d, &s, None);
            assert_eq!(r["safety"]["mode"], "off");
            if r["collisions"].as_u64().unwrap() > 0 {
                collided += 1;
            }
        }
    }
    eprintln!("runs with collisions without the safety layer: {collided} of 12");
    assert!(
        collided >= 8,
        "only {collided} of 12 reckless runs collided without the safety layer"
    );
}

#[test]
fn in_assist_mode_the_chair_gets_through_a_door_when_steered_roughly_at_it() {
    // The 1.0 m door of the third north room (x 14.5–15.5, wall at y = 7.0–7.1); the user
    // starts 5 cm off the door's axis, 1.5° askew, and asks for full speed.
    let d = deployment(&[]);
    let text =
        "duration_s = 12\n[world]\nbuiltin = \"office\"\n[start]\npose = [15.05, 5.6, 1.597]\n\
                [[user]]\nt = 2.0\nv = 1.5\nomega = 0.0\n[[user]]\nt = 6.0\nv = 0.0\nomega = 0.0\n";
    let s = Scenario::parse(text, Path::new("door.toml")).unwrap();
    let r = run(&d, &s, Some(table()));
    eprintln!(
        "door: final pose {}, interventions {} ms",
        r["final_pose"], r["safety"]["interventions_ms"]
    );
    assert_eq!(r["collisions"], 0);
    assert!(
        f(&r["final_pose"][1]) > 7.5,
        "through the door into the room: {}",
        r["final_pose"]
    );
    assert!(
        f(&r["safety"]["interventions_ms"]) > 0.0,
        "slowed at the door frame"
    );
}

#[test]
fn in_steer_mode_the_reckless_users_never_collide_either() {
    // The steering Drive Assistant grants only commands the same virtual sensors call clear:
    // no new way to collide (the negative control without the check is above).
    let d = deployment(&[("mode = \"assist\"", "mode = \"steer\"")]);
    let mut distance = 0.0;
    for world in ["office", "clutter"] {
        for seed in 1..=6 {
            let s = reckless_user(world, starts(world, seed), seed, 25.0);
            let r = run(&d, &s, Some(table()));
            assert_eq!(r["safety"]["mode"], "steer");
            assert_eq!(r["collisions"], 0, "{world} seed {seed}: {r:#}");
            distance += f(&r["distance_m"]);
        }
    }
    assert!(distance > 30.0, "{distance} m");
}

#[test]
fn in_steer_mode_a_user_drifting_at_a_wall_is_turned_along_it_and_keeps_going() {
    // Down the office corridor east of the bench at 1 m/s, 5° towards its north wall (y = 7).
    let text =
        "duration_s = 14\n[world]\nbuiltin = \"office\"\n[start]\npose = [12.0, 6.0, 0.09]\n\
                [[user]]\nt = 2.0\nv = 1.0\nomega = 0.0\n";
    let s = Scenario::parse(text, Path::new("wall.toml")).unwrap();
    let mut driven = Vec::new();
    for mode in ["assist", "steer"] {
        let d = deployment(&[("mode = \"assist\"", &format!("mode = \"{mode}\""))]);
        let r = run(&d, &s, Some(table()));
        eprintln!(
            "{mode}: {:.2} m, final pose {}, interventions {} ms",
            f(&r["distance_m"]),
            r["final_pose"],
            r["safety"]["interventions_ms"]
        );
        assert_eq!(r["collisions"], 0, "{mode}");
        driven.push(f(&r["distance_m"]));
    }
    // Assist slows the chair to a crawl at the wall; steer turns it along and keeps going.
    assert!(driven[1] > 1.3 * driven[0] && driven[1] > 9.0, "{driven:?}");
}

/// Issue 30's scenario and its neighbours: started at the corridor's end of `narrow_door`, the
/// nose 0.3 m from the north wall it has never seen (its side is the scanners' blind zone), the
/// user reverses and turns hard. The chair must not swing its nose into the wall in any mode;
/// in `assist` and `steer` it reverses straight (the request's straight part) until it has
/// seen its sides. Negative control: without the check the same command hits the wall.
#[test]
fn reversing_and_turning_beside_an_unseen_wall_never_swings_into_it() {
    let scenario = |y: f64, w: f64| {
        let text = format!(
            "duration_s = 6\n[world]\nbuiltin = \"narrow_door\"\n[start]\npose = [-1.0, {y}, 0.0]\n\
             [[user]]\nt = 2.0\nv = -0.4\nomega = {w}\n"
        );
        Scenario::parse(&text, Path::new("swing.toml")).unwrap()
    };
    for mode in ["assist", "brake", "steer"] {
        let d = deployment(&[("mode = \"assist\"", &format!("mode = \"{mode}\""))]);
        for (y, w) in [(0.9, 1.07), (0.9, 1.2), (0.9, 0.9), (0.85, 1.07)] {
            let r = run(&d, &scenario(y, w), Some(table()));
            eprintln!(
                "{mode} y {y} ω {w}: {} collisions, {:.2} m, final pose {}",
                r["collisions"],
                f(&r["distance_m"]),
                r["final_pose"]
            );
            assert_eq!(r["collisions"], 0, "{mode}, y {y}, ω {w}: {r:#}");
        }
    }
    let d = deployment(&[(
        "mode = \"assist\"",
        "mode = \"assist\"\nobstacle_check = false",
    )]);
    let r = run(&d, &scenario(0.9, 1.07), None);
    assert!(
        r["collisions"].as_u64().unwrap() > 0,
        "without the check the nose hits the wall: {r:#}"
    );
}
