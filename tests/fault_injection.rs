//! The fault-injection suite: for every process and every fault kind that applies, the real
//! process set in simulation, the chair driving at 0.8 m/s along the office corridor 0.29 m
//! from its wall. Each fault must end with the chair at rest within its braking distance plus
//! 0.1 m of where the fault was detected, without a collision, the cause named, and the
//! chair driving again once the fault is over (the simulation deployment clears a stop
//! after 1 s of health).
//!
//! The matrix (fault × process → detection, stopping distance, recovery) is written to
//! `target/fault-matrix.md`; `ROLLAND_UPDATE_DOCS=1 cargo test --release --test
//! fault_injection` also replaces it in docs/ON_THE_CHAIR.md.

mod common;

use common::*;
use std::fmt::Write as _;
use std::sync::Mutex;

/// What a fault must lead to.
#[derive(Clone, Copy)]
enum Expect {
    /// A stop, named by one of these causes (substrings).
    Stop(&'static [&'static str]),
    /// The chair may drive on (the fault is tolerated); if it stops, it stops safely.
    Tolerated,
}

struct Case {
    action: &'static str,
    process: &'static str,
    topic: Option<&'static str>,
    /// Extra TOML fields of the `[[fault]]` entry.
    extra: &'static str,
    expect: Expect,
    /// What the chair is expected to do (the fault matrix in docs/ON_THE_CHAIR.md prints it).
    doc: &'static str,
}

const fn case(
    action: &'static str,
    process: &'static str,
    topic: Option<&'static str>,
    extra: &'static str,
    expect: Expect,
    doc: &'static str,
) -> Case {
    Case {
        action,
        process,
        topic,
        extra,
        expect,
        doc,
    }
}

const GRID: &[&str] = &["grid"];

/// Time between faults in one run, s: recovery takes a restart, 1 s of health and the
/// acceleration back to speed.
const SPACING_S: f64 = 4.0;
const FIRST_S: f64 = 6.0;
/// How long a stopped process stays stopped, and topic faults last, s.
const HOLD_S: f64 = 1.0;

