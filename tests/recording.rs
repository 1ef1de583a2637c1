//! `rolland record` writes every topic of a real run to MCAP (read back with the `mcap`
//! crate), and `rolland replay` feeds its sensor and user side into a fresh set whose safety
//! layer reaches the recorded verdicts.

mod common;

use common::*;
use std::collections::BTreeMap;

/// Drives at 0.6 m/s at the column of the office's end bay: the safety layer must brake.
const SCENARIO: &str =
    "name = \"towards the column\"\nduration_s = 12.0\n[world]\nbuiltin = \"office\"\n\
[start]\npose = [19.0, 5.6, 0.0]\n[[user]]\nt = 3.0\nv = 0.6\nomega = 0.0\n";

#[test]
fn a_recording_holds_every_topic_and_its_replay_reaches_the_same_safety_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "column.toml", SCENARIO);
    let dep = sim_deployment(dir.path(), "sim.toml", &[]);
    let mcap_path = dir.path().join("run.mcap");
    let _serial = serial();
    warm_table_cache();
    let out = std::process::Command::new(bin("rolland"))
        .arg("record")
        .arg(&mcap_path)
        .arg(&dep)
        .arg("--scenario")
        .arg(&scen)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let bytes = std::fs::read(&mcap_path).unwrap();
    let mut per_topic: BTreeMap<String, (u64, String, String)> = BTreeMap::new();
    let mut views: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        let e = per_topic.entry(m.channel.topic.clone()).or_insert((
            0,
            schema,
            m.channel.message_encoding.clone(),
        ));
        e.0 += 1;
        if m.channel.topic.starts_with('/') {
            views
                .entry(m.channel.topic.clone())
                .or_default()
                .push(m.data.to_vec());
        } else {
            serde_json::from_slice::<serde_json::Value>(&m.data).expect("exact topics are JSON");
        }
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let channels: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    // The SDK's writer adds a channel with its first message: every one is a topic of the set
    // (exact) or of the view (`/…`).
    for c in &channels {
        assert!(
            c.starts_with('/')
                || c.ends_with("/heartbeat")
                || rolland_messages::topics::NAMES.contains(&c.as_str()),
            "unknown channel {c}"
        );
    }
    for p in ["sim", "mapping", "control", "safety", "planning", "hmi"] {
        assert!(
            per_topic[&format!("{p}/heartbeat")].0 > 100,
            "{p} heartbeats"
        );
    }
    // Every topic the set publishes in this run has messages, exactly in its own schema …
    for (t, schema) in [
        ("laser/front", "rolland.v2.LaserScan"),
        ("laser/rear", "rolland.v2.LaserScan"),
        ("odom", "rolland.v2.Odometry"),
        ("grid/evidence", "rolland.v2.EvidenceGrid"),
        ("grid/distance", "rolland.v2.DistanceGrid"),
        ("graph/voronoi", "rolland.v2.VoronoiGraph"),
        ("nav/trajectory", "rolland.v2.Trajectory"),
        ("sim/truth", "rolland.v2.SimTruth"),
        ("imu/head", "rolland.v2.HeadOrientation"),
        ("cmd/user", "rolland.v2.VelocityCommand"),
        ("cmd/desired", "rolland.v2.VelocityCommand"),
        ("cmd/safe", "rolland.v2.VelocityCommand"),
        ("safety/check", "rolland.v2.SafetyCheck"),
        ("supervisor/state", "rolland.v2.SupervisorState"),
        ("supervisor/stop", "rolland.v2.SupervisorStop"),
        ("map/correction", "rolland.v2.MapCorrection"),
    ] {
        let (n, s, enc) = &per_topic[t];
        assert!(*n > 50, "{t}: {n} messages");
        assert_eq!((s.as_str(), enc.as_str()), (schema, "json"), "{t}");
    }
    // … and to look at in Foxglove's own schemas, written by its SDK.
    for (t, schema) in [
        ("/view/laser/front", "foxglove.LaserScan"),
        ("/view/laser/rear", "foxglove.LaserScan"),
        ("/tf", "foxglove.FrameTransforms"),
        ("/view/grid/evidence", "foxglove.Grid"),
        ("/view/grid/distance", "foxglove.Grid"),
        ("/view/graph/voronoi", "foxglove.SceneUpdate"),
        ("/view/nav/trajectory", "foxglove.SceneUpdate"),
        ("/view/safety", "foxglove.SceneUpdate"),
        ("/view/sim/truth", "foxglove.PoseInFrame"),
    ] {
        let (n, s, enc) = &per_topic[t];
        assert!(*n > 50, "{t}: {n} messages");
        assert_eq!((s.as_str(), enc.as_str()), (schema, "protobuf"), "{t}");
    }
    // The floor plan once, at the start.
    assert_eq!(per_topic["/view/floor_plan"].0, 1);
    use foxglove::Decode;
    let scan = foxglove::messages::LaserScan::decode(views["/view/laser/front"][5].as_slice())
        .expect("a Foxglove LaserScan");
    assert!(scan.ranges.len() > 400, "{} beams", scan.ranges.len());

    let report = dir.path().join("replay.json");
    warm_table_cache();
    let out = std::process::Command::new(bin("rolland"))
        .arg("replay")
        .arg(&mcap_path)
        .arg(&dep)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{}", String::from_utf8_lossy(&out.stdout));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    assert!(f(&r["verdicts_compared"]) > 300.0, "{r:#}");
    // 90–97 % agree on a quiet machine; under load the live chain's timing differs from the
    // recording's (86 % with two process sets sharing the 2 cores, 72 % in one CI run), so
    // the bar is what a replay that reproduced nothing reaches — one verdict throughout, the
    // most frequent recorded one — plus 10 points. Exactness is the deterministic replay's.
    let recorded: Vec<f64> = (0..4).map(|i| f(&r["recorded_verdicts"][i])).collect();
    let constant = recorded.iter().cloned().fold(0.0, f64::max) / recorded.iter().sum::<f64>();
    assert!(
        f(&r["agreement"]) >= constant + 0.10,
        "replayed verdicts differ: {:.1} % agree, one constant verdict would reach {:.1} %: {r:#}",
        100.0 * f(&r["agreement"]),
        100.0 * constant
    );
    // The replay is not trivially "all clear": the column made the safety layer brake in both.
    let brake = |k: &str| f(&r[k][1]) + f(&r[k][2]);
    assert!(
        brake("recorded_verdicts") > 50.0 && brake("replayed_verdicts") > 50.0,
        "{r:#}"
    );
    assert!(f(&r["replayed"]["laser/front"]) > 200.0);

    exact_replay_reproduces_every_check(dir.path(), &mcap_path, &dep);
}

