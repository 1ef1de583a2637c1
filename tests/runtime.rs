//! The runtime in a real process (the fixture binary), observed over iceoryx2: overruns are
//! counted, a refused real-time request is reported and not fatal, SIGTERM ends it cleanly.

mod common;
use common::*;
use rolland_messages::{Heartbeat, PHASE_STARTING, RT_POLICY};
use rolland_runtime::ipc::{cleanup_run, RunIdentity};
use rolland_runtime::Ipc;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn deployment(dir: &std::path::Path, policy: &str) -> std::path::PathBuf {
    let strict = policy == "fifo-strict";
    let policy = match policy {
        "fifo" | "fifo-strict" => "policy = \"fifo\"\npriority = 50\n",
        _ => "",
    };
    write(
        dir,
        "fixture.toml",
        &format!(
            "[deployment]\nname = \"fixture\"\nstrict = {strict}\nchair = \"{}\"\n[supervisor]\nperiod_ms = 10\n\
             [processes.fix]\nbinary = \"rolland-fixture\"\ncritical = true\nperiod_ms = 20\ndeadline_ms = 5\n{policy}",
            repo().join("rt_config/chair.toml").display()
        ),
    )
}

struct Observed {
    heartbeats: Vec<Heartbeat>,
    stderr: String,
    exit_code: Option<i32>,
}

/// Runs the fixture for `secs` (optionally wrapped, e.g. in `setpriv`), then SIGTERM.
fn observe(mode: &str, policy: &str, wrapper: &[&str], secs: f64) -> Observed {
    let dir = tempfile::tempdir().unwrap();
    let dep = deployment(dir.path(), policy);
    let id = run_id("rt");
    let run = RunIdentity::named(&id);
    let ipc = Ipc::open(&run, "observer").unwrap();
    let mut hb = ipc.subscriber_named::<Heartbeat>("fix/heartbeat").unwrap();
    let fixture = bin("rolland-fixture");
    let mut cmd = if wrapper.is_empty() {
        Command::new(&fixture)
    } else {
        let mut c = Command::new(wrapper[0]);
        c.args(&wrapper[1..]).arg(&fixture);
        c
    };
    cmd.args(["--mode", mode, "--sleep-ms", "12"])
        .env("ROLLAND_DEPLOYMENT", &dep)
        .env("ROLLAND_PROCESS", "fix")
        .stderr(Stdio::piped());
    run.export(&mut cmd);
    let child = cmd.spawn().unwrap();
    let mut heartbeats = Vec::new();
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        hb.drain(|h| heartbeats.push(*h)).unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    drop(hb);
    drop(ipc);
    cleanup_run(&run).unwrap();
    Observed {
        heartbeats,
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        exit_code: out.status.code(),
    }
}

#[test]
fn a_slow_step_is_counted_as_an_overrun_and_a_steady_one_is_not() {
    let _g = serial();
    let slow = observe("slow", "other", &[], 1.5);
    let last = slow
        .heartbeats
        .last()
        .expect("heartbeats from the slow fixture");
    eprintln!(
        "slow: {} cycles, {} overruns, exec max {} µs",
        last.cycles,
        last.overruns,
        last.exec_max_ns / 1000
    );
    assert!(last.cycles >= 20);
    // Every cycle sleeps 12 ms against a 5 ms deadline.
    assert!(
        last.overruns + 2 >= last.cycles,
        "{} overruns of {} cycles",
        last.overruns,
        last.cycles
    );
    assert!(last.consecutive_overruns >= 5);
    assert!(last.exec_ns >= 12_000_000);
    assert_eq!(
        slow.exit_code,
        Some(0),
        "SIGTERM ends the process cleanly: {}",
        slow.stderr
    );

    // Negative control: the same process without the sleep.
    let steady = observe("steady", "other", &[], 1.5);
    let last = steady
        .heartbeats
        .last()
        .expect("heartbeats from the steady fixture");
    eprintln!("steady: {} cycles, {} overruns", last.cycles, last.overruns);
    assert!(last.cycles >= 20);
    assert!(
        last.overruns * 4 < last.cycles,
        "a steady step rarely overruns: {} of {}",
        last.overruns,
        last.cycles
    );
    assert_eq!(steady.exit_code, Some(0));
}

/// Takes the right to real-time scheduling away (root has it otherwise): no CAP_SYS_NICE
/// after exec; RLIMIT_RTPRIO is 0.
fn without_rt_privilege() -> Vec<&'static str> {
    if unsafe { libc::geteuid() } != 0 {
        return vec![];
    }
    assert!(
        Command::new("setpriv").arg("--version").output().is_ok(),
        "setpriv (util-linux) is needed to drop CAP_SYS_NICE for this test"
    );
    vec![
        "setpriv",
        "--bounding-set=-sys_nice",
        "--inh-caps=-sys_nice",
        "--",
    ]
}

#[test]
fn a_refused_fifo_request_in_a_strict_deployment_is_fatal() {
    let _g = serial();
    let o = observe("steady", "fifo-strict", &without_rt_privilege(), 1.0);
    assert_ne!(
        o.exit_code,
        Some(0),
        "strict: the refusal ends the process: {}",
        o.stderr
    );
    assert!(o.stderr.contains("strict"), "{}", o.stderr);
    // The set-up may say "starting"; no heartbeat may come from a cycle.
    assert!(
        o.heartbeats.iter().all(|h| h.phase == PHASE_STARTING),
        "no cycle runs: {:?}",
        o.heartbeats.iter().map(|h| h.phase).collect::<Vec<_>>()
    );
}

#[test]
fn a_refused_fifo_request_is_reported_once_and_not_fatal() {
    let _g = serial();
    let wrapper = without_rt_privilege();
    let o = observe("steady", "fifo", &wrapper, 1.0);
    let refusals = o.stderr.matches("real-time setting refused").count();
    eprintln!("stderr: {}", o.stderr.trim());
    assert_eq!(refusals, 1, "reported once: {}", o.stderr);
    assert!(o.stderr.contains("SCHED_FIFO"));
    let last = o.heartbeats.last().expect("the process runs on");
    assert!(last.cycles >= 20);
    assert_ne!(
        last.rt_refused & RT_POLICY,
        0,
        "the refusal is in the heartbeat"
    );
    assert_eq!(o.exit_code, Some(0));

    // Negative control: SCHED_OTHER asks for nothing and nothing is refused.
    let o = observe("steady", "other", &wrapper, 0.5);
    assert!(!o.stderr.contains("refused"), "{}", o.stderr);
    assert_eq!(o.heartbeats.last().map(|h| h.rt_refused), Some(0));
}