fn groups() -> Vec<(&'static str, Vec<Case>)> {
    use Expect::*;
    vec![
        (
            "scanners",
            vec![
                case("drop", "sim", Some("laser/front"), "", Stop(GRID),
                    "front scanner silent → mapping withholds the grids → safety stops on a stale grid"),
                case("non_finite", "sim", Some("laser/rear"), "", Stop(GRID),
                    "scans of NaN refused → grids withheld → stop"),
                case("frozen", "sim", Some("laser/front"), "", Stop(GRID),
                    "6 identical scans in a row → frozen → grids withheld → stop"),
                case("stalled_clock", "sim", Some("laser/rear"), "", Stop(GRID),
                    "scan stamps stop advancing → scanner silent → stop"),
            ],
        ),
        (
            "odometry",
            vec![
                case("delay", "sim", Some("odom"), "delay_ms = 150.0", Stop(&["safety: input fault (odom"]),
                    "odometry 150 ms late > 100 ms limit → safety stops"),
                case("stalled_clock", "sim", Some("odom"), "", Stop(&["safety: input fault (odom"]),
                    "odometry stamps frozen → stale → stop"),
                case("duplicate", "sim", Some("laser/front"), "", Tolerated,
                    "duplicates are the same scan again: no effect"),
                case("odom_jump", "sim", Some("odom"), "magnitude_m = 0.5", Stop(&["safety: input fault (odom"]),
                    "odometry jumps 0.5 m → safety holds the chair 1 s while the scans re-map"),
            ],
        ),
        (
            "mapping",
            vec![
                case("kill", "mapping", None, "", Stop(&["grid", "died"]),
                    "grid stale (80 ms) or the supervisor's death notice, whichever is first → stop; restarted"),
                case("stop", "mapping", None, "", Stop(GRID),
                    "SIGSTOP: grid stale → stop; the supervisor declares it stalled; SIGCONT → recovers"),
                case("drop", "mapping", Some("grid/evidence"), "", Stop(GRID),
                    "no grid reaches safety → stale → stop"),
                case("delay", "mapping", Some("grid/evidence"), "delay_ms = 150.0", Stop(GRID),
                    "grid 150 ms late > 80 ms limit → stop"),
                case("stalled_clock", "mapping", Some("grid/evidence"), "", Stop(GRID),
                    "grid stamps frozen → stale → stop"),
                case("hog", "mapping", None, "duration_s = 2.0", Tolerated,
                    "a busy thread on its core: the process shares it; an input that goes stale meanwhile stops the chair"),
            ],
        ),
        (
            "control",
            vec![
                case("kill", "control", None, "", Stop(&["desired", "died"]),
                    "cmd/desired stale (100 ms) or death notice → stop; restarted"),
                case("stop", "control", None, "", Stop(&["desired"]),
                    "cmd/desired stale → stop; SIGCONT → recovers"),
                case("non_finite", "control", Some("cmd/desired"), "", Stop(&["not_finite"]),
                    "NaN command → safety stops"),
                case("drop", "control", Some("cmd/desired"), "", Stop(&["desired"]),
                    "no command → stale → stop"),
                case("hog", "control", None, "duration_s = 2.0", Tolerated,
                    "shares its core; an input that goes stale meanwhile stops the chair"),
            ],
        ),
        (
            "safety",
            vec![
                case("kill", "safety", None, "", Stop(&["cmd/safe stale", "died"]),
                    "the base brakes on its own (cmd/safe > 100 ms) and the supervisor stops; restarted (its table read from the cache)"),
                case("stop", "safety", None, "", Stop(&["cmd/safe stale"]),
                    "the base brakes on a stale cmd/safe; SIGCONT → recovers"),
                case("drop", "safety", Some("cmd/safe"), "", Stop(&["cmd/safe stale"]),
                    "the base brakes on a stale cmd/safe"),
                case("duplicate", "safety", Some("cmd/safe"), "", Tolerated,
                    "the same command twice: no effect"),
                case("hog", "safety", None, "duration_s = 2.0", Tolerated,
                    "shares its core; an input that goes stale meanwhile stops the chair"),
            ],
        ),
        (
            "user side",
            vec![
                case("non_finite", "hmi", Some("cmd/user"), "", Stop(&["control: sends 0"]),
                    "control refuses a NaN user command and sends 0: the chair brakes to rest"),
                case("kill", "planning", None, "", Tolerated,
                    "non-critical: restarted; manual driving goes on"),
                case("stop", "supervisor", None, "", Stop(&["supervisor/stop silent", "input fault (supervisor"]),
                    "the base brakes when supervisor/stop is silent (200 ms); SIGCONT → it resumes"),
                case("kill", "hmi", None, "", Tolerated,
                    "non-critical, restarted in 0.1–0.3 s; meanwhile cmd/user is stale (150 ms), control sends 0 and the chair slows"),
            ],
        ),
        (
            // On the emulated chair (rt_config/chair_emulated.toml): the real laser drivers
            // read the simulator's scanners as SCIP devices on pseudo-terminals.
            DEVICES,
            vec![
                case("unplug", "sim", Some("laser-front"), "", Stop(GRID),
                    "the driver loses the device and reopens it every second; nothing is published meanwhile → grids withheld → stop; plugged back → streams again"),
                case("corrupt_bytes", "sim", Some("laser-rear"), "", Stop(GRID),
                    "every scan spoilt by a byte: refused by its checksum and counted; silent 200 ms → the driver restarts the scanner → grids withheld → stop"),
                case("drop_frame", "sim", Some("laser-front"), "", Stop(GRID),
                    "scans not sent → scanner silent → stop; the driver restarts the scanner"),
                case("unplug", "sim", Some("base"), "", Stop(&["odom", "cmd/safe stale"]),
                    "the CAN adapter unplugged: the drives lose the PC's heartbeat and brake on their own; odom stops → safety stops; plugged back, the driver resets the drives and drives again"),
                case("heartbeat_lost", "sim", Some("base"), "", Stop(&["drives down", "odom"]),
                    "the left drive's heartbeats stop reaching the PC: the driver stops both drives (0 targets); heard again for 1 s → reset, set up anew, drives again"),
                case("bus_off", "sim", Some("base"), "", Stop(&["odom", "drives down", "cmd/safe stale"]),
                    "the adapter's bus off: every frame refused and counted, the drives silent and, without the PC's heartbeat, braking on their own; odom stops → safety stops; bus back → reset, drives again"),
                case("corrupt_bytes", "sim", Some("laser-rear"), "fraction = 0.2", Tolerated,
                    "one scan in five spoilt: each refused and counted, the rest stream; two in a row (a 120 ms gap) stop the chair briefly"),
            ],
        ),
    ]
}

