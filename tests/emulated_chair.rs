//! The chair's drivers on the emulated chair (rt_config/chair_emulated.toml): the simulator
//! presents the scanners as SCIP 2.0 devices on pseudo-terminals and the real laser processes
//! read them byte by byte. The office demo must drive as the simulation drives it.

mod common;

use rolland_world::scenario::Scenario;

#[test]
fn the_emulated_chair_drives_the_office_demo_as_the_simulation_does() {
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
}

/// The emulated deployment is sim.toml with the scanners' drivers: nothing else may drift.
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
    let drivers = ["laser_front", "laser_rear"];
    for d in drivers {
        assert!(processes.contains_key(d), "{d}");
    }
    let mut kept = processes.clone();
    kept.retain(|k, _| !drivers.contains(&k));
    let sim_section = kept["sim"].as_table().unwrap().clone();
    let mut sim_section = sim_section;
    let emulate = sim_section.remove("params").unwrap();
    assert_eq!(emulate["emulate"].as_array().unwrap().len(), 2);
    kept.insert("sim".into(), sim_section.into());
    emulated.insert("processes".into(), kept.into());
    emulated["deployment"]
        .as_table_mut()
        .unwrap()
        .insert("name".into(), "sim".into());
    assert_eq!(emulated, sim);
}
