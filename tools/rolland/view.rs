//! `rolland view`: a running set live in Foxglove, over the Foxglove WebSocket protocol (the
//! SDK's server). Attached to a run with `--run-id` (its deployment and scenario read from the
//! run's root), or a set started here from a deployment and scenario. The channels are the
//! recording's (`crate::foxglove_bridge`): the view in Foxglove's schemas, and every topic exactly.

use crate::foxglove_bridge::{Bridge, FloorPlan};
use crate::{prepare, Prepared, RunArgs};
use rolland_routegraph::{Annotations, RouteGraph, VoronoiParams};
use rolland_runtime::ipc::RunIdentity;
use rolland_runtime::{monotonic_ns, signals, Ipc};
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub struct ViewArgs {
    /// Deployment file (started here unless `--run-id` names a running one).
    #[arg(default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("scenarios/office_demo.toml"))]
    pub scenario: PathBuf,
    /// Join this running set instead of starting one.
    #[arg(long)]
    pub run_id: Option<String>,
    /// Address the server listens on (127.0.0.1: this machine only).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Port (Foxglove's default 8765; 0 picks a free one, printed).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Serve this long, s (default: until the set ends or Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
}

/// The floor plan a prepared run drives on, with its route graph if it is annotated.
pub fn floor_plan_of(p: &Prepared) -> Result<FloorPlan, String> {
    let graph = match Annotations::of_scenario(&p.scenario, &p.world).map_err(|e| e.to_string())? {
        Some(a) => Some(
            RouteGraph::build(&p.world, a, &VoronoiParams::default())
                .map_err(|e| format!("route graph: {e}"))?,
        ),
        None => None,
    };
    Ok(FloorPlan {
        map: p.world.clone(),
        graph,
    })
}

/// Static channels (floor plan, route graph) again this often, for viewers that join later.
const STATIC_EVERY_NS: u64 = 2_000_000_000;

pub fn view(a: &ViewArgs) -> Result<(), String> {
    signals::install_termination_handlers();
    match &a.run_id {
        Some(id) => {
            let files = crate::attach::run_files(id)?;
            let args = RunArgs::quiet_run(files.deployment, files.scenario, None);
            let p = prepare(&args)?;
            let ipc = crate::attach::attach(id, "view")?;
            serve(a, &ipc, &p, u64::MAX, Some(id))
        }
        None => {
            let args = RunArgs::quiet_run(a.deployment.clone(), a.scenario.clone(), a.duration);
            let p = prepare(&args)?;
            crate::realtime::with_running_set(&args, &p, |ipc, _sup, epoch| {
                serve(
                    a,
                    ipc,
                    &p,
                    epoch + (p.scenario.duration_s * 1e9) as u64,
                    None,
                )
            })
        }
    }
}

/// Serves until `set_ends_ns`, `--duration`, Ctrl-C, or the joined run `attached` has ended.
fn serve(
    a: &ViewArgs,
    ipc: &Ipc,
    p: &Prepared,
    set_ends_ns: u64,
    attached: Option<&str>,
) -> Result<(), String> {
    let run_gone = || attached.is_some_and(|id| !RunIdentity::named(id).root.exists());
    let floor_plan = floor_plan_of(p)?;
    let ctx = foxglove::Context::new();
    let names: Vec<String> = p.deployment.processes.keys().cloned().collect();
    let mut bridge = Bridge::open(&ctx, ipc, &p.deployment, &names, Some(&floor_plan))?;
    let server = ctx
        .websocket_server()
        .name(format!("rolland {}", p.deployment.deployment.name))
        .bind(a.host.clone(), a.port)
        .start_blocking()
        .map_err(|e| format!("{}:{}: {e}", a.host, a.port))?;
    println!(
        "rolland view: serving on ws://{}:{} — in Foxglove: Open connection → Foxglove WebSocket",
        a.host,
        server.port()
    );
    let start = monotonic_ns();
    let end = a
        .duration
        .map(|d| start + (d * 1e9) as u64)
        .unwrap_or(u64::MAX)
        .min(set_ends_ns);
    let mut static_at = 0;
    while monotonic_ns() < end && !signals::termination_requested() {
        if monotonic_ns() >= static_at {
            if run_gone() {
                println!("rolland view: the run has ended");
                break;
            }
            bridge.log_floor_plan();
            static_at = monotonic_ns() + STATIC_EVERY_NS;
        }
        bridge.pump()?;
        std::thread::sleep(Duration::from_millis(2));
    }
    server.stop().wait_blocking();
    Ok(())
}
