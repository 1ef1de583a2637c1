//! The three configuration parsers — deployment, chair, scenario — on generated inputs: the
//! project's own files with numbers replaced by extreme values, lines dropped, doubled or cut,
//! and bytes changed. None may panic; whatever they accept must be within the documented
//! ranges (a period that would divide by zero later is refused here).
//!
//! `ROLLAND_FUZZ_INPUTS` inputs (default 200 000; `ROLLAND_FUZZ_INPUTS=1000000` is the full run).

use rand::{Rng, SeedableRng};
use rolland_chair::ChairConfig;
use rolland_runtime::Deployment;
use rolland_world::scenario::Scenario;
use std::path::Path;

mod common;

const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "0.0",
    "1e-7",
    "-1",
    "-1e-300",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "9223372036854775807",
    "0.5",
    "1e9",
    "3",
    "-3.0",
    "\"x\"",
    "[]",
    "true",
];

/// One generated variant of `text`.
fn mutate(text: &str, rng: &mut impl Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for _ in 0..rng.gen_range(1..=3) {
        let i = rng.gen_range(0..lines.len());
        match rng.gen_range(0..6) {
            0 | 1 => lines[i] = replace_a_number(&lines[i], rng),
            2 => {
                lines.remove(i);
            }
            3 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            4 => {
                let l = &mut lines[i];
                let cut = rng.gen_range(0..=l.len());
                if l.is_char_boundary(cut) {
                    l.truncate(cut);
                }
            }
            _ => {
                let mut bytes = lines[i].clone().into_bytes();
                if !bytes.is_empty() {
                    let j = rng.gen_range(0..bytes.len());
                    bytes[j] = rng.gen_range(32..127);
                }
                lines[i] = String::from_utf8_lossy(&bytes).into_owned();
            }
        }
        if lines.is_empty() {
            break;
        }
    }
    lines.join("\n")
}

/// The line with one of its numbers replaced by an extreme value.
fn replace_a_number(line: &str, rng: &mut impl Rng) -> String {
    let starts: Vec<usize> = line
        .char_indices()
        .filter(|&(i, c)| {
            (c.is_ascii_digit() || c == '-')
                && line[..i]
                    .chars()
                    .last()
                    .is_none_or(|p| !p.is_ascii_alphanumeric() && p != '_' && p != '.')
        })
        .map(|(i, _)| i)
        .collect();
    let Some(&start) = starts.get(rng.gen_range(0..starts.len().max(1))) else {
        return line.to_string();
    };
    let end = line[start + 1..]
        .find(|c: char| {
            !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+' || c == '_')
        })
        .map_or(line.len(), |e| start + 1 + e);
    let value = EXTREMES[rng.gen_range(0..EXTREMES.len())];
    format!("{}{value}{}", &line[..start], &line[end..])
}

fn inputs() -> usize {
    std::env::var("ROLLAND_FUZZ_INPUTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200_000)
}

/// What an accepted deployment must hold: nothing later divides by a zero period.
fn accepted_deployment(d: &Deployment) {
    assert!(d.supervisor.period_ms >= 1.0);
    for p in d.processes.values() {
        assert!(p.period_ns() >= 500_000, "{p:?}");
        assert!(
            p.deadline_ns() > 0 && p.deadline_ns() <= p.period_ns(),
            "{p:?}"
        );
    }
}

fn accepted_chair(c: &ChairConfig) {
    let l = &c.limits;
    for v in [
        l.v_max,
        l.v_reverse_max,
        l.omega_max,
        l.accel_max,
        l.decel_max,
        l.alpha_max,
    ] {
        assert!(v > 0.0 && v.is_finite());
    }
    assert!(c.footprint_bounds().iter().all(|v| v.abs() <= 3.0));
}

fn accepted_scenario(s: &Scenario) {
    assert!(s.duration_s > 0.0 && s.duration_s <= 86_400.0);
    assert!(s.start.iter().all(|v| v.is_finite()));
}

#[test]
fn generated_inputs_never_panic_the_parsers_and_what_they_accept_is_in_range() {
    let repo = common::repo();
    let read = |p: &str| std::fs::read_to_string(repo.join(p)).expect("a project file");
    let deployments = [read("rt_config/sim.toml"), read("rt_config/sim_rt.toml")];
    let chair = read("rt_config/chair.toml");
    let scenario = read("scenarios/office_demo.toml");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let n = inputs();
    let mut accepted = [0usize; 3];
    let dep_path = repo.join("rt_config/fuzz.toml");
    for k in 0..n {
        match k % 3 {
            0 => {
                let text = mutate(&deployments[k % 2], &mut rng);
                if let Ok(d) = Deployment::parse(&text, &dep_path) {
                    accepted_deployment(&d);
                    accepted[0] += 1;
                }
            }
            1 => {
                if let Ok(c) = ChairConfig::from_toml(&mutate(&chair, &mut rng), "fuzz.toml") {
                    accepted_chair(&c);
                    accepted[1] += 1;
                }
            }
            _ => {
                let text = mutate(&scenario, &mut rng);
                if let Ok(s) = Scenario::parse(&text, Path::new("fuzz.toml")) {
                    accepted_scenario(&s);
                    accepted[2] += 1;
                }
            }
        }
    }
    eprintln!(
        "{n} inputs; accepted: deployment {}, chair {}, scenario {}",
        accepted[0], accepted[1], accepted[2]
    );
    // The generator must reach both sides: some variants stay valid, most do not.
    for a in accepted {
        assert!(a > 0 && a < n / 3, "{accepted:?}");
    }
}

/// Negative control: the old check ("positive") lets a period of 1e-7 ms through, and the
/// property the fuzz test asserts catches it.
#[test]
fn a_period_of_1e7_ms_is_refused_with_its_field() {
    let text = std::fs::read_to_string(common::repo().join("rt_config/sim.toml")).unwrap();
    let bad = text.replacen("period_ms = 20", "period_ms = 1e-7", 1);
    assert_ne!(bad, text);
    let e = Deployment::parse(&bad, Path::new("sim.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sim.toml") && e.contains(".period_ms") && e.contains("within"),
        "{e}"
    );
    let old_check = |v: f64| v.is_finite() && v > 0.0;
    assert!(
        old_check(1e-7) && (1e-7f64 * 1e6) as u64 == 0,
        "would have divided by zero"
    );
}
