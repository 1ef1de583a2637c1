//! The supervisor against misbehaving fixture processes (crash, hang, slow), end to end:
//! the real `rolland-supervisor` binary, observed over iceoryx2.

mod common;
use common::*;
use rolland_messages::*;
use rolland_runtime::ipc::{cleanup_run, RunIdentity};
use rolland_runtime::Ipc;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SUPERVISOR: &str = "[supervisor]\nperiod_ms = 10\nstall_min_ms = 300\nstall_kill_s = 1.0\n\
                          restart_backoff_ms = 50\nrestart_limit = 3\noverrun_limit = 5\n\
                          startup_timeout_s = 1.5\n";

fn fixture(name: &str, critical: bool, args: &str, deadline_ms: u32) -> String {
    format!(
        "[processes.{name}]\nbinary = \"rolland-fixture\"\nargs = [{args}]\ncritical = {critical}\n\
         period_ms = 20\ndeadline_ms = {deadline_ms}\n"
    )
}

/// Runs the supervisor on `processes` for `secs`; returns every supervisor state seen.
fn supervise(processes: &str, secs: f64) -> (Vec<SupervisorState>, String, RunIdentity) {
    let dir = tempfile::tempdir().unwrap();
    let dep = write(
        dir.path(),
        "fixtures.toml",
        &format!(
            "[deployment]\nname = \"fixtures\"\nchair = \"{}\"\nauto_clear_s = 0.3\n{SUPERVISOR}{}{processes}",
            repo().join("rt_config/chair.toml").display(),
            fixture("steady", true, "\"--mode\", \"steady\"", 10)
        ),
    );
    let id = run_id("sv");
    let run = RunIdentity::named(&id);
    let ipc = Ipc::open(&run, "observer").unwrap();
    let mut state = ipc.subscriber(topics::SUPERVISOR_STATE).unwrap();
    let mut cmd = Command::new(bin("rolland-supervisor"));
    cmd.arg(&dep).stderr(Stdio::piped());
    run.export(&mut cmd);
    let child = cmd.spawn().unwrap();
    let mut seen = Vec::new();
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        state.drain(|s| seen.push(*s)).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    drop(state);
    drop(ipc);
    cleanup_run(&run).unwrap();
    (seen, String::from_utf8_lossy(&out.stderr).into_owned(), run)
}

fn health<'a>(s: &'a SupervisorState, name: &str) -> &'a ProcessHealth {
    s.processes
        .iter()
        .take(s.count as usize)
        .find(|h| h.name.as_str() == name)
        .unwrap()
}

#[test]
fn a_crashing_non_critical_process_is_restarted_with_backoff_up_to_its_limit_without_a_stop() {
    let _g = serial();
    let (seen, log, run) = supervise(
        &fixture(
            "crasher",
            false,
            "\"--mode\", \"crash\", \"--after\", \"5\"",
            10,
        ),
        4.0,
    );
    let last = seen.last().unwrap();
    let c = health(last, "crasher");
    eprintln!("{log}");
    assert_eq!(c.restarts, 3, "restart limit");
    assert_eq!(c.state, PROC_FAILED);
    assert_eq!(last.stop.stop, 0, "a non-critical crash is no stop");
    assert_eq!(health(last, "steady").state, PROC_UP);
    assert_eq!(health(last, "steady").restarts, 0);
    assert!(log.contains("restart limit (3) reached"));
    assert_nothing_left(run.id());
}

#[test]
fn a_hanging_critical_process_is_a_stall_latches_a_stop_and_is_killed_and_restarted() {
    let _g = serial();
    let (seen, log, run) = supervise(
        &fixture(
            "hanger",
            true,
            "\"--mode\", \"hang\", \"--after\", \"60\"",
            10,
        ),
        5.0,
    );
    eprintln!("{log}");
    let stalled = seen
        .iter()
        .find(|s| s.stop.cause == CAUSE_STALLED)
        .expect("a stall stop");
    assert_eq!(stalled.stop.process.as_str(), "hanger");
    assert!(seen
        .iter()
        .any(|s| health(s, "hanger").state == PROC_STALLED));
    let last = seen.last().unwrap();
    assert!(
        health(last, "hanger").restarts >= 1,
        "killed after stall_kill_s and restarted"
    );
    assert!(log.contains("stalled too long: killing"));
    // Negative control: before the hang, the same process was up with no stop.
    assert!(seen
        .iter()
        .any(|s| s.stop.stop == 0 && health(s, "hanger").state == PROC_UP));
    assert_nothing_left(run.id());
}

#[test]
fn a_critical_process_overrunning_its_deadline_repeatedly_stops_the_chair() {
    let _g = serial();
    let (seen, log, run) = supervise(
        &fixture(
            "slow",
            true,
            "\"--mode\", \"slow\", \"--sleep-ms\", \"12\"",
            5,
        ),
        2.5,
    );
    eprintln!("{log}");
    let over = seen
        .iter()
        .find(|s| s.stop.cause == CAUSE_OVERRUN)
        .expect("an overrun stop");
    assert_eq!(over.stop.process.as_str(), "slow");
    assert!(health(seen.last().unwrap(), "slow").overruns >= 5);
    assert_nothing_left(run.id());
}

#[test]
fn a_process_that_says_it_is_starting_is_left_to_finish_and_a_silent_one_is_killed() {
    let _g = serial();
    for silent in [false, true] {
        // A 4 s set-up against a 1.5 s start-up timeout, as safety building its table on a
        // busy machine.
        let args = format!(
            "\"--mode\", \"steady\", \"--setup-ms\", \"4000\"{}",
            if silent { ", \"--silent-setup\"" } else { "" }
        );
        let (seen, log, run) = supervise(&fixture("builder", true, &args, 10), 6.0);
        eprintln!("{log}");
        let last = seen.last().unwrap();
        if silent {
            // Negative control: the same set-up without a word is taken for a hang.
            assert!(
                log.contains("builder: silent after start: killing"),
                "{log}"
            );
            assert!(health(last, "builder").restarts >= 1);
        } else {
            assert!(!log.contains("killing"), "{log}");
            assert!(log.contains("builder: starting (setting up)"));
            assert_eq!(health(last, "builder").restarts, 0);
            assert_eq!(health(last, "builder").state, PROC_UP);
            assert!(
                seen.iter()
                    .any(|s| health(s, "builder").state == PROC_STARTING && s.stop.stop != 0),
                "stopped while it sets up"
            );
        }
        assert_nothing_left(run.id());
    }
}