/// `rolland replay --exact`: every recorded check, run again through the step function from
/// its recorded memory and inputs, is identical, and so is every `cmd/safe`; with a safety
/// layer that ages its grid out after 1 µs (negative control) the same recording is not
/// reproduced. (Another mode is no control: a recording that never needed the assistant is
/// reproduced by the braking manoeuvre too — seen in CI.)
fn exact_replay_reproduces_every_check(
    dir: &std::path::Path,
    mcap: &std::path::Path,
    dep: &std::path::Path,
) {
    let exact = |dep: &std::path::Path, report: &str| {
        let report = dir.join(report);
        let out = std::process::Command::new(bin("rolland"))
            .args(["replay", "--exact", "--report"])
            .arg(&report)
            .arg(mcap)
            .arg(dep)
            .output()
            .unwrap();
        eprintln!("{}", String::from_utf8_lossy(&out.stdout));
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
        (
            out.status.success(),
            r,
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (ok, r, stderr) = exact(dep, "exact.json");
    assert!(ok, "{stderr}\n{r:#}");
    let n = |k: &str| f(&r[k]);
    assert!(n("replayed") > 300.0, "{r:#}");
    // A check can be replayed only if the recorder caught every input it names.
    assert!(n("missing_inputs") <= 0.02 * n("checks"), "{r:#}");
    assert_eq!(n("checks_identical"), n("replayed"), "{r:#}");
    assert_eq!(n("verdicts_agree"), n("replayed"), "{r:#}");
    assert!(n("commands_compared") >= 0.98 * n("replayed"), "{r:#}");
    assert_eq!(n("commands_identical"), n("commands_compared"), "{r:#}");
    assert!(n("memory_compared") >= 0.95 * n("replayed"), "{r:#}");
    assert_eq!(n("memory_identical"), n("memory_compared"), "{r:#}");

    let impatient = sim_deployment(
        dir,
        "impatient.toml",
        &[(
            "mode = \"assist\"",
            "mode = \"assist\"\ngrid_timeout_ms = 0.001",
        )],
    );
    let (ok, r, _) = exact(&impatient, "exact-impatient.json");
    assert!(!ok, "another grid timeout reproduced the recording: {r:#}");
    assert!(f(&r["checks_identical"]) < f(&r["replayed"]), "{r:#}");
}
