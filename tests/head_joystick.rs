//! The head joystick end to end: a simulated person on the head tracker calibrates and
//! drives the real process set over iceoryx2; a tracker that sends non-finite readings stops
//! it and hmi names the cause (the same run in lockstep without the fault is the negative
//! control). And the experiment's command runs in its short form, the gaze user included.

mod common;
use common::*;

fn scenario(dir: &std::path::Path, faults: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/head_joystick.toml"))
        .unwrap()
        .replace("duration_s = 75.0", "duration_s = 20.0");
    write(dir, "head.toml", &(text + faults))
}

const FAULT: &str = "\n[[fault]]\nt = 15.0\naction = \"non_finite\"\nprocess = \"sim\"\n\
                     topic = \"imu/head\"\nduration_s = 2.0\n";

#[test]
fn a_head_joystick_user_calibrates_drives_and_a_faulty_tracker_is_named() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = sim_deployment(dir.path(), "sim.toml", &[]);
    let run = rolland_run(dir.path(), &dep, &scenario(dir.path(), FAULT), &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let hmi = &run.report["hmi"];
    assert_eq!(hmi["input"], "head", "{hmi:#}");
    let calibrated = hmi["calibrated_t_s"].as_f64().expect("calibrated");
    assert!(calibrated < 12.0, "{hmi:#}");
    assert!(
        run.report["distance_m"].as_f64().unwrap() > 2.0,
        "{:#}",
        run.report
    );
    assert_eq!(run.report["collisions"], 0);
    let faults = hmi["input_faults"].as_array().unwrap();
    let named = faults.iter().find(|f| f["cause"] == "not finite");
    let t = named
        .and_then(|f| f["t_s"].as_f64())
        .expect("the fault named");
    assert!((15.0..15.5).contains(&t), "{hmi:#}");

    // Negative control: the same person without the fault, in lockstep: no input fault.
    let lockstep = scenario(dir.path(), "");
    let args: [&std::ffi::OsStr; 6] = [
        "run".as_ref(),
        "--lockstep".as_ref(),
        "--quiet".as_ref(),
        dep.as_ref(),
        "--scenario".as_ref(),
        lockstep.as_ref(),
    ];
    let r = rolland_report(&args, &dir.path().join("lockstep.json"));
    assert_eq!(
        r["hmi"]["input_faults"].as_array().unwrap().len(),
        0,
        "{:#}",
        r["hmi"]
    );
    assert!(r["distance_m"].as_f64().unwrap() > 2.0);
}

#[test]
fn the_experiment_runs_in_its_short_form_and_tabulates_every_interface() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("head.json");
    let args = ["experiment", "head-joystick", "--participants", "1"].map(std::ffi::OsStr::new);
    let table = rolland_report(&args, &report);
    let rows = table["quantitative"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    // The qualitative head joystick: its confirmed targets are counted as "go" commands.
    let gaze = &table["qualitative"];
    assert_eq!(gaze["runs"], 1, "{gaze:#}");
    let goals = gaze["each"][0]["goals_sent"].as_u64().unwrap();
    assert!(goals >= 3, "{gaze:#}");
    for r in rows {
        assert_eq!(r["runs"], 1, "{r:#}");
        assert!(std::path::Path::new(r["svg"].as_str().unwrap()).exists());
    }
    // The hand joystick user gets there (the head users may not: that is a finding).
    assert_eq!(rows[0]["arrived"], 1, "{:#}", rows[0]);
    assert!(report.with_extension("txt").exists());
}

#[test]
fn a_carer_asks_a_running_set_for_a_new_calibration() {
    let _g = serial();
    warm_table_cache();
    let dir = tempfile::tempdir().unwrap();
    let dep = sim_deployment(dir.path(), "sim.toml", &[]);
    let id = run_id("cal");
    let scenario = scenario(dir.path(), "");
    let mut run = common::spawn_run(dir.path(), &dep, &scenario, &id);
    // Calibrated by 10 s (8 s of postures); then the request.
    std::thread::sleep(std::time::Duration::from_secs(12));
    let out = std::process::Command::new(bin("rolland"))
        .args(["calibrate", "--run-id", &id])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout).to_string();
    let _ = run.wait();
    assert!(
        out.status.success(),
        "{said} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(said.contains("calibrating 1/4"), "{said}");
    // The report holds the second calibration too: more than the first one's 8 s.
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r.json")).unwrap()).unwrap();
    assert!(
        report["hmi"]["calibrating_s"].as_f64().unwrap() > 9.0,
        "{:#}",
        report["hmi"]
    );
}
