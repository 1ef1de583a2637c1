//! `laser_rear`: the rear scanner's driver (`laser/rear`). Declared once in `rolland_laser`
//! (`impl Process for LaserDriver<true>`).

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_laser::RearLaser>()
}
