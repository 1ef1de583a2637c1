//! `control`: the mode arbiter — the user's request (`cmd/user`) or, autonomously, the planned
//! trajectory (`nav/trajectory`) tracked against odometry — published as `cmd/desired`.

use rolland_messages::topics;
use rolland_runtime::{process_main, CycleInfo, IpcError, ShellError};
use rolland_steps::control::{ControlInputs, ControlParams, ControlState};
use rolland_steps::params::parse_params;
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("control", |ctx| {
        let params: ControlParams =
            parse_params(&ctx.section.params, &ctx.name).map_err(ShellError::Setup)?;
        let mut state = ControlState::new(&params);
        let mut user = ctx.ipc.subscriber(topics::CMD_USER)?;
        let mut trajectory = ctx.ipc.subscriber(topics::NAV_TRAJECTORY)?;
        let mut odom = ctx.ipc.subscriber(topics::ODOM)?;
        let mut desired = ctx.ipc.publisher(topics::CMD_DESIRED)?;
        Ok(move |cycle: &CycleInfo| {
            let e = |e: IpcError| e.to_string();
            user.update().map_err(e)?;
            trajectory.update().map_err(e)?;
            odom.update().map_err(e)?;
            let inputs = ControlInputs {
                user: user.get(),
                trajectory: trajectory.get(),
                odom: odom.get(),
            };
            let (out, _verdict) = state.step(cycle.now_ns, &inputs);
            desired.publish_copy(&out).map_err(e)
        })
    })
}
