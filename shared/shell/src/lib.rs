//! The one shell every process binary runs: a process declared once (`rolland_process`)
//! on iceoryx2, in real time. A process's binary is one line: `serve::<MappingState>()`.
//!
//! The shell loads what the declaration needs (the scenario, its world), parses and checks the
//! parameters, prepares the resource (kept in the cache directory if the declaration names a
//! file; the heartbeat says "starting" meanwhile), sets the state up, opens the ports and runs
//! the cycle of `rolland_runtime::process_main` until SIGTERM.

use rolland_process::{Process, Setting};
use rolland_runtime::cache::{self, CacheNote};
use rolland_runtime::{monotonic_ns, process_main, CycleInfo, ProcessContext, ShellError};
use rolland_world::scenario::Scenario;
use rolland_world::{Footprint, OccupancyMap};
use std::process::ExitCode;

/// Runs process `P` as this executable.
pub fn serve<P: Process>() -> ExitCode {
    let default_name = P::BINARY.strip_prefix("rolland-").unwrap_or(P::BINARY);
    process_main(default_name, |ctx| {
        let (scenario, world) = needs::<P>(ctx)?;
        let run = rolland_runtime::RunIdentity::from_env();
        let setting = Setting {
            name: &ctx.name,
            chair: &ctx.chair,
            epoch_ns: ctx.epoch_ns,
            now_ns: monotonic_ns(),
            scenario: scenario.as_ref(),
            world: world.as_ref(),
            live: true,
            run_dir: Some(&run.root),
            deployment: facts(&ctx.deployment, &ctx.chair),
        };
        let setup = |e: rolland_process::SetupError| ShellError::Setup(e.to_string());
        let params = P::params(&ctx.section.params, &setting).map_err(setup)?;
        let resource = prepare::<P>(ctx, &params, &setting)?;
        let mut state = P::set_up(&params, &setting, resource).map_err(setup)?;
        let mut ports = P::open(&mut ctx.ipc)?;
        Ok(move |cycle: &CycleInfo| state.cycle(cycle.now_ns, &mut ports))
    })
}

/// The facts of `deployment` its processes' parameters are judged against.
pub fn facts(
    deployment: &rolland_runtime::Deployment,
    chair: &rolland_chair::ChairConfig,
) -> rolland_process::DeploymentFacts {
    rolland_process::DeploymentFacts {
        test_switches: deployment.allows_test_switches(),
        chain_ms: deployment.chain_ms(chair),
        cmd_timeout_ms: chair.base.cmd_timeout_ms,
        drive_hold_ms: deployment.drive_hold_ms(),
    }
}

/// The scenario and its world, if the declaration needs them.
fn needs<P: Process>(
    ctx: &ProcessContext,
) -> Result<(Option<Scenario>, Option<OccupancyMap>), ShellError> {
    if !(P::NEEDS.scenario || P::NEEDS.world) {
        return Ok((None, None));
    }
    let path = ctx
        .scenario_path
        .clone()
        .ok_or_else(|| ShellError::Setup("no scenario (ROLLAND_SCENARIO)".into()))?;
    let scenario = Scenario::load(&path).map_err(|e| ShellError::Setup(e.to_string()))?;
    let world = match P::NEEDS.world {
        true => {
            let footprint = Footprint::new(&ctx.chair.geometry.footprint, 0.0125);
            let world = scenario.load_world(&footprint);
            Some(world.map_err(|e| ShellError::Setup(e.to_string()))?)
        }
        false => None,
    };
    Ok((Some(scenario), world))
}

/// The resource, from the cache directory if the declaration names a file; the heartbeat says
/// "starting" while it is made, so slow is told apart from hung.
fn prepare<P: Process>(
    ctx: &ProcessContext,
    params: &P::Params,
    setting: &Setting,
) -> Result<P::Resource, ShellError> {
    let Some(file) = P::resource_file(params, setting) else {
        let made = ctx.while_starting(|| P::prepare(params, setting, None))?;
        return made
            .map(|(value, _, _)| value)
            .map_err(|e| ShellError::Setup(e.to_string()));
    };
    let dir = cache::default_dir();
    let made = ctx.while_starting(|| {
        cache::cached(dir.as_deref(), &file, |kept| {
            P::prepare(params, setting, kept)
        })
    })?;
    let (value, note) = made.map_err(|e| ShellError::Setup(e.to_string()))?;
    let (name, what) = (&ctx.name, P::RESOURCE);
    match note {
        CacheNote::Loaded(p) => eprintln!("rolland-{name}: {what} from {}", p.display()),
        CacheNote::Stored(p) => eprintln!("rolland-{name}: {what} built, kept in {}", p.display()),
        CacheNote::Skipped(why) => eprintln!("rolland-{name}: {what} built, not cached: {why}"),
    }
    Ok(value)
}
