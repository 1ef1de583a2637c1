//! `imu`: the head tracker's driver (`imu/head`). Declared once in `rolland_imu`
//! (`impl Process for ImuDriver`).

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_imu::ImuDriver>()
}
