//! `control`: the mode arbiter; in manual mode it passes the user's request (`cmd/user`) on as
//! `cmd/desired`.

use rolland_messages::topics;
use rolland_runtime::{process_main, CycleInfo, IpcError, ShellError};
use rolland_steps::control::{ControlParams, ControlState};
use rolland_steps::params::parse_params;
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("control", |ctx| {
        let params: ControlParams =
            parse_params(&ctx.section.params, &ctx.name).map_err(ShellError::Setup)?;
        let mut state = ControlState::new(&params);
        let mut user = ctx.ipc.subscriber(topics::CMD_USER)?;
        let mut desired = ctx.ipc.publisher(topics::CMD_DESIRED)?;
        Ok(move |cycle: &CycleInfo| {
            let e = |e: IpcError| e.to_string();
            user.update().map_err(e)?;
            let (out, _verdict) = state.step(cycle.now_ns, user.get());
            desired.publish_copy(&out).map_err(e)
        })
    })
}
