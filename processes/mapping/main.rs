//! `mapping`: lays every laser scan into the evidence grid and publishes it (`grid/evidence`)
//! with its exact distance grid (`grid/distance`, as often as planning reads it). Woken by each scan (trigger topics
//! `laser/front`, `laser/rear`).

use rolland_messages::topics;
use rolland_runtime::{process_main, CycleInfo, IpcError, ShellError};
use rolland_steps::mapping::{MappingParams, MappingState};
use rolland_steps::params::parse_params;
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("mapping", |ctx| {
        let params: MappingParams =
            parse_params(&ctx.section.params, &ctx.name).map_err(ShellError::Setup)?;
        params.validate(&ctx.name).map_err(ShellError::Setup)?;
        let mut state = MappingState::new(&ctx.chair, &params);
        let mut scans = [
            ctx.ipc.subscriber(topics::LASER_FRONT)?,
            ctx.ipc.subscriber(topics::LASER_REAR)?,
        ];
        let mut odom = ctx.ipc.subscriber(topics::ODOM)?;
        let mut grid = ctx.ipc.publisher(topics::GRID_EVIDENCE)?;
        let mut distance = ctx.ipc.publisher(topics::GRID_DISTANCE)?;
        Ok(move |cycle: &CycleInfo| {
            let e = |e: IpcError| e.to_string();
            odom.update().map_err(e)?;
            for sub in scans.iter_mut() {
                sub.update().map_err(e)?;
            }
            let out = state.step(cycle.now_ns, [scans[0].get(), scans[1].get()], odom.get());
            if let Some((s, o)) = out.publish {
                grid.publish_with(s, o, |g| state.write_grid(g))
                    .map_err(e)?;
            }
            if let (Some((s, o)), true) = (out.publish, out.distance) {
                // After the evidence grid: the safety layer is not kept waiting.
                state.update_distance();
                distance
                    .publish_with(s, o, |d| state.write_distance(d))
                    .map_err(e)?;
            }
            if out.errors.is_empty() {
                Ok(())
            } else {
                Err(out.errors.join("; "))
            }
        })
    })
}
