//! Adding a process is one declaration: this toy "cruise" user (always 0.4 m/s ahead) takes
//! the place of `hmi` in the default deployment, and the lockstep runner runs it beside the
//! declared set — the safety layer still keeps the chair off the walls.

use rolland_messages::*;
use rolland_process::{Declaration, NoParams, Process, Setting, SetupError, StepError};
use rolland_run::lockstep::run_lockstep_declared;
use rolland_runtime::Deployment;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;
use std::path::Path;

/// The toy: its params, ports and cycle.
struct Cruise;

impl Process for Cruise {
    const BINARY: &'static str = "rolland-cruise";
    type Params = NoParams;
    type Resource = ();
    type Ports<B: Bus> = B::Writer<VelocityCommand>;

    fn open<B: Bus>(bus: &mut B) -> Result<Self::Ports<B>, PortError> {
        bus.writer(topics::CMD_USER)
    }
    fn set_up(_: &NoParams, _: &Setting, (): ()) -> Result<Self, SetupError> {
        Ok(Cruise)
    }
    fn cycle<B: Bus>(&mut self, now: u64, user: &mut Self::Ports<B>) -> Result<(), StepError> {
        user.write(Some((now, now)), |c| c.v = 0.4)?;
        Ok(())
    }
}

/// The default deployment with `hmi` replaced by `[processes.cruise]` (`extra` added to it).
fn deployment(extra: &str) -> Deployment {
    let path = Path::new("rt_config/sim.toml");
    let text = std::fs::read_to_string(path).unwrap();
    // The deployment without hmi (its section and its params tables), with cruise instead.
    let mut kept = String::new();
    let mut in_hmi = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_hmi = line.starts_with("[processes.hmi]") || line.starts_with("[processes.hmi.");
        }
        if !in_hmi {
            kept += line;
            kept.push('\n');
        }
    }
    let cruise = format!(
        "[processes.cruise]\nbinary = \"rolland-cruise\"\ncritical = true\nperiod_ms = 50\ndeadline_ms = 40\n{extra}\n"
    );
    Deployment::parse(&format!("{kept}\n{cruise}"), path).unwrap()
}

fn run(extra: &str) -> Result<rolland_run::report::Report, String> {
    let deployment = deployment(extra);
    let chair = rolland_chair::load_chair_file(&deployment.chair_path).unwrap();
    let mut scenario = Scenario::load(Path::new("scenarios/office_demo.toml")).unwrap();
    scenario.duration_s = 10.0;
    scenario.faults.clear();
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    let mut declarations = rolland_run::declarations();
    declarations.insert(1, Box::new(Declaration::<Cruise>::new()));
    run_lockstep_declared(&deployment, &chair, &scenario, &world, None, declarations)
        .map(|(report, _)| report)
}

#[test]
fn a_toy_process_declared_in_a_few_lines_drives_the_chair_and_safety_still_guards_it() {
    let report = run("").unwrap();
    assert!(
        report.processes["cruise"].cycles > 100,
        "{:?}",
        report.processes["cruise"]
    );
    assert!(
        report.distance_m > 0.5,
        "the cruise user drove: {} m",
        report.distance_m
    );
    assert_eq!(report.collisions, 0);
}

#[test]
fn a_trigger_on_a_topic_the_process_does_not_read_is_refused_by_name() {
    let e = run("triggers = [\"odom\"]").unwrap_err();
    assert!(
        e.contains("processes.cruise.triggers: `odom` is not a topic rolland-cruise reads"),
        "{e}"
    );
}
