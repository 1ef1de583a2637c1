//! Bad input gets a clear error naming the file and field, a non-zero exit, and nothing is
//! started or left behind.

mod common;
use common::*;

fn good_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    write(
        dir,
        "ok.toml",
        "duration_s = 3\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6.0, 0.0]\n",
    )
}

fn expect_refused(run: &Run, must_contain: &[&str]) {
    assert!(!run.output.status.success(), "must fail: {}", run.stderr);
    assert_eq!(run.output.status.code(), Some(2));
    for m in must_contain {
        assert!(
            run.stderr.contains(m),
            "error should name `{m}`: {}",
            run.stderr
        );
    }
    assert!(
        run.report.is_null(),
        "no report for a run that never started"
    );
    assert_nothing_left(&run.run_id);
}

#[test]
fn a_malformed_deployment_names_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let scen = good_scenario(dir.path());
    let dep = sim_deployment(
        dir.path(),
        "typo.toml",
        &[("deadline_ms = 10\ntriggers", "deadlin_ms = 10\ntriggers")],
    );
    let r = rolland_run(dir.path(), &dep, &scen, &[]);
    expect_refused(&r, &["typo.toml", "deadlin_ms", "line"]);
    let dep = sim_deployment(
        dir.path(),
        "neg.toml",
        &[(
            "period_ms = 20\ndeadline_ms = 10\ntriggers",
            "period_ms = -20\ndeadline_ms = 10\ntriggers",
        )],
    );
    let r = rolland_run(dir.path(), &dep, &scen, &[]);
    expect_refused(&r, &["neg.toml", "processes.safety.period_ms"]);
    let dep = sim_deployment(
        dir.path(),
        "bin.toml",
        &[("binary = \"rolland-hmi\"", "binary = \"rolland-nothing\"")],
    );
    let r = rolland_run(dir.path(), &dep, &scen, &[]);
    expect_refused(&r, &["bin.toml", "processes.hmi.binary", "rolland-nothing"]);
    let dep = sim_deployment(
        dir.path(),
        "params.toml",
        &[("mode = \"assist\"", "mode = \"assist\"\ngrid_timeout = 5")],
    );
    let r = rolland_run(dir.path(), &dep, &scen, &[]);
    expect_refused(
        &r,
        &["params.toml", "processes.safety.params", "grid_timeout"],
    );
}

#[test]
fn a_malformed_scenario_names_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let dep = repo().join("rt_config/sim.toml");
    let s = write(
        dir.path(),
        "s1.toml",
        "duration_s = 3\n[world]\nbuiltin = \"mars\"\n[start]\npose = [1.5, 6.0, 0.0]\n",
    );
    expect_refused(
        &rolland_run(dir.path(), &dep, &s, &[]),
        &["s1.toml", "world.builtin", "mars"],
    );
    let s = write(
        dir.path(),
        "s2.toml",
        "duration_s = 3\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6.0, 0.0]\n[[fault]]\nt = 1\naction = \"kill\"\nprocess = \"nobody\"\n",
    );
    expect_refused(
        &rolland_run(dir.path(), &dep, &s, &[]),
        &["s2.toml", "fault[0].process", "nobody"],
    );
    let s = write(
        dir.path(),
        "s3.toml",
        "duration_s = 3\n[world]\nbuiltin = \"office\"\n[start]\npose = [0.0, 0.0, 0.0]\n",
    );
    expect_refused(
        &rolland_run(dir.path(), &dep, &s, &[]),
        &["s3.toml", "start.pose"],
    );
    let s = write(dir.path(), "s4.toml", "duration_s = 3\n[world\n");
    expect_refused(
        &rolland_run(dir.path(), &dep, &s, &[]),
        &["s4.toml", "line 2"],
    );
}

#[test]
fn a_malformed_map_names_its_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let dep = repo().join("rt_config/sim.toml");
    write(dir.path(), "floor.yaml", "image: floor.pgm\nresolution: 0.05\norigin: [0.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    let s = write(
        dir.path(),
        "m.toml",
        "duration_s = 3\n[world]\nmap = \"floor.yaml\"\n[start]\npose = [1.0, 1.0, 0.0]\n",
    );
    expect_refused(
        &rolland_run(dir.path(), &dep, &s, &[]),
        &["m.toml", "floor.yaml", "origin"],
    );
    write(dir.path(), "floor.yaml", "image: missing.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    expect_refused(&rolland_run(dir.path(), &dep, &s, &[]), &["missing.pgm"]);
}