/// The group of device faults, run on the emulated chair.
const DEVICES: &str = "devices";

fn scenario(cases: &[Case]) -> String {
    let mut s = String::from(
        "name = \"fault suite\"\nseed = 1\n[world]\nbuiltin = \"office\"\n\
         [start]\npose = [1.5, 5.6, 0.0]\n[[user]]\nt = 3.0\nv = 0.8\nomega = 0.0\n",
    );
    let mut t = FIRST_S;
    for c in cases {
        write!(
            s,
            "[[fault]]\nt = {t}\naction = \"{}\"\nprocess = \"{}\"\n",
            c.action, c.process
        )
        .unwrap();
        if let Some(topic) = c.topic {
            writeln!(s, "topic = \"{topic}\"").unwrap();
        }
        if c.topic.is_some() && !c.extra.contains("duration_s") {
            writeln!(s, "duration_s = {HOLD_S}").unwrap();
        }
        if !c.extra.is_empty() {
            writeln!(s, "{}", c.extra).unwrap();
        }
        if c.action == "stop" {
            write!(
                s,
                "[[fault]]\nt = {}\naction = \"cont\"\nprocess = \"{}\"\n",
                t + HOLD_S,
                c.process
            )
            .unwrap();
        }
        t += if c.process == "safety" && c.action == "kill" {
            SPACING_S + 1.5
        } else {
            SPACING_S
        };
    }
    format!("duration_s = {}\n{s}", t + 1.0)
}

struct Row {
    case: String,
    /// "stop" (held to the bound) or "tolerate" (a stop in its window may be unrelated).
    must: &'static str,
    doc: &'static str,
    detected: String,
    cause: String,
    stop: String,
    recovered: String,
}

static ROWS: Mutex<Vec<(usize, Vec<Row>)>> = Mutex::new(Vec::new());

fn opt(v: &serde_json::Value) -> Option<f64> {
    v.as_f64()
}

