//! Naming places on the spot (issue 15 item 7, thesis A.1 §8) on the real process set over
//! iceoryx2: `rolland annotate NAME` names the chair's place in the scenario's annotation
//! file, the name works at once in `rolland goto`, and a restarted hmi still knows it — from
//! the file (negative control: a name taken out of the file before the restart is unknown
//! after it).

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

fn rolland(args: &[&str]) -> (bool, String) {
    let out = Command::new(common::bin("rolland"))
        .args(args)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

/// Names the place, asking again while the chair is not yet localised (a busy machine may
/// take a while).
fn name_once_localised(name: &str, id: &str) -> (bool, String) {
    let start = Instant::now();
    loop {
        let (ok, text) = rolland(&["annotate", name, "--run-id", id]);
        let waiting = text.contains("does not know where it is");
        if !waiting || start.elapsed() > Duration::from_secs(25) {
            return (ok, text);
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

#[test]
fn a_place_named_on_the_spot_is_saved_works_at_once_and_survives_a_restart() {
    let _g = common::serial();
    common::warm_table_cache();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("office.annotations.yaml");
    let original = std::fs::read_to_string("scenarios/maps/office.annotations.yaml").unwrap();
    std::fs::write(&file, &original).unwrap();
    let dep = common::sim_deployment(dir.path(), "sim.toml", &[]);
    let scenario = common::write(
        dir.path(),
        "still.toml",
        "name = \"annotate\"\nduration_s = 60\n[world]\nbuiltin = \"office\"\n\
         annotations = \"office.annotations.yaml\"\n[start]\npose = [1.5, 6.0, 0.0]\n",
    );
    let id = common::run_id("annotate");
    let mut run = common::spawn_run(dir.path(), &dep, &scenario, &id);
    std::thread::sleep(Duration::from_secs(4));
    let named = name_once_localised("my spot", &id);
    let other = rolland(&["annotate", "fleeting", "--run-id", &id]);
    let twice = rolland(&["annotate", "kitchen", "--run-id", &id]);
    let at_once = rolland(&["goto", "my spot", "--run-id", &id]);
    std::thread::sleep(Duration::from_millis(500));
    let saved = std::fs::read_to_string(&file).unwrap();
    // Negative control: "fleeting" taken out of the file again before the hmi restarts.
    let kept: Vec<&str> = saved.lines().filter(|l| !l.contains("fleeting")).collect();
    std::fs::write(&file, kept.join("\n") + "\n").unwrap();
    let dep_arg = dep.display().to_string();
    let killed = rolland(&[
        "fault",
        "kill",
        "--process",
        "hmi",
        "--run-id",
        &id,
        "--deployment",
        &dep_arg,
    ]);
    std::thread::sleep(Duration::from_secs(3));
    let after = rolland(&["goto", "my spot", "--run-id", &id]);
    let gone = rolland(&["goto", "fleeting", "--run-id", &id]);
    let _ = Command::new("kill")
        .args(["-INT", &run.id().to_string()])
        .status();
    let _ = run.wait();
    assert!(named.0 && named.1.contains("named at (1."), "{named:?}");
    assert!(other.0, "{other:?}");
    assert!(!twice.0 && twice.1.contains("named twice"), "{twice:?}");
    assert!(at_once.0, "the name works at once: {at_once:?}");
    assert!(
        saved.contains("\"my spot\"") && saved.contains("# The built-in office"),
        "{saved}"
    );
    assert!(
        saved.starts_with(&original[..original.len() - 1]),
        "{saved}"
    );
    assert!(killed.0, "{killed:?}");
    assert!(after.0, "a restarted hmi knows the saved name: {after:?}");
    assert!(
        !gone.0 && gone.1.contains("no place named `fleeting`"),
        "{gone:?}"
    );
}
