//! The chair's drivers on the emulated chair (rt_config/chair_emulated.toml): the simulator
//! presents the scanners as SCIP 2.0 devices, the head tracker as an XSens MT and the base as two
//! CiA 402 drives behind an slcan adapter, on pseudo-terminals, and the real driver processes
//! talk to them byte by byte. The office demo must drive as the simulation drives it.

mod common;

use rolland_world::scenario::Scenario;

#[test]
fn the_emulated_chair_drives_the_office_demo_as_the_simulation_does() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = common::deployment_copy(dir.path(), "rt_config/chair_emulated.toml", "e.toml", &[]);
    let demo = common::repo().join("scenarios/office_demo.toml");
    let run = common::rolland_run(dir.path(), &dep, &demo, &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let r = &run.report;
    let sim = common::lockstep_report(&Scenario::load(&demo).unwrap());
    println!(
        "emulated: {} m, {} collisions, stops {}; simulated: {} m, {} collisions, stops {:?}",
        r["distance_m"], r["collisions"], r["stops"], sim.distance_m, sim.collisions, sim.stops
    );
    assert_eq!(r["collisions"], 0);
    assert_eq!(sim.collisions, 0);
    // The same drive: the scripted user's route, to a few centimetres.
    assert!((common::f(&r["distance_m"]) - sim.distance_m).abs() < 0.3);
    // The same safety behaviour: no stop and no intervention in either.
    assert_eq!(r["stops"].as_array().map(Vec::len), Some(sim.stops.len()));
    assert_eq!(common::f(&r["safety"]["interventions_ms"]), 0.0);
    assert_eq!(sim.safety.interventions_ms, 0.0);
    // The scans came through the drivers: each streamed from its first opening, nothing
    // refused, every scan read published (28 s at 25 Hz: some 650).
    for (p, topic) in [
        ("laser_front", "laser/front/device"),
        ("laser_rear", "laser/rear/device"),
    ] {
        assert_eq!(r["processes"][p]["restarts"], 0, "{p}");
        let d = &r["devices"][topic];
        assert_eq!(
            (d["opens"].as_u64(), d["lost"].as_u64()),
            (Some(1), Some(0)),
            "{d}"
        );
        assert_eq!(
            (d["broken"].as_u64(), d["restarts"].as_u64()),
            (Some(0), Some(0)),
            "{d}"
        );
        assert!(common::f(&d["frames"]) > 500.0, "{d}");
        assert_eq!(d["frames"], d["published"], "{d}");
    }
    // The base: its drives enabled once and streaming odometry all along (100 Hz, some 2500).
    let base = &r["devices"]["base/device"];
    assert_eq!(
        (base["opens"].as_u64(), base["restarts"].as_u64()),
        (Some(1), Some(0)),
        "{base}"
    );
    assert_eq!(base["state"], "streaming", "{base}");
    assert!(common::f(&base["published"]) > 2000.0, "{base}");
}

/// The emulated deployment is sim.toml with the drivers (and the margin drives ask for):
/// nothing else may drift.
#[test]
fn the_emulated_deployment_is_the_simulated_one_with_the_drivers() {
    let read = |f: &str| -> toml::Table {
        toml::from_str(&std::fs::read_to_string(common::repo().join(f)).unwrap()).unwrap()
    };
    let (sim, mut emulated) = (
        read("rt_config/sim.toml"),
        read("rt_config/chair_emulated.toml"),
    );
    let processes = emulated["processes"].as_table().unwrap().clone();
    let drivers = ["laser_front", "laser_rear", "imu", "base"];
    for d in drivers {
        assert!(processes.contains_key(d), "{d}");
    }
    let mut kept = processes.clone();
    kept.retain(|k, _| !drivers.contains(&k));
    let sim_section = kept["sim"].as_table().unwrap().clone();
    let mut sim_section = sim_section;
    let emulate = sim_section.remove("params").unwrap();
    assert_eq!(emulate["emulate"].as_array().unwrap().len(), 4);
    kept.insert("sim".into(), sim_section.into());
    // With drives, the margin covers their own stop when the PC falls silent.
    let safety = kept["safety"]["params"].as_table().unwrap().clone();
    let mut safety = safety;
    let margin = safety.remove("margin_m").and_then(|m| m.as_float());
    assert_eq!(margin, Some(rolland_chair::QUICK_STOP_OUT_M));
    kept["safety"]
        .as_table_mut()
        .unwrap()
        .insert("params".into(), safety.into());
    emulated.insert("processes".into(), kept.into());
    emulated["deployment"]
        .as_table_mut()
        .unwrap()
        .insert("name".into(), "sim".into());
    assert_eq!(emulated, sim);
}

