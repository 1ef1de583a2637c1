//! Golden recorded outputs: the lockstep reports of the office demo and of a reckless user in
//! the cluttered hall (a ROS map) are kept in `tests/golden/`; a change that alters what the
//! chair does in either shows here, field by field. After a change meant to alter behaviour,
//! `ROLLAND_UPDATE_GOLDEN=1 cargo test --test golden` writes them anew (and the diff says how).

mod common;

use rolland_run::lockstep::run_lockstep;
use rolland_runtime::Deployment;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;
use serde_json::Value;

fn lockstep_report(scenario: &str, seed_offset: u64) -> Value {
    let repo = common::repo();
    let deployment = Deployment::load(&repo.join("rt_config/sim.toml")).unwrap();
    let chair = rolland_chair::load_chair_file(&deployment.chair_path).unwrap();
    let mut scenario = Scenario::load(&repo.join("scenarios").join(scenario)).unwrap();
    scenario.seed += seed_offset;
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    let (report, _) = run_lockstep(&deployment, &chair, &scenario, &world).unwrap();
    serde_json::to_value(report).unwrap()
}

/// Paths where `a` and `b` differ.
fn differences(a: &Value, b: &Value, path: &str, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                let (u, v) = (
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                );
                differences(u, v, &format!("{path}.{k}"), out);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differences(u, v, &format!("{path}[{i}]"), out);
            }
        }
        _ if a != b => out.push(format!("{path}: {a} (golden {b})")),
        _ => {}
    }
}

fn check_golden(scenario: &str) {
    let got = lockstep_report(scenario, 0);
    let file = common::repo()
        .join("tests/golden")
        .join(scenario.replace(".toml", ".json"));
    if std::env::var_os("ROLLAND_UPDATE_GOLDEN").is_some() {
        let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
        std::fs::write(&file, text).unwrap();
        return;
    }
    let golden: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let mut diff = Vec::new();
    differences(&got, &golden, "report", &mut diff);
    assert!(
        diff.is_empty(),
        "{}: {} fields differ:\n{}",
        file.display(),
        diff.len(),
        diff.join("\n")
    );
}

#[test]
fn the_office_demo_does_what_its_golden_report_says() {
    check_golden("office_demo.toml");
}

#[test]
fn the_reckless_user_in_the_cluttered_hall_does_what_its_golden_report_says() {
    check_golden("cluttered_hall.toml");
}

/// Negative control: another seed of the simulator's noise is seen as a difference.
#[test]
fn negative_control_another_noise_seed_differs_from_the_golden_report() {
    if std::env::var_os("ROLLAND_UPDATE_GOLDEN").is_some() {
        return; // the golden files are being written by the tests beside this one
    }
    let file = common::repo().join("tests/golden/office_demo.json");
    let golden: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    let mut diff = Vec::new();
    differences(
        &lockstep_report("office_demo.toml", 1),
        &golden,
        "report",
        &mut diff,
    );
    assert!(
        !diff.is_empty(),
        "a different run matched the golden report"
    );
}