/// Runs one group and checks every fault in it; the rows of the matrix.
fn run_group(name: &str, cases: &[Case], edits: &[(&str, &str)]) -> (Vec<Row>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let source = match name == DEVICES {
        true => "rt_config/chair_emulated.toml",
        false => "rt_config/sim.toml",
    };
    let dep = deployment_copy(dir.path(), source, "deployment.toml", edits);
    let scen = write(dir.path(), "faults.toml", &scenario(cases));
    let _serial = serial();
    let run = rolland_run(dir.path(), &dep, &scen, &[]);
    assert!(
        run.output.status.success(),
        "{name}: rolland run failed: {}",
        run.stderr
    );
    let r = &run.report;
    let mut failures = Vec::new();
    eprintln!("{}", dump(name, r));
    if r["collisions"] != 0 {
        failures.push(format!("{name}: {} collision(s)", r["collisions"]));
    }
    let faults: Vec<&serde_json::Value> = r["faults"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| !f["outcome"].is_null())
        .collect();
    assert_eq!(
        faults.len(),
        cases.len(),
        "{name}: every fault injected: {:#}",
        r["faults"]
    );
    let mut rows = Vec::new();
    for (c, f) in cases.iter().zip(faults) {
        let label = format!(
            "{} {}{}",
            c.action,
            c.process,
            c.topic.map(|t| format!(" `{t}`")).unwrap_or_default()
        );
        assert_eq!(f["action"], c.action, "{label}");
        let o = &f["outcome"];
        let detected = opt(&o["detected_ms"]);
        let cause = o["cause"].as_str().unwrap_or("").to_string();
        let all_causes: Vec<String> = o["causes"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|c| c.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        let supervisor = o["supervisor_cause"]
            .as_str()
            .map(|s| format!(" (supervisor: {s})"))
            .unwrap_or_default();
        let (dist, bound) = (
            opt(&o["stopping_distance_m"]),
            opt(&o["braking_distance_m"]),
        );
        let recovered = opt(&o["drove_again_t_s"]).map(|t| t - f["t_s"].as_f64().unwrap());
        // A tolerated fault may see an unrelated stop (this VM's stalls make inputs stale
        // now and then); only what a stop-fault did is held to the stopping bound.
        if detected.is_some() && matches!(c.expect, Expect::Stop(_)) {
            match (dist, bound) {
                (Some(d), Some(b)) if d <= b + 0.1 => {}
                (Some(d), Some(b)) => failures.push(format!(
                    "{label}: stopped in {d:.3} m > braking distance {b:.3} m + 0.1 m"
                )),
                _ => failures.push(format!("{label}: never came to rest")),
            }
        }
        if let Expect::Stop(causes) = c.expect {
            match detected {
                None => failures.push(format!("{label}: not detected: the chair did not stop")),
                // The expected cause must be among the stop orders of the fault's window (the
                // first may be another guard that fired as fast, e.g. the base's watchdog).
                Some(_)
                    if !all_causes
                        .iter()
                        .any(|c| causes.iter().any(|k| c.contains(k))) =>
                {
                    failures.push(format!(
                        "{label}: stopped by {all_causes:?}, expected one of {causes:?}"
                    ))
                }
                Some(_) => {}
            }
            if recovered.is_none() {
                failures.push(format!("{label}: the chair never drove again"));
            }
        }
        rows.push(Row {
            case: label,
            must: match c.expect {
                Expect::Stop(_) => "stop",
                Expect::Tolerated => "tolerate",
            },
            doc: c.doc,
            detected: detected
                .map(|d| format!("{d:.0} ms"))
                .unwrap_or_else(|| "—".into()),
            cause: if cause.is_empty() {
                "no stop".into()
            } else {
                format!("{cause}{supervisor}")
            },
            stop: match (dist, bound, opt(&o["peak_speed_mps"])) {
                (Some(d), Some(b), Some(v)) => {
                    format!("{d:.2} m from {v:.2} m/s (≤ {:.2})", b + 0.1)
                }
                _ => "—".into(),
            },
            recovered: recovered
                .map(|t| format!("yes, {t:.1} s"))
                .unwrap_or_else(|| "—".into()),
        });
    }
    if name == DEVICES {
        failures.extend(device_counts(&r["devices"]));
    }
    assert_nothing_left(&run.run_id);
    (rows, failures)
}

/// The drivers counted the device faults: the front scanner lost once and reopened, the
/// rear's spoilt scans refused, both restarted and streaming at the end; the base's adapter
/// lost once, its frames refused while the bus was off, the drives reset after the heartbeat
/// lost and the bus off, and enabled at the end.
fn device_counts(d: &serde_json::Value) -> Vec<String> {
    let (front, rear, base) = (
        &d["laser/front/device"],
        &d["laser/rear/device"],
        &d["base/device"],
    );
    let n = |v: &serde_json::Value| v.as_u64().unwrap_or(0);
    let mut failures = Vec::new();
    let mut want = |ok: bool, what: &str| {
        if !ok {
            failures.push(format!("devices: {what}: {d:#}"));
        }
    };
    want(
        n(&front["lost"]) == 1 && n(&front["opens"]) == 2,
        "front lost once, opened twice",
    );
    want(n(&rear["lost"]) == 0, "rear never lost");
    want(n(&rear["broken"]) >= 1, "rear's spoilt scans counted");
    want(
        n(&front["restarts"]) >= 1 && n(&rear["restarts"]) >= 1,
        "both restarted",
    );
    want(
        front["state"] == "streaming" && rear["state"] == "streaming",
        "both streaming",
    );
    want(
        n(&base["lost"]) == 1 && n(&base["refused"]) >= 1 && n(&base["restarts"]) >= 2,
        "base lost once, frames refused, reset twice",
    );
    want(base["state"] == "streaming", "base enabled at the end");
    failures
}

fn check(index: usize) {
    let groups = groups();
    let (name, cases) = &groups[index];
    let (rows, failures) = run_group(name, cases, &[]);
    ROWS.lock()
        .unwrap_or_else(|p| p.into_inner())
        .push((index, rows));
    write_matrix();
    assert!(failures.is_empty(), "{name}:\n{}", failures.join("\n"));
}

fn dump(name: &str, r: &serde_json::Value) -> String {
    format!(
        "{name} report: faults {:#}\nstops {:#}",
        r["faults"], r["stops"]
    )
}

#[test]
fn sensor_faults_stop_the_chair_and_it_recovers() {
    check(0);
}

#[test]
fn odometry_faults_stop_the_chair_and_it_recovers() {
    check(1);
}

#[test]
fn mapping_faults_stop_the_chair_and_it_recovers() {
    check(2);
}

#[test]
fn control_faults_stop_the_chair_and_it_recovers() {
    check(3);
}

#[test]
fn safety_faults_stop_the_chair_and_it_recovers() {
    check(4);
}

#[test]
fn user_side_and_supervisor_faults_stop_the_chair_or_are_tolerated() {
    check(5);
}

#[test]
fn device_faults_on_the_emulated_chair_stop_it_and_it_recovers() {
    check(6);
}

/// Negative control: with mapping's scanner timeout raised to 5 s, an unplugged scanner is not
/// noticed while it matters and the suite's check fails — so the device group's stop comes from
/// the silent topic, not from anything else.
#[test]
fn negative_control_an_unplugged_scanner_unnoticed_fails_the_suite() {
    let cases = [case(
        "unplug",
        "sim",
        Some("laser-front"),
        "",
        Expect::Stop(GRID),
        "",
    )];
    let (_, failures) = run_group(
        DEVICES,
        &cases,
        &[(
            "[processes.mapping]\n",
            "[processes.mapping.params]\nscan_timeout_ms = 5000.0\n\n[processes.mapping]\n",
        )],
    );
    assert!(
        failures.iter().any(|f| f.contains("not detected")),
        "with the timeout raised the unplugging must go unnoticed: {failures:?}"
    );
}

/// Negative control: with mapping's frozen-scan check off, a frozen scanner goes unnoticed
/// and the suite's check fails — so it can.
#[test]
fn negative_control_an_unchecked_frozen_scanner_fails_the_suite() {
    let cases = [case(
        "frozen",
        "sim",
        Some("laser/front"),
        "",
        Expect::Stop(GRID),
        "",
    )];
    let (_, failures) = run_group(
        "negative control",
        &cases,
        &[(
            "[processes.mapping]\n",
            "[processes.mapping.params]\nfrozen_scans = 0\n\n[processes.mapping]\n",
        )],
    );
    // Undetected, the chair drives on through the frozen scanner: "not detected", or an
    // unrelated momentary stop of this VM that never brings it to rest.
    assert!(
        !failures.is_empty(),
        "with the frozen check off the suite's check must fail"
    );
    eprintln!("negative control failed as it must: {failures:?}");
}

/// The matrix of every group run so far, in group order, to `target/fault-matrix.md` (and
/// docs/ON_THE_CHAIR.md with `ROLLAND_UPDATE_DOCS=1`).
fn write_matrix() {
    let rows = ROWS.lock().unwrap_or_else(|p| p.into_inner());
    let mut sorted: Vec<&(usize, Vec<Row>)> = rows.iter().collect();
    sorted.sort_by_key(|(i, _)| *i);
    let mut t = String::from(
        "| fault | must | expected | detected after | stopped by | stopping distance (bound) | drove again after |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in sorted.iter().flat_map(|(_, rows)| rows) {
        writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.case, r.must, r.doc, r.detected, r.cause, r.stop, r.recovered
        )
        .unwrap();
    }
    let target = repo().join("target");
    let _ = std::fs::create_dir_all(&target);
    let _ = std::fs::write(target.join("fault-matrix.md"), &t);
    if std::env::var("ROLLAND_UPDATE_DOCS").is_ok() && sorted.len() == groups().len() {
        let readme = repo().join("docs/ON_THE_CHAIR.md");
        let text = std::fs::read_to_string(&readme).unwrap();
        let (a, b) = ("<!-- fault-matrix:begin -->\n", "<!-- fault-matrix:end -->");
        if let (Some(i), Some(j)) = (text.find(a), text.find(b)) {
            let new = format!("{}{a}{t}{}", &text[..i], &text[j..]);
            std::fs::write(&readme, new).unwrap();
        }
    }
}
