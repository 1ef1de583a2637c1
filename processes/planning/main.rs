//! `planning`: the CBCPP (thesis chapter 4) — every cycle a trajectory from the chair's pose
//! to the current goal (`nav/goal`) on the newest distance grid (`grid/distance`, read in place
//! in shared memory), published as `nav/trajectory`; or, just as explicitly, why there is none.

use rolland_messages::topics;
use rolland_runtime::{process_main, CycleInfo, IpcError, ShellError};
use rolland_steps::params::parse_params;
use rolland_steps::planning::{PlanningInputs, PlanningParams, PlanningState};
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("planning", |ctx| {
        let params: PlanningParams =
            parse_params(&ctx.section.params, &ctx.name).map_err(ShellError::Setup)?;
        let config = params
            .config(&ctx.chair, &ctx.name)
            .map_err(ShellError::Setup)?;
        let mut state = PlanningState::new(&ctx.chair, &params, config);
        let mut goal = ctx.ipc.subscriber(topics::NAV_GOAL)?;
        let mut odom = ctx.ipc.subscriber(topics::ODOM)?;
        let mut grid = ctx.ipc.subscriber(topics::GRID_DISTANCE)?;
        let mut trajectory = ctx.ipc.publisher(topics::NAV_TRAJECTORY)?;
        Ok(move |cycle: &CycleInfo| {
            let e = |e: IpcError| e.to_string();
            goal.update().map_err(e)?;
            odom.update().map_err(e)?;
            grid.update().map_err(e)?;
            let inputs = PlanningInputs {
                goal: goal.get(),
                odom: odom.get(),
                grid: grid.get(),
            };
            trajectory
                .publish_filled(|t| {
                    state.step(cycle.now_ns, &inputs, t);
                })
                .map_err(e)
        })
    })
}
