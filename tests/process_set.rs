//! The whole process set, end to end: real processes, real iceoryx2, the built-in simulation.
//! Real-time runs are serialized (two cores); timing bounds carry an allowance for this
//! machine's measured stalls (a VM: whole-machine hiccups of 30–110 ms) and print the figure.

mod common;
use common::*;
use std::f64::consts::FRAC_PI_2;

/// Drives east along the corridor at `v` from t = 3.5 s (once the safety process has built
/// its virtual-sensor table), with `faults` (TOML) appended.
fn corridor_scenario(v: f64, duration: f64, faults: &str) -> String {
    format!(
        "duration_s = {duration}\nseed = 7\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6.0, 0.0]\n\
         [[user]]\nt = 3.5\nv = {v}\nomega = 0.0\n{faults}"
    )
}

fn stops(r: &serde_json::Value) -> Vec<serde_json::Value> {
    r["stops"].as_array().cloned().unwrap_or_default()
}

#[test]
fn the_default_demo_drives_the_office_with_no_collision_every_process_healthy_and_lockstep_agrees()
{
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = repo().join("rt_config/sim.toml");
    let scen = repo().join("scenarios/office_demo.toml");
    let rt = rolland_run(dir.path(), &dep, &scen, &[]);
    assert!(rt.output.status.success(), "{}", rt.stderr);
    let r = &rt.report;
    assert_eq!(r["mode"], "realtime");
    assert_eq!(r["collisions"], 0, "{r:#}");
    assert!(
        f(&r["distance_m"]) > 12.0,
        "the chair drove: {}",
        r["distance_m"]
    );
    assert!(f(&r["min_clearance_m"]) > 0.2);
    assert!(
        stops(r).is_empty(),
        "no safe stop in the demo: {:#}",
        r["stops"]
    );
    assert_eq!(r["safety"]["mode"], "assist");
    assert!(
        r["safety"]["checks"].as_u64().unwrap() > 500,
        "every command is checked"
    );
    eprintln!("demo safety: {}", r["safety"]);
    for (name, p) in r["processes"].as_object().unwrap() {
        assert_eq!(p["state"], "up", "{name}");
        assert_eq!(p["restarts"], 0, "{name}");
        assert!(p["cycles"].as_u64().unwrap() > 100, "{name}");
    }
    let lat = &r["latency_ms"]["scan_to_cmd_safe"];
    assert!(
        lat["samples"].as_u64().unwrap() > 100,
        "scan origins reach cmd/safe: {lat}"
    );
    eprintln!("realtime scan→cmd/safe latency: {lat}");
    let svg = std::fs::read_to_string(r["svg"].as_str().unwrap()).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("polyline"));
    assert_nothing_left(&rt.run_id);

    // The same scenario in lockstep ends in the same place, and twice identically.
    let a = rolland_run(dir.path(), &dep, &scen, &["--lockstep"]);
    let b = rolland_run(dir.path(), &dep, &scen, &["--lockstep"]);
    assert!(a.output.status.success(), "{}", a.stderr);
    let (mut ra, mut rb) = (a.report.clone(), b.report.clone());
    ra["svg"] = serde_json::Value::Null;
    rb["svg"] = serde_json::Value::Null;
    assert_eq!(
        ra, rb,
        "two lockstep runs with the same seed give identical reports"
    );
    let (pa, pr) = (&a.report["final_pose"], &r["final_pose"]);
    let dx = f(&pa[0]) - f(&pr[0]);
    let dy = f(&pa[1]) - f(&pr[1]);
    let d = (dx * dx + dy * dy).sqrt();
    eprintln!("lockstep vs realtime final pose: {pa} vs {pr} ({d:.3} m apart)");
    assert!(d < 0.6, "lockstep and real time end {d:.3} m apart");
    assert_eq!(a.report["collisions"], 0);
}

/// Facing the corridor's north wall, 0.46 m from it, asking for full speed.
fn wall_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    write(
        dir,
        "wall.toml",
        &format!(
            "duration_s = 6\n[world]\nbuiltin = \"office\"\n[start]\npose = [4.5, 5.7, {FRAC_PI_2}]\n\
             [[user]]\nt = 2.5\nv = 1.5\nomega = 0.0\n"
        ),
    )
}

