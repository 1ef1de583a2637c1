//! `laser_front`: the front scanner's driver (`laser/front`). Declared once in `rolland_laser`
//! (`impl Process for LaserDriver<false>`).

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_laser::FrontLaser>()
}
