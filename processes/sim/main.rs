//! `sim`: the simulated chair and world, in place of the laser, base and imu drivers. Declared once in
//! `rolland_simulator` (`impl Process for SimState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_simulator::SimState>()
}
