//! Start-up that never loses the race: the whole real process set of the test build starts
//! with a busy loop on every core and a cold table cache (safety builds its virtual-sensor
//! table from scratch, slowly) against a start-up timeout shorter than that build, and no
//! process is killed; the chair then drives. The negative control — the same slow set-up
//! without "starting" heartbeats is killed — is in `supervisor_fixtures.rs`, where a fixture
//! can keep silent on purpose.

mod common;
use common::*;
use std::sync::atomic::{AtomicBool, Ordering};

#[test]
fn the_full_set_starts_on_a_busy_machine_with_a_cold_cache_and_no_process_is_killed() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // 1 s of silence kills; building the table on two busy cores takes several.
    let dep = sim_deployment(
        dir.path(),
        "startup.toml",
        &[("startup_timeout_s = 5.0", "startup_timeout_s = 1.0")],
    );
    let scen = write(
        dir.path(),
        "drive.toml",
        "duration_s = 16.0\nseed = 3\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6.0, 0.0]\n\
         [[user]]\nt = 0.0\nv = 0.5\nomega = 0.0\n",
    );
    let stop = AtomicBool::new(false);
    let run = std::thread::scope(|s| {
        for _ in 0..std::thread::available_parallelism().map_or(2, |n| n.get()) {
            s.spawn(|| {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            });
        }
        let run = rolland_run_env(
            dir.path(),
            &dep,
            &scen,
            &[],
            &[("ROLLAND_CACHE_DIR", cache.path())],
        );
        stop.store(true, Ordering::Relaxed);
        run
    });
    eprintln!("{}", run.stderr);
    assert!(run.output.status.success(), "{}", run.stderr);
    assert!(
        !run.stderr.contains("killing"),
        "a process was killed at start-up"
    );
    assert!(run.stderr.contains("safety: starting (setting up)"));
    assert!(run.stderr.contains("virtual sensors built, kept in"));
    let r = &run.report;
    for (name, p) in r["processes"].as_object().unwrap() {
        assert_eq!(p["restarts"], 0, "{name} restarted");
        assert_eq!(p["state"], "up", "{name}");
    }
    assert!(
        f(&r["distance_m"]) > 1.0,
        "the chair drove: {}",
        r["distance_m"]
    );
    // The table is cached now: the next start reads it.
    assert_eq!(std::fs::read_dir(cache.path()).unwrap().count(), 1);
    assert_nothing_left(&run.run_id);
}
