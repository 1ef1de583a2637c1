//! Helpers for the integration tests: real binaries, real iceoryx2, temporary files.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A binary of this package (all of them sit beside `rolland`).
pub fn bin(name: &str) -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_rolland"))
        .parent()
        .unwrap()
        .join(name)
}

/// Real-time runs share two cores: one at a time per test binary keeps timing honest.
pub fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// A run id no other test uses.
pub fn run_id(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "t{}{}x{}",
        tag,
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    )
}

/// The default deployment, with the chair file made absolute and `edits` applied
/// (plain text replacements; each must match).
pub fn sim_deployment(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    deployment_copy(dir, "rt_config/sim.toml", name, edits)
}

/// As [`sim_deployment`], of the project's deployment `source`.
pub fn deployment_copy(dir: &Path, source: &str, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(repo().join(source)).unwrap();
    text = text.replace(
        "chair = \"chair.toml\"",
        &format!(
            "chair = \"{}\"",
            repo().join("rt_config/chair.toml").display()
        ),
    );
    for (from, to) in edits {
        assert!(
            text.contains(from),
            "deployment edit `{from}` matches nothing"
        );
        text = text.replace(from, to);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `rolland ARGS… --report REPORT`, which must succeed; the report it wrote.
pub fn rolland_report(args: &[&std::ffi::OsStr], report: &Path) -> serde_json::Value {
    let out = Command::new(bin("rolland"))
        .args(args)
        .arg("--report")
        .arg(report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rolland {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap()
}

pub struct Run {
    pub output: Output,
    pub report: serde_json::Value,
    pub stderr: String,
    pub run_id: String,
}

/// `rolland run` with a unique run id; the report is parsed.
pub fn rolland_run(dir: &Path, deployment: &Path, scenario: &Path, extra: &[&str]) -> Run {
    warm_table_cache();
    rolland_run_env(dir, deployment, scenario, extra, &[])
}

/// `rolland run` with `id` started in the background (its report in `dir`, stderr dropped):
/// for tests that talk to a running set (`goto`, `annotate`, a carer's request).
#[allow(dead_code)]
pub fn spawn_run(dir: &Path, deployment: &Path, scenario: &Path, id: &str) -> std::process::Child {
    Command::new(bin("rolland"))
        .args(["run", "--quiet", "--run-id", id, "--report"])
        .arg(dir.join("r.json"))
        .arg(deployment)
        .arg("--scenario")
        .arg(scenario)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("rolland run starts")
}

/// The default safety parameters' virtual-sensor table in the cache before a run, so the
/// scripted timings of the suites (the chair drives from t = 3.5 s, faults follow) do not
/// depend on the first, cold build of a fresh machine. `tests/startup.rs` starts cold on a
/// cache of its own.
#[allow(dead_code)]
pub fn warm_table_cache() {
    static WARM: std::sync::Once = std::sync::Once::new();
    WARM.call_once(|| {
        let chair = rolland_chair::ChairConfig::rolland3();
        let p = rolland_safety::SafetyParams::default();
        let dir = rolland_runtime::cache::default_dir();
        let made = rolland_runtime::cache::cached(dir.as_deref(), &p.table_file(&chair), |b| {
            p.make_table(&chair, b.as_deref())
        });
        if let Err(e) = made {
            eprintln!("table cache not warmed: {e}");
        }
    });
}

/// As [`rolland_run`], with environment variables set for the run.
pub fn rolland_run_env(
    dir: &Path,
    deployment: &Path,
    scenario: &Path,
    extra: &[&str],
    envs: &[(&str, &Path)],
) -> Run {
    let id = run_id("r");
    let report = dir.join(format!("{id}.json"));
    let output = Command::new(bin("rolland"))
        .arg("run")
        .arg(deployment)
        .arg("--scenario")
        .arg(scenario)
        .arg("--report")
        .arg(&report)
        .arg("--run-id")
        .arg(&id)
        .arg("--quiet")
        .args(extra)
        .envs(envs.iter().map(|(k, v)| (k, v)))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let report = std::fs::read_to_string(&report)
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(serde_json::Value::Null);
    Run {
        output,
        report,
        stderr,
        run_id: id,
    }
}

/// Nothing of run `id` is left: no process, no shared memory, no iceoryx2 root.
pub fn assert_nothing_left(id: &str) {
    let run = rolland_runtime::ipc::RunIdentity::named(id);
    let shm = rolland_runtime::ipc::leftover_shm_files(&run);
    assert!(shm.is_empty(), "stale shared memory of run {id}: {shm:?}");
    assert!(
        !run.root.exists(),
        "iceoryx2 root of run {id} left behind: {}",
        run.root.display()
    );
    let pids = processes_of_run(id);
    assert!(
        pids.is_empty(),
        "processes of run {id} still running: {pids:?}"
    );
}

/// Pids of running processes whose environment names this run.
pub fn processes_of_run(id: &str) -> Vec<u32> {
    let prefix = rolland_runtime::ipc::RunIdentity::named(id).prefix;
    let mut pids = Vec::new();
    if let Ok(dir) = std::fs::read_dir("/proc") {
        for e in dir.flatten() {
            let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            if let Ok(env) = std::fs::read(e.path().join("environ")) {
                let needle = format!("ROLLAND_IPC_PREFIX={prefix}");
                if env.split(|&b| b == 0).any(|kv| kv == needle.as_bytes()) {
                    pids.push(pid);
                }
            }
        }
    }
    pids
}

pub fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// `scenario` run in lockstep on the default deployment (rt_config/sim.toml): its report.
pub fn lockstep_report(
    scenario: &rolland_world::scenario::Scenario,
) -> rolland_run::report::Report {
    let deployment = rolland_runtime::Deployment::load(&repo().join("rt_config/sim.toml")).unwrap();
    let chair = rolland_chair::load_chair_file(&deployment.chair_path).unwrap();
    let world = scenario
        .load_world(&rolland_world::Footprint::new(
            &chair.geometry.footprint,
            0.0125,
        ))
        .unwrap();
    rolland_run::lockstep::run_lockstep(&deployment, &chair, scenario, &world)
        .unwrap()
        .0
}