#[test]
fn driving_at_a_wall_at_full_speed_stops_before_it() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let run = rolland_run(
        dir.path(),
        &repo().join("rt_config/sim.toml"),
        &wall_scenario(dir.path()),
        &[],
    );
    assert!(run.output.status.success(), "{}", run.stderr);
    let r = &run.report;
    assert_eq!(r["collisions"], 0, "{r:#}");
    eprintln!(
        "stopped {:.3} m before the wall; interventions {} ms",
        f(&r["min_clearance_m"]),
        r["safety"]["interventions_ms"]
    );
    assert!(f(&r["min_clearance_m"]) > 0.0);
    assert!(f(&r["distance_m"]) > 0.1, "it did drive towards the wall");
    assert!(
        f(&r["safety"]["interventions_ms"]) > 500.0,
        "the safety layer held the chair back"
    );
    assert_eq!(r["safety"]["mode"], "assist");
}

#[test]
fn negative_control_without_the_obstacle_check_the_same_drive_is_a_collision() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = sim_deployment(
        dir.path(),
        "off.toml",
        &[(
            "mode = \"assist\"",
            "mode = \"assist\"\nobstacle_check = false",
        )],
    );
    let run = rolland_run(dir.path(), &dep, &wall_scenario(dir.path()), &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    assert!(
        run.report["collisions"].as_u64().unwrap() >= 1,
        "the simulator counts the collision: {:#}",
        run.report
    );
    assert_eq!(f(&run.report["min_clearance_m"]), 0.0);
    assert_eq!(run.report["safety"]["mode"], "off");
}

#[test]
fn when_the_scan_stream_stops_the_chair_stops_within_two_scan_periods() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    // Mapping frozen: no evidence grid from any scan after t = 5 s.
    let faults = "[[fault]]\nt = 5.0\naction = \"stop\"\nprocess = \"mapping\"\n";
    let scen = write(
        dir.path(),
        "mute.toml",
        &corridor_scenario(0.8, 7.0, faults),
    );
    let run = rolland_run(dir.path(), &repo().join("rt_config/sim.toml"), &scen, &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let r = &run.report;
    let fault_t = f(&r["faults"][0]["t_s"]);
    let faults = r["safety"]["input_faults"].as_array().unwrap();
    let grid = faults
        .iter()
        .find(|x| {
            f(&x["t_s"]) >= fault_t && x["inputs"].as_array().unwrap().iter().any(|i| i == "grid")
        })
        .unwrap_or_else(|| panic!("no grid fault after the freeze: {:#}", r["safety"]));
    let after_ms = (f(&grid["t_s"]) - fault_t) * 1e3;
    eprintln!(
        "grid stale → stop {after_ms:.1} ms after the scan stream stopped (2 scan periods = 80 ms)"
    );
    // 2 scan periods (80 ms), one safety period, and this VM's stall allowance.
    assert!(after_ms <= 80.0 + 20.0 + 150.0, "{after_ms} ms");
    assert!(
        after_ms >= 20.0,
        "not before the grid could be stale: {after_ms} ms"
    );
    assert_eq!(r["collisions"], 0);
}

#[test]
fn killing_any_critical_process_while_driving_stops_the_chair_and_names_the_cause() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = repo().join("rt_config/sim.toml");
    // 1 m/s along the corridor; each critical process is killed in turn, the set restarts it
    // and (simulation deployment) clears the stop once all is up again. The simulator goes
    // last: a restarted simulator restarts its world.
    // Spaced so that the set is back up, cleared and driving again before the next kill (a
    // restarted safety process first builds its virtual-sensor table, ~2 s).
    let kills = [
        ("safety", 5.0),
        ("mapping", 10.0),
        ("control", 14.0),
        ("sim", 17.5),
    ];
    let faults: String = kills
        .iter()
        .map(|(p, t)| format!("[[fault]]\nt = {t}\naction = \"kill\"\nprocess = \"{p}\"\n"))
        .collect();
    let scen = write(
        dir.path(),
        "kills.toml",
        &corridor_scenario(1.0, 19.0, &faults),
    );
    let run = rolland_run(dir.path(), &dep, &scen, &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let r = &run.report;
    let all = stops(r);
    let faults = r["faults"].as_array().unwrap();
    assert_eq!(faults.len(), 4);
    for (name, _) in kills {
        let fault = faults.iter().find(|x| x["process"] == name).unwrap();
        let stop = all
            .iter()
            .find(|s| s["process"] == name)
            .unwrap_or_else(|| panic!("no stop for killed {name}: {:#}", r["stops"]));
        assert_eq!(stop["cause"], format!("{name}: died"));
        let period_ms = if name == "sim" {
            10.0
        } else if name == "mapping" {
            40.0
        } else {
            20.0
        };
        let detect_ms = (f(&stop["t_s"]) - f(&fault["t_s"])) * 1e3;
        eprintln!(
            "{name}: stop detected {detect_ms:.1} ms after the kill; at rest after {} ms",
            stop["stopped_after_ms"]
        );
        // 3 cycles of the killed process, plus this VM's stall allowance.
        assert!(
            detect_ms >= 0.0 && detect_ms <= 3.0 * period_ms + 150.0,
            "{name}: detected after {detect_ms} ms"
        );
        assert!(
            stop["stopped_after_ms"].is_number(),
            "{name}: the chair came to rest"
        );
        if name != "sim" {
            // 1 m/s braking at 1.5 m/s²: 0.33 m, plus what is driven before the brake acts.
            assert!(
                f(&stop["distance_m"]) < 0.6,
                "{name}: {}",
                stop["distance_m"]
            );
        }
        assert!(
            stop["cleared_t_s"].is_number(),
            "{name}: cleared once back (auto-clear)"
        );
    }
    for name in ["safety", "mapping", "control", "sim"] {
        assert!(
            r["processes"][name]["restarts"].as_u64().unwrap() >= 1,
            "{name} restarted"
        );
    }
    assert_eq!(r["collisions"], 0);
    assert_nothing_left(&run.run_id);
}

