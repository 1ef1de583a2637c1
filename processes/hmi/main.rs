//! `hmi`: the user interfaces; for now the scenario's scripted user, publishing `cmd/user`
//! and `nav/goal`.

use rolland_messages::topics;
use rolland_runtime::{monotonic_ns, process_main, CycleInfo, IpcError, ShellError};
use rolland_steps::hmi::HmiState;
use rolland_steps::scenario::Scenario;
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("hmi", |ctx| {
        let path = ctx
            .scenario_path
            .clone()
            .ok_or_else(|| ShellError::Setup("no scenario (ROLLAND_SCENARIO)".into()))?;
        let scenario = Scenario::load(&path).map_err(|e| ShellError::Setup(e.to_string()))?;
        let mut state = HmiState::new(&scenario, ctx.epoch_ns);
        state.resume_at(monotonic_ns());
        let mut user = ctx.ipc.publisher(topics::CMD_USER)?;
        let mut goal = ctx.ipc.publisher(topics::NAV_GOAL)?;
        Ok(move |cycle: &CycleInfo| {
            let e = |e: IpcError| e.to_string();
            let out = state.step(cycle.now_ns);
            user.publish_copy(&out.cmd_user).map_err(e)?;
            if let Some(g) = out.goal {
                goal.publish_copy(&g).map_err(e)?;
            }
            Ok(())
        })
    })
}
