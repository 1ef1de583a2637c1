//! The benches' office: the simulated chair at a pose in the built-in office world, and the
//! grids mapping makes from a second of its scans there.

use rolland_chair::ChairConfig;
use rolland_mapping::{MappingParams, MappingState};
use rolland_messages::*;
use rolland_simulator::SimState;
use rolland_world::scenario::Scenario;
use rolland_world::{Footprint, OccupancyMap};
use std::path::Path;

/// Rolland III at `pose` in the office: its configuration, the map, the simulator.
pub fn office_sim(pose: [f64; 3]) -> (ChairConfig, OccupancyMap, SimState) {
    let chair = ChairConfig::rolland3();
    let text = format!(
        "duration_s = 10\n[world]\nbuiltin = \"office\"\n[start]\npose = [{}, {}, {}]\n",
        pose[0], pose[1], pose[2]
    );
    let scenario = Scenario::parse(&text, Path::new("bench.toml")).expect("the scenario parses");
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .expect("the office world loads");
    let sim = SimState::new(world.clone(), &chair, &scenario, 0);
    (chair, world, sim)
}

/// Mapping after a second of scans (50 of each scanner) at `pose` in the office.
pub fn office_mapping(pose: [f64; 3]) -> MappingState {
    let (chair, _, mut sim) = office_sim(pose);
    let mut mapping = MappingState::new(&chair, &MappingParams::default());
    let mut scan = LaserScan::boxed();
    let odom = Pose2::new(0.0, 0.0, 0.0);
    for k in 0..50u64 {
        for i in 0..2 {
            sim.render_scan(i, k * 20_000_000, &mut scan);
            mapping
                .integrate(&scan, &odom)
                .expect("a simulated scan is valid");
        }
    }
    mapping
}