#[test]
fn a_stalled_control_stops_the_chair_which_resumes_only_after_cont_and_clear() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    // No auto-clear: the attendant's clear (a scenario `clear`) is needed, also at start-up.
    let dep = sim_deployment(dir.path(), "manual.toml", &[("auto_clear_s = 1.0", "")]);
    // The first clear once everything is up (the safety process builds its table first).
    let faults = "[[fault]]\nt = 3.5\naction = \"clear\"\n\
                  [[fault]]\nt = 6.0\naction = \"stop\"\nprocess = \"control\"\n\
                  [[fault]]\nt = 7.0\naction = \"cont\"\nprocess = \"control\"\n\
                  [[fault]]\nt = 8.5\naction = \"clear\"\n";
    let scen = write(
        dir.path(),
        "stall.toml",
        &corridor_scenario(0.8, 11.5, faults),
    );
    let run = rolland_run(dir.path(), &dep, &scen, &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let r = &run.report;
    let all = stops(r);
    assert_eq!(all.len(), 1, "{:#}", r["stops"]);
    let s = &all[0];
    assert_eq!(s["cause"], "control: stalled");
    let t = f(&s["t_s"]);
    eprintln!(
        "control stall detected at {t:.3} s (SIGSTOP at 6.0 s), at rest after {} ms",
        s["stopped_after_ms"]
    );
    assert!(t > 6.0 && t < 6.6, "{t}");
    assert!(s["stopped_after_ms"].is_number());
    // Latched through SIGCONT: cleared only by the clear at 8.5 s.
    let cleared = f(&s["cleared_t_s"]);
    assert!((8.5..9.0).contains(&cleared), "cleared at {cleared}");
    // Driving resumed after the clear: ~2.5 s at up to 0.8 m/s.
    let after = f(&r["distance_m"]) - f(&s["odometer_at_rest_m"]);
    assert!(after > 1.0, "drove {after} m after the clear");
    assert_eq!(
        r["processes"]["control"]["restarts"], 0,
        "a 1 s stall is not killed (stall_kill_s = 2)"
    );
}

#[test]
fn a_killed_non_critical_process_is_restarted_and_the_rest_untouched() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let dep = repo().join("rt_config/sim.toml");
    let faults = "[[fault]]\nt = 5.0\naction = \"kill\"\nprocess = \"hmi\"\n";
    let scen = write(dir.path(), "hmi.toml", &corridor_scenario(0.5, 9.0, faults));
    let run = rolland_run(dir.path(), &dep, &scen, &[]);
    assert!(run.output.status.success(), "{}", run.stderr);
    let r = &run.report;
    assert_eq!(r["processes"]["hmi"]["restarts"], 1, "{:#}", r["processes"]);
    assert_eq!(r["processes"]["hmi"]["state"], "up");
    assert!(
        stops(r).is_empty(),
        "a non-critical death is no safe stop: {:#}",
        r["stops"]
    );
    for name in ["sim", "mapping", "control", "safety"] {
        assert_eq!(r["processes"][name]["restarts"], 0, "{name} untouched");
        assert_eq!(r["processes"][name]["state"], "up");
    }
    assert!(f(&r["distance_m"]) > 1.0);
}
