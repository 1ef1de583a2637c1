//! The swing census and the reckless users end to end (`rolland experiment swing`,
//! `rolland experiment reckless`), in their short form: started near walls and at corridor
//! ends, no run with the check collides in `assist`, `brake` or `steer`, and without the
//! check (the negative control) the same runs do. The full figures (2 000 starts, 1 000
//! episodes of 40 s) are in docs/RESULTS.md with the commands.

mod common;
use common::*;
use std::process::Command;

fn experiment(args: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let out = Command::new(env!("CARGO_BIN_EXE_rolland"))
        .args(["experiment"])
        .args(args)
        .arg("--report")
        .arg(&report)
        .current_dir(repo())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the check collided: {text}");
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

fn rows(r: &serde_json::Value) -> Vec<(String, u64, u64)> {
    r["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            (
                row["mode"].as_str().unwrap().to_string(),
                row["runs"].as_u64().unwrap(),
                row["collided"].as_u64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn one_hard_turn_from_near_a_wall_never_swings_into_it_and_does_without_the_check() {
    let r = experiment(&["swing", "--starts", "16", "--jobs", "2"]);
    let rows = rows(&r);
    assert_eq!(rows.len(), 4, "three modes and the control: {rows:?}");
    for (mode, runs, collided) in &rows {
        assert_eq!(*runs, 16, "{mode}");
        match mode.as_str() {
            "off" => assert!(*collided > 0, "the control must collide: {rows:?}"),
            _ => assert_eq!(*collided, 0, "{mode}"),
        }
    }
}

#[test]
fn reckless_users_from_near_walls_never_collide_and_do_without_the_check() {
    let r = experiment(&[
        "reckless",
        "--episodes",
        "6",
        "--duration",
        "20",
        "--jobs",
        "2",
    ]);
    let rows = rows(&r);
    for (mode, _, collided) in &rows {
        match mode.as_str() {
            "off" => assert!(*collided > 0, "the control must collide: {rows:?}"),
            _ => assert_eq!(*collided, 0, "{mode}"),
        }
    }
}

/// The reckless episode that found v and ω braked each on its own (seed 55, office): turning
/// away from a room's corner at full speed, refused, the chair braked — ω ended first and it
/// ran on straight off the arc the check had predicted, into the wall. Stopping along the arc
/// (`rolland_chair::StopModel`) it does not; without the check it does.
#[test]
fn the_episode_that_found_the_stop_leaving_its_arc_no_longer_collides() {
    let r = experiment(&[
        "reckless",
        "--seed",
        "55",
        "--episodes",
        "1",
        "--safety",
        "steer",
        "--control",
        "1",
    ]);
    let rows = rows(&r);
    assert_eq!(rows, [("steer".into(), 1, 0), ("off".into(), 1, 1)]);
}
