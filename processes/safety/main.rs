//! `safety`: checks every desired command against the newest evidence grid with its virtual
//! sensor and publishes the only command the base obeys, `cmd/safe`, with the record of the
//! check on `safety/check`. Woken by each new evidence grid and each desired command; the grid
//! is read in place in shared memory.

use rolland_messages::topics;
use rolland_runtime::cache::{self, CacheNote};
use rolland_runtime::{process_main, CycleInfo, IpcError, ShellError};
use rolland_steps::params::parse_params;
use rolland_steps::safety::{SafetyInputs, SafetyParams, SafetyState};
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("safety", |ctx| {
        let params: SafetyParams =
            parse_params(&ctx.section.params, &ctx.name).map_err(ShellError::Setup)?;
        // The virtual-sensor table (cached, or built in about a second) before the first
        // cycle; meanwhile the heartbeat says "starting".
        let (chair, name) = (&ctx.chair, &ctx.name);
        let dir = params.table_cache.then(cache::default_dir).flatten();
        let table = ctx
            .while_starting(|| {
                cache::cached(dir.as_deref(), &params.table_file(chair), |bytes| {
                    params.make_table(chair, bytes.as_deref())
                })
            })?
            .map_err(|e| ShellError::Setup(format!("processes.{name}.{e}")))?;
        match &table.1 {
            CacheNote::Loaded(p) => {
                eprintln!("rolland-{name}: virtual sensors from {}", p.display())
            }
            CacheNote::Stored(p) => eprintln!(
                "rolland-{name}: virtual sensors built, kept in {}",
                p.display()
            ),
            CacheNote::Skipped(why) => {
                eprintln!("rolland-{name}: virtual sensors built, not cached: {why}")
            }
        }
        let mut state = SafetyState::with_table(chair, &params, table.0);
        let mut desired = ctx.ipc.subscriber(topics::CMD_DESIRED)?;
        let mut odom = ctx.ipc.subscriber(topics::ODOM)?;
        let mut grid = ctx.ipc.subscriber(topics::GRID_EVIDENCE)?;
        let mut stop = ctx.ipc.subscriber(topics::SUPERVISOR_STOP)?;
        let mut cmd_safe = ctx.ipc.publisher(topics::CMD_SAFE)?;
        let mut check = ctx.ipc.publisher(topics::SAFETY_CHECK)?;
        Ok(move |cycle: &CycleInfo| {
            let e = |e: IpcError| e.to_string();
            desired.update().map_err(e)?;
            odom.update().map_err(e)?;
            grid.update().map_err(e)?;
            stop.update().map_err(e)?;
            let inputs = SafetyInputs {
                desired: desired.get(),
                odom: odom.get(),
                grid: grid.get(),
                stop: stop.get(),
            };
            let (cmd, record) = state.step(cycle.now_ns, &inputs);
            cmd_safe.publish_copy(&cmd).map_err(e)?;
            check.publish_copy(&record).map_err(e)
        })
    })
}
