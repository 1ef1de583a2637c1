//! `sim`: the simulated chair and world, in place of the laser, base and imu drivers.
//! Publishes the drivers' topics (`laser/front`, `laser/rear`, `odom`, `imu/head`) and the
//! ground truth (`sim/truth`); drives with `cmd/safe` through the base watchdog. With
//! `params.sensors = false` (a replay) it publishes nothing but its heartbeat.

use rolland_messages::topics;
use rolland_runtime::{process_main, ShellError};
use rolland_steps::params::parse_params;
use rolland_steps::scenario::Scenario;
use rolland_steps::sim::{SimParams, SimState};
use rolland_world::Footprint;
use std::process::ExitCode;

fn main() -> ExitCode {
    process_main("sim", |ctx| {
        let path = ctx
            .scenario_path
            .clone()
            .ok_or_else(|| ShellError::Setup("no scenario (ROLLAND_SCENARIO)".into()))?;
        let scenario = Scenario::load(&path).map_err(|e| ShellError::Setup(e.to_string()))?;
        let footprint = Footprint::new(&ctx.chair.geometry.footprint, 0.0125);
        let world = scenario
            .load_world(&footprint)
            .map_err(|e| ShellError::Setup(e.to_string()))?;
        let mut sim = SimState::new(world, &ctx.chair, &scenario, ctx.epoch_ns);
        let params: SimParams =
            parse_params(&ctx.section.params, &ctx.name).map_err(ShellError::Setup)?;

        let mut cmd_safe = ctx.ipc.subscriber(topics::CMD_SAFE)?;
        let mut stop = ctx.ipc.subscriber(topics::SUPERVISOR_STOP)?;
        let mut odom = ctx.ipc.publisher(topics::ODOM)?;
        let mut head = ctx.ipc.publisher(topics::IMU_HEAD)?;
        let mut truth = ctx.ipc.publisher(topics::SIM_TRUTH)?;
        let mut lasers = [
            ctx.ipc.publisher(topics::LASER_FRONT)?,
            ctx.ipc.publisher(topics::LASER_REAR)?,
        ];

        Ok(move |cycle: &rolland_runtime::CycleInfo| {
            let e = |e: rolland_runtime::IpcError| e.to_string();
            cmd_safe.update().map_err(e)?;
            stop.update().map_err(e)?;
            let now = cycle.now_ns;
            let tick = sim.step(now, cmd_safe.get(), stop.get());
            if !params.sensors {
                return Ok(()); // a replay publishes the sensor side
            }
            for (i, laser) in lasers.iter_mut().enumerate() {
                if tick.scans_due[i] {
                    laser
                        .publish_with(now, now, |scan| sim.render_scan(i, now, scan))
                        .map_err(e)?;
                }
            }
            odom.publish_copy(&tick.odom).map_err(e)?;
            head.publish_copy(&tick.head).map_err(e)?;
            truth.publish_copy(&tick.truth).map_err(e)?;
            Ok(())
        })
    })
}