#[test]
fn a_ros_map_world_runs_end_to_end_in_lockstep() {
    // The positive control of the map tests: a real PGM floor plan drives.
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (200usize, 120usize); // 10 m × 6 m at 5 cm
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for row in 0..h {
        for col in 0..w {
            let wall = row < 2 || row >= h - 2 || col < 2 || col >= w - 2;
            pgm.push(if wall { 0 } else { 254 });
        }
    }
    std::fs::write(dir.path().join("floor.pgm"), pgm).unwrap();
    write(dir.path(), "floor.yaml", "image: floor.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    let s = write(
        dir.path(),
        "m.toml",
        "duration_s = 6\n[world]\nmap = \"floor.yaml\"\n[start]\npose = [1.0, 3.0, 0.0]\n[[user]]\nt = 1.0\nv = 0.5\nomega = 0.0\n",
    );
    let r = rolland_run(
        dir.path(),
        &repo().join("rt_config/sim.toml"),
        &s,
        &["--lockstep"],
    );
    assert!(r.output.status.success(), "{}", r.stderr);
    assert!(f(&r.report["distance_m"]) > 1.5);
    assert_eq!(r.report["collisions"], 0);
}

/// The chair's deployments refuse the check switched off or weakened below its floors, naming
/// the file and field, before anything starts; the simulation's test deployment lets the
/// switch through (the negative controls of the suites use it: the refusal's control).
#[test]
fn the_chair_deployments_refuse_the_check_switched_off_or_weakened() {
    let dir = tempfile::tempdir().unwrap();
    let scen = good_scenario(dir.path());
    let params = "[processes.safety.params]\nmode = \"assist\"";
    // The chair itself: its drivers' devices are checked first (absent here), so its refusal
    // is read from the deployment's facts; the emulated chair is refused end to end.
    let facts = |f: &str| rolland_runtime::Deployment::load(&repo().join(f)).unwrap();
    assert!(!facts("rt_config/rolland3.toml").allows_test_switches());
    assert!(!facts("rt_config/chair_emulated.toml").allows_test_switches());
    assert!(facts("rt_config/sim.toml").allows_test_switches());
    let margin = "margin_m = 0.03";
    let base = "[processes.base.params]";
    let weak = |edit: &str| format!("{params}\n{edit}");
    for (from, to, field) in [
        (
            params,
            weak("obstacle_check = false"),
            "processes.safety.params.obstacle_check",
        ),
        (
            margin,
            "margin_m = 0.005".into(),
            "processes.safety.params.margin_m",
        ),
        // Above the floor, but under what the drives' own stop may leave the predicted one by.
        (
            margin,
            "margin_m = 0.02".into(),
            "processes.safety.params.margin_m",
        ),
        (
            params,
            weak("reaction_time_s = 0.03"),
            "processes.safety.params.reaction_time_s",
        ),
        (
            params,
            weak("grid_timeout_ms = 500.0"),
            "processes.safety.params.grid_timeout_ms",
        ),
        // The drives would run the last command past the reaction time once the PC is silent.
        (
            base,
            format!("{base}\npc_heartbeat_timeout_ms = 150"),
            "pc_heartbeat_timeout_ms",
        ),
    ] {
        let source = "rt_config/chair_emulated.toml";
        let dep = deployment_copy(dir.path(), source, "weak.toml", &[(from, to.as_str())]);
        let r = rolland_run(dir.path(), &dep, &scen, &[]);
        expect_refused(&r, &["weak.toml", field]);
    }
    let dep = sim_deployment(
        dir.path(),
        "test.toml",
        &[(params, &format!("{params}\nobstacle_check = false"))],
    );
    let r = rolland_run(
        dir.path(),
        &dep,
        &scen,
        &["--lockstep", "--duration", "0.5"],
    );
    assert!(r.output.status.success(), "{}", r.stderr);
}