/// The head joystick user on the emulated chair: the imu driver configures the emulated XSens
/// tracker and its samples drive the chair; the tracker unplugged at 15 s is named by hmi as a
/// fault of its input (and nothing is named before it: the check can fail), and plugged back
/// the driver opens it again.
#[test]
fn a_head_joystick_user_drives_the_emulated_chair_and_an_unplugged_tracker_stops_it() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = common::deployment_copy(dir.path(), "rt_config/chair_emulated.toml", "e.toml", &[]);
    let text = std::fs::read_to_string(common::repo().join("scenarios/head_joystick.toml"))
        .unwrap()
        .replace("duration_s = 75.0", "duration_s = 20.0");
    let unplug = "\n[[fault]]\nt = 15.0\naction = \"unplug\"\nprocess = \"sim\"\n\
                  topic = \"head-tracker\"\nduration_s = 2.0\n";
    let scenario = common::write(dir.path(), "head.toml", &(text + unplug));
    let run = common::rolland_run(dir.path(), &dep, &scenario, &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let (r, hmi) = (&run.report, &run.report["hmi"]);
    assert_eq!(hmi["input"], "head", "{hmi:#}");
    let calibrated = common::f(&hmi["calibrated_t_s"]);
    assert!(calibrated < 12.0, "{hmi:#}");
    assert!(common::f(&r["distance_m"]) > 2.0, "{r:#}");
    assert_eq!(r["collisions"], 0);
    let faults = hmi["input_faults"].as_array().unwrap();
    let t: Vec<f64> = faults.iter().filter_map(|f| f["t_s"].as_f64()).collect();
    // (Before the calibration the tracker may not be open yet: the driver tries every second.)
    let between = |&t: &f64| t > calibrated && t < 15.0;
    assert!(
        !t.iter().any(between),
        "no input fault before the unplugging: {hmi:#}"
    );
    assert!(
        t.iter().any(|&t| (15.0..15.5).contains(&t)),
        "the unplugging named: {hmi:#}"
    );
    let d = &r["devices"]["imu/head/device"];
    assert_eq!(
        (d["lost"].as_u64(), d["opens"].as_u64()),
        (Some(1), Some(2)),
        "{d}"
    );
    assert_eq!(d["state"], "streaming", "{d}");
    assert!(common::f(&d["frames"]) > 1000.0, "{d}");
}

/// The chair's own deployment on a machine without its devices stops at once, naming the
/// missing device's path (the check before any process starts).
#[test]
fn the_chairs_deployment_without_its_devices_stops_at_once_naming_the_path() {
    if std::path::Path::new("/dev/rolland").exists() {
        eprintln!("skipped: this machine has the chair's devices (the set would start)");
        return;
    }
    let out = std::process::Command::new(common::bin("rolland"))
        .args(["run", "--quiet"])
        .arg(common::repo().join("rt_config/rolland3.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("/dev/rolland/") && err.contains("no such device"),
        "{err}"
    );
    // Nothing was started: the run's folder was never made.
    let run = rolland_runtime::ipc::RunIdentity::named("rolland3");
    assert!(!run.root.exists(), "{}", run.root.display());
}

/// `rolland check-rt` judges this machine against the chair's deployment: every item in the
/// table, each shortfall with what to change, and it fails exactly when a setting would be
/// refused; a deployment that cannot be read is named.
#[test]
fn check_rt_tabulates_what_this_machine_offers_the_chairs_deployment() {
    let out = std::process::Command::new(common::bin("rolland"))
        .arg("check-rt")
        .arg(common::repo().join("rt_config/rolland3.toml"))
        .output()
        .unwrap();
    let (table, err) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    eprintln!("{table}{err}");
    let items = [
        "kernel preemption",
        "RT throttling",
        "memlock limit",
        "FIFO priorities allowed",
        "CPU governor",
        "isolated CPUs",
    ];
    for item in items {
        let line = table.lines().find(|l| l.starts_with(item));
        let line = line.unwrap_or_else(|| panic!("no row `{item}`: {table}"));
        let verdict = line[item.len()..]
            .split("  ")
            .map(str::trim)
            .find(|w| ["ok", "improve", "refused"].contains(w));
        match verdict {
            Some("ok") => {}
            Some(_) => assert!(line.trim_end().len() > item.len() + 40, "no change: {line}"),
            None => panic!("no verdict: {line}"),
        }
    }
    let refused = table.lines().any(|l| l.contains("  refused  "));
    assert_eq!(out.status.success(), !refused, "{table}{err}");
    assert!(refused == err.contains("refuses the deployment's"), "{err}");
    let out = std::process::Command::new(common::bin("rolland"))
        .args(["check-rt", "no/such/deployment.toml"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("no/such/deployment.toml"),
        "{err}"
    );
}
