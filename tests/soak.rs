//! The soak's short version (docs/ON_THE_CHAIR.md has the long one): a run of the demo deployment keeps
//! every process's memory flat after the warm-up and its report says so; a leaking fixture
//! process beside it shows the check can fail.

mod common;

use common::*;

fn soak(edits: &[(&str, &str)]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let dep = sim_deployment(dir.path(), "sim.toml", edits);
    let _serial = serial();
    let run = rolland_run(
        dir.path(),
        &dep,
        &repo().join("scenarios/office_demo.toml"),
        &["--duration", "35"],
    );
    assert!(run.output.status.success(), "{}", run.stderr);
    assert_nothing_left(&run.run_id);
    run.report
}

#[test]
fn memory_stays_flat_and_the_report_says_so() {
    let r = soak(&[]);
    let s = &r["soak"];
    eprintln!(
        "soak: deadline misses {}, memory {:#}",
        s["deadline_misses"], s["memory"]
    );
    for p in [
        "sim",
        "mapping",
        "control",
        "safety",
        "planning",
        "hmi",
        "supervisor",
    ] {
        assert!(f(&s["memory"][p]["samples"]) >= 4.0, "{p} sampled: {s:#}");
    }
    assert_eq!(s["memory_flat"], true, "{s:#}");
    assert!(s["deadline_misses"].is_u64(), "deadline misses reported");
}

#[test]
fn negative_control_a_leaking_process_is_reported_growing() {
    let leaker =
        "[processes.leaker]\nbinary = \"rolland-fixture\"\nargs = [\"--mode\", \"leak\"]\n\
                  critical = false\nperiod_ms = 20\ndeadline_ms = 15\n\n[processes.hmi]\n";
    let r = soak(&[("[processes.hmi]\n", leaker)]);
    let s = &r["soak"];
    assert_eq!(s["memory_flat"], false, "{s:#}");
    assert!(f(&s["memory"]["leaker"]["growth_kb"]) > 10_000.0, "{s:#}");
}
