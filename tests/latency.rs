//! `rolland latency` on the real process set: a known injected delay reads as that much more
//! in its stage and in the chain after it, and nothing else.

mod common;

use common::*;

fn profile(dir: &std::path::Path, scenario: &str, tag: &str) -> serde_json::Value {
    let scen = write(dir, &format!("{tag}.toml"), scenario);
    let dep = sim_deployment(dir, "sim.toml", &[]);
    let json = dir.join(format!("{tag}.json"));
    let _serial = serial();
    warm_table_cache();
    let out = std::process::Command::new(bin("rolland"))
        .arg("latency")
        .arg(&dep)
        .arg("--scenario")
        .arg(&scen)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("scan → wheels"), "{text}");
    assert!(dir.join(format!("{tag}.svg")).exists());
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

const BASE: &str =
    "duration_s = 10.0\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6.0, 0.0]\n";

#[test]
fn a_grid_delayed_by_20_ms_reads_20_ms_more() {
    let dir = tempfile::tempdir().unwrap();
    let clean = profile(dir.path(), BASE, "clean");
    let delayed = profile(
        dir.path(),
        &format!("{BASE}[[fault]]\nt = 0.0\naction = \"delay\"\nprocess = \"mapping\"\ntopic = \"grid/evidence\"\ndelay_ms = 20.0\n"),
        "delayed",
    );
    let p50 = |p: &serde_json::Value, s: &str| f(&p["stages"][s]["p50_ms"]);
    let grid = p50(&delayed, "scan → grid/evidence") - p50(&clean, "scan → grid/evidence");
    let chain = p50(&delayed, "scan → cmd/safe") - p50(&clean, "scan → cmd/safe");
    eprintln!("delay read: grid stage +{grid:.2} ms, scan → cmd/safe +{chain:.2} ms");
    // Medians: this VM's stalls move the tails, not the middle.
    assert!((grid - 20.0).abs() < 5.0, "grid stage +{grid:.2} ms");
    assert!((chain - 20.0).abs() < 5.0, "scan → cmd/safe +{chain:.2} ms");
    // Negative control within the same runs: safety wakes on each grid it receives, so the
    // stage after the delayed one is untouched.
    let check =
        p50(&delayed, "grid/evidence → safety/check") - p50(&clean, "grid/evidence → safety/check");
    assert!(
        check.abs() < 5.0,
        "grid/evidence → safety/check moved by {check:.2} ms"
    );
    for p in ["sim", "mapping", "safety", "control"] {
        assert!(f(&clean["processes"][p]["cycles"]) > 100.0, "{p} profiled");
    }
}
